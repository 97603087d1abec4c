"""Warm starts kept from earlier updates: the re-planner starts from the nearest earlier optimum when
its boundary conditions are nearer the new ones than the last plan's (:class:`WarmLibrary`).

A re-planner's warm start is the previous update's optimum. When the goal jumps (a new task, a new
target among a few places) the previous plan can be the worst start there is, while an earlier one
went almost where the new plan goes. The library keeps the last :data:`LIBRARY_SIZE` verified optima
with their boundary conditions (:func:`boundary_key`) and the back-off factors they were solved
under, and :meth:`WarmLibrary.nearer` offers the nearest one when it is nearer the new conditions
than the kept point (:data:`LIBRARY_GAIN`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.problem.layout import CircleObstacle

#: Optima kept (the oldest goes first).
LIBRARY_SIZE = 16
#: An earlier optimum replaces the kept point as the warm start when its distance from the new
#: boundary conditions is below this share of the kept point's (1: whichever is nearer).
LIBRARY_GAIN = 1.0
#: ``until_s`` [s] of a circle that never stops, in the key (a later stop hardly changes a plan).
_NEVER_S = 10.0


def boundary_key(problem, slots: int) -> np.ndarray:
    """The boundary conditions of a re-plan as one vector: the start's and the goal's pose and world
    velocity, each waypoint's position and heading, and for each of the ``slots`` obstacle places its
    circle's centre, velocity, acceleration, radius and stop time (``nan`` for an empty place, a free
    heading or a free waypoint heading).

    Parameters
    ----------
    problem : Problem
        The re-plan's problem (start, goal, field layout now).
    slots : int
        The re-planner's obstacle places (``max_obstacles``).

    Returns
    -------
    ndarray, shape (12 + 3 W + 8 slots,)
        [m, rad, m/s, rad/s, m/s^2, s] (see :func:`key_distance` for how they weigh).
    """
    s, g = problem.start, problem.goal
    parts = [s.pose, s.velocity, g.pose, g.velocity]
    for w in problem.field_layout.waypoints:
        parts.append((w.x_m, w.y_m, math.nan if w.phi_rad is None else w.phi_rad))
    circles = [o for o in problem.field_layout.obstacles if isinstance(o, CircleObstacle)]   # as they fill the places
    for k in range(slots):
        if k < len(circles):
            c = circles[k]
            parts.append((*c.center, *c.velocity_m_s, *c.acceleration_m_s2, c.radius_m,
                          _NEVER_S if c.until_s is None else min(c.until_s, _NEVER_S)))
        else:
            parts.append((math.nan,) * 8)
    return np.concatenate([np.asarray(p, float) for p in parts])


def key_distance(a: np.ndarray, b: np.ndarray) -> float:
    """The L1 distance of two :func:`boundary_key` s (metres, radians, m/s weighed by 1 s, rad/s by
    1 s, m/s^2 by 1 s^2, seconds as they are); ``inf`` when they differ in which entries are ``nan``
    (an empty place against a circle, a free heading against a fixed one) or in length."""
    if a.shape != b.shape:
        return math.inf
    na, nb = np.isnan(a), np.isnan(b)
    if (na != nb).any():
        return math.inf
    return float(np.abs(a[~na] - b[~na]).sum())


@dataclasses.dataclass(frozen=True, kw_only=True)
class WarmEntry:
    """One kept optimum.

    Attributes
    ----------
    key : ndarray
        Its boundary conditions (:func:`boundary_key`).
    point : tuple of 3 ndarray
        IPOPT's primal-dual point ``(x, lam_x, lam_g)``.
    scale : dict or None
        The back-off factors carried with it (``Boundary.interval_scale``).
    """

    key: np.ndarray
    point: tuple
    scale: dict | None = None


class WarmLibrary:
    """The last ``size`` verified optima of a re-planner (:data:`LIBRARY_SIZE`); ``size=0`` keeps none.

    Parameters
    ----------
    size : int
    gain : float
        :data:`LIBRARY_GAIN`.
    """

    def __init__(self, size: int = LIBRARY_SIZE, gain: float = LIBRARY_GAIN):
        if size < 0 or not (0.0 < gain <= 1.0):
            raise ValueError(f"WarmLibrary needs size >= 0 and 0 < gain <= 1, got {size!r}, {gain!r}")
        self.size, self.gain = int(size), float(gain)
        self.entries: list[WarmEntry] = []
        self.used = 0                    # how often nearer() offered an entry

    def add(self, entry: WarmEntry) -> None:
        """Keep ``entry`` (the oldest leaves when full)."""
        if self.size:
            self.entries = [*self.entries[-(self.size - 1):], entry] if self.size > 1 else [entry]

    def nearer(self, key: np.ndarray, kept_key: np.ndarray | None) -> WarmEntry | None:
        """The kept optimum nearest ``key`` (of equally near ones the newest) if its distance is below
        ``gain`` times that of ``kept_key`` (the warm start's own conditions; None: unknown, any entry
        is nearer), else None: the kept point wins a tie (e.g. a seeded point of the same conditions
        as an earlier optimum)."""
        if not self.entries:
            return None
        keys = np.array([e.key for e in reversed(self.entries)])            # a tie goes to the newest
        if keys.shape[1:] != key.shape:
            return None
        empty = np.isnan(keys)
        d = np.where(empty, 0.0, np.abs(keys - key)).sum(axis=1)            # key_distance, all at once
        d[(empty != np.isnan(key)).any(axis=1)] = math.inf
        j = int(np.argmin(d))
        ref = math.inf if kept_key is None else key_distance(key, kept_key)
        if not (math.isfinite(d[j]) and d[j] < self.gain * ref):       # a tie goes to the kept point
            return None
        self.used += 1
        return self.entries[-1 - j]


__all__ = ["LIBRARY_GAIN", "LIBRARY_SIZE", "WarmEntry", "WarmLibrary", "boundary_key", "key_distance"]
