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

The equations of motion, written once
-------------------------------------
Each wheel, reflected to its axle (eq. 10-12 and 19), and the body (eq. 8 in the body frame)::

    J_w wdot_i + c_w w_i = n k_M/R (E_i - k_E n w_i) - r cos(roller_i) T_i,   J_w = J_L + n^2 J_m,  c_w = c_L + n^2 c_m
    M (vdot + omega S v) = sum_i T_i (a_i, p_i x a_i) = J^T (cos(roller) T)

With ``w = J v / r`` these give ``M_eff vdot = (n k_M/(R r)) J^T E - (D/r^2) J^T J v - omega M S v``,
``M_eff = M + (J_w/r^2) J^T J``, ``D = c_w + n^2 k_M k_E / R``, and the traction forces ``T`` [N]
of the ground on the wheels, along the roller axes (for an omni wheel, along its drive direction).
A mecanum robot is the same EOM with its own ``J``: the rollers enter only through ``J`` and
the ``cos(roller_i)`` between the axle's force ``T_J`` [N at the rim] and the ground's
``T = T_J / cos(roller_i)``. :meth:`Robot._eom` builds these expressions once; the CasADi functions
:attr:`Robot.dynamics` and :attr:`Robot.traction_function` and the NumPy evaluation
:meth:`Robot.f` / :meth:`Robot.traction_from_controls` all go through them. For the paper's robot
this is the corrected EOM (20) of ``shared/paper/READING-NOTES.md`` (tested to 1e-12).

The inverse dynamics of a kinematic motion (:meth:`Robot.inverse_dynamics`) gives the traction
and voltages a body motion needs. With N > 3 the body equation does not determine ``T`` (N
unknowns, 3 equations): the least-norm axle force ``T_J = cos(roller) T = J (J^T J)^-1 M (vdot +
omega S v)`` is taken, which is also the choice of least voltage norm (for omni wheels ``T_J = T``).

Normal loads: the centre of mass is at the body origin, ``com_height_m`` = h above the floor. With
``(a_x, a_y)`` the first two components of ``vdot + omega S v`` (body frame), the loads solve
``sum N_i = m g``, ``sum N_i x_i = -m h a_x``, ``sum N_i y_i = -m h a_y`` (:meth:`Robot.normal_loads_N`):
exactly for three wheels; for more (statically indeterminate: the split depends on the chassis'
compliance) the solution nearest to the equal share ``m g / N`` in the 2-norm. They are affine in the
acceleration, ``N = N_static + K a_xy``; at rest they follow the layout (a wheel nearer the centre of
mass carries more), and for a layout symmetric about both axes they are the equal share. The traction
limit of wheel ``i`` is ``mu N_i`` (eq. 30 with each wheel's own load).
"""

from __future__ import annotations

import dataclasses
import math
from functools import cached_property

import casadi as ca
import numpy as np

from planner.errors import ModelError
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
from planner.robot.state import HEADING, POSE, POSITION, STATE_DIM, STATE_NAMES, TWIST
from planner.robot.table2 import K2_PATTERN, K4_PATTERN, PaperCoefficients

#: Rows per call of the mapped EOM when many states are evaluated at once (the checks' grids).
EOM_CHUNK = 4096


@dataclasses.dataclass(frozen=True, kw_only=True)
class Robot(PaperCoefficients):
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

    # ------------------------------------------------------------ coefficients
    @property
    def k_lr(self) -> float:
        """Inverse terminal resistance ``k_lr = 1/R`` [1/ohm]."""
        return 1.0 / self.resistance_ohm

    @property
    def wheel_axle_inertia_kg_m2(self) -> float:
        """``J_w = J_L + n^2 J_m``: wheel and rotor inertia at the wheel axle [kg m^2]."""
        return self.wheel_inertia_kg_m2 + self.gear_ratio**2 * self.motor_inertia_kg_m2

    @property
    def wheel_axle_damping_N_m_s(self) -> float:
        """``c_w = c_L + n^2 c_m``: damping at the wheel axle [N m s]."""
        return self.wheel_damping_N_m_s + self.gear_ratio**2 * self.motor_damping_N_m_s

    @property
    def torque_per_volt_N_m_V(self) -> float:
        """``n k_M / R``: wheel-axle torque per volt at stall [N m/V]."""
        return self.gear_ratio * self.torque_constant_N_m_A / self.resistance_ohm

    @property
    def axle_friction_N_m_s(self) -> float:
        """``D = c_w + n^2 k_M k_E / R``: damping plus back-EMF at the wheel axle [N m s]."""
        return self.wheel_axle_damping_N_m_s + self.torque_per_volt_N_m_V * self.gear_ratio * self.back_emf_V_s_rad

    @cached_property
    def effective_mass_matrix(self) -> np.ndarray:
        """``M_eff = M + (J_w/r^2) J^T J``, shape (3, 3): body plus wheel inertia [kg, kg m^2]."""
        r = self.wheel_radius_m
        return self.mass_matrix + (self.wheel_axle_inertia_kg_m2 / r**2) * self.J.T @ self.J

    @cached_property
    def _eom_matrices(self) -> dict:
        """The constant matrices of the EOM ``vdot = Ku E - Kv v - omega Ks v`` (NumPy)."""
        r = self.wheel_radius_m
        Mi = np.linalg.inv(self.effective_mass_matrix)
        return {"Ku": Mi @ self.J.T * (self.torque_per_volt_N_m_V / r),        # (3, N) [m/s^2 / V]
                "Kv": Mi @ self.J.T @ self.J * (self.axle_friction_N_m_s / r**2),  # (3, 3) [1/s]
                "Ks": Mi @ self.mass_matrix @ S_MATRIX}                             # (3, 3)

    @property
    def k3(self) -> float:
        """``k3 = c_m + c_L/n^2`` of (16) [N m s]."""
        return self.motor_damping_N_m_s + self.wheel_damping_N_m_s / self.gear_ratio**2

    @property
    def wheel_speed_limit_rad_s(self) -> float:
        """Wheel speed limit ``u`` [rad/s]: the given one, else the no-load speed."""
        if self.wheel_speed_max_rad_s is not None:
            return float(self.wheel_speed_max_rad_s)
        return self.no_load_wheel_speed_rad_s

    @property
    def supply_voltage_V(self) -> float:
        """The most a motor can be given [V]: ``e``, or the battery's open-circuit ``V`` when lower."""
        return self.voltage_max_V if not self.has_battery else min(self.voltage_max_V, self.battery_voltage_V)

    @property
    def no_load_wheel_speed_rad_s(self) -> float:
        """Steady no-load wheel speed ``e / (n (k_E + k3/(k_lr k_M)))`` [rad/s] (``e`` the
        :attr:`supply_voltage_V`: a battery below ``e`` lowers it)."""
        g = self.k_lr * self.torque_constant_N_m_A
        return self.supply_voltage_V / (self.gear_ratio * (self.back_emf_V_s_rad + self.k3 / g))

    @property
    def normal_load_N(self) -> float:
        """The mean normal load per wheel, ``m g / N`` [N] (each wheel's: :meth:`normal_loads_N`)."""
        return self.mass_kg * self.gravity_m_s2 / self.wheel_count

    @property
    def traction_limit_N(self) -> float:
        """The mean traction limit per wheel, ``mu m g / N`` [N] (eq. 30; the scale of the traction;
        each wheel's at rest: :attr:`traction_limits_N`)."""
        return self.friction * self.normal_load_N

    @cached_property
    def _load_split(self) -> tuple[np.ndarray, np.ndarray]:
        """``(N_static (N,) [N], K (N, 2) [N per m/s^2])``: ``N = N_static + K (a_x, a_y)`` (module docstring)."""
        P = np.vstack([np.ones(self.wheel_count), self.wheel_positions_m.T])       # (3, N)
        Pp = np.linalg.pinv(P)                                                      # least-norm about n0
        n0 = np.full(self.wheel_count, self.normal_load_N)
        mg = self.mass_kg * self.gravity_m_s2
        static = n0 + Pp @ (np.array([mg, 0.0, 0.0]) - P @ n0)
        K = -self.mass_kg * self.com_height_m * Pp[:, 1:3]
        return static, K

    @property
    def static_loads_N(self) -> np.ndarray:
        """Each wheel's normal load at rest (or at constant velocity) [N], shape (N,)."""
        return self._load_split[0].copy()

    @property
    def load_transfer_N_s2_m(self) -> np.ndarray:
        """``K`` (N, 2) [N per m/s^2]: the loads' change per body acceleration ``(a_x, a_y)`` (0 when h = 0)."""
        return self._load_split[1].copy()

    @property
    def has_load_transfer(self) -> bool:
        """The centre of mass is above the floor (``com_height_m > 0``): the loads move with the acceleration."""
        return self.com_height_m > 0

    @property
    def traction_limits_N(self) -> np.ndarray:
        """Each wheel's traction limit at rest, ``mu N_i`` [N], shape (N,)."""
        return self.friction * self._load_split[0]

    def normal_loads_N(self, a_body_xy) -> np.ndarray:
        """Normal loads [N], shape (..., N), at body-frame accelerations ``(a_x, a_y)`` (..., 2) [m/s^2]
        (the first two components of ``vdot + omega S v``; module docstring)."""
        static, K = self._load_split
        return static + np.asarray(a_body_xy, float) @ K.T

    def normal_loads_expr(self, state, state_dot):
        """:meth:`normal_loads_N` as a CasADi expression of a state (6) and its derivative (6) [N]."""
        static, K = self._load_split
        v, vdot = state[TWIST], state_dot[TWIST]
        a = ca.vertcat(vdot[0] - v[2] * v[1], vdot[1] + v[2] * v[0])
        return ca.DM(static) + ca.mtimes(ca.DM(K), a)

    def motor_currents_A(self, wheel_speeds_rad_s, voltages_V):
        """Motor currents ``I_i = (E_i - k_E n w_i) / R`` [A], shape (..., N), at wheel speeds (..., N)
        [rad/s] under voltages (..., N) [V] (the motor's inductance neglected, as in the EOM)."""
        back_emf = self.back_emf_V_s_rad * self.gear_ratio * np.asarray(wheel_speeds_rad_s, float)
        return (np.asarray(voltages_V, float) - back_emf) / self.resistance_ohm

    @property
    def has_battery(self) -> bool:
        """A battery with its own voltage (``battery_voltage_V``): the bus sags with the power drawn."""
        return self.battery_voltage_V is not None

    def electrical_power_W(self, wheel_speeds_rad_s, voltages_V):
        """The motors' electrical power ``P = sum_i E_i I_i`` [W], shape (...,) (negative: regenerating)."""
        E = np.asarray(voltages_V, float)
        return np.sum(E * self.motor_currents_A(wheel_speeds_rad_s, E), axis=-1)

    def bus_voltage_V(self, power_W):
        """``V_bus = (V + sqrt(V^2 - 4 R_b P)) / 2`` [V], shape of ``power_W`` [W]; NaN where the bus
        collapses (``P > V^2 / (4 R_b)``); ``voltage_max_V`` without a battery."""
        P = np.asarray(power_W, float)
        if not self.has_battery:
            return np.full(P.shape, self.voltage_max_V)
        V, Rb = self.battery_voltage_V, self.battery_resistance_ohm
        disc = V**2 - 4.0 * Rb * P
        with np.errstate(invalid="ignore"):
            return np.where(disc >= 0, 0.5 * (V + np.sqrt(np.maximum(disc, 0.0))), np.nan)

    def battery_expr(self, state, E):
        """CasADi ``(P [W], V_bus [V], 4 R_b P / V^2)`` of a state (6) and voltages (N); the square root's
        argument is kept >= 1e-9 V^2 (the third, which must stay <= 1, says where the bus would collapse)."""
        P = ca.dot(E, self.current_expr(state, E))
        V, Rb = self.battery_voltage_V, self.battery_resistance_ohm
        load = 4.0 * Rb * P / V**2
        v_bus = 0.5 * V * (1.0 + ca.sqrt(ca.fmax(1.0 - load, 1e-9)))
        return P, v_bus, load

    def current_expr(self, state, E):
        """:meth:`motor_currents_A` as a CasADi expression of a state (6,) and voltages (N,) [A]."""
        w = ca.mtimes(ca.DM(self.body_to_wheel), state[TWIST])
        return (E - self.back_emf_V_s_rad * self.gear_ratio * w) / self.resistance_ohm

    # ---------------------------------------------------------------- kinematics
    def wheel_speeds(self, v_body) -> np.ndarray:
        """Wheel speeds [rad/s], shape (..., N), of rolling wheels at body velocity ``v_body`` (..., 3)."""
        return np.asarray(v_body, float) @ self.body_to_wheel.T

    def body_velocity(self, w) -> np.ndarray:
        """Body velocity (..., 3) from wheel speeds (..., N) (eq. 4; least squares when N > 3)."""
        return np.asarray(w, float) @ self.wheel_to_body.T

    # ------------------------------------------------------------------ dynamics
    def _eom(self, state, E):
        """The EOM as CasADi expressions: ``(state_dot, traction_N)`` for symbolic ``state`` (6), ``E`` (N).

        The one place the equations of motion are written (module docstring).
        """
        m = self._eom_matrices
        r = self.wheel_radius_m
        phi, v = state[HEADING], state[TWIST]
        vdot = ca.mtimes(ca.DM(m["Ku"]), E) - ca.mtimes(ca.DM(m["Kv"]), v) - v[2] * ca.mtimes(ca.DM(m["Ks"]), v)
        c, s = ca.cos(phi), ca.sin(phi)
        pose_dot = ca.vertcat(c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])
        w = ca.mtimes(ca.DM(self.J / r), v)
        wdot = ca.mtimes(ca.DM(self.J / r), vdot)
        T = (self.torque_per_volt_N_m_V * E - self.axle_friction_N_m_s * w
             - self.wheel_axle_inertia_kg_m2 * wdot) / r
        if self.has_rollers:
            T = T / ca.DM(self.roller_cos)
        return ca.vertcat(pose_dot, vdot), T

    @cached_property
    def _eom_function(self) -> ca.Function:
        x = ca.SX.sym("state", STATE_DIM)
        E = ca.SX.sym("E", self.wheel_count)
        xdot, T = self._eom(x, E)
        return ca.Function("eom", [x, E], [xdot, T], ["state", "E"], ["state_dot", "traction_N"])

    @cached_property
    def dynamics(self) -> ca.Function:
        """The EOM as a CasADi function ``f(state[6], E[N]) -> state_dot[6]``.

        ``state = (x, y, phi, vx_body, vy_body, omega)``, ``E`` [V]. Pure: it depends on the
        robot's fields only.
        """
        x = ca.SX.sym("state", STATE_DIM)
        E = ca.SX.sym("E", self.wheel_count)
        return ca.Function("f", [x, E], [self._eom(x, E)[0]], ["state", "E"], ["state_dot"])

    @cached_property
    def traction_function(self) -> ca.Function:
        """Traction forces as a CasADi function ``T(state[6], E[N]) -> traction_N[N]`` [N]."""
        x = ca.SX.sym("state", STATE_DIM)
        E = ca.SX.sym("E", self.wheel_count)
        return ca.Function("traction", [x, E], [self._eom(x, E)[1]], ["state", "E"], ["traction_N"])

    def f_and_traction(self, state, E) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`f` and :meth:`traction_from_controls` of the same states in one evaluation.

        Returns
        -------
        state_dot : ndarray, shape (6,) or (n, 6)
        traction_N : ndarray, shape (N,) or (n, N)
        """
        return self._evaluate(state, E)

    @cached_property
    def _eom_chunk(self) -> ca.Function:
        """:attr:`_eom_function` mapped over :data:`EOM_CHUNK` points (built once per robot)."""
        return self._eom_function.map(EOM_CHUNK)

    def _evaluate(self, state, E):
        """``(state_dot (n, 6), traction_N (n, N))`` of ``n`` states and voltages (rows), through
        :attr:`_eom_function` mapped over chunks of :data:`EOM_CHUNK` rows; NumPy rows are the
        column-major matrices CasADi reads and writes, passed without conversion (``Function.buffer``)."""
        state = np.asarray(state, float)
        E = np.asarray(E, float)
        single = state.ndim == 1 and E.ndim == 1
        nw = self.wheel_count
        n = max(state.reshape(-1, STATE_DIM).shape[0], E.reshape(-1, nw).shape[0])
        S = np.broadcast_to(state.reshape(-1, STATE_DIM), (n, STATE_DIM))
        U = np.broadcast_to(E.reshape(-1, nw), (n, nw))
        if n < EOM_CHUNK // 8:    # few rows (one state in a loop): one call, no padding
            xdot, T = self._eom_function.map(n)(S.T, U.T)
            xdot, T = np.asarray(xdot).T, np.asarray(T).T
            return (xdot[0], T[0]) if single else (xdot, T)
        xdot, T = np.empty((n, STATE_DIM)), np.empty((n, nw))
        chunk = [np.zeros((EOM_CHUNK, STATE_DIM)), np.zeros((EOM_CHUNK, nw)),     # in: states, voltages
                 np.empty((EOM_CHUNK, STATE_DIM)), np.empty((EOM_CHUNK, nw))]     # out: state_dot, traction
        buf, run = self._eom_chunk.buffer()
        for i in range(2):
            buf.set_arg(i, memoryview(chunk[i]))
            buf.set_res(i, memoryview(chunk[2 + i]))
        for a in range(0, n, EOM_CHUNK):
            b = min(a + EOM_CHUNK, n)
            chunk[0][: b - a], chunk[1][: b - a] = S[a:b], U[a:b]
            run()
            xdot[a:b], T[a:b] = chunk[2][: b - a], chunk[3][: b - a]
        return (xdot[0], T[0]) if single else (xdot, T)

    def f(self, state, E) -> np.ndarray:
        """Numeric EOM: ``state_dot = f(state, E)`` (through :attr:`dynamics`' expressions).

        Parameters
        ----------
        state : array_like, shape (6,) or (n, 6)
            ``(x, y, phi, vx_body, vy_body, omega)`` [m, m, rad, m/s, m/s, rad/s].
        E : array_like, shape (N,) or (n, N)
            Motor voltages [V].

        Returns
        -------
        ndarray, shape (6,) or (n, 6)
        """
        return self._evaluate(state, E)[0]

    def state_derivative(self, state, E) -> np.ndarray:
        """NumPy twin of :attr:`dynamics` for one state, shape (6,) (no CasADi call overhead).

        The same constant matrices as :meth:`_eom` (``vdot = Ku E - Kv v - omega Ks v``); the scipy
        integrator of the check calls it tens of thousands of times per plan. Tested against :meth:`f`.
        """
        m = self._eom_matrices
        v = np.asarray(state, float)[TWIST]
        c, s = math.cos(state[HEADING]), math.sin(state[HEADING])
        vdot = m["Ku"] @ np.asarray(E, float) - m["Kv"] @ v - v[2] * (m["Ks"] @ v)
        return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2], vdot[0], vdot[1], vdot[2]])

    def integrator(self, backend: str = "scipy"):
        """The ZOH integrator of this robot's EOM (:class:`planner.robot.integrate.ZOHIntegrator`)."""
        from planner.robot.integrate import ZOHIntegrator

        return ZOHIntegrator(self.dynamics, backend, rhs=self.state_derivative)

    def traction_from_controls(self, state, E) -> np.ndarray:
        """Traction forces [N], shape (N,) or (n, N), at ``state`` under voltages ``E``."""
        return self._evaluate(state, E)[1]

    def body_acceleration(self, v_body, dv_body) -> np.ndarray:
        """``R^T a_world = d/dt v_body + omega S v_body`` [m/s^2, m/s^2, rad/s^2], shape (..., 3)."""
        v_body = np.asarray(v_body, float)
        return np.asarray(dv_body, float) + rotation_term(v_body)

    def inverse_dynamics(self, v_body, dv_body) -> tuple[np.ndarray, np.ndarray]:
        """Traction and voltages that give a body motion (the inverse of :meth:`f`).

        Parameters
        ----------
        v_body : array_like, shape (..., 3)
            Body-frame velocity [m/s, m/s, rad/s].
        dv_body : array_like, shape (..., 3)
            Its time derivative [m/s^2, m/s^2, rad/s^2].

        Returns
        -------
        traction_N : ndarray, shape (..., N)
            ``T = T_J / cos(roller)`` with ``T_J`` the least-norm solution of ``J^T T_J = M (vdot +
            omega S v)`` (unique for N = 3).
        voltages_V : ndarray, shape (..., N)
            ``E = (J_w wdot + D w + r T_J) / (n k_M / R)`` with ``w = J v / r``.
        """
        r = self.wheel_radius_m
        force = self.body_acceleration(v_body, dv_body) @ self.mass_matrix.T
        T = force @ np.linalg.pinv(self.J.T).T
        w = self.wheel_speeds(v_body)
        wdot = self.wheel_speeds(dv_body)
        E = (self.wheel_axle_inertia_kg_m2 * wdot + self.axle_friction_N_m_s * w + r * T) / self.torque_per_volt_N_m_V
        return T / self.roller_cos, E

    def traction(self, v_body, dv_body) -> np.ndarray:
        """Traction forces [N], shape (..., N), a body motion needs (:meth:`inverse_dynamics`)."""
        return self.inverse_dynamics(v_body, dv_body)[0]

    def voltages(self, v_body, dv_body) -> np.ndarray:
        """Voltages [V], shape (..., N), a body motion needs (:meth:`inverse_dynamics`)."""
        return self.inverse_dynamics(v_body, dv_body)[1]

    def traction_from_world(self, phi, a_world) -> np.ndarray:
        """Least-norm traction [N], shape (..., N), for world acceleration ``a_world`` at heading ``phi``.

        ``J^T (cos(roller) T) = M R^T a_world`` (no velocity term; READING-NOTES on (31)-(32)).
        """
        force = to_body(phi, a_world) @ self.mass_matrix.T
        return force @ np.linalg.pinv(self.J.T).T / self.roller_cos

    def kinetic_energy_J(self, v_body) -> np.ndarray:
        """Kinetic energy [J] of body, wheels and rotors at body velocity ``v_body`` (..., 3), shape (...,)."""
        v = np.asarray(v_body, float)
        w = self.wheel_speeds(v)
        body = 0.5 * np.einsum("...i,ij,...j->...", v, self.mass_matrix, v)
        return body + 0.5 * self.wheel_axle_inertia_kg_m2 * np.sum(w**2, -1)

    def simulate(self, state0, times_s, voltages_V, t_eval=None, rtol=1e-10, atol=1e-10):
        """Integrate the EOM under piecewise-constant voltages (:func:`planner.robot.integrate.zoh_simulate`).

        Returns
        -------
        t : ndarray, shape (n,)
        states : ndarray, shape (n, 6)
        controls : ndarray, shape (n, N)
            The voltage in force at each output time (the interval's own at a switch).
        """
        from planner.robot.integrate import ZOHIntegrator

        run = ZOHIntegrator(self.dynamics, "scipy", rtol, atol, rhs=self.state_derivative).run(
            state0, times_s, voltages_V, t_eval=t_eval)
        return run.t_s, run.states, run.controls


__all__ = ["HEADING", "K2_PATTERN", "K4_PATTERN", "PAPER_WHEEL_ANGLES_DEG", "POSE", "POSITION", "Robot",
           "STATE_DIM", "STATE_NAMES", "S_MATRIX", "TWIST", "Wheel", "check_wheel_layout", "paper_wheels", "rotation",
           "rotation_term", "to_body", "to_world", "wheel_jacobian"]
