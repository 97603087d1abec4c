"""Constraint objects of a real field: obstacles, keep-in region, waypoints and segment limits.

Each is a small :class:`~planner.ocp.limits.Constraint` (an expression plus where it applies); the
transcription walks them like the robot's own limits. Positions are in metres, the footprint is
the robot's circle of radius ``R`` (:attr:`~planner.robot.model.Robot.body_radius_m`).

Obstacle clearance is imposed at every constraint point (state-only rows, so not repeated at an
interval's start):

* a circle of radius ``r`` at ``c``: ``|p - c|^2 / (r + R + s)^2 >= 1`` (smooth); a moving circle's
  ``c(t)`` is its predicted centre at the point's time ``t`` (the transcription's interval start
  times plus the point's share of the interval: the rows stay per interval);
* a convex polygon: for every edge ``[a, b]``, the squared distance from ``p`` to the segment,
  ``|p - a - t* (b - a)|^2 / (R + s)^2 >= 1`` with ``t* = clip((p - a).(b - a) / |b - a|^2, 0, 1)``.
  Outside a convex polygon the smallest of these is the squared distance to the polygon; each
  row is continuously differentiable (its Hessian jumps where ``t*`` clips, which IPOPT handles).
  The rows keep the footprint off every edge; a point deep inside a large polygon would satisfy
  them too, so the guess goes around the obstacles and the check measures the exact signed
  clearance between points (:mod:`planner.check.field`).

A time window at a waypoint or the goal is one row on the arrival time, the sum of the interval
lengths before that mesh point (:class:`ArrivalWindow`).

``s`` is a small safety distance (:attr:`planner.solve.options.SolverOptions.obstacle_margin_m`, 3 mm by
default; the check accepts -1 mm between points).

The classes live by concept: obstacles in :mod:`planner.ocp.obstacle_limits`, the keep-in region
in :mod:`planner.ocp.keep_in_limits`, waypoints and time windows in :mod:`planner.ocp.waypoint_limits`,
segment limits in :mod:`planner.ocp.segment_limits` (their shared row base in
:mod:`planner.ocp.field_rows`); this module re-exports them and builds a layout's list
(:func:`field_constraints`).
"""

from __future__ import annotations

from planner.ocp.keep_in_limits import KeepInLimit
from planner.ocp.obstacle_limits import CircleClearance, ObstacleSlot, PolygonClearance
from planner.ocp.segment_limits import SEGMENT_LIMIT_SHARE, PointAtLimit, SpeedLimit, TurnRateLimit
from planner.ocp.waypoint_limits import ArrivalWindow, WaypointLimit
from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn, PolygonObstacle

__all__ = ["SEGMENT_LIMIT_SHARE", "ArrivalWindow", "CircleClearance", "KeepInLimit", "ObstacleSlot", "PointAtLimit",
           "PolygonClearance", "SpeedLimit", "TurnRateLimit", "WaypointLimit", "field_constraints"]


def field_constraints(layout: FieldLayout, footprint_radius_m: float, safety_m: float = 0.0,
                      per_solve_waypoints: bool = False) -> tuple:
    """The constraint objects of a field layout.

    Parameters
    ----------
    layout : FieldLayout
    footprint_radius_m : float
        The robot's ``R`` [m].
    safety_m : float
        Extra distance kept from obstacles and the keep-in edge [m].
    per_solve_waypoints : bool
        The waypoints are given per solve (:attr:`Boundary.waypoints <planner.ocp.limits.Boundary.waypoints>`):
        ``WaypointLimit(..., per_solve=True)`` and an :class:`ArrivalWindow` at every waypoint (an open
        window is free rows), so that one NLP takes other waypoints of the same count.

    Returns
    -------
    tuple of Constraint
        Obstacles, keep-in, waypoints (``WaypointLimit(k, ...)`` for k = 1..), time windows,
        segment limits.
    """
    R = float(footprint_radius_m)
    out = []
    for ob in layout.obstacles:
        if isinstance(ob, CircleObstacle):
            out.append(CircleClearance.of(ob, R + safety_m))
        elif isinstance(ob, PolygonObstacle):
            out.append(PolygonClearance(ob.vertices, R + safety_m))
        else:
            raise TypeError(f"unknown obstacle {ob!r}")
    if isinstance(layout.keep_in, KeepIn):
        out.append(KeepInLimit(layout.keep_in.vertices, R + safety_m))
    out += [WaypointLimit(k + 1, w, per_solve_waypoints) for k, w in enumerate(layout.waypoints)]
    out += [ArrivalWindow(k + 1, w.window) for k, w in enumerate(layout.waypoints)
            if w.window.bounded or per_solve_waypoints]
    if layout.goal_window.bounded:
        out.append(ArrivalWindow(None, layout.goal_window))
    for seg in layout.segments:
        if seg.max_speed_m_s is not None:
            out.append(SpeedLimit(seg.index, seg.max_speed_m_s))
        if seg.max_omega_rad_s is not None:
            out.append(TurnRateLimit(seg.index, seg.max_omega_rad_s))
        if seg.point_at is not None:
            pa = seg.point_at
            out.append(PointAtLimit(seg.index, (pa.x_m, pa.y_m), pa.tolerance_rad))
    return tuple(out)
