"""An independent reference solver for field problems: direct multiple shooting with RK4.

Not used by the planner. It cross-checks the planner's durations on fields
(``benchmarks/field_reference.py``, ``tests/integration/test_field_reference.py``,
``tests/integration/test_reference_new_limits.py``) with another transcription of the same continuous
problem, written apart from :mod:`planner.ocp.transcription`, :mod:`planner.ocp.limits`,
:mod:`planner.ocp.field_limits` and :mod:`planner.check.measures`:

* one phase per segment (start, waypoints, goal), each with its own duration ``T_j`` and
  ``intervals`` shooting intervals of equal length; the voltages ramp linearly between the
  shooting nodes (continuous across waypoints), as the planner's default ``control: ramp``;
* each interval is integrated by ``substeps`` classic RK4 steps of the robot's EOM
  (:attr:`planner.robot.model.Robot.dynamics`, the one written copy of the physics), and every limit
  is imposed at every RK4 step's end (``substeps`` points per interval), not at collocation points;
* the robot's limits are written here from the issue's formulas (:class:`_RobotLimits`; only the
  state derivative comes from the EOM): the voltage box, the wheel speeds (from the wheels' own
  kinematics, the no-load speed at the supply ``min(V, e)``), the traction along the roller axes from
  each wheel's torque balance against each wheel's own normal load (the load split solved here, with
  load transfer when ``com_height_m > 0``), the least normal load, the driver's current and the
  battery (its bus through one auxiliary variable per point: :func:`_battery_rows`);
* obstacles: a circle as a squared distance (a moving one's centre from its own velocity,
  acceleration and stop time at each RK4 point's time, the sum of the earlier segments' durations
  plus the point's share of its own); a convex polygon through a separating line per point
  (its angle and offset are variables: the footprint's centre lies at least ``R`` on one side,
  every vertex on the other), a formulation the planner does not use; the keep-in polygon as
  half-planes shrunk by ``R``; the legacy ``field`` rectangle as bounds on the centre; a time
  window as bounds on a row of the segment durations' sum;
* the problem's margins (voltage, friction, wheel speed, current) applied as the planner applies
  them, its segment limits at their full value, no back-off, and an obstacle margin only when asked
  for (``obstacle_margin_m``, to compare with the planner's like for like). Measured against the
  planner on twelve fields, the limit came out within -0.3 % and +0.5 % of the planner's verified
  durations on ten (README, "Checked against an independent solver"); on a robot whose fastest mode
  is shorter than the RK4 step spacing times a few, the limits bulge between the RK4 points and the
  reference is not converged.

IPOPT solves it from a guess: a :class:`~planner.result.PlanResult` (the planner's plan: a local
comparison, same way around) or, without one, straight lines through the waypoints.
"""

from __future__ import annotations

import dataclasses
import math
import time

import casadi as ca
import numpy as np

from planner.robot.model import HEADING, POSITION, TWIST, to_body

__all__ = ["ReferencePlan", "reference_extrapolated", "reference_solve"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class ReferencePlan:
    """The reference solver's answer.

    Attributes
    ----------
    duration_s : float
        Total duration [s] (``nan`` when IPOPT failed).
    segment_durations_s : tuple of float
        Per segment [s].
    converged : bool
    status : str
        IPOPT's return status.
    iterations : int
    solve_time_s : float
        Wall time of the build and the solve [s].
    min_clearance_m : float
        Smallest footprint clearance to an obstacle over the RK4 points [m] (``inf`` without obstacles).
    intervals : int
        Shooting intervals in all.
    t_s : ndarray, shape (K+1,)
        Times of the shooting nodes [s], over all segments.
    states : ndarray, shape (K+1, 6)
        The nodes' states ``(x, y, phi, vx_body, vy_body, omega)``.
    voltages_V : ndarray, shape (K+1, N)
        The nodes' voltages [V]; they ramp linearly in between.
    limit_use : dict
        ``{limit: largest use over the RK4 points}``, each as a fraction of the bound the reference
        imposed (after the margins; 1: at it): ``voltage``, ``wheel_speed``, ``traction`` (``|T_i| /
        (mu N_i - margin mu N_static,i)``), and with the robot's features ``normal_load`` ((``N_static,i -
        N_i) / (N_static,i - N_min)``), ``current``, ``bus_voltage`` (``|E_i| / ((1 - margin) V_bus)``,
        ``V_bus`` by the closed form), ``bus_power`` (``4 R_b P / V^2`` over its bound) and
        ``battery_current``. Empty when IPOPT failed.
    """

    duration_s: float
    segment_durations_s: tuple
    converged: bool
    status: str
    iterations: int
    solve_time_s: float
    min_clearance_m: float
    intervals: int
    t_s: np.ndarray
    states: np.ndarray
    voltages_V: np.ndarray
    limit_use: dict = dataclasses.field(default_factory=dict)


def _rk4_interval(f, x, e0, e1, h, substeps: int):
    """States after each of ``substeps`` RK4 steps over one interval (voltage ramping ``e0 -> e1``)."""
    out, dt = [], h / substeps
    for s in range(substeps):
        a, b = s / substeps, (s + 1) / substeps
        ea, em, eb = e0 + (e1 - e0) * a, e0 + (e1 - e0) * (0.5 * (a + b)), e0 + (e1 - e0) * b
        k1 = f(x, ea)
        k2 = f(x + dt / 2 * k1, em)
        k3 = f(x + dt / 2 * k2, em)
        k4 = f(x + dt * k3, eb)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append((x, eb))
    return out


def _world_velocity(x):
    c, s = ca.cos(x[HEADING]), ca.sin(x[HEADING])
    return ca.vertcat(c * x[3] - s * x[4], s * x[3] + c * x[4])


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
    limit name, of expressions of each limit's use (for :attr:`ReferencePlan.limit_use`).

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


class _Builder:
    """Collects variables (with bounds and guesses) and constraint rows of the reference NLP."""

    def __init__(self):
        self.w, self.lbw, self.ubw, self.w0 = [], [], [], []
        self.g, self.lbg, self.ubg = [], [], []

    def var(self, name, n, lo, hi, guess):
        v = ca.MX.sym(name, n)
        self.w.append(v)
        self.lbw.append(np.broadcast_to(np.asarray(lo, float), (n,)))
        self.ubw.append(np.broadcast_to(np.asarray(hi, float), (n,)))
        self.w0.append(np.broadcast_to(np.asarray(guess, float), (n,)))
        return v

    def row(self, expr, lo, hi):
        n = expr.numel()
        self.g.append(expr)
        self.lbg.append(np.broadcast_to(np.asarray(lo, float), (n,)))
        self.ubg.append(np.broadcast_to(np.asarray(hi, float), (n,)))


def _guess(problem, plan, points: list, durations: list, intervals: int, robot):
    """Node states (6,) and voltages per segment: from ``plan``, else straight lines at rest-to-rest pace."""
    out = []
    if plan is not None:
        starts = [s.start_s for s in plan.segments] if len(plan.segments) > 1 else [0.0]
        ends = starts[1:] + [plan.duration_s]
        traj = plan.trajectory
        for a, b in zip(starts, ends, strict=True):
            t = np.linspace(a, b, intervals + 1)
            X = np.column_stack([np.interp(t, traj.t_s, traj.states[:, i]) for i in range(traj.states.shape[1])])
            out.append((b - a, X, plan.controls.voltages_at(t)))
        return out
    for (p0, p1), T in zip(zip(points[:-1], points[1:], strict=True), durations, strict=True):
        s = np.linspace(0.0, 1.0, intervals + 1)[:, None]
        pose = np.asarray(p0) + s * (np.asarray(p1) - np.asarray(p0))
        v = np.tile((np.asarray(p1) - np.asarray(p0)) / T, (intervals + 1, 1))
        X = np.hstack([pose, np.array([to_body(pose[k, 2], v[k]) for k in range(intervals + 1)])])
        out.append((T, X, np.zeros((intervals + 1, robot.wheel_count))))
    return out


def reference_solve(problem, plan=None, intervals: int = 40, substeps: int = 4, max_iter: int = 3000,
                    tol: float = 1e-8, obstacle_margin_m: float = 0.0, ipopt: dict | None = None) -> ReferencePlan:
    """Solve ``problem`` (start, goal, field) with the independent reference transcription.

    Parameters
    ----------
    problem : planner.problem.Problem
        With a start and a goal; constraint set ``full`` (voltage, traction and wheel-speed limits,
        and the robot's driver current, battery and normal loads when it has them).
    plan : PlanResult, optional
        The guess (a plan of the same problem); default: straight lines through the waypoints.
    intervals : int
        Shooting intervals per segment.
    substeps : int
        RK4 steps per interval; every limit holds at each step's end.
    max_iter : int
        IPOPT's iteration limit.
    tol : float
        IPOPT's tolerance.
    obstacle_margin_m : float
        Extra clearance to every obstacle [m] (the planner plans with
        :attr:`~planner.solve.options.SolverOptions.obstacle_margin_m`; pass it for a like-for-like duration).
    ipopt : dict, optional
        More IPOPT options (e.g. ``{"mu_init": 1e-3}``: from a plan, a small initial barrier keeps
        IPOPT in the plan's basin; from IPOPT's default 0.1 it may wander to another local optimum).

    Returns
    -------
    ReferencePlan
    """
    t0 = time.perf_counter()
    robot, lay = problem.robot, problem.field_layout
    R = robot.footprint_radius_m
    lim = _RobotLimits.of(robot, problem.settings.margins)
    wps = list(lay.waypoints)
    s, gl = problem.start, problem.goal
    pts = [tuple(s.pose)] + [(w.x_m, w.y_m, w.phi_rad if w.phi_rad is not None else s.pose[2]) for w in wps]
    pts.append((gl.pose[0], gl.pose[1], pts[-1][2] if gl.phi_free else gl.pose[2]))
    dist = [math.hypot(b[0] - a[0], b[1] - a[1]) + 0.2 * abs(b[2] - a[2])
            for a, b in zip(pts[:-1], pts[1:], strict=True)]
    pace = 0.5 * lim.w_max * robot.wheel_radius_m
    guesses = _guess(problem, plan, pts, [max(d / pace, 0.2) for d in dist], intervals, robot)
    nb = _Builder()
    keep = None if lay.keep_in is None else _half_planes(lay.keep_in.vertices, R)
    box_lo, box_hi = np.full(6, -np.inf), np.full(6, np.inf)
    if problem.field is not None:
        (box_lo[0], box_hi[0]), (box_lo[1], box_hi[1]) = problem.field
    ctx = {"limits": lim, "obstacle_margin": obstacle_margin_m, "keep": keep, "box": (box_lo, box_hi),
           "clear": [], "intervals": intervals, "substeps": substeps, "nodes": [],
           "use": {k: [] for k in ("voltage", "wheel_speed", "traction", "normal_load", "current", "bus_voltage",
                                   "bus_power", "battery_current")}}
    prev, Ts = None, []
    for j, guess in enumerate(guesses):
        ctx["t_start"] = sum(Ts[1:], Ts[0]) if Ts else 0.0
        T, prev = _segment(nb, problem, j, guess, prev, ctx)
        Ts.append(T)
        if j < len(wps):
            _waypoint_rows(nb, wps[j], prev[0])
            _window_row(nb, wps[j].window, sum(Ts[1:], Ts[0]))
    x_prev, T_total = prev[0], sum(Ts[1:], Ts[0])
    _window_row(nb, lay.goal_window, T_total)
    pose = [0, 1] if gl.phi_free else [0, 1, 2]     # a free heading: the world velocity, not the body's
    nb.row(ca.vertcat(x_prev[pose] - np.asarray(gl.pose)[pose], _world_velocity(x_prev) - np.asarray(gl.velocity)[:2],
                      x_prev[5] - gl.velocity[2]), 0.0, 0.0)
    nlp = {"x": ca.vertcat(*nb.w), "f": T_total, "g": ca.vertcat(*nb.g)}
    opts = {"expand": True, "print_time": False,
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": float(tol), **(ipopt or {})}}
    solver = ca.nlpsol("field_reference", "ipopt", nlp, opts)
    sol = solver(x0=np.concatenate(nb.w0), lbx=np.concatenate(nb.lbw), ubx=np.concatenate(nb.ubw),
                 lbg=np.concatenate(nb.lbg), ubg=np.concatenate(nb.ubg))
    return _plan(nlp["x"], sol["x"], solver.stats(), Ts, ctx, robot.voltage_max_V, t0)


def _half_planes(vertices, R: float):
    """``(n (m, 2) as DM, b - R (m,))`` of a convex polygon: the footprint's centre keeps ``n p <= b - R``."""
    v = np.asarray(vertices, float)
    d1, d2 = v[1] - v[0], v[2] - v[1]
    if d1[0] * d2[1] - d1[1] * d2[0] < 0:   # clockwise: reverse to counter-clockwise
        v = v[::-1]
    e = np.roll(v, -1, axis=0) - v
    n = np.column_stack([e[:, 1], -e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]
    return ca.DM(n), np.einsum("ij,ij->i", n, v) - R


def _plan(w, w_opt, stats: dict, Ts: list, ctx: dict, e_max: float, t0: float) -> ReferencePlan:
    """The :class:`ReferencePlan` of the solution ``w_opt`` of the variables ``w``."""
    ok = bool(stats.get("success"))
    seg_T = tuple(np.asarray(ca.Function("T", [w], [ca.vertcat(*Ts)])(w_opt), float).ravel())
    t, X, E = _nodes(w, w_opt, ctx["nodes"], e_max)
    min_clear = math.inf
    if ctx["clear"]:
        min_clear = float(np.min(np.asarray(ca.Function("clearance", [w], [ca.vertcat(*ctx["clear"])])(w_opt))))
    use = {}
    if ok:
        for name, exprs in ctx["use"].items():
            if exprs:
                use[name] = float(np.max(np.asarray(ca.Function("use", [w], [ca.vertcat(*exprs)])(w_opt))))
    return ReferencePlan(duration_s=float(sum(seg_T)) if ok else math.nan, segment_durations_s=seg_T,
                         converged=ok, status=str(stats.get("return_status")),
                         iterations=int(stats.get("iter_count", 0)), solve_time_s=time.perf_counter() - t0,
                         min_clearance_m=min_clear, intervals=ctx["intervals"] * len(ctx["nodes"]),
                         t_s=t, states=X, voltages_V=E, limit_use=use)


def _nodes(w, w_opt, nodes, e_max):
    """Node times, states and voltages of the solution over all segments (shared nodes once)."""
    ts, Xs, Es, t0 = [], [], [], 0.0
    for j, (T, X, E) in enumerate(nodes):
        fn = ca.Function("nodes", [w], [T, ca.horzcat(*X).T, ca.horzcat(*E).T])
        Tv, Xv, Ev = (np.asarray(v, float) for v in fn(w_opt))
        Tv = Tv.item()
        first = 0 if j == 0 else 1
        ts.append(t0 + np.linspace(0.0, Tv, len(X))[first:])
        Xs.append(Xv[first:])
        Es.append(Ev[first:] * e_max)
        t0 += Tv
    return np.concatenate(ts), np.vstack(Xs), np.vstack(Es)


def _segment(nb, problem, j: int, guess, prev, ctx):
    """Segment ``j``'s duration, nodes, ramped voltages, RK4 shooting rows and path rows.

    ``prev``: the previous segment's last node and voltage (``None`` for the first: the start
    state). Returns the segment's duration variable and its own last ``(node, voltage)``.
    """
    robot, N, sub = problem.robot, ctx["intervals"], ctx["substeps"]
    T_guess, Xg, Eg = guess
    e_max = robot.voltage_max_V
    T = nb.var(f"T{j}", 1, 1e-3, 100.0, T_guess)
    X = [nb.var(f"X{j}_{k}", 6, *ctx["box"], Xg[k]) for k in range(N + 1)]
    E = [nb.var(f"E{j}_{k}", robot.wheel_count, -1.0, 1.0, np.clip(Eg[k] / e_max, -1, 1)) for k in range(N + 1)]
    if prev is None:
        s = problem.start
        nb.row(X[0] - np.concatenate([s.pose, to_body(s.pose[HEADING], np.asarray(s.velocity))]), 0.0, 0.0)
    else:
        nb.row(ca.vertcat(X[0] - prev[0], E[0] - prev[1]), 0.0, 0.0)
    points, near, guess = [(X[0], E[0] * e_max)], [Xg[0, :2]], [(Xg[0], Eg[0])]
    for k in range(N):
        steps = _rk4_interval(robot.dynamics, X[k], E[k] * e_max, E[k + 1] * e_max, T / N, sub)
        nb.row(steps[-1][0] - X[k + 1], 0.0, 0.0)
        points += steps[:-1] + [(X[k + 1], steps[-1][1])]
        near += [Xg[k, :2]] * (sub - 1) + [Xg[k + 1, :2]]
        guess += [(Xg[k] + (Xg[k + 1] - Xg[k]) * (s / sub), Eg[k] + (Eg[k + 1] - Eg[k]) * (s / sub))
                  for s in range(1, sub + 1)]
    seg = next((sg for sg in problem.field_layout.segments if sg.index == j), None)
    for q, ((x, e), p_guess, g) in enumerate(zip(points, near, guess, strict=True)):
        t = ctx["t_start"] + T * (q / (N * sub))
        _robot_rows(nb, robot, ctx["limits"], x, e, g, ctx["use"])
        _point_rows(nb, problem, robot, (x, e, t), ctx, seg, p_guess)
    ctx["nodes"].append((T, X, E))
    return T, (X[-1], E[-1])


def _window_row(nb, window, t) -> None:
    """An arrival time ``t`` [s] inside a time window (nothing when it is unbounded)."""
    if window.bounded:
        nb.row(t, -np.inf if window.not_before_s is None else window.not_before_s,
               np.inf if window.not_after_s is None else window.not_after_s)


def _circle_center(ob, t):
    """A circle obstacle's centre at time ``t`` [s] (its own prediction: velocity, acceleration, stop)."""
    v, a = np.asarray(getattr(ob, "velocity_m_s", (0.0, 0.0))), np.asarray(getattr(ob, "acceleration_m_s2", (0.0, 0.0)))
    if not (v.any() or a.any()):
        return np.asarray(ob.center, float)
    until = getattr(ob, "until_s", None)
    tau = ca.fmax(t if until is None else ca.fmin(t, until), 0.0)
    return ca.vertcat(ob.center[0] + v[0] * tau + 0.5 * a[0] * tau**2, ob.center[1] + v[1] * tau + 0.5 * a[1] * tau**2)


def _point_rows(nb, problem, robot, point, ctx, seg, p_guess):
    """The field's path limits at one RK4 point ``(state, voltages, time [s])``: obstacles, keep-in,
    segment (the robot's own: :func:`_robot_rows`).

    ``ctx["obstacle_margin"]``: the obstacle margin [m]; ``p_guess``: a position near the point's
    guess [m] (to start each polygon's separating line).
    """
    x, _, t = point
    keep, clear = ctx["keep"], ctx["clear"]
    R = robot.footprint_radius_m + ctx["obstacle_margin"]
    p = x[POSITION]
    for ob in problem.field_layout.obstacles:
        if hasattr(ob, "radius_m"):
            c = _circle_center(ob, t)
            d2 = ca.sumsqr(p - c)
            nb.row(d2 / (ob.radius_m + R) ** 2, 1.0, np.inf)
            clear.append(ca.sqrt(d2) - ob.radius_m - robot.footprint_radius_m)
        else:
            V = np.asarray(ob.vertices, float)
            out = np.asarray(p_guess, float) - V.mean(axis=0)
            th0 = math.atan2(out[1], out[0])
            theta = nb.var("theta", 1, -np.inf, np.inf, th0)
            b = nb.var("b", 1, -np.inf, np.inf, float(np.max(V @ [math.cos(th0), math.sin(th0)])))
            nrm = ca.vertcat(ca.cos(theta), ca.sin(theta))
            nb.row(ca.dot(nrm, p) - b - R, 0.0, np.inf)
            nb.row(ca.mtimes(ca.DM(V), nrm) - b, -np.inf, 0.0)
            clear.append(ca.dot(nrm, p) - b - robot.footprint_radius_m)
    if keep is not None:
        nb.row(ca.mtimes(keep[0], p) - keep[1], -np.inf, 0.0)
    if seg is not None:
        v = _world_velocity(x)
        if seg.max_speed_m_s is not None:
            nb.row(ca.sumsqr(v) / seg.max_speed_m_s ** 2, -np.inf, 1.0)
        if seg.max_omega_rad_s is not None:
            nb.row(x[5] / seg.max_omega_rad_s, -1.0, 1.0)
        if seg.point_at is not None:
            pa = seg.point_at
            d = np.array([pa.x_m, pa.y_m]) - p
            face = ca.vertcat(ca.cos(x[HEADING]), ca.sin(x[HEADING]))
            nb.row(ca.dot(face, d) - math.cos(pa.tolerance_rad) * ca.sqrt(ca.sumsqr(d) + 1e-12), 0.0, np.inf)


def _waypoint_rows(nb, w, x):
    """A waypoint at the end node ``x`` of its segment: position (within its tolerance), heading, rest or velocity."""
    d = x[POSITION] - np.array([w.x_m, w.y_m])
    if w.tolerance_m > 0:
        nb.row(ca.sumsqr(d) / w.tolerance_m ** 2, -np.inf, 1.0)
    else:
        nb.row(d, 0.0, 0.0)
    if w.phi_rad is not None:
        nb.row(x[HEADING] - w.phi_rad, 0.0, 0.0)
    if w.stop:
        nb.row(x[TWIST], 0.0, 0.0)
    elif w.speed_m_s is not None:
        h = w.heading_rad if w.heading_rad is not None else 0.0
        nb.row(_world_velocity(x) - w.speed_m_s * np.array([math.cos(h), math.sin(h)]), 0.0, 0.0)


def reference_extrapolated(problem, plan=None, meshes=(40, 80), order: float = 2.0, **kwargs):
    """:func:`reference_solve` on each of ``meshes`` (intervals per segment) and Richardson's limit.

    With ``T(N) = T* + C N^-p``: ``T* = T_N - (T_M - T_N) / ((N / M)^p - 1)`` from the last two
    meshes, ``p`` the order the last three show (clipped to ``[1, order]``), else ``order``.

    Returns
    -------
    plans : list of ReferencePlan
    limit_s : float
        The extrapolated duration [s] (``nan`` unless the last two converged).
    """
    plans = [reference_solve(problem, plan, intervals=n, **kwargs) for n in meshes]
    ok = [(n, r.duration_s) for n, r in zip(meshes, plans, strict=True) if r.converged]
    if len(ok) < 2 or ok[-1][0] != meshes[-1]:
        return plans, math.nan
    p = float(order)
    if len(ok) >= 3:
        (a, ta), (b, tb), (c, tc) = ok[-3:]
        if (ta - tb) * (tb - tc) > 0 and a * 2 == b and b * 2 == c:
            p = min(max(math.log2((ta - tb) / (tb - tc)), 1.0), float(order))
    (m, tm), (n, tn) = ok[-2:]
    return plans, tn - (tm - tn) / ((n / m) ** p - 1.0)
