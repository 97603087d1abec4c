"""The schema of robot files (``models/*.yaml``) and problem files (``problems/*.yaml``), pydantic v2.

Strict: an unknown key, a number given as a string or boolean (``mass: "2"``, ``mass: true``), a
non-finite number, or a value outside its range is an error; an int is still a valid float.
Every field's description gives its meaning and unit, and is quoted in error messages
(:mod:`planner.yaml_errors`). Cross-field checks raise :class:`~planner.yaml_errors.KeyPathError`
naming the key they concern.

These classes are the single declaration of the file formats and of their defaults; the plain
dataclasses of :mod:`planner.problem` are built from them by keyword.
"""

from __future__ import annotations

import re
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict, field_validator, model_validator

from .errors import ModelError
from .model import Wheel, check_wheel_layout
from .yaml_errors import KeyPathError

__all__ = [
    "BaselineSpec", "BodySpec", "ExpectSpec", "FieldSpec", "GroundSpec", "MarginsSpec", "MotorSpec",
    "PlannerSpec", "ProblemFile", "ReferenceSpec", "RobotFile", "StateSpec", "WheelPlacement", "WheelSpec",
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
        return tuple(Wheel(angle_deg=w.angle_deg, drive_deg=w.drive_deg,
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

    @model_validator(mode="after")
    def _one_way_each(self):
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


class PlannerSpec(_Strict):
    """``planner:``: mesh, multi-start, constraint set, margins."""

    constraints: Literal["full", "cones", "no_slip_off"] = "full"
    intervals: Int = Field(40, ge=4, le=2000, description="the number of mesh intervals")
    degree: Int = Field(3, ge=1, le=9, description="the collocation degree")
    scheme: Literal["radau", "legendre", "hermite_simpson"] = "radau"
    starts: Int = Field(3, ge=1, le=20, description="the number of multi-start initial guesses")
    facets: Int = Field(16, ge=8, le=512, description="the facets of the inscribed cones")
    refine: Bool = True
    margins: MarginsSpec = MarginsSpec()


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

    @model_validator(mode="after")
    def _has_boundaries(self):
        if self.reference is None and (self.start is None or self.goal is None):
            raise KeyPathError("start" if self.start is None else "goal",
                               "required field is missing: a problem needs start and goal (or a tracking reference)")
        if self.start is not None and self.start.phi == "free":
            raise KeyPathError("start.phi", "the start heading cannot be free (only goal.phi may be 'free'); "
                                            "give a number [rad] or phi_deg")
        if self.baseline.kind == "trapezoid":
            for which in ("start", "goal"):
                state = getattr(self, which)
                if state is not None and state.moving:
                    raise KeyPathError(which, "the trapezoid baseline is rest to rest; speed and omega must be 0")
        return self
