"""The multiple-shooting transcription of the independent field reference (:mod:`planner.runs.field_reference`):
the NLP's variables and rows (:class:`_Builder`), the classic RK4 steps of one shooting interval, the guess of
each segment's nodes and one segment (phase) with its duration, nodes, ramped voltages and rows at every RK4 point."""

from __future__ import annotations

import casadi as ca
import numpy as np

from planner.robot.model import HEADING, to_body
from planner.runs.reference_field import _point_rows
from planner.runs.reference_robot import _robot_rows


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
