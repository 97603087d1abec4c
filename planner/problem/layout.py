"""A real field: waypoints, obstacles, a keep-in region and per-segment limits (plain frozen data).

A problem's path between its start and goal is cut into *segments* by its waypoints: segment 0
runs from the start to the first waypoint, segment ``k`` from waypoint ``k`` to ``k+1``, and the
last one to the goal (with no waypoints there is one segment). The planner gives each segment its
own duration and mesh (a phase) and reaches each waypoint exactly at a phase boundary.

Everything here is in world coordinates, metres, seconds and radians; the robot's footprint is a
circle of radius ``Robot.body_radius_m`` around its centre, and obstacles and the keep-in region
are taken as they are (the planner inflates them by the footprint). Times are measured from the
plan's start (``t = 0``): a circle may move (a constant-velocity or constant-acceleration
prediction, standing still after ``until_s``), and a waypoint or the goal may have a time window.
"""

from __future__ import annotations

import dataclasses
import math

__all__ = ["CircleObstacle", "FieldLayout", "KeepIn", "PointAt", "PolygonObstacle", "Segment", "TimeWindow", "Waypoint"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class TimeWindow:
    """When a point may be reached, from the plan's start [s].

    Attributes
    ----------
    not_before_s, not_after_s : float or None
        Earliest and latest arrival [s]; ``None``: unbounded on that side; equal values fix the time.
    """

    not_before_s: float | None = None
    not_after_s: float | None = None

    def __post_init__(self):
        for name in ("not_before_s", "not_after_s"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite time >= 0 [s], got {v!r}")
        if self.not_before_s is not None and self.not_after_s is not None and self.not_before_s > self.not_after_s:
            raise ValueError(f"not_before_s = {self.not_before_s} s is after not_after_s = {self.not_after_s} s")

    @property
    def bounded(self) -> bool:
        """Either side is given."""
        return self.not_before_s is not None or self.not_after_s is not None

    def contains(self, t_s: float, tol_s: float = 0.0) -> bool:
        """Whether an arrival at ``t_s`` [s] is inside the window (``tol_s`` either side)."""
        lo = -math.inf if self.not_before_s is None else self.not_before_s
        hi = math.inf if self.not_after_s is None else self.not_after_s
        return lo - tol_s <= t_s <= hi + tol_s

    def describe(self) -> str:
        """``"[lo, hi] s"`` with ``-`` for an open side."""
        lo = "-" if self.not_before_s is None else f"{self.not_before_s:g}"
        hi = "-" if self.not_after_s is None else f"{self.not_after_s:g}"
        return f"[{lo}, {hi}] s"


@dataclasses.dataclass(frozen=True, kw_only=True)
class Waypoint:
    """A point the robot passes (or stops) at, in order.

    Attributes
    ----------
    x_m, y_m : float
        Position [m, world frame].
    phi_rad : float or None
        Heading of the body x axis there [rad]; ``None``: free.
    stop : bool
        Arrive at rest (zero velocity and turn rate).
    speed_m_s : float or None
        With ``heading_rad``: the world velocity there is fixed to ``speed_m_s`` along
        ``heading_rad``. ``None``: the velocity is free (unless ``stop``).
    heading_rad : float or None
        Direction of the velocity [rad, world frame] (only with ``speed_m_s``).
    tolerance_m : float
        The position must be within this distance [m]; ``0``: exactly.
    window : TimeWindow
        When it may be reached [s from the start]; unbounded by default.
    """

    x_m: float
    y_m: float
    phi_rad: float | None = None
    stop: bool = False
    speed_m_s: float | None = None
    heading_rad: float | None = None
    tolerance_m: float = 0.0
    window: TimeWindow = TimeWindow()

    @property
    def position(self) -> tuple[float, float]:
        """``(x, y)`` [m]."""
        return (self.x_m, self.y_m)

    @property
    def velocity_world(self) -> tuple[float, float] | None:
        """The fixed world velocity ``(xdot, ydot)`` [m/s]: ``(0, 0)`` when ``stop``; ``None`` when free."""
        if self.stop:
            return (0.0, 0.0)
        if self.speed_m_s is None:
            return None
        h = self.heading_rad or 0.0
        return (self.speed_m_s * math.cos(h), self.speed_m_s * math.sin(h))


@dataclasses.dataclass(frozen=True, kw_only=True)
class CircleObstacle:
    """A disc the robot's footprint must stay out of; it may move (a prediction of another agent).

    Its centre at time ``t`` [s from the plan's start] is ``c + v s + a s^2 / 2`` with
    ``s = min(t, until_s)``: a constant-acceleration prediction that stands still after ``until_s``
    (a predicted stop; without it the motion goes on).

    Attributes
    ----------
    center : tuple of 2 float
        ``(x, y)`` at ``t = 0`` [m].
    radius_m : float
        Radius [m] (> 0).
    velocity_m_s : tuple of 2 float
        ``(vx, vy)`` at ``t = 0`` [m/s, world frame]; ``(0, 0)``: static.
    acceleration_m_s2 : tuple of 2 float
        ``(ax, ay)`` [m/s^2, world frame], constant until ``until_s``.
    until_s : float or None
        The time [s] after which it stands still; ``None``: never.
    """

    center: tuple
    radius_m: float
    velocity_m_s: tuple = (0.0, 0.0)
    acceleration_m_s2: tuple = (0.0, 0.0)
    until_s: float | None = None

    def __post_init__(self):
        for name in ("center", "velocity_m_s", "acceleration_m_s2"):
            v = tuple(float(c) for c in getattr(self, name))
            if len(v) != 2 or not all(math.isfinite(c) for c in v):
                raise ValueError(f"CircleObstacle.{name} must be two finite numbers, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        if not (math.isfinite(self.radius_m) and self.radius_m > 0):
            raise ValueError(f"CircleObstacle.radius_m must be a finite number > 0 [m], got {self.radius_m!r}")
        if self.until_s is not None and not (math.isfinite(self.until_s) and self.until_s >= 0):
            raise ValueError(f"CircleObstacle.until_s must be a finite time >= 0 [s], got {self.until_s!r}")

    @property
    def moving(self) -> bool:
        """Whether it moves at all (a nonzero velocity or acceleration before ``until_s``)."""
        if self.until_s == 0.0:
            return False
        return any(self.velocity_m_s) or any(self.acceleration_m_s2)

    def center_at(self, t_s):
        """The centre at times ``t_s`` [s]: shape ``t_s.shape + (2,)`` [m] (NumPy)."""
        import numpy as np

        t = np.asarray(t_s, float)
        s = t if self.until_s is None else np.minimum(t, self.until_s)
        s = np.maximum(s, 0.0)[..., None]
        v, a = np.asarray(self.velocity_m_s), np.asarray(self.acceleration_m_s2)
        return np.asarray(self.center) + v * s + 0.5 * a * s**2

    def later(self, t_s: float) -> "CircleObstacle":
        """The same motion seen from ``t_s`` [s] on: its ``t = 0`` at ``t_s`` (position, velocity and
        the time left before it stops re-based; the acceleration as long as it lasts)."""
        t = max(float(t_s), 0.0)
        s = t if self.until_s is None else min(t, self.until_s)
        stopped = self.until_s is not None and t >= self.until_s
        v = (0.0, 0.0) if stopped else tuple(float(v + a * s) for v, a in
                                             zip(self.velocity_m_s, self.acceleration_m_s2, strict=True))
        return CircleObstacle(center=tuple(float(c) for c in self.center_at(t)), radius_m=self.radius_m,
                              velocity_m_s=v, acceleration_m_s2=(0.0, 0.0) if stopped else self.acceleration_m_s2,
                              until_s=None if self.until_s is None else max(self.until_s - t, 0.0))

    def at(self, t_s: float) -> "CircleObstacle":
        """The static disc where it stands at ``t_s`` [s]."""
        return CircleObstacle(center=tuple(float(c) for c in self.center_at(float(t_s))), radius_m=self.radius_m)


@dataclasses.dataclass(frozen=True, kw_only=True)
class PolygonObstacle:
    """A convex polygon the robot's footprint must stay out of.

    Attributes
    ----------
    vertices : tuple of (x, y) tuples
        At least 3 vertices [m], in order (either orientation), convex.
    """

    vertices: tuple


@dataclasses.dataclass(frozen=True, kw_only=True)
class KeepIn:
    """A convex polygon the whole footprint must stay inside (generalises the ``field`` rectangle).

    Attributes
    ----------
    vertices : tuple of (x, y) tuples
        At least 3 vertices [m], in order (either orientation), convex.
    """

    vertices: tuple


@dataclasses.dataclass(frozen=True, kw_only=True)
class PointAt:
    """The body x axis faces a point during a segment.

    Attributes
    ----------
    x_m, y_m : float
        The point [m, world frame].
    tolerance_rad : float
        Largest angle between the body x axis and the direction to the point [rad] (< pi/2).
    """

    x_m: float
    y_m: float
    tolerance_rad: float


@dataclasses.dataclass(frozen=True, kw_only=True)
class Segment:
    """Limits that hold on one segment only.

    Attributes
    ----------
    index : int
        The segment (0: start to the first waypoint; ``len(waypoints)``: last waypoint to goal).
    max_speed_m_s : float or None
        Translational speed limit [m/s].
    max_omega_rad_s : float or None
        Turn-rate limit ``|omega| <=`` [rad/s].
    point_at : PointAt or None
    """

    index: int
    max_speed_m_s: float | None = None
    max_omega_rad_s: float | None = None
    point_at: PointAt | None = None


@dataclasses.dataclass(frozen=True, kw_only=True)
class FieldLayout:
    """Everything on the field besides the start and the goal.

    Attributes
    ----------
    waypoints : tuple of Waypoint
    obstacles : tuple of CircleObstacle or PolygonObstacle
    keep_in : KeepIn or None
    segments : tuple of Segment
        At most one per segment index.
    goal_window : TimeWindow
        When the goal may be reached [s]; unbounded by default.
    """

    waypoints: tuple = ()
    obstacles: tuple = ()
    keep_in: KeepIn | None = None
    segments: tuple = ()
    goal_window: TimeWindow = TimeWindow()

    @property
    def moving_obstacles(self) -> tuple:
        """The obstacles that move."""
        return tuple(o for o in self.obstacles if getattr(o, "moving", False))

    @property
    def timed(self) -> bool:
        """Anything that depends on the time: a moving obstacle or a time window."""
        return bool(self.moving_obstacles) or self.goal_window.bounded or any(w.window.bounded for w in self.waypoints)

    def static_at(self, t_s: float = 0.0) -> "FieldLayout":
        """The layout with each moving obstacle frozen where it stands at ``t_s`` [s] and no windows."""
        obstacles = tuple(o.at(t_s) if getattr(o, "moving", False) else o for o in self.obstacles)
        waypoints = tuple(dataclasses.replace(w, window=TimeWindow()) for w in self.waypoints)
        return dataclasses.replace(self, obstacles=obstacles, waypoints=waypoints, goal_window=TimeWindow())

    def without_moving(self) -> "FieldLayout":
        """The layout without its moving obstacles (and without windows)."""
        static = tuple(o for o in self.obstacles if not getattr(o, "moving", False))
        return dataclasses.replace(self.static_at(0.0), obstacles=static)

    @property
    def segment_count(self) -> int:
        """Number of segments (phases): waypoints + 1."""
        return len(self.waypoints) + 1

    @property
    def empty(self) -> bool:
        """No waypoints, obstacles, keep-in region or segment limits."""
        return not (self.waypoints or self.obstacles or self.keep_in or self.segments or self.goal_window.bounded)

    def segment(self, index: int) -> Segment | None:
        """The limits of segment ``index`` (``None`` when it has none)."""
        for s in self.segments:
            if s.index == index:
                return s
        return None
