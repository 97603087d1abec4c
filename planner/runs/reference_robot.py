"""The robot's limits as the independent field reference (:mod:`planner.runs.field_reference`) imposes them:
written here from the issue's formulas, apart from :mod:`planner.ocp.limits` (only the state derivative comes
from the EOM): the voltage box, the wheel speeds, the traction along the roller axes against each wheel's
own normal load (the load split solved here), the least normal load, the driver's current and the battery."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np

from planner.robot.model import TWIST


@dataclasses.dataclass(frozen=True)
class _RobotLimits:
    """The robot's limits as the reference imposes them, computed here from the robot's fields.

    Attributes
    ----------
    e_max : float
        ``e (1 - m_voltage)`` [V]: the voltage box.
    w_max : float
        ``u (1 - m_wheel_speed)`` [rad/s]; ``u`` the given limit, else the no-load speed
        ``e_s / (n (k_E + k3 R / k_M))`` with ``k3 = c_m + c_L / n^2`` and the supply ``e_s = min(e, V)``.
    wheel_map : ndarray, shape (N, 3)
        ``w = wheel_map v_body``: row ``i = (a_ix, a_iy, p_ix a_iy - p_iy a_ix) / (r cos g_i)`` from
        ``r cos g_i w_i = a_i . (v + omega x p_i)``, ``a_i`` the unit vector at ``drive_deg + roller_deg``.
    rim : ndarray, shape (N,)
        ``r cos g_i`` [m]: the lever of the ground's force ``T_i`` (along ``a_i``) on the axle.
    loads_static, load_gain : ndarray, shapes (N,), (N, 2)
        ``N = loads_static + load_gain (a_x, a_y)`` [N, N s^2/m] (:func:`_load_split`).
    mu, friction_margin : float
    tip_min : float or None
        ``tip_margin m g / N`` [N] when the loads move (``com_height_m > 0``), else ``None``.
    current_max : float or None
        ``current_max (1 - m_current)`` [A].
    battery : tuple or None
        ``(V [V], R_b [ohm], 1 - m_voltage, battery current_max (1 - m_current) [A] or None)``.
    """

    e_max: float
    w_max: float
    wheel_map: np.ndarray
    rim: np.ndarray
    loads_static: np.ndarray
    load_gain: np.ndarray
    mu: float
    friction_margin: float
    tip_min: float | None
    current_max: float | None
    battery: tuple | None

    @classmethod
    def of(cls, robot, margins) -> "_RobotLimits":
        """From the robot's own fields (no derived property of it) and the problem's margins."""
        n, r = robot.gear_ratio, robot.wheel_radius_m
        rows, rim = [], []
        for wh in robot.wheels:
            q, t, g = (math.radians(wh.angle_deg), math.radians(wh.drive_deg + wh.roller_deg),
                       math.radians(wh.roller_deg))
            px, py, ax, ay = wh.distance_m * math.cos(q), wh.distance_m * math.sin(q), math.cos(t), math.sin(t)
            rim.append(r * math.cos(g))
            rows.append(np.array([ax, ay, px * ay - py * ax]) / rim[-1])
        battery_V = robot.battery_voltage_V
        supply = robot.voltage_max_V if battery_V is None else min(robot.voltage_max_V, battery_V)
        k3 = robot.motor_damping_N_m_s + robot.wheel_damping_N_m_s / n**2
        u = robot.wheel_speed_max_rad_s
        if u is None:
            u = supply / (n * (robot.back_emf_V_s_rad + k3 * robot.resistance_ohm / robot.torque_constant_N_m_A))
        static, gain = _load_split(robot)
        battery = None
        if battery_V is not None:
            ib = robot.battery_current_max_A
            battery = (float(battery_V), float(robot.battery_resistance_ohm), 1.0 - margins.voltage,
                       None if ib is None else ib * (1.0 - margins.current))
        return cls(e_max=robot.voltage_max_V * (1.0 - margins.voltage), w_max=u * (1.0 - margins.wheel_speed),
                   wheel_map=np.array(rows), rim=np.array(rim), loads_static=static, load_gain=gain,
                   mu=float(robot.friction), friction_margin=float(margins.friction),
                   tip_min=(robot.tip_margin * robot.mass_kg * robot.gravity_m_s2 / robot.wheel_count
                            if robot.com_height_m > 0 else None),
                   current_max=None if robot.current_max_A is None else robot.current_max_A * (1.0 - margins.current),
                   battery=battery)


def _load_split(robot) -> tuple[np.ndarray, np.ndarray]:
    """``(N_static (N,), K (N, 2))``: the normal loads ``N = N_static + K (a_x, a_y)`` [N].

    ``P N = b`` with ``P = (1; x_i; y_i)`` (3, N) and ``b = (m g, -m h a_x, -m h a_y)``; of its solutions
    the one nearest the equal share ``n0 = m g / N``: the KKT conditions of ``min |N - n0|^2 / 2``
    subject to ``P N = b`` are ``N - n0 + P^T lam = 0``, ``P N = b``, so ``lam = (P P^T)^-1 (P n0 - b)``
    and ``N = n0 + P^T (P P^T)^-1 (b - P n0)`` -- for three wheels (``P`` square, invertible) exactly
    ``P^-1 b``. Affine in ``b``, hence in the acceleration: ``K = -m h P^T (P P^T)^-1 [:, 1:3]``.
    """
    nw, m, g, h = robot.wheel_count, robot.mass_kg, robot.gravity_m_s2, robot.com_height_m
    xy = np.array([[wh.distance_m * math.cos(math.radians(wh.angle_deg)),
                    wh.distance_m * math.sin(math.radians(wh.angle_deg))] for wh in robot.wheels])
    P = np.vstack([np.ones(nw), xy.T])
    n0 = np.full(nw, m * g / nw)
    G = P @ P.T
    static = n0 + P.T @ np.linalg.solve(G, np.array([m * g, 0.0, 0.0]) - P @ n0)
    gain = -m * h * (P.T @ np.linalg.solve(G, np.eye(3)[:, 1:3]))
    return static, gain


def _wheel_terms(robot, lim: _RobotLimits, x, e) -> dict:
    """At a state ``x`` (6) under voltages ``e`` (N) [V], CasADi: the wheel speeds ``w`` [rad/s], the motor
    currents ``I = (E - k_E n w) / R`` [A], the ground's forces ``T`` along the roller axes [N] from each
    wheel's torque balance ``J_w wdot + c_w w = n k_M I - r cos(g) T`` (``J_w = J_L + n^2 J_m``, ``c_w = c_L
    + n^2 c_m``; ``vdot`` from the EOM), the body-frame acceleration ``a_xy = (vdot + omega S v)[:2]``
    [m/s^2] and the normal loads ``N = N_static + K a_xy`` [N]."""
    v = x[TWIST]
    vdot = robot.dynamics(x, e)[TWIST]
    W = ca.DM(lim.wheel_map)
    w, wdot = ca.mtimes(W, v), ca.mtimes(W, vdot)
    n = robot.gear_ratio
    current = (e - robot.back_emf_V_s_rad * n * w) / robot.resistance_ohm
    J_w = robot.wheel_inertia_kg_m2 + n**2 * robot.motor_inertia_kg_m2
    c_w = robot.wheel_damping_N_m_s + n**2 * robot.motor_damping_N_m_s
    T = (n * robot.torque_constant_N_m_A * current - c_w * w - J_w * wdot) / ca.DM(lim.rim)
    a_xy = ca.vertcat(vdot[0] - v[2] * v[1], vdot[1] + v[2] * v[0])
    loads = ca.DM(lim.loads_static) + ca.mtimes(ca.DM(lim.load_gain), a_xy)
    return {"w": w, "current": current, "traction": T, "a_xy": a_xy, "loads": loads}


def _robot_rows(nb, robot, lim: _RobotLimits, x, e, guess, use: dict) -> None:
    """The robot's limits at one RK4 point (state ``x``, voltages ``e`` [V]); ``guess``: that point's
    guessed ``(state, voltages)`` (NumPy, for the battery's auxiliary variable); ``use``: lists, by
    limit name, of expressions of each limit's use (for :attr:`~planner.runs.field_reference.ReferencePlan.limit_use`).

    Traction ``|T_i| <= mu N_i - m_friction mu N_static,i`` (the planner's margin): with load transfer the
    linear pair ``(+-T_i - mu N_i) / (mu N_static,i) <= -m_friction``; without (``h = 0``, ``N = N_static``)
    the two-sided row ``|T_i| / (mu N_static,i) <= 1 - m_friction``."""
    terms = _wheel_terms(robot, lim, x, e)
    w, current, T, loads = terms["w"], terms["current"], terms["traction"], terms["loads"]
    nb.row(e / lim.e_max, -1.0, 1.0)
    nb.row(w / lim.w_max, -1.0, 1.0)
    use["voltage"].append(ca.mmax(ca.fabs(e)) / lim.e_max)
    use["wheel_speed"].append(ca.mmax(ca.fabs(w)) / lim.w_max)
    cap0 = ca.DM(lim.mu * lim.loads_static)
    if lim.tip_min is None:    # the loads are the static ones: one two-sided row per wheel
        nb.row(T / cap0, -(1.0 - lim.friction_margin), 1.0 - lim.friction_margin)
    else:
        nb.row(ca.vertcat((T - lim.mu * loads) / cap0, (-T - lim.mu * loads) / cap0), -np.inf, -lim.friction_margin)
    use["traction"].append(ca.mmax(ca.fabs(T) / (lim.mu * loads - lim.friction_margin * cap0)))
    if lim.tip_min is not None:
        share = robot.mass_kg * robot.gravity_m_s2 / robot.wheel_count
        nb.row((loads - lim.tip_min) / share, 0.0, np.inf)
        use["normal_load"].append(ca.mmax((ca.DM(lim.loads_static) - loads) / ca.DM(lim.loads_static - lim.tip_min)))
    if lim.current_max is not None:
        nb.row(current / lim.current_max, -1.0, 1.0)
        use["current"].append(ca.mmax(ca.fabs(current)) / lim.current_max)
    if lim.battery is not None:
        _battery_rows(nb, robot, lim, e, ca.dot(e, current), guess, use)


def _battery_rows(nb, robot, lim: _RobotLimits, e, P, guess, use: dict) -> None:
    """The sagging bus at one point: ``|E_i| <= (1 - m_v) V_bus``, ``4 R_b P / V^2 <= 1 - m_v`` and
    ``P / V_bus <= I_b,max`` (after the current margin), with ``P = sum E_i I_i``.

    ``V_bus = (V + sqrt(V^2 - 4 R_b P)) / 2`` is the upper root of ``q(z) = z (V - z) = R_b P`` (the
    battery's current ``(V - V_bus) / R_b`` times the bus is the power). ``q`` rises on ``[0, V/2]``, falls
    beyond, and its largest value is ``V^2 / 4``; so for ``z >= V/2``, ``q(z) >= R_b P`` holds exactly
    when the root exists (``P <= V^2 / (4 R_b)``) and ``z <= V_bus``. With one variable ``z >= V/2``
    per point the limits become the polynomial rows

        ``z (V - z) - R_b P >= 0``,  ``+-E_i - (1 - m_v) z <= 0``,  ``P - I_b,max z <= 0``,

    which a ``z`` satisfies exactly when the closed-form bus satisfies the original limits (take
    ``z = V_bus``; any feasible ``z`` lies below it, and the rows only loosen as ``z`` rises). No square
    root, no ``|E_i|`` (the form ``|E_i| (V - |E_i|) >= R_b P`` with ``|E_i|`` itself in place of ``z`` holds
    only for ``|E_i| >= V/2``: a wheel at low voltage would wrongly fail it). ``z`` is scaled by ``V``.
    """
    V, Rb, keep_v, ib = lim.battery
    x_g, e_g = (np.asarray(g, float) for g in guess)
    back_emf = robot.gear_ratio * robot.back_emf_V_s_rad * (lim.wheel_map @ x_g[TWIST])
    P_g = float(np.dot(e_g, (e_g - back_emf) / robot.resistance_ohm))
    z_guess = 0.5 * (1.0 + math.sqrt(max(1.0 - 4.0 * Rb * P_g / V**2, 0.0)))
    z = nb.var("bus", 1, 0.5, np.inf, max(z_guess, 0.5))
    nb.row(z * (1.0 - z) - Rb * P / V**2, 0.0, np.inf)
    nb.row(ca.vertcat(e / V - keep_v * z, -e / V - keep_v * z), -np.inf, 0.0)
    nb.row(4.0 * Rb * P / V**2, -np.inf, keep_v)
    bus = 0.5 * (V + ca.sqrt(ca.fmax(V**2 - 4.0 * Rb * P, 0.0)))
    use["bus_voltage"].append(ca.mmax(ca.fabs(e)) / (keep_v * bus))
    use["bus_power"].append(4.0 * Rb * P / V**2 / keep_v)
    if ib is not None:
        nb.row((P / V - ib * z) / ib, -np.inf, 0.0)
        use["battery_current"].append(P / bus / ib)
