"""Obstacle clearance: static and moving circles, the per-solve obstacle slots, convex polygons.

State-only rows that keep the robot's footprint out of each obstacle at every constraint point;
their formulas (the circle's smooth squared-distance row, the polygon's row per edge, the safety
distance ``s``) are in :mod:`planner.ocp.field_limits`, which re-exports these classes.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from planner.ocp.field_rows import _ccw, _StateRows, _tuple2
from planner.problem.layout import CircleObstacle
from planner.robot.model import POSITION

__all__ = ["CircleClearance", "ObstacleSlot", "PolygonClearance"]


def _predicted(c0, v, a, until_s, t):
    """A circle's predicted centre at time ``t`` [s] (CasADi): ``c0 + v s + a s^2 / 2`` with
    ``s = min(max(t, 0), until_s)`` (:meth:`planner.problem.layout.CircleObstacle.center_at`'s
    motion, written for the rows)."""
    s = ca.fmax(ca.fmin(t, until_s), 0.0)
    return c0 + v * s + 0.5 * a * s**2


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


class PolygonClearance(_StateRows):
    """The footprint stays off every edge of a convex polygon: one row per edge (:mod:`planner.ocp.field_limits`).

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
