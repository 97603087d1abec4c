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
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from planner.ocp.limits import Constraint, Where
from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn, PolygonObstacle, TimeWindow, Waypoint
from planner.robot.model import HEADING, POSITION, TWIST, to_world

__all__ = ["ArrivalWindow", "CircleClearance", "KeepInLimit", "ObstacleSlot", "PointAtLimit", "PolygonClearance",
           "SpeedLimit", "TurnRateLimit", "WaypointLimit", "field_constraints"]


def _tuple2(points) -> tuple:
    return tuple((float(x), float(y)) for x, y in np.asarray(points, float).reshape(-1, 2))


def _ccw(vertices) -> np.ndarray:
    """Vertices (m, 2) in counter-clockwise order."""
    v = np.asarray(vertices, float)
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    return v if area > 0 else v[::-1]


def _predicted(c0, v, a, until_s, t):
    """A circle's predicted centre at time ``t`` [s] (CasADi): ``c0 + v s + a s^2 / 2`` with
    ``s = min(max(t, 0), until_s)`` (:meth:`planner.problem.layout.CircleObstacle.center_at`'s
    motion, written for the rows)."""
    s = ca.fmax(ca.fmin(t, until_s), 0.0)
    return c0 + v * s + 0.5 * a * s**2


class _StateRows(Constraint):
    """A state-only row constraint ``g(x) >= 1`` (or ``<= hi``) at every constraint point."""

    uses_control = False
    two_sided = False

    def bounds(self, boundary, m):
        return np.ones(m), np.full(m, np.inf)


class CircleClearance(_StateRows):
    """The footprint stays out of a disc, which may move: ``|p - c(t)|^2 / (r + R)^2 >= 1``.

    Parameters
    ----------
    center : tuple of 2 float
        Centre at ``t = 0`` [m].
    radius_m : float
        Obstacle radius [m].
    footprint_radius_m : float
        The robot's footprint radius ``R`` plus any safety distance [m].
    velocity_m_s, acceleration_m_s2 : tuple of 2 float
        The centre's motion [m/s, m/s^2] (:class:`~planner.problem.layout.CircleObstacle`).
    until_s : float or None
        When the motion stops [s].
    """

    name = "obstacle_circle"

    def __init__(self, center, radius_m: float, footprint_radius_m: float, velocity_m_s=(0.0, 0.0),
                 acceleration_m_s2=(0.0, 0.0), until_s: float | None = None):
        self.center = (float(center[0]), float(center[1]))
        self.radius_m = float(radius_m)
        self.footprint_radius_m = float(footprint_radius_m)
        self.velocity_m_s = (float(velocity_m_s[0]), float(velocity_m_s[1]))
        self.acceleration_m_s2 = (float(acceleration_m_s2[0]), float(acceleration_m_s2[1]))
        self.until_s = None if until_s is None else float(until_s)
        self.uses_time = until_s != 0.0 and bool(any(self.velocity_m_s) or any(self.acceleration_m_s2))

    @classmethod
    def of(cls, obstacle: CircleObstacle, footprint_radius_m: float) -> "CircleClearance":
        """The clearance rows of a (static or moving) circle obstacle."""
        return cls(obstacle.center, obstacle.radius_m, footprint_radius_m, obstacle.velocity_m_s,
                   obstacle.acceleration_m_s2, obstacle.until_s)

    def center_at(self, t):
        """The centre at time ``t`` (CasADi or float) [m], shape (2,)."""
        until = ObstacleSlot.NEVER_S if self.until_s is None else self.until_s
        return _predicted(ca.DM(self.center), ca.DM(self.velocity_m_s), ca.DM(self.acceleration_m_s2), until, t)

    def expression(self, model, x, u, t=0.0):
        r = self.radius_m + self.footprint_radius_m
        c = self.center_at(t) if self.uses_time else ca.DM(self.center)
        d = x[POSITION] - c
        return ca.sumsqr(d) / r**2


class ObstacleSlot(_StateRows):
    """A place for one circle obstacle given per solve (the re-planner's moving opponents).

    The circle's centre, velocity, acceleration, stop time and radius are NLP parameters, so that a
    new set of obstacles is a new parameter vector, not a new NLP:
    ``1 + w (|p - c(t)|^2 / (r + R)^2 - 1) >= 1`` with ``w = 1`` for a circle and ``w = 0`` for an
    empty slot (its rows are then the constant 1: no Jacobian entries, nothing to keep out).

    Parameters
    ----------
    index : int
        The slot (0, 1, ...): the circle ``boundary.obstacles[index]``.
    footprint_radius_m : float
        The robot's ``R`` plus any safety distance [m].
    """

    name = "obstacle_slot"
    uses_time = True
    #: ``(x, y, vx, vy, ax, ay, until_s, radius_m, used)``
    parameters = 9
    #: ``until_s`` of a circle that never stops [s]
    NEVER_S = 1e6

    def __init__(self, index: int, footprint_radius_m: float):
        self.index = int(index)
        self.footprint_radius_m = float(footprint_radius_m)

    @property
    def label(self) -> str:
        return f"obstacle_slot[{self.index}]"

    @property
    def scale_key(self) -> str:
        """Each slot's back-off factors are its own (``obstacle_slot[i]``): an empty slot's rows are
        the constant 1, which a factor > 1 on its bound would make infeasible."""
        return self.label

    def expression(self, model, x, u, t=0.0, theta=None):
        c0, v, a, until, r, used = theta[0:2], theta[2:4], theta[4:6], theta[6], theta[7], theta[8]
        d = x[POSITION] - _predicted(c0, v, a, until, t)
        return 1.0 + used * (ca.sumsqr(d) / (r + self.footprint_radius_m) ** 2 - 1.0)

    def parameter_values(self, boundary) -> np.ndarray:
        """This slot's numbers for ``boundary.obstacles`` (an empty slot: unused, radius 1 m)."""
        obstacles = boundary.obstacles
        if self.index >= len(obstacles):
            return np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, self.NEVER_S, 1.0, 0.0])
        ob = obstacles[self.index]
        until = self.NEVER_S if ob.until_s is None else ob.until_s
        return np.array([*ob.center, *ob.velocity_m_s, *ob.acceleration_m_s2, until, ob.radius_m, 1.0], float)


class ArrivalWindow(Constraint):
    """Reach a waypoint (or the goal) within a time window: ``not_before_s <= t <= not_after_s``.

    One row, the arrival time [s]: the sum of the interval lengths before the waypoint's mesh point.
    An open side is an infinite bound, so a window given per solve (:attr:`Boundary.waypoints
    <planner.ocp.limits.Boundary.waypoints>`) may open, close or move on the same NLP.

    Parameters
    ----------
    waypoint : int or None
        The phase boundary (1 = the first waypoint); ``None``: the goal.
    window : TimeWindow
        The window when the solve gives no waypoints of its own (and always at the goal).
    """

    name = "time_window"
    uses_control = False
    uses_time = True

    def __init__(self, waypoint: int | None, window: TimeWindow):
        self.waypoint = None if waypoint is None else int(waypoint)
        self.where = Where.GOAL if waypoint is None else Where.WAYPOINT
        self.window = window

    @property
    def label(self) -> str:
        return "goal_time_window" if self.waypoint is None else f"time_window[{self.waypoint}]"

    def expression(self, model, x, u, t=0.0):
        return ca.vertcat(t)

    def current(self, boundary) -> TimeWindow:
        """The window of this solve: its waypoint's in ``boundary.waypoints`` when given, else its own."""
        waypoints = getattr(boundary, "waypoints", ())
        if self.waypoint is None or not waypoints:
            return self.window
        return waypoints[self.waypoint - 1].window

    def bounds(self, boundary, m):
        w = self.current(boundary)
        return (np.array([-np.inf if w.not_before_s is None else w.not_before_s]),
                np.array([np.inf if w.not_after_s is None else w.not_after_s]))


class PolygonClearance(_StateRows):
    """The footprint stays off every edge of a convex polygon: one row per edge (module docstring).

    Parameters
    ----------
    vertices : sequence of (x, y)
        The polygon [m], in order.
    footprint_radius_m : float
        ``R`` plus any safety distance [m].
    """

    name = "obstacle_polygon"

    def __init__(self, vertices, footprint_radius_m: float):
        self.vertices = _tuple2(_ccw(vertices))
        self.footprint_radius_m = float(footprint_radius_m)

    def expression(self, model, x, u):
        v = np.asarray(self.vertices)
        p = x[POSITION]
        rows = []
        for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
            e = b - a
            t = ca.fmin(ca.fmax(ca.dot(p - ca.DM(a), ca.DM(e)) / float(e @ e), 0.0), 1.0)
            rows.append(ca.sumsqr(p - ca.DM(a) - t * ca.DM(e)))
        return ca.vertcat(*rows) / self.footprint_radius_m**2


class KeepInLimit(_StateRows):
    """The footprint stays inside a convex polygon: ``n_i . p <= b_i - R`` for every edge.

    Rows are the signed distances (unit outward normals ``n_i``) [m]. An axis-aligned rectangle
    needs no rows: it becomes bounds on the positions of every mesh and collocation point
    (:meth:`narrow`), the same constraint at the same points, which IPOPT handles without slacks
    or Jacobian rows.

    Parameters
    ----------
    vertices : sequence of (x, y)
        The keep-in polygon [m], in order.
    footprint_radius_m : float
        ``R`` [m].
    """

    name = "keep_in"

    def __init__(self, vertices, footprint_radius_m: float):
        self.vertices = _tuple2(_ccw(vertices))
        self.footprint_radius_m = float(footprint_radius_m)

    @property
    def rectangle(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """``((x_min, x_max), (y_min, y_max))`` [m] of the polygon when it is an axis-aligned
        rectangle (every edge horizontal or vertical), else ``None``."""
        v = np.asarray(self.vertices)
        e = np.roll(v, -1, axis=0) - v
        if len(v) != 4 or not np.all((e[:, 0] == 0) ^ (e[:, 1] == 0)):
            return None
        return (float(v[:, 0].min()), float(v[:, 0].max())), (float(v[:, 1].min()), float(v[:, 1].max()))

    def halfplanes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(n (m, 2), b (m,))``: unit outward normals and offsets, inside is ``n p <= b``."""
        v = np.asarray(self.vertices)
        e = np.roll(v, -1, axis=0) - v
        n = np.column_stack([e[:, 1], -e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]
        return n, np.einsum("ij,ij->i", n, v)

    def expression(self, model, x, u):
        if self.rectangle is not None:
            return None
        n, _ = self.halfplanes()
        return ca.mtimes(ca.DM(n), x[POSITION])

    def bounds(self, boundary, m):
        _, b = self.halfplanes()
        return np.full(m, -np.inf), b - self.footprint_radius_m

    def narrow(self, model, box, boundary):
        rect, R = self.rectangle, self.footprint_radius_m
        if rect is None:
            return
        for i, (lo, hi) in zip(range(POSITION.start, POSITION.stop), rect, strict=True):
            box.states(i, lo + R, hi - R)


#: fraction of a segment's speed or turn-rate limit the optimizer plans to, so that the motion
#: between its points (checked densely, 0.5 % accepted) keeps the limit; where it does not, the
#: local back-off tightens the intervals that cross it. 0.995 (was 0.975, which cost field_lane
#: 1.4 %: 5.8350 -> 5.7550 s, both verified; 1.0035 of the independent reference's limit, was 1.0175)
SEGMENT_LIMIT_SHARE = 0.995


class SpeedLimit(_StateRows):
    """``|v|^2 / (0.995 v_max)^2 <= 1`` on one segment (the body speed equals the world speed).

    Parameters
    ----------
    phase : int
        The segment.
    max_speed_m_s : float
        [m/s].
    """

    name = "segment_speed"
    ratio_power = 2   # the rows bound the squared speed

    def __init__(self, phase: int, max_speed_m_s: float):
        self.phase = int(phase)
        self.max_speed_m_s = float(max_speed_m_s)

    def ratios(self, robot, sim, phase_times_s=None):
        """The world speed over ``max_speed_m_s`` on this segment's grid points (0 elsewhere)."""
        X = sim.states
        v = to_world(X[:, HEADING], X[:, TWIST])
        return np.where(self.in_phase(sim.t_s, phase_times_s), np.hypot(v[:, 0], v[:, 1]) / self.max_speed_m_s, 0.0)

    def excess_reason(self, ratio, worst_t_s, tol):
        return (f"segment {self.phase} speed {ratio * self.max_speed_m_s:.4g} m/s > {self.max_speed_m_s:g} m/s "
                f"at t = {worst_t_s:.3f} s")

    def expression(self, model, x, u):
        return ca.sumsqr(model.world_velocity_expr(x)[:2]) / (SEGMENT_LIMIT_SHARE * self.max_speed_m_s)**2

    def bounds(self, boundary, m):
        return np.full(m, -np.inf), np.ones(m)


class TurnRateLimit(Constraint):
    """``|omega| <= 0.995 omega_max`` on one segment: bounds on the turn rate at its points.

    Parameters
    ----------
    phase : int
    max_omega_rad_s : float
        [rad/s].
    """

    name = "segment_omega"
    reads_interval_scale = True

    def __init__(self, phase: int, max_omega_rad_s: float):
        self.phase = int(phase)
        self.max_omega_rad_s = float(max_omega_rad_s)

    def ratios(self, robot, sim, phase_times_s=None):
        """The turn rate over ``max_omega_rad_s`` on this segment's grid points (0 elsewhere)."""
        om = np.abs(np.asarray(sim.states, float)[:, TWIST.stop - 1])
        return np.where(self.in_phase(sim.t_s, phase_times_s), om / self.max_omega_rad_s, 0.0)

    def excess_reason(self, ratio, worst_t_s, tol):
        return (f"segment {self.phase} turn rate {ratio * self.max_omega_rad_s:.4g} rad/s > "
                f"{self.max_omega_rad_s:g} rad/s at t = {worst_t_s:.3f} s")

    def narrow(self, model, box, boundary):
        w = SEGMENT_LIMIT_SHARE * self.max_omega_rad_s
        factor = (getattr(boundary, "interval_scale", None) or {}).get(self.name)   # the local back-off
        box.phase_states(TWIST.stop - 1, -w, w, self.phase, factor)


class PointAtLimit(_StateRows):
    """The body x axis within ``tol`` of the direction to a point, on one segment.

    With ``(c, s) = (cos phi, sin phi)`` and ``d = target - p``: ``dot = c d_x + s d_y``,
    ``cross = c d_y - s d_x``; the rows ``cross - tan(tol) dot <= 0`` and
    ``-cross - tan(tol) dot <= 0`` say the angle is at most ``tol`` (and the point is ahead).

    Parameters
    ----------
    phase : int
    target : tuple of 2 float
        [m].
    tolerance_rad : float
        In ``(0, pi/2)``.
    """

    name = "point_at"

    def __init__(self, phase: int, target, tolerance_rad: float):
        self.phase = int(phase)
        self.target = (float(target[0]), float(target[1]))
        self.tolerance_rad = float(tolerance_rad)

    def expression(self, model, x, u):
        c, s = ca.cos(x[HEADING]), ca.sin(x[HEADING])
        d = ca.DM(self.target) - x[POSITION]
        dot = c * d[0] + s * d[1]
        cross = c * d[1] - s * d[0]
        k = math.tan(self.tolerance_rad)
        return ca.vertcat(cross - k * dot, -cross - k * dot)

    def bounds(self, boundary, m):
        return np.full(m, -np.inf), np.zeros(m)


class WaypointLimit(Constraint):
    """Reach a waypoint at the boundary where phase ``waypoint`` starts.

    Bounds fix what is exact: the position (without a tolerance), the heading when given, the
    body velocity and turn rate when ``stop``, the body velocity when the world velocity and the
    heading are both given. Rows carry the rest: ``|p - w|^2 <= tol^2`` for a tolerance, and the
    world velocity ``R(phi) v_body`` when it is given but the heading is free.

    With ``per_solve`` the waypoint's numbers are the solve's (:attr:`Boundary.waypoints
    <planner.ocp.limits.Boundary.waypoints>`, the re-planner's moving waypoints) and the rows are
    always there: the distance row ``|p - theta|^2 <= tol^2`` with its centre ``theta`` two NLP
    parameters (:attr:`parameters`), and the world-velocity rows. A row the solve's waypoint does
    not need is free (infinite bounds: a tolerance 0 fixes the position by bounds instead; a stop
    or a velocity with a given heading fixes the body velocity by bounds), so the position,
    tolerance, heading, stop, velocity and window may all change from solve to solve on one NLP.

    Parameters
    ----------
    waypoint : int
        The phase boundary (1 = the first waypoint).
    point : Waypoint
        The waypoint (without ``per_solve``, the one of every solve; with it, the one of a solve
        whose boundary gives none).
    per_solve : bool
        Read the waypoint of each solve from ``boundary.waypoints`` (default False: ``point``,
        and a different one in ``boundary.waypoints`` is a ``ValueError``).
    """

    name = "waypoint"
    where = Where.WAYPOINT

    def __init__(self, waypoint: int, point: Waypoint, per_solve: bool = False):
        self.waypoint = int(waypoint)
        self.point = point
        self.per_solve = bool(per_solve)
        #: the distance row's centre ``(x, y)`` [m] when the waypoints are the solve's
        self.parameters = 2 if self.per_solve else 0

    def current(self, boundary) -> Waypoint:
        """The waypoint of this solve: ``boundary.waypoints[waypoint - 1]`` when given, else :attr:`point`.

        Raises
        ------
        ValueError
            Without ``per_solve``, a waypoint in ``boundary.waypoints`` that is not :attr:`point`
            (its numbers are built into this NLP's rows).
        """
        waypoints = getattr(boundary, "waypoints", ())
        if not waypoints:
            return self.point
        w = waypoints[self.waypoint - 1]
        if not self.per_solve and w != self.point:
            raise ValueError(f"waypoint {self.waypoint}: {w!r} given to an NLP built for {self.point!r} "
                             "(WaypointLimit(..., per_solve=True) reads the waypoints of each solve)")
        return w

    @staticmethod
    def _velocity_by_rows(p: Waypoint) -> bool:
        """A world velocity to meet with the heading free: with the body velocity in the state, bounds
        cannot fix it (rows do)."""
        return not p.stop and p.velocity_world is not None and p.phi_rad is None

    def _velocity_rows(self, model) -> bool:
        """Whether the NLP has the world-velocity rows (with ``per_solve``: always, free when unused)."""
        return not model.world_velocity_in_state and (self.per_solve or self._velocity_by_rows(self.point))

    def _distance_row(self) -> bool:
        return self.per_solve or self.point.tolerance_m > 0

    def expression(self, model, x, u, t=0.0, theta=None):
        rows = []
        if self._distance_row():
            center = theta[0:2] if theta is not None else ca.DM(self.point.position)
            rows.append(ca.sumsqr(x[POSITION] - center))
        if self._velocity_rows(model):
            rows.append(model.world_velocity_expr(x)[:2])
        return ca.vertcat(*rows) if rows else None

    def parameter_values(self, boundary) -> np.ndarray:
        """The distance row's centre ``(x, y)`` [m] of this solve's waypoint."""
        return np.array(self.current(boundary).position, float)

    def bounds(self, boundary, m):
        w = self.current(boundary)
        lo, hi = [], []
        if self._distance_row():
            lo.append(-np.inf)
            hi.append(w.tolerance_m**2 if w.tolerance_m > 0 else np.inf)   # 0: fixed by bounds (narrow)
        if m > len(lo) and self._velocity_by_rows(w):   # the world-velocity rows
            v = [float(c) for c in w.velocity_world]
            lo, hi = lo + v, hi + v
        elif m > len(lo):   # free: the bounds fix the velocity (narrow), or it is free
            lo, hi = lo + [-np.inf, -np.inf], hi + [np.inf, np.inf]
        return np.array(lo), np.array(hi)

    def narrow(self, model, box, boundary):
        p, k = self.current(boundary), box.node(self.waypoint)
        if p.tolerance_m == 0:
            box.fix(POSITION, np.array(p.position), k)
        if p.phi_rad is not None:
            box.fix(HEADING, p.phi_rad, k)
        if p.stop:
            box.fix(TWIST, np.zeros(3), k)
        elif p.velocity_world is not None and not (self._velocity_rows(model) and self._velocity_by_rows(p)):
            v = np.array([*p.velocity_world, 0.0])
            b = model.boundary_state(np.array([0.0, 0.0, p.phi_rad or 0.0]), v)
            box.fix(slice(TWIST.start, TWIST.stop - 1), b[TWIST][:2], k)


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
