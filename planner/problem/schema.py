"""The schema of robot files (``models/*.yaml``) and problem files (``problems/*.yaml``), pydantic v2.

Strict: an unknown key, a number given as a string or boolean (``mass: "2"``, ``mass: true``), a
non-finite number, or a value outside its range is an error; an int is still a valid float.
Every field's description gives its meaning and unit, and is quoted in error messages
(:mod:`planner.problem.yaml_errors`). Cross-field checks raise :class:`~planner.problem.yaml_errors.KeyPathError`
naming the key they concern.

These classes are the single declaration of the file formats and of their defaults; the plain
dataclasses of :mod:`planner.problem.frozen` are built from them by keyword.

The robot file's classes live in :mod:`planner.problem.schema_robot`, the real field's (waypoints,
obstacles, keep-in, segments) in :mod:`planner.problem.schema_field`, on the strict base of
:mod:`planner.problem.schema_strict`; this module holds the problem file itself and re-exports them all.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from planner.problem.schema_field import (
    CircleSpec,
    KeepInSpec,
    ObstacleSpec,
    PointAtSpec,
    SegmentSpec,
    VectorSpec,
    WaypointSpec,
    _window_ordered,
)
from planner.problem.schema_field import Polygon as Polygon
from planner.problem.schema_robot import (
    BatterySpec,
    BodySpec,
    GroundSpec,
    MotorSpec,
    RobotFile,
    WheelPlacement,
    WheelSpec,
)
from planner.problem.schema_strict import Bool, Int, Num, Str, _Strict
from planner.problem.yaml_errors import KeyPathError

__all__ = [
    "BaselineSpec", "BatterySpec", "BodySpec", "CircleSpec", "ExpectSpec", "FieldSpec", "GroundSpec", "KeepInSpec",
    "MarginsSpec",
    "MotorSpec", "ObstacleSpec", "PlannerSpec", "PointAtSpec", "ProblemFile", "ReferenceSpec", "RobotFile",
    "SegmentSpec", "StateSpec", "VectorSpec", "WaypointSpec", "WheelPlacement", "WheelSpec",
]
# ``Polygon`` moved to schema_field; imported above so that it stays importable from here.

# ---------------------------------------------------------------------------- problem file


class StateSpec(_Strict):
    """``start:`` / ``goal:``: a world-frame pose and velocity."""

    x: Num = Field(0.0, description="the x coordinate [m, world frame]")
    y: Num = Field(0.0, description="the y coordinate [m, world frame]")
    phi: Num | Literal["free"] | None = Field(None, description="the heading [rad], or 'free' (goal only)")
    phi_deg: Num | None = Field(None, description="the heading [deg]")
    speed: Num | None = Field(None, ge=0, description="the translational speed [m/s]")
    heading: Num | None = Field(None, description="the velocity's direction [rad, world frame]")
    heading_deg: Num | None = Field(None, description="the velocity's direction [deg, world frame]")
    vx: Num | None = Field(None, description="the velocity's x component [m/s, world frame]")
    vy: Num | None = Field(None, description="the velocity's y component [m/s, world frame]")
    omega: Num = Field(0.0, description="the turn rate [rad/s]")
    not_before_s: Num | None = Field(None, ge=0, description="the earliest arrival at the goal [s from the start]")
    not_after_s: Num | None = Field(None, ge=0, description="the latest arrival at the goal [s from the start]")

    @model_validator(mode="after")
    def _one_way_each(self):
        _window_ordered(self)
        if self.phi is not None and self.phi_deg is not None:
            raise KeyPathError("phi_deg", "give phi or phi_deg, not both")
        if self.heading is not None and self.heading_deg is not None:
            raise KeyPathError("heading_deg", "give heading or heading_deg, not both")
        polar = self.speed is not None or self.heading is not None or self.heading_deg is not None
        cartesian = self.vx is not None or self.vy is not None
        if polar and cartesian:
            raise KeyPathError("vx" if self.vx is not None else "vy", "give speed/heading or vx/vy, not both")
        if (self.heading is not None or self.heading_deg is not None) and self.speed is None:
            raise KeyPathError("heading" if self.heading is not None else "heading_deg",
                               "heading given without speed; add speed [m/s] (the heading is the direction of "
                               "the velocity) or remove the heading")
        return self

    @property
    def moving(self) -> bool:
        """Any non-zero speed, velocity component or turn rate."""
        return bool(self.speed or self.vx or self.vy or self.omega)


class BaselineSpec(_Strict):
    """``baseline:``: the motion the optimum is compared with."""

    kind: Literal["cubic", "trapezoid"] = "cubic"
    v_max: Num | None = Field(None, gt=0, description="[m/s]; default: the Velocity Cone's D'")
    a_max: Num | None = Field(None, gt=0, description="[m/s^2]; default: the No-Slip Cone's D'")


class MarginsSpec(_Strict):
    """``planner.margins:``: fractions of each limit kept in reserve (0 = none)."""

    voltage: Num = Field(0.0, ge=0, lt=1, description="the fraction of e kept in reserve")
    friction: Num = Field(0.0, ge=0, lt=1, description="the fraction of mu m g / N kept in reserve")
    wheel_speed: Num = Field(0.0, ge=0, lt=1, description="the fraction of u kept in reserve")
    current: Num = Field(0.0, ge=0, lt=1, description="the fraction of motor.current_max kept in reserve")


class PlannerSpec(_Strict):
    """``planner:``: mesh, multi-start, constraint set, margins."""

    constraints: Literal["full", "cones", "no_slip_off"] = "full"
    intervals: Int = Field(40, ge=4, le=2000, description="the number of mesh intervals")
    degree: Int | None = Field(
        None, ge=1, le=9, description="the collocation degree (null: 1 for hermite_simpson, 3 for radau and legendre)")
    scheme: Literal["radau", "legendre", "hermite_simpson"] = Field(
        "hermite_simpson", description="the transcription: separated Hermite-Simpson (default), or Radau or Legendre "
                                       "collocation of any degree")
    starts: Int = Field(3, ge=1, le=20, description="the number of multi-start initial guesses")
    facets: Int = Field(16, ge=8, le=512, description="the facets of the inscribed cones")
    refine: Bool = True
    control: Literal["hold", "ramp"] = Field(
        "ramp", description="the voltage between mesh points: 'hold' (held per interval, as a motor driver holds "
                            "a setpoint) or 'ramp' (a state ramping linearly, continuous in time)")
    smooth: Num | None = Field(
        None, gt=0, description="a voltage slew-rate limit [V/s] (with control: ramp); null: none")
    margins: MarginsSpec = MarginsSpec()

    @model_validator(mode="after")
    def _degree_of_scheme(self):
        if self.scheme == "hermite_simpson" and self.degree not in (None, 1):
            raise KeyPathError("degree", "hermite_simpson has one midpoint per interval: the degree must be 1 "
                                         "(or left out)")
        return self

    @property
    def resolved_degree(self) -> int:
        """The collocation degree: the given one, else 1 for hermite_simpson and 3 otherwise."""
        if self.degree is not None:
            return int(self.degree)
        return 1 if self.scheme == "hermite_simpson" else 3

    @model_validator(mode="after")
    def _smooth_needs_ramp(self):
        if self.smooth is not None and self.control != "ramp":
            raise KeyPathError("smooth", "a slew-rate limit needs the voltages as states: add control: ramp")
        return self


class FieldSpec(_Strict):
    """``field:``: the rectangle the robot must stay in [m]."""

    x: tuple[Num, Num] = Field(description="the allowed x range [min, max] [m]")
    y: tuple[Num, Num] = Field(description="the allowed y range [min, max] [m]")

    @model_validator(mode="after")
    def _ordered(self):
        for k in ("x", "y"):
            lo, hi = getattr(self, k)
            if not lo < hi:
                raise KeyPathError(k, f"expected [min, max] with min < max, got [{lo}, {hi}]")
        return self


class ExpectSpec(_Strict):
    """``expect:``: what the regression suite should find."""

    status: Literal["verified", "infeasible"]


class ReferenceSpec(_Strict):
    """``reference:``: a tracking reference for the closed-loop simulation."""

    kind: Literal["circle"]
    center: tuple[Num, Num] = Field(description="the circle's centre (x, y) [m]")
    radius: Num = Field(gt=0, description="the circle's radius [m]")
    rate: Num = Field(description="the angular rate around the centre [rad/s]")
    phi: Num = Field(0.0, description="the constant heading [rad]")
    revolutions: Num = Field(1.0, gt=0, description="the number of laps")




class ProblemFile(_Strict):
    """Schema of ``problems/*.yaml``."""

    name: Str
    description: Str = ""
    robot: Str = Field(description="the robot file's path, relative to the problem file")
    start: StateSpec | None = None
    goal: StateSpec | None = None
    baseline: BaselineSpec = BaselineSpec()
    planner: PlannerSpec = PlannerSpec()
    field: FieldSpec | None = None
    expect: ExpectSpec | None = None
    reference: ReferenceSpec | None = None
    waypoints: list[WaypointSpec] = Field([], description="points visited in order between start and goal")
    obstacles: list[ObstacleSpec] = Field([], description="static keep-out regions, each a circle or a polygon")
    keep_in: KeepInSpec | None = Field(None, description="{polygon: [[x, y], ...]}: the convex region the "
                                                         "robot stays in [m]")
    segments: list[SegmentSpec] = Field([], description="limits per segment between consecutive points")

    @model_validator(mode="after")
    def _has_boundaries(self):
        if self.reference is None and (self.start is None or self.goal is None):
            raise KeyPathError("start" if self.start is None else "goal",
                               "required field is missing: a problem needs start and goal (or a tracking reference)")
        if self.start is not None and (self.start.not_before_s is not None or self.start.not_after_s is not None):
            key = "not_before_s" if self.start.not_before_s is not None else "not_after_s"
            raise KeyPathError(("start", key), "the start is at t = 0 by definition; a time window applies to "
                                               "the goal or a waypoint")
        if self.start is not None and self.start.phi == "free":
            raise KeyPathError("start.phi", "the start heading cannot be free (only goal.phi may be 'free'); "
                                            "give a number [rad] or phi_deg")
        if self.baseline.kind == "trapezoid":
            for which in ("start", "goal"):
                state = getattr(self, which)
                if state is not None and state.moving:
                    raise KeyPathError(which, "the trapezoid baseline is rest to rest; speed and omega must be 0")
        return self

    @model_validator(mode="after")
    def _field_layout(self):
        if self.field is not None and self.keep_in is not None:
            raise KeyPathError("keep_in", "give field or keep_in, not both (keep_in generalises the field "
                                          "rectangle)")
        n, seen = len(self.waypoints), {}
        for i, seg in enumerate(self.segments):
            if seg.index > n:
                raise KeyPathError(("segments", i, "index"), f"segment {seg.index} does not exist: with {n} "
                                   f"waypoint{'' if n == 1 else 's'} the segments are 0..{n}")
            if seg.index in seen:
                raise KeyPathError(("segments", i, "index"), f"segment {seg.index} is given twice (segments"
                                   f"[{seen[seg.index]}] and segments[{i}]); merge them into one entry")
            seen[seg.index] = i
        return self
