"""The drive train and the equations of motion of a :class:`~planner.robot.model.Robot`.

:class:`RobotDynamics` holds the coefficients of the wheels and motors reflected to the wheel axles,
the motors' currents and the battery, the forward EOM (CasADi, with its NumPy twin and the chunked
evaluation of many states), the inverse dynamics and the ZOH simulation. It is a mixin: it reads
the fields and the geometry (``J``, ``mass_matrix``, ``roller_cos``, ...) of
:class:`planner.robot.model.Robot`, which inherits it.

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
"""

from __future__ import annotations

import math
from functools import cached_property

import casadi as ca
import numpy as np

from planner.robot.geometry import S_MATRIX, rotation_term, to_body
from planner.robot.state import HEADING, STATE_DIM, TWIST

#: Rows per call of the mapped EOM when many states are evaluated at once (the checks' grids).
EOM_CHUNK = 4096


class RobotDynamics:
    """Drive-train coefficients, motor currents and battery, the EOM and the inverse dynamics of a robot
    with the fields and geometry of :class:`planner.robot.model.Robot`."""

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

    # ------------------------------------------------------- motor currents and battery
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
