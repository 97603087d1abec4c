"""The schema of robot files (``models/*.yaml``): the chassis, the wheels and their placement, the
motors, the battery and the floor (re-exported by :mod:`planner.problem.schema`)."""

from __future__ import annotations

import re

from pydantic import Field, field_validator, model_validator

from planner.errors import ModelError
from planner.problem.schema_strict import Num, Str, _Strict
from planner.problem.yaml_errors import KeyPathError
from planner.robot.model import Wheel, check_wheel_layout

__all__ = ["BatterySpec", "BodySpec", "GroundSpec", "MotorSpec", "RobotFile", "WheelPlacement", "WheelSpec"]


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
