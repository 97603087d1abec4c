"""The schema of robot files (``models/*.yaml``) and problem files (``problems/*.yaml``), pydantic v2.

Strict: an unknown key, a number given as a string or boolean (``mass: "2"``, ``mass: true``), a
non-finite number, or a value outside its range is an error; an int is still a valid float.
Every field's description gives its meaning and unit, and is quoted in error messages
(:mod:`planner.problem.yaml_errors`). Cross-field checks raise :class:`~planner.problem.yaml_errors.KeyPathError`
naming the key they concern.

These classes are the single declaration of the file formats and of their defaults; the plain
dataclasses of :mod:`planner.problem.frozen` are built from them by keyword.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict, field_validator, model_validator

from planner.errors import ModelError
from planner.problem.yaml_errors import KeyPathError
from planner.robot.model import Wheel, check_wheel_layout

__all__ = [
    "BaselineSpec", "BatterySpec", "BodySpec", "CircleSpec", "ExpectSpec", "FieldSpec", "GroundSpec", "KeepInSpec",
    "MarginsSpec",
    "MotorSpec", "ObstacleSpec", "PlannerSpec", "PointAtSpec", "ProblemFile", "ReferenceSpec", "RobotFile",
    "SegmentSpec", "StateSpec", "VectorSpec", "WaypointSpec", "WheelPlacement", "WheelSpec",
]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


# Strict scalar types: no silent coercion of booleans or strings into numbers, nor of numbers
# into booleans or integers.
Num = Annotated[float, Strict()]
Int = Annotated[int, Strict()]
Bool = Annotated[bool, Strict()]
Str = Annotated[str, Strict()]


# ------------------------------------------------------------------------------ robot file


class BodySpec(_Strict):
    """``body:``: the chassis."""

    mass: Num = Field(gt=0, description="m [kg]")
    inertia: Num = Field(gt=0, description="J [kg m^2]")
    wheel_distance: Num | None = Field(
        None, gt=0, description="L [m], the distance of every wheel without its own 'distance'")
    radius: Num | None = Field(
        None, gt=0, description="the footprint circle's radius [m] (default: largest wheel distance + r)")
    com_height: Num = Field(0.0, ge=0, description="h [m], the centre of mass' height above the floor (it is at "
                                                   "the body origin): the normal loads move with the acceleration")
    tip_margin: Num = Field(0.0, ge=0, lt=1, description="the least normal load on any wheel, as a fraction of "
                                                         "m g / N (0: no wheel lifts)")


class WheelSpec(_Strict):
    """``wheel:``: what all wheels share."""

    radius: Num = Field(gt=0, description="r [m]")
    inertia: Num = Field(ge=0, description="J_L [kg m^2]")
    damping: Num = Field(0.0, ge=0, description="c_L [N m s]")


class WheelPlacement(_Strict):
    """One item of ``wheels:``: where a wheel touches the floor and which way it pushes."""

    angle_deg: Num = Field(description="the contact point's direction from the centre, "
                                       "counter-clockwise from the body x axis [deg]")
    distance: Num | None = Field(None, gt=0, description="the contact point's distance from the centre [m] "
                                                         "(default: body.wheel_distance)")
    drive_deg: Num | None = Field(None, description="the direction a positive wheel speed pushes the body "
                                                    "[deg, body frame] (default: angle_deg + 90)")
    roller_deg: Num = Field(0.0, gt=-90, lt=90, description="the angle from drive_deg to the axis of the rollers "
                                                            "touching the floor [deg]: 0 an omni wheel, +-45 a "
                                                            "mecanum wheel")


class MotorSpec(_Strict):
    """``motor:``: one motor and gearbox per wheel, all alike."""

    inertia: Num = Field(ge=0, description="J_m [kg m^2]")
    damping: Num = Field(0.0, ge=0, description="c_m [N m s]")
    gear_ratio: Num = Field(gt=0, description="n")
    resistance: Num = Field(gt=0, description="R [ohm]")
    torque_constant: Num = Field(gt=0, description="k_M [N m/A]")
    back_emf_constant: Num = Field(gt=0, description="k_E [V s/rad]")
    voltage_max: Num = Field(gt=0, description="e [V]")
    wheel_speed_max: Num | None = Field(None, gt=0, description="u [rad/s]")
    current_max: Num | None = Field(None, gt=0, description="the motor driver's current limit [A]: "
                                                            "|E - k_E n w| / R <= current_max on every wheel")


class BatterySpec(_Strict):
    """``battery:``: the battery that feeds the motor drivers (without it: an ideal source at motor.voltage_max)."""

    voltage: Num = Field(gt=0, description="V [V], the open-circuit voltage")
    internal_resistance: Num = Field(gt=0, description="R_b [ohm]: the bus sags to (V + sqrt(V^2 - 4 R_b P)) / 2 "
                                                       "under the motors' electrical power P")
    current_max: Num | None = Field(None, gt=0, description="the battery's current limit [A] (null: none)")


class GroundSpec(_Strict):
    """``ground:``: the floor."""

    friction: Num = Field(gt=0, le=2, description="mu")
    gravity: Num = Field(9.81, gt=0, description="g [m/s^2]")


class RobotFile(_Strict):
    """Schema of ``models/*.yaml``.

    Without ``wheels:`` the robot has the paper's three wheels at ``body.wheel_distance``; with
    it, three or more wheels, each at its own ``distance`` or at ``body.wheel_distance``.
    """

    name: Str = "robot"
    body: BodySpec
    wheel: WheelSpec
    wheels: list[WheelPlacement] | None = Field(None, description="a list of 3 or more wheels")
    motor: MotorSpec
    battery: BatterySpec | None = None
    ground: GroundSpec
    controller: dict[Str, Num | list[Num]] | None = None

    @field_validator("wheels", mode="before")
    @classmethod
    def _a_list_if_given(cls, value):
        if value is None:
            raise ValueError("expected a list of 3 or more wheels, got nothing (null); remove the key for the "
                             "paper's three wheels at body.wheel_distance")
        return value

    def wheel_layout(self) -> tuple[Wheel, ...]:
        """The wheels of ``wheels:`` (distances defaulted), or ``()`` for the paper's layout."""
        if self.wheels is None:
            return ()
        return tuple(Wheel(angle_deg=w.angle_deg, drive_deg=w.drive_deg, roller_deg=w.roller_deg,
                           distance_m=w.distance if w.distance is not None else self.body.wheel_distance)
                     for w in self.wheels)

    @model_validator(mode="after")
    def _wheels_drive_the_body(self):
        if self.wheels is None:
            if self.body.wheel_distance is None:
                raise KeyPathError("body.wheel_distance", "required field is missing (expected L [m]): without a "
                                                          "'wheels:' list the robot has the paper's three wheels "
                                                          "at body.wheel_distance")
            return self
        if len(self.wheels) < 3:
            raise KeyPathError("wheels", f"a robot needs at least 3 wheels, got {len(self.wheels)}")
        for i, w in enumerate(self.wheels):
            if w.distance is None and self.body.wheel_distance is None:
                raise KeyPathError(("wheels", i, "distance"), "required field is missing: this wheel has no "
                                   "distance [m] and there is no body.wheel_distance to default to; give one")
        try:
            wheels = self.wheel_layout()
            check_wheel_layout(wheels)
        except ModelError as exc:
            numbered = re.search(r"wheels \d+ and \d+", str(exc)) is not None
            raise KeyPathError("wheels", f"{exc}" + (" (wheel k is item wheels[k-1])" if numbered else "")) from None
        return self


# ---------------------------------------------------------------------------- problem file


def _window_ordered(spec) -> None:
    """A time window's ends in order (equal: the time is fixed)."""
    lo, hi = spec.not_before_s, spec.not_after_s
    if lo is not None and hi is not None and lo > hi:
        raise KeyPathError("not_before_s", f"not_before_s = {lo} s is after not_after_s = {hi} s; the window "
                                           "[not_before_s, not_after_s] must not be empty (equal values fix the time)")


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


# ------------------------------------------------------------- problem file: the real field


class WaypointSpec(_Strict):
    """One item of ``waypoints:``: a point passed (or stopped at) between start and goal, in order."""

    x: Num = Field(description="the x coordinate [m, world frame]")
    y: Num = Field(description="the y coordinate [m, world frame]")
    phi: Num | None = Field(None, description="the heading of the body x axis there [rad] (default: free)")
    phi_deg: Num | None = Field(None, description="the heading of the body x axis there [deg] (default: free)")
    stop: Bool = Field(False, description="whether to arrive at rest: zero velocity [m/s] and zero turn rate "
                                          "[rad/s]")
    speed: Num | None = Field(None, ge=0, description=(
        "the translational speed there [m/s] (default: free); a nonzero speed needs heading or heading_deg; "
        "speed 0 fixes the velocity to zero but, unlike stop, leaves the turn rate free"))
    heading: Num | None = Field(None, description="the velocity's direction there [rad, world frame] (needs speed)")
    heading_deg: Num | None = Field(None, description="the velocity's direction there [deg, world frame] "
                                                      "(needs speed)")
    tolerance: Num = Field(0.0, ge=0, description="the largest allowed distance from (x, y) [m]; 0: exactly")
    not_before_s: Num | None = Field(None, ge=0, description="the earliest arrival there [s from the start]")
    not_after_s: Num | None = Field(None, ge=0, description="the latest arrival there [s from the start]")

    @model_validator(mode="after")
    def _consistent(self):
        _window_ordered(self)
        if self.phi is not None and self.phi_deg is not None:
            raise KeyPathError("phi_deg", "give phi or phi_deg, not both")
        if self.heading is not None and self.heading_deg is not None:
            raise KeyPathError("heading_deg", "give heading or heading_deg, not both")
        heading_key = "heading" if self.heading is not None else "heading_deg" if self.heading_deg is not None else None
        if heading_key and self.speed is None:
            raise KeyPathError(heading_key, "heading given without speed; add speed [m/s] (the heading is the "
                                            "direction of the velocity) or remove the heading")
        if self.stop and self.speed:
            raise KeyPathError("speed", f"stop: true means at rest, but speed is {self.speed} m/s; remove "
                                        "the speed or the stop")
        if self.speed and heading_key is None:
            raise KeyPathError("speed", f"speed {self.speed} m/s given without heading; add heading [rad] or "
                                        "heading_deg (the direction of the velocity), or remove the speed")
        return self


def _polygon_problem(vertices) -> str | None:
    """Why ``vertices`` is not a strictly convex simple polygon with 3 or more vertices, or ``None``."""
    n = len(vertices)
    if n < 3:
        return f"a polygon needs at least 3 vertices [[x, y], ...] [m], got {n}"
    if n > 3 and tuple(vertices[0]) == tuple(vertices[-1]):
        return "the last vertex repeats the first; list each vertex once (the polygon is closed implicitly)"
    edges = [(vertices[(i + 1) % n][0] - vertices[i][0], vertices[(i + 1) % n][1] - vertices[i][1])
             for i in range(n)]
    for i, e in enumerate(edges):
        if e == (0.0, 0.0):
            return f"vertices [{i}] and [{(i + 1) % n}] are the same point {list(vertices[i])}; list each vertex once"
    scale = max(math.hypot(*e) for e in edges)
    (x0, y0), (ex, ey) = vertices[0], edges[0]
    if all(abs(ex * (y - y0) - ey * (x - x0)) <= 1e-9 * scale * scale for x, y in vertices):
        return "zero area (the vertices lie on one line); a polygon needs an interior"
    turns, signs = [], set()
    for i in range(n):
        (ax, ay), (bx, by) = edges[i - 1], edges[i]  # the edges into and out of vertex i
        cross, dot = ax * by - ay * bx, ax * bx + ay * by
        if abs(cross) <= 1e-9 * scale * scale:
            return (f"vertex [{i}] {list(vertices[i])} is collinear with its neighbours (not a corner); "
                    "remove it or move it off the line")
        signs.add(cross > 0)
        turns.append(math.atan2(cross, dot))
    if len(signs) > 1:
        return ("not convex (it turns both ways); split it into convex polygons, or list the vertices in order "
                "around the boundary")
    if abs(abs(sum(turns)) - 2.0 * math.pi) > 1e-6:
        return "self-intersecting (its edges cross); list the vertices in order around the boundary"
    return None


Polygon = list[tuple[Num, Num]]
_POLYGON = "a convex polygon [[x, y], ...] [m, world frame]: 3 or more vertices in order (either way round)"


class CircleSpec(_Strict):
    """``circle:`` of an obstacle: a disc."""

    x: Num = Field(description="the centre's x coordinate [m, world frame]")
    y: Num = Field(description="the centre's y coordinate [m, world frame]")
    radius: Num = Field(gt=0, description="the radius [m]")


class VectorSpec(_Strict):
    """``velocity:`` / ``acceleration:`` of a moving obstacle: world-frame components."""

    x: Num = Field(description="the x component [m/s or m/s^2, world frame]")
    y: Num = Field(description="the y component [m/s or m/s^2, world frame]")


class ObstacleSpec(_Strict):
    """One item of ``obstacles:``: a keep-out region (the robot's footprint stays out of it); a circle
    may move: ``velocity`` (and ``acceleration``) from its position at the plan's start, standing
    still after ``until_s``."""

    circle: CircleSpec | None = Field(None, description="a disc {x, y, radius} [m] (its position at t = 0)")
    polygon: Polygon | None = Field(None, description=_POLYGON)
    velocity: VectorSpec | None = Field(None, description="a circle's velocity {x, y} at t = 0 [m/s, world frame]")
    acceleration: VectorSpec | None = Field(None, description="a circle's constant acceleration {x, y} [m/s^2, "
                                                              "world frame] (needs velocity)")
    until_s: Num | None = Field(None, ge=0, description="the time [s from the plan's start] after which the "
                                                        "circle stands still (needs velocity)")

    @model_validator(mode="after")
    def _one_shape(self):
        if self.circle is not None and self.polygon is not None:
            raise KeyPathError("polygon", "give circle or polygon, not both (one obstacle per item)")
        if self.circle is None and self.polygon is None:
            raise KeyPathError((), "an obstacle needs exactly one of circle: {x, y, radius} or polygon: "
                                   "[[x, y], ...] [m]")
        if self.polygon is not None and (why := _polygon_problem(self.polygon)):
            raise KeyPathError("polygon", why)
        for key in ("velocity", "acceleration", "until_s"):
            if getattr(self, key) is not None and self.polygon is not None:
                raise KeyPathError(key, "only a circle may move; give the moving obstacle as circle: {x, y, radius}")
            if key != "velocity" and getattr(self, key) is not None and self.velocity is None:
                raise KeyPathError(key, f"{key} given without velocity; add velocity: {{x, y}} [m/s] (its "
                                        "velocity at t = 0, may be {x: 0, y: 0}) or remove it")
        return self


class KeepInSpec(_Strict):
    """``keep_in:``: a convex region the robot's whole footprint stays inside (generalises ``field:``)."""

    polygon: Polygon = Field(description=_POLYGON)

    @model_validator(mode="after")
    def _convex(self):
        if why := _polygon_problem(self.polygon):
            raise KeyPathError("polygon", why)
        return self


class PointAtSpec(_Strict):
    """``point_at:`` of a segment: the body x axis faces a point throughout the segment."""

    x: Num = Field(description="the point's x coordinate [m, world frame]")
    y: Num = Field(description="the point's y coordinate [m, world frame]")
    tolerance_deg: Num = Field(gt=0, lt=90, description="the largest angle between the body x axis and the "
                                                        "direction to the point [deg]")


class SegmentSpec(_Strict):
    """One item of ``segments:``: limits on one segment (0: start to the first waypoint, ..., last: to the goal)."""

    index: Int = Field(ge=0, description="the segment: 0 runs from the start to waypoints[0], k from "
                                         "waypoints[k-1] to waypoints[k], len(waypoints) to the goal")
    max_speed: Num | None = Field(None, gt=0, description="the translational speed limit on the segment [m/s]")
    max_omega: Num | None = Field(None, gt=0, description="the turn-rate limit |omega| on the segment [rad/s]")
    point_at: PointAtSpec | None = Field(None, description="a point {x, y} [m] the body x axis faces, within "
                                                           "tolerance_deg [deg]")

    @model_validator(mode="after")
    def _something(self):
        if self.max_speed is None and self.max_omega is None and self.point_at is None:
            raise KeyPathError((), f"segment {self.index} has no limit; give max_speed [m/s], max_omega [rad/s] "
                                   "or point_at, or remove the entry")
        return self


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
