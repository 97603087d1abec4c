"""The field's rows of the independent field reference (:mod:`planner.runs.field_reference`), written apart
from :mod:`planner.ocp.field_limits`: obstacles (a circle as a squared distance, a moving one's centre from its
own motion; a convex polygon through a separating line per point), the keep-in polygon as half-planes, the
segment limits, the waypoints and the time windows."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from planner.robot.model import HEADING, POSITION, TWIST


def _world_velocity(x):
    c, s = ca.cos(x[HEADING]), ca.sin(x[HEADING])
    return ca.vertcat(c * x[3] - s * x[4], s * x[3] + c * x[4])


def _half_planes(vertices, R: float):
    """``(n (m, 2) as DM, b - R (m,))`` of a convex polygon: the footprint's centre keeps ``n p <= b - R``."""
    v = np.asarray(vertices, float)
    d1, d2 = v[1] - v[0], v[2] - v[1]
    if d1[0] * d2[1] - d1[1] * d2[0] < 0:   # clockwise: reverse to counter-clockwise
        v = v[::-1]
    e = np.roll(v, -1, axis=0) - v
    n = np.column_stack([e[:, 1], -e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]
    return ca.DM(n), np.einsum("ij,ij->i", n, v) - R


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
    segment (the robot's own: :func:`~planner.runs.reference_robot._robot_rows`).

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
