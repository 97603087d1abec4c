"""A real field: waypoints, obstacles, a keep-in region and per-segment limits (plain frozen data).

A problem's path between its start and goal is cut into *segments* by its waypoints: segment 0
runs from the start to the first waypoint, segment ``k`` from waypoint ``k`` to ``k+1``, and the
last one to the goal (with no waypoints there is one segment). The planner gives each segment its
own duration and mesh (a phase) and reaches each waypoint exactly at a phase boundary.

Everything here is in world coordinates, metres and radians; the robot's footprint is a circle of
radius ``Robot.body_radius_m`` around its centre, and obstacles and the keep-in region are taken
as they are (the planner inflates them by the footprint).
"""

from __future__ import annotations

import dataclasses
import math

__all__ = ["CircleObstacle", "FieldLayout", "KeepIn", "PointAt", "PolygonObstacle", "Segment", "Waypoint"]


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
    """

    x_m: float
    y_m: float
    phi_rad: float | None = None
    stop: bool = False
    speed_m_s: float | None = None
    heading_rad: float | None = None
    tolerance_m: float = 0.0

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
    """A disc the robot's footprint must stay out of.

    Attributes
    ----------
    center : tuple of 2 float
        ``(x, y)`` [m].
    radius_m : float
        Radius [m] (> 0).
    """

    center: tuple
    radius_m: float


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
    """

    waypoints: tuple = ()
    obstacles: tuple = ()
    keep_in: KeepIn | None = None
    segments: tuple = ()

    @property
    def segment_count(self) -> int:
        """Number of segments (phases): waypoints + 1."""
        return len(self.waypoints) + 1

    @property
    def empty(self) -> bool:
        """No waypoints, obstacles, keep-in region or segment limits."""
        return not (self.waypoints or self.obstacles or self.keep_in or self.segments)

    def segment(self, index: int) -> Segment | None:
        """The limits of segment ``index`` (``None`` when it has none)."""
        for s in self.segments:
            if s.index == index:
                return s
        return None
