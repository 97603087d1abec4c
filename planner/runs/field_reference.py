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
  battery (its bus through one auxiliary variable per point: :func:`~planner.runs.reference_robot._battery_rows`);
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

from planner.runs.reference_field import _half_planes, _waypoint_rows, _window_row, _world_velocity
from planner.runs.reference_robot import _RobotLimits
from planner.runs.reference_shooting import _Builder, _guess, _segment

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
