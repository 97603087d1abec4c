"""The robot: an immutable description and everything derived from it.

Conventions (the paper's, eq. 1-7)
----------------------------------
* ``{w}`` is the world frame, ``{m}`` the body frame rotated by ``phi`` [rad].
* Body-frame velocity ``v_body = (xdot_m, ydot_m, phidot)`` [m/s, m/s, rad/s]:
  ``v_body = r B^-T w`` (eq. 4) with ``w = (qdot_L1, qdot_L2, qdot_L3)`` the wheel
  speeds [rad/s] in the paper's numbering and signs.
* World velocity ``v_world = R(phi) v_body`` (eq. 5).
* The state used everywhere (planner, simulator, checks) is
  ``state = (x [m], y [m], phi [rad], w1, w2, w3 [rad/s])``: world pose and wheel speeds.
  The control is the three motor voltages ``E = (E1, E2, E3)`` [V].

The equations of motion
-----------------------
From (9)-(12), reflected to the motor shafts (the corrected form of (13) and (20), see
``shared/paper/READING-NOTES.md``)::

    tau_m = M_m qddot_m + k3 qdot_m + phidot K4 qdot_m
    M_m   = (J_m + J_L/n^2) I + (r^2/n^2) B^-1 M B^-T      (k1 on the diagonal, k2 off it)
    K4    = (r^2/n^2) B^-1 M S B^-T                         (= k4 * [[0,1,-1],[-1,0,1],[1,-1,0]])
    tau_m = k_lr k_M (E - k_E qdot_m)                        (19)

with ``qdot_m = n w``.  :meth:`Robot.f` is that one function ``state_dot = f(state, E)``,
available symbolically as the CasADi function :attr:`Robot.dynamics`, used alike by the
planner, the simulator and every check.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cached_property

import casadi as ca
import numpy as np

from .errors import ModelError

#: The rotation generator ``S`` with ``dR/dt = R S phidot`` (READING-NOTES).
S_MATRIX = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
#: Sign pattern of the ``k4`` term in (13) and (20).
K4_PATTERN = np.array([[0.0, 1.0, -1.0], [-1.0, 0.0, 1.0], [1.0, -1.0, 0.0]])
#: Sign pattern of the ``k2`` term in (13) and (20).
K2_PATTERN = np.ones((3, 3)) - np.eye(3)


def rotation(phi):
    """Rotation matrix ``R(phi)`` of eq. (6), mapping body to world vectors.

    Parameters
    ----------
    phi : float or ndarray, shape (n,)
        Heading [rad].

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
    """
    phi = np.asarray(phi, dtype=float)
    c, s = np.cos(phi), np.sin(phi)
    z, o = np.zeros_like(phi), np.ones_like(phi)
    out = np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)
    return out


@dataclasses.dataclass(frozen=True)
class Robot:
    """An immutable three-wheeled omni-directional robot (the paper's Table I).

    Every derived matrix and coefficient is a property computed from these fields.

    Parameters
    ----------
    mass_kg : float
        Body mass ``m``.
    inertia_kg_m2 : float
        Body rotational inertia ``J`` about the vertical axis.
    wheel_distance_m : float
        Distance ``L`` from the robot centre to each wheel.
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
    gravity_m_s2 : float
        Gravitational acceleration ``g``.
    wheel_speed_max_rad_s : float or None
        Wheel speed limit ``u``; ``None`` means the steady no-load speed of (20).
    name : str
        Free text.
    """

    mass_kg: float
    inertia_kg_m2: float
    wheel_distance_m: float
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
    gravity_m_s2: float = 9.81
    wheel_speed_max_rad_s: float | None = None
    name: str = "robot"

    def __post_init__(self):
        positive = [
            "mass_kg", "inertia_kg_m2", "wheel_distance_m", "wheel_radius_m", "gear_ratio",
            "resistance_ohm", "torque_constant_N_m_A", "back_emf_V_s_rad", "voltage_max_V",
            "gravity_m_s2",
        ]
        non_negative = [
            "wheel_inertia_kg_m2", "wheel_damping_N_m_s", "motor_inertia_kg_m2",
            "motor_damping_N_m_s",
        ]
        for name in positive + non_negative + ["friction"]:
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ModelError(f"{name} must be a finite number, got {value!r}")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ModelError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in non_negative:
            if getattr(self, name) < 0:
                raise ModelError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if not 0 < self.friction <= 2:
            raise ModelError(f"friction must be in (0, 2], got {self.friction!r}")
        u = self.wheel_speed_max_rad_s
        if u is not None and (not math.isfinite(u) or u <= 0):
            raise ModelError(f"wheel_speed_max_rad_s must be > 0, got {u!r}")

    def replace(self, **changes) -> "Robot":
        """A copy with some fields changed (the robot itself is immutable)."""
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ geometry
    @cached_property
    def B(self) -> np.ndarray:
        """Geometry matrix ``B`` of eq. (1), shape (3, 3): body force = B @ traction."""
        L = self.wheel_distance_m
        h = math.sqrt(3.0) / 2.0
        return np.array([[0.0, h, -h], [1.0, -0.5, -0.5], [L, L, L]])

    @cached_property
    def B_inv(self) -> np.ndarray:
        """``B^-1``, shape (3, 3)."""
        return np.linalg.inv(self.B)

    @cached_property
    def mass_matrix(self) -> np.ndarray:
        """Body mass matrix ``M = diag(m, m, J)`` [kg, kg, kg m^2]."""
        return np.diag([self.mass_kg, self.mass_kg, self.inertia_kg_m2])

    @cached_property
    def wheel_to_body(self) -> np.ndarray:
        """``r B^-T``, shape (3, 3): ``v_body = wheel_to_body @ w`` (eq. 4)."""
        return self.wheel_radius_m * np.linalg.inv(self.B.T)

    @cached_property
    def body_to_wheel(self) -> np.ndarray:
        """``B^T / r``, shape (3, 3): ``w = body_to_wheel @ v_body``."""
        return self.B.T / self.wheel_radius_m

    # ------------------------------------------------------------ coefficients
    @property
    def k_lr(self) -> float:
        """Inverse terminal resistance ``k_lr = 1/R`` [1/ohm]."""
        return 1.0 / self.resistance_ohm

    @cached_property
    def motor_mass_matrix(self) -> np.ndarray:
        """Mass matrix at the motor shafts ``M_m`` [kg m^2], shape (3, 3) (k1 diag, k2 off)."""
        n, r = self.gear_ratio, self.wheel_radius_m
        own = self.motor_inertia_kg_m2 + self.wheel_inertia_kg_m2 / n**2
        return own * np.eye(3) + (r**2 / n**2) * self.B_inv @ self.mass_matrix @ self.B_inv.T

    @cached_property
    def k4_matrix(self) -> np.ndarray:
        """Rotation coupling ``K4 = (r^2/n^2) B^-1 M S B^-T`` [kg m^2], shape (3, 3)."""
        n, r = self.gear_ratio, self.wheel_radius_m
        return (r**2 / n**2) * self.B_inv @ self.mass_matrix @ S_MATRIX @ self.B_inv.T

    @property
    def k1(self) -> float:
        """``k1`` of (14) [kg m^2]."""
        return float(self.motor_mass_matrix[0, 0])

    @property
    def k2(self) -> float:
        """``k2`` of (15) [kg m^2]."""
        return float(self.motor_mass_matrix[0, 1])

    @property
    def k3(self) -> float:
        """``k3 = c_m + c_L/n^2`` of (16) [N m s]."""
        return self.motor_damping_N_m_s + self.wheel_damping_N_m_s / self.gear_ratio**2

    @property
    def k4(self) -> float:
        """``k4`` of (17) [kg m^2]; the K4 matrix is ``k4 * K4_PATTERN``."""
        return float(self.k4_matrix[0, 1])

    def coefficients(self) -> dict:
        """Table II: k1..k4 and their values scaled by ``1/(k_lr k_M)`` (k3 scaled plus k_E).

        Returns
        -------
        dict
            ``k1``, ``k2``, ``k4`` [kg m^2], ``k3`` [N m s]; ``k1_scaled``, ``k2_scaled``,
            ``k4_scaled`` [V s^2/rad], ``k3_scaled`` [V s/rad].
        """
        g = self.k_lr * self.torque_constant_N_m_A
        return {
            "k1": self.k1, "k2": self.k2, "k3": self.k3, "k4": self.k4,
            "k1_scaled": self.k1 / g, "k2_scaled": self.k2 / g,
            "k3_scaled": self.k3 / g + self.back_emf_V_s_rad, "k4_scaled": self.k4 / g,
        }

    @property
    def wheel_speed_limit_rad_s(self) -> float:
        """Wheel speed limit ``u`` [rad/s]: the given one, else the no-load speed of (20)."""
        if self.wheel_speed_max_rad_s is not None:
            return float(self.wheel_speed_max_rad_s)
        return self.no_load_wheel_speed_rad_s

    @property
    def no_load_wheel_speed_rad_s(self) -> float:
        """Steady no-load wheel speed ``e / (n (k_E + k3/(k_lr k_M)))`` [rad/s]."""
        g = self.k_lr * self.torque_constant_N_m_A
        return self.voltage_max_V / (self.gear_ratio * (self.back_emf_V_s_rad + self.k3 / g))

    @property
    def traction_limit_N(self) -> float:
        """Largest traction per wheel without slip, ``mu m g / 3`` [N] (eq. 30)."""
        return self.friction * self.mass_kg * self.gravity_m_s2 / 3.0

    # ---------------------------------------------------------------- kinematics
    def body_velocity(self, w):
        """Body-frame velocity from wheel speeds (eq. 4).

        Parameters
        ----------
        w : array_like, shape (..., 3)
            Wheel speeds [rad/s].

        Returns
        -------
        ndarray, shape (..., 3)
            ``(xdot_m, ydot_m, phidot)`` [m/s, m/s, rad/s].
        """
        return np.asarray(w, float) @ self.wheel_to_body.T

    def wheel_speeds(self, v_body):
        """Wheel speeds [rad/s], shape (..., 3), from body-frame velocity (inverse of eq. 4)."""
        return np.asarray(v_body, float) @ self.body_to_wheel.T

    def world_velocity(self, phi, w):
        """World velocity ``(xdot, ydot, phidot)``, shape (..., 3), from heading and wheel speeds (eq. 5)."""
        return np.einsum("...ij,...j->...i", rotation(phi), self.body_velocity(w))

    def wheel_speeds_from_world(self, phi, v_world):
        """Wheel speeds [rad/s], shape (..., 3), that give world velocity ``v_world`` at heading ``phi``."""
        v_body = np.einsum("...ji,...j->...i", rotation(phi), np.asarray(v_world, float))
        return self.wheel_speeds(v_body)

    # ------------------------------------------------------------------ traction
    def traction(self, v_body, dv_body):
        """Traction forces ``T`` [N], shape (..., 3), of the ground on the wheels (eq. 8-9).

        ``T = B^-1 M (d/dt v_body + phidot S v_body)``, the force each wheel must transmit
        for the body to have that velocity and acceleration.

        Parameters
        ----------
        v_body : array_like, shape (..., 3)
            Body-frame velocity [m/s, m/s, rad/s].
        dv_body : array_like, shape (..., 3)
            Its time derivative [m/s^2, m/s^2, rad/s^2].
        """
        v_body = np.asarray(v_body, float)
        a = np.asarray(dv_body, float) + v_body[..., 2:3] * (v_body @ S_MATRIX.T)
        return a @ (self.B_inv @ self.mass_matrix).T

    def traction_from_world(self, phi, a_world):
        """Traction [N], shape (..., 3), for world acceleration ``a_world`` at heading ``phi``.

        ``T = B^-1 M R^T a_world`` (no velocity term; READING-NOTES on (31)-(32)).
        """
        a_body = np.einsum("...ji,...j->...i", rotation(phi), np.asarray(a_world, float))
        return a_body @ (self.B_inv @ self.mass_matrix).T

    # ------------------------------------------------------------------ dynamics
    def _wheel_accel_expr(self, w, E):
        """Symbolic wheel accelerations (CasADi) for speeds ``w`` and voltages ``E``."""
        n, g = self.gear_ratio, self.k_lr * self.torque_constant_N_m_A
        phidot = ca.mtimes(ca.DM(self.wheel_to_body[2:3, :]), w)
        damping = self.k3 + g * self.back_emf_V_s_rad
        rhs = g * E / n - damping * w - phidot * ca.mtimes(ca.DM(self.k4_matrix), w)
        return ca.mtimes(ca.DM(np.linalg.inv(self.motor_mass_matrix)), rhs)

    @cached_property
    def dynamics(self) -> ca.Function:
        """The EOM (20) as a CasADi function ``f(state[6], E[3]) -> state_dot[6]``.

        ``state = (x, y, phi, w1, w2, w3)`` [m, m, rad, rad/s x3], ``E`` [V].
        Pure: it depends on the robot's fields only.
        """
        x = ca.SX.sym("state", 6)
        E = ca.SX.sym("E", 3)
        phi, w = x[2], x[3:6]
        vb = ca.mtimes(ca.DM(self.wheel_to_body), w)
        c, s = ca.cos(phi), ca.sin(phi)
        pose_dot = ca.vertcat(c * vb[0] - s * vb[1], s * vb[0] + c * vb[1], vb[2])
        wdot = self._wheel_accel_expr(w, E)
        return ca.Function("f", [x, E], [ca.vertcat(pose_dot, wdot)], ["state", "E"], ["state_dot"])

    def f(self, state, E) -> np.ndarray:
        """Numeric EOM: ``state_dot = f(state, E)``.

        Parameters
        ----------
        state : array_like, shape (6,) or (n, 6)
            ``(x, y, phi, w1, w2, w3)`` [m, m, rad, rad/s, rad/s, rad/s].
        E : array_like, shape (3,) or (n, 3)
            Motor voltages [V].

        Returns
        -------
        ndarray, shape (6,) or (n, 6)
        """
        state = np.asarray(state, float)
        E = np.asarray(E, float)
        if state.ndim == 1 and E.ndim == 1:
            return np.asarray(self.dynamics(state, E)).ravel()
        n = max(state.reshape(-1, 6).shape[0], E.reshape(-1, 3).shape[0])
        S = np.broadcast_to(state.reshape(-1, 6), (n, 6))
        U = np.broadcast_to(E.reshape(-1, 3), (n, 3))
        return np.asarray(self.dynamics.map(n)(S.T, U.T)).T

    def wheel_accel(self, w, E) -> np.ndarray:
        """Wheel accelerations [rad/s^2], shape (..., 3), for speeds ``w`` [rad/s] and voltages ``E`` [V].

        The NumPy evaluation of the same expression as :attr:`dynamics` (vectorized).
        """
        n, g = self.gear_ratio, self.k_lr * self.torque_constant_N_m_A
        w = np.asarray(w, float)
        E = np.asarray(E, float)
        phidot = w @ self.wheel_to_body[2, :]
        damping = self.k3 + g * self.back_emf_V_s_rad
        rhs = g * E / n - damping * w - phidot[..., None] * (w @ self.k4_matrix.T)
        return rhs @ np.linalg.inv(self.motor_mass_matrix).T

    def voltages(self, w, wdot) -> np.ndarray:
        """Inverse dynamics: the voltages [V], shape (..., 3), that give ``wdot`` at speeds ``w``.

        Parameters
        ----------
        w : array_like, shape (..., 3)
            Wheel speeds [rad/s].
        wdot : array_like, shape (..., 3)
            Wheel accelerations [rad/s^2].
        """
        n, g = self.gear_ratio, self.k_lr * self.torque_constant_N_m_A
        w = np.asarray(w, float)
        wdot = np.asarray(wdot, float)
        phidot = w @ self.wheel_to_body[2, :]
        damping = self.k3 + g * self.back_emf_V_s_rad
        rhs = wdot @ self.motor_mass_matrix.T + damping * w + phidot[..., None] * (w @ self.k4_matrix.T)
        return rhs * n / g

    def kinetic_energy_J(self, w) -> np.ndarray:
        """Kinetic energy [J] of body, wheels and rotors at wheel speeds ``w``, shape (...,)."""
        w = np.asarray(w, float)
        vb = self.body_velocity(w)
        n = self.gear_ratio
        body = 0.5 * self.mass_kg * (vb[..., 0] ** 2 + vb[..., 1] ** 2) + 0.5 * self.inertia_kg_m2 * vb[..., 2] ** 2
        spin = 0.5 * (self.wheel_inertia_kg_m2 + self.motor_inertia_kg_m2 * n**2) * np.sum(w**2, -1)
        return body + spin

    def simulate(self, state0, times_s, voltages_V, t_eval=None, rtol=1e-10, atol=1e-10):
        """Integrate the EOM under piecewise-constant voltages with ``scipy.integrate.solve_ivp``.

        Parameters
        ----------
        state0 : array_like, shape (6,)
            Initial state.
        times_s : array_like, shape (K+1,)
            Control switching times; voltage ``k`` holds on ``[times_s[k], times_s[k+1])``.
        voltages_V : array_like, shape (K, 3)
            Held voltages.
        t_eval : array_like, optional
            Sorted output times inside ``[times_s[0], times_s[-1]]``.

        Returns
        -------
        t : ndarray, shape (n,)
        states : ndarray, shape (n, 6)
        controls : ndarray, shape (n, 3)
            The voltage in force at each output time (the interval's own at a switch).
        """
        from scipy.integrate import solve_ivp

        times_s = np.asarray(times_s, float)
        U = np.asarray(voltages_V, float)
        t_eval = times_s if t_eval is None else np.asarray(t_eval, float)
        fun = self.dynamics
        ts, xs, us = [], [], []
        x = np.asarray(state0, float)
        for k in range(len(U)):
            t0, t1 = times_s[k], times_s[k + 1]
            last = k == len(U) - 1
            mask = (t_eval >= t0) & ((t_eval < t1) | (last & (t_eval <= t1)))
            te = t_eval[mask]
            if t1 > t0:
                grid = np.append(te[te < t1], t1)
                sol = solve_ivp(lambda t, y, u=U[k]: np.asarray(fun(y, u)).ravel(), (t0, t1), x,
                                method="DOP853", t_eval=grid, rtol=rtol, atol=atol)
                if not sol.success:
                    raise RuntimeError(f"integration failed on interval {k}: {sol.message}")
                xe = sol.y.T[: len(te)]
                x = sol.y[:, -1]
            else:
                xe = np.repeat(x[None], len(te), 0)
            ts.append(te)
            xs.append(xe.reshape(-1, 6))
            us.append(np.repeat(U[k][None], len(te), 0))
        return np.concatenate(ts), np.concatenate(xs), np.concatenate(us)
