"""An independent reference solver for field problems: direct multiple shooting with RK4.

Not used by the planner. It cross-checks the planner's durations on fields
(``benchmarks/field_reference.py``, ``tests/test_field_reference.py``) with another transcription
of the same continuous problem, written apart from :mod:`planner.ocp.transcription`,
:mod:`planner.ocp.limits` and :mod:`planner.ocp.field_limits`:

* one phase per segment (start, waypoints, goal), each with its own duration ``T_j`` and
  ``intervals`` shooting intervals of equal length; the voltages ramp linearly between the
  shooting nodes (continuous across waypoints), as the planner's default ``control: ramp``;
* each interval is integrated by ``substeps`` classic RK4 steps of the robot's EOM
  (:attr:`planner.robot.model.Robot.dynamics`, the one written copy of the physics), and every limit
  is imposed at every RK4 step's end (``substeps`` points per interval), not at collocation points;
* obstacles: a circle as a squared distance (a moving one's centre from its own velocity,
  acceleration and stop time at each RK4 point's time, the sum of the earlier segments' durations
  plus the point's share of its own); a convex polygon through a separating line per point
  (its angle and offset are variables: the footprint's centre lies at least ``R`` on one side,
  every vertex on the other), a formulation the planner does not use; the keep-in polygon as
  half-planes shrunk by ``R``; the legacy ``field`` rectangle as bounds on the centre; a time
  window as bounds on a row of the segment durations' sum;
* the problem's margins (voltage, friction, wheel speed) and its segment limits at their full
  value, no back-off, and an obstacle margin only when asked for (``obstacle_margin_m``, to compare
  with the planner's like for like). Measured against the planner on twelve fields, the limit came
  out within -0.3 % and +0.5 % of the planner's verified durations on ten (README, "Checked
  against an independent solver"); on a robot whose fastest mode is shorter than the RK4 step
  spacing times a few, the limits bulge between the RK4 points and the reference is not converged.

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
                    tol: float = 1e-8, obstacle_margin_m: float = 0.0) -> ReferencePlan:
    """Solve ``problem`` (start, goal, field) with the independent reference transcription.

    Parameters
    ----------
    problem : planner.problem.Problem
        With a start and a goal; constraint set ``full`` (voltage, traction and wheel-speed limits).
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

    Returns
    -------
    ReferencePlan
    """
    t0 = time.perf_counter()
    robot, lay, m = problem.robot, problem.field_layout, problem.settings.margins
    R = robot.footprint_radius_m
    e_max = robot.voltage_max_V * (1.0 - m.voltage)
    t_lim = ca.DM(robot.traction_limits_N * (1.0 - m.friction))   # each wheel's, static loads
    w_lim = robot.wheel_speed_limit_rad_s * (1.0 - m.wheel_speed)
    wps = list(lay.waypoints)
    s, gl = problem.start, problem.goal
    pts = [tuple(s.pose)] + [(w.x_m, w.y_m, w.phi_rad if w.phi_rad is not None else s.pose[2]) for w in wps]
    pts.append((gl.pose[0], gl.pose[1], pts[-1][2] if gl.phi_free else gl.pose[2]))
    dist = [math.hypot(b[0] - a[0], b[1] - a[1]) + 0.2 * abs(b[2] - a[2])
            for a, b in zip(pts[:-1], pts[1:], strict=True)]
    pace = 0.5 * robot.wheel_speed_limit_rad_s * robot.wheel_radius_m
    guesses = _guess(problem, plan, pts, [max(d / pace, 0.2) for d in dist], intervals, robot)
    nb = _Builder()
    keep = None if lay.keep_in is None else _half_planes(lay.keep_in.vertices, R)
    box_lo, box_hi = np.full(6, -np.inf), np.full(6, np.inf)
    if problem.field is not None:
        (box_lo[0], box_hi[0]), (box_lo[1], box_hi[1]) = problem.field
    ctx = {"limits": (t_lim, w_lim, e_max, obstacle_margin_m), "keep": keep, "box": (box_lo, box_hi),
           "B": ca.DM(robot.body_to_wheel), "clear": [], "intervals": intervals, "substeps": substeps,
           "nodes": []}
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
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": float(tol)}}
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
    return ReferencePlan(duration_s=float(sum(seg_T)) if ok else math.nan, segment_durations_s=seg_T,
                         converged=ok, status=str(stats.get("return_status")),
                         iterations=int(stats.get("iter_count", 0)), solve_time_s=time.perf_counter() - t0,
                         min_clearance_m=min_clear, intervals=ctx["intervals"] * len(ctx["nodes"]),
                         t_s=t, states=X, voltages_V=E)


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
    points, near = [(X[0], E[0] * e_max)], [Xg[0, :2]]
    for k in range(N):
        steps = _rk4_interval(robot.dynamics, X[k], E[k] * e_max, E[k + 1] * e_max, T / N, sub)
        nb.row(steps[-1][0] - X[k + 1], 0.0, 0.0)
        points += steps[:-1] + [(X[k + 1], steps[-1][1])]
        near += [Xg[k, :2]] * (sub - 1) + [Xg[k + 1, :2]]
    seg = next((sg for sg in problem.field_layout.segments if sg.index == j), None)
    for q, ((x, e), p_guess) in enumerate(zip(points, near, strict=True)):
        t = ctx["t_start"] + T * (q / (N * sub))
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
    """Every path limit at one RK4 point ``(state, voltages, time [s])``: voltage, traction, wheel
    speed, obstacles, keep-in, segment.

    ``ctx["limits"]``: traction [N], wheel speed [rad/s] and voltage [V] after the margins, and the
    obstacle margin [m]; ``p_guess``: a position near the point's guess [m] (to start each
    polygon's separating line).
    """
    x, e, t = point
    B, keep, clear = ctx["B"], ctx["keep"], ctx["clear"]
    t_lim, w_lim, e_max, margin = ctx["limits"]
    R = robot.footprint_radius_m + margin
    nb.row(e / e_max, -1.0, 1.0)
    nb.row(robot.traction_function(x, e) / t_lim, -1.0, 1.0)
    nb.row(ca.mtimes(B, x[TWIST]) / w_lim, -1.0, 1.0)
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
