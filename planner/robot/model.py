"""The robot: an immutable description of an omni-directional robot with N wheels, and its physics.

Conventions (the paper's, eq. 1-7, generalised to N wheels)
-----------------------------------------------------------
* ``{w}`` is the world frame, ``{m}`` the body frame rotated by ``phi`` [rad].
* Wheel ``i`` touches the floor at ``p_i`` (body frame) and a positive wheel speed pushes the body
  along the unit vector ``d_i``; the rollers touching the floor turn about the axis ``a_i`` at
  ``roller_i`` from ``d_i`` (0 for an omni wheel, +-45 deg for a mecanum wheel), along which the
  ground's force acts. Rolling without slip: ``r cos(roller_i) w_i = a_i . (v + omega x p_i)``, i.e.
  ``r w = J v_body`` with the wheel Jacobian ``J`` of shape (N, 3), row
  ``i = (a_ix, a_iy, p_ix a_iy - p_iy a_ix) / cos(roller_i)`` (:attr:`Robot.J`). For the paper's three
  wheels ``J = B^T`` of eq. (1)-(4).
* Body-frame velocity ``v_body = (vx_body, vy_body, omega)`` [m/s, m/s, rad/s]; world velocity
  ``v_world = R(phi) v_body`` (eq. 5).
* The state used everywhere (planner, simulator, checks, CSV) is pose + body velocity,
  ``state = (x [m], y [m], phi [rad], vx_body [m/s], vy_body [m/s], omega [rad/s])``
  (:data:`STATE_NAMES`): with N > 3 the wheel speeds are not independent, so they are derived.
  The control is the N motor voltages ``E`` [V].

The physics lives in mixins along its seams, which :class:`Robot` combines with its fields, their
validation, the geometry and the kinematics here: :mod:`planner.robot.dynamics` (the drive train,
the motors' currents and the battery, the equations of motion and the inverse dynamics) and
:mod:`planner.robot.loads` (the normal loads and traction limits); :mod:`planner.robot.table2`
gives the paper's Table II.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cached_property

import numpy as np

from planner.errors import ModelError
from planner.robot.dynamics import EOM_CHUNK, RobotDynamics
from planner.robot.geometry import (
    PAPER_WHEEL_ANGLES_DEG,
    S_MATRIX,
    Wheel,
    check_wheel_layout,
    paper_wheels,
    rotation,
    rotation_term,
    to_body,
    to_world,
    wheel_jacobian,
)
from planner.robot.loads import WheelLoads
from planner.robot.state import HEADING, POSE, POSITION, STATE_DIM, STATE_NAMES, TWIST
from planner.robot.table2 import K2_PATTERN, K4_PATTERN, PaperCoefficients


@dataclasses.dataclass(frozen=True, kw_only=True)
class Robot(RobotDynamics, WheelLoads, PaperCoefficients):
    """An immutable omni-directional robot with N >= 3 wheels (the paper's Table I for N = 3).

    Every derived matrix and coefficient is a property computed from these fields. Wheel radius,
    inertia and damping and the motor are shared by all wheels.

    Parameters
    ----------
    mass_kg : float
        Body mass ``m``.
    inertia_kg_m2 : float
        Body rotational inertia ``J`` about the vertical axis.
    wheel_radius_m : float
        Wheel radius ``r``.
    wheel_inertia_kg_m2 : float
        Wheel (load) inertia ``J_L``.
    wheel_damping_N_m_s : float
        Wheel (load) damping ``c_L``.
    motor_inertia_kg_m2 : float
        Rotor inertia ``J_m``.
    motor_damping_N_m_s : float
        Motor damping ``c_m``.
    gear_ratio : float
        Gear ratio ``n`` (motor speed / wheel speed).
    resistance_ohm : float
        Terminal resistance ``R`` (``k_lr = 1/R``).
    torque_constant_N_m_A : float
        Torque constant ``k_M``.
    back_emf_V_s_rad : float
        Back-EMF constant ``k_E``.
    voltage_max_V : float
        Voltage limit ``e``: ``|E_i| <= e``.
    friction : float
        Wheel/floor friction coefficient ``mu`` (dimensionless).
    wheel_distance_m : float or None
        Default distance ``L`` of a wheel from the centre [m] (the paper's layout uses it).
    wheels : tuple of Wheel
        The wheels; empty: the paper's three at ``wheel_distance_m`` (resolved at construction,
        so the explicit list and the default are the same robot).
    body_radius_m : float or None
        Footprint circle radius [m]; ``None``: the largest wheel distance plus the wheel radius.
    gravity_m_s2 : float
        Gravitational acceleration ``g``.
    wheel_speed_max_rad_s : float or None
        Wheel speed limit ``u``; ``None`` means the steady no-load speed.
    current_max_A : float or None
        The motor driver's current limit [A]: ``|I_i| = |E_i - k_E n w_i| / R <= current_max_A``
        for every wheel; ``None``: a driver that delivers any current.
    com_height_m : float
        Height ``h`` of the centre of mass above the floor [m] (>= 0): the normal loads move with the
        acceleration (load transfer); 0: the static loads only.
    tip_margin : float
        Least normal load on any wheel as a fraction of ``m g / N`` (in [0, 1); 0: no wheel lifts).
    battery_voltage_V : float or None
        The battery's open-circuit voltage ``V`` [V]; ``None``: an ideal source (the bus is always at
        ``voltage_max_V``).
    battery_resistance_ohm : float
        The battery's internal resistance ``R_b`` [ohm] (with ``battery_voltage_V``): the bus sags to
        ``V_bus = (V + sqrt(V^2 - 4 R_b P)) / 2`` under the motors' electrical power ``P``.
    battery_current_max_A : float or None
        The battery's current limit ``P / V_bus <= battery_current_max_A`` [A]; ``None``: none.
    name : str
        Free text.
    """

    mass_kg: float
    inertia_kg_m2: float
    wheel_radius_m: float
    wheel_inertia_kg_m2: float
    wheel_damping_N_m_s: float
    motor_inertia_kg_m2: float
    motor_damping_N_m_s: float
    gear_ratio: float
    resistance_ohm: float
    torque_constant_N_m_A: float
    back_emf_V_s_rad: float
    voltage_max_V: float
    friction: float
    wheel_distance_m: float | None = None
    wheels: tuple = ()
    body_radius_m: float | None = None
    gravity_m_s2: float = 9.81
    wheel_speed_max_rad_s: float | None = None
    current_max_A: float | None = None
    com_height_m: float = 0.0
    tip_margin: float = 0.0
    battery_voltage_V: float | None = None
    battery_resistance_ohm: float = 0.0
    battery_current_max_A: float | None = None
    name: str = "robot"

    def __post_init__(self):
        positive = [
            "mass_kg", "inertia_kg_m2", "wheel_radius_m", "gear_ratio",
            "resistance_ohm", "torque_constant_N_m_A", "back_emf_V_s_rad", "voltage_max_V",
            "gravity_m_s2",
        ]
        non_negative = [
            "wheel_inertia_kg_m2", "wheel_damping_N_m_s", "motor_inertia_kg_m2",
            "motor_damping_N_m_s", "com_height_m", "tip_margin", "battery_resistance_ohm",
        ]
        for name in positive + non_negative + ["friction"]:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ModelError(f"{name} must be a finite number, got {value!r}")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ModelError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in non_negative:
            if getattr(self, name) < 0:
                raise ModelError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if not 0 < self.friction <= 2:
            raise ModelError(f"friction must be in (0, 2], got {self.friction!r}")
        if not self.tip_margin < 1:
            raise ModelError(f"tip_margin must be in [0, 1), got {self.tip_margin!r}")
        if self.battery_voltage_V is None and (self.battery_resistance_ohm or self.battery_current_max_A is not None):
            raise ModelError("battery_resistance_ohm and battery_current_max_A need battery_voltage_V")
        for name in ("wheel_speed_max_rad_s", "wheel_distance_m", "body_radius_m", "current_max_A",
                     "battery_voltage_V", "battery_current_max_A"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                      or not math.isfinite(value) or value <= 0):
                raise ModelError(f"{name} must be a finite number > 0, got {value!r}")
        wheels = tuple(self.wheels)
        if not wheels:
            if self.wheel_distance_m is None:
                raise ModelError("wheel_distance_m is needed for the paper's default wheel layout")
            wheels = paper_wheels(self.wheel_distance_m)
        if not all(isinstance(w, Wheel) for w in wheels):
            raise ModelError("wheels must be Wheel objects")
        object.__setattr__(self, "wheels", wheels)
        check_wheel_layout(wheels)
        low = self.static_loads_N.min() / self.normal_load_N
        if low <= self.tip_margin + 1e-9:   # (a wheel at exactly zero load, to rounding, lifts too)
            raise ModelError(f"the wheels' static loads lift a wheel: the least carries {low:.3g} of m g / N "
                             f"(tip_margin {self.tip_margin:g}); the centre of mass (the body origin) must lie "
                             "inside the wheels' contact points")

    def replace(self, **changes) -> "Robot":
        """A copy with some fields changed (the robot itself is immutable).

        ``roller_deg=g`` (not a field) sets every wheel's roller angle to ``+-g`` [deg], keeping each
        wheel's sign (a mecanum robot's rollers stay alternating); wheels with rollers at 0 cannot be
        given one this way.
        """
        if "roller_deg" in changes:
            g = float(changes.pop("roller_deg"))
            if g and any(w.roller_deg == 0 for w in self.wheels):
                raise ModelError("roller_deg: this robot has wheels with rollers at 0 deg; give each wheel's "
                                 "roller_deg in its wheels: list")
            changes["wheels"] = tuple(dataclasses.replace(w, roller_deg=math.copysign(g, w.roller_deg))
                                      for w in self.wheels)
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ geometry
    @property
    def wheel_count(self) -> int:
        """Number of wheels ``N``."""
        return len(self.wheels)

    @cached_property
    def J(self) -> np.ndarray:
        """Wheel Jacobian, shape (N, 3): ``r w = J v_body``; row ``i = (d_ix, d_iy, p_i x d_i)``."""
        return wheel_jacobian(self.wheels)

    @property
    def B(self) -> np.ndarray:
        """Geometry matrix ``B = J^T`` of eq. (1), shape (3, N): body force = ``B @ traction``."""
        return self.J.T

    @cached_property
    def mass_matrix(self) -> np.ndarray:
        """Body mass matrix ``M = diag(m, m, J)`` [kg, kg, kg m^2]."""
        return np.diag([self.mass_kg, self.mass_kg, self.inertia_kg_m2])

    @cached_property
    def roller_cos(self) -> np.ndarray:
        """``cos(roller_i)``, shape (N,): 1 for omni wheels; the ground's traction ``T_i`` is the
        axle's force ``T_J,i`` divided by it."""
        return np.array([w.roller_cos for w in self.wheels], float)

    @property
    def has_rollers(self) -> bool:
        """Some wheel's rollers are not at 0 deg (a mecanum wheel)."""
        return bool(np.any(self.roller_cos < 1.0))

    @cached_property
    def body_to_wheel(self) -> np.ndarray:
        """``J / r``, shape (N, 3): ``w = body_to_wheel @ v_body`` [rad/s per m/s]."""
        return self.J / self.wheel_radius_m

    @cached_property
    def wheel_to_body(self) -> np.ndarray:
        """``r J^+``, shape (3, N): the body velocity that rolling wheels at speeds ``w`` give
        (least squares when N > 3; exact for wheel speeds of a rolling motion)."""
        return self.wheel_radius_m * np.linalg.pinv(self.J)

    @property
    def footprint_radius_m(self) -> float:
        """Footprint circle [m]: ``body_radius_m``, else the largest wheel distance plus ``r``."""
        if self.body_radius_m is not None:
            return float(self.body_radius_m)
        return max(w.distance_m for w in self.wheels) + self.wheel_radius_m

    @property
    def wheel_positions_m(self) -> np.ndarray:
        """Contact points, shape (N, 2) [m], body frame."""
        return np.array([w.position_m for w in self.wheels])

    # ---------------------------------------------------------------- kinematics
    def wheel_speeds(self, v_body) -> np.ndarray:
        """Wheel speeds [rad/s], shape (..., N), of rolling wheels at body velocity ``v_body`` (..., 3)."""
        return np.asarray(v_body, float) @ self.body_to_wheel.T

    def body_velocity(self, w) -> np.ndarray:
        """Body velocity (..., 3) from wheel speeds (..., N) (eq. 4; least squares when N > 3)."""
        return np.asarray(w, float) @ self.wheel_to_body.T


__all__ = ["EOM_CHUNK", "HEADING", "K2_PATTERN", "K4_PATTERN", "PAPER_WHEEL_ANGLES_DEG", "POSE", "POSITION",
           "Robot", "STATE_DIM", "STATE_NAMES", "S_MATRIX", "TWIST", "Wheel", "check_wheel_layout", "paper_wheels",
           "rotation", "rotation_term", "to_body", "to_world", "wheel_jacobian"]
