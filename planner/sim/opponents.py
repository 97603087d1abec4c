"""Moving obstacles in a closed-loop run: how they really move, and what the robot's footprint met.

A *truth* is anything with ``at(t_s) -> tuple of CircleObstacle`` (each circle as seen at ``t_s``:
its position there, its velocity, as a prediction from ``t_s`` on: what the re-planner is told)
and ``centers(t_s) -> ndarray (n, K, 2)`` (where the circles really are at the times ``t_s``):

:class:`PredictedMotion`
    The problem's own circles moving exactly as predicted (``omniplan simulate --replan-hz``).
:class:`RandomOpponents`
    Circles moving straight, bouncing off a field's edges and turning at random: a truth that a
    constant-velocity prediction does not know (``benchmarks/opponents.py``).

:func:`footprint_contact` measures a run's footprint against a truth: the smallest clearance and
the number of collisions (times a footprint starts to overlap a circle).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.problem.layout import CircleObstacle


class PredictedMotion:
    """The circles of a field moving as their own prediction says (static ones standing).

    Parameters
    ----------
    circles : iterable of CircleObstacle
    """

    def __init__(self, circles):
        self.circles = tuple(circles)

    @property
    def radii_m(self) -> np.ndarray:
        """Radii [m], shape (K,)."""
        return np.array([c.radius_m for c in self.circles], float)

    def at(self, t_s: float) -> tuple:
        """The circles as seen from ``t_s`` [s] on (:meth:`CircleObstacle.later`)."""
        return tuple(c.later(t_s) for c in self.circles)

    def centers(self, t_s) -> np.ndarray:
        """Centres [m] at the times ``t_s``, shape (n, K, 2)."""
        t = np.atleast_1d(np.asarray(t_s, float))
        if not self.circles:
            return np.zeros((len(t), 0, 2))
        return np.stack([c.center_at(t) for c in self.circles], axis=1)

    def changes_s(self, k: int) -> np.ndarray:
        """When circle ``k``'s motion departs from what was predicted at ``t = 0`` [s]: never (empty)."""
        return np.zeros(0)


@dataclasses.dataclass(frozen=True, kw_only=True)
class OpponentField:
    """Where :class:`RandomOpponents` move and how (built by keyword).

    Attributes
    ----------
    half_size_m : tuple of 2 float
        The field is ``[-hx, hx] x [-hy, hy]`` [m] (an SSL division B field: 4.5 m x 3.0 m).
    radius_m : float
        Each circle's radius [m].
    speed_max_m_s : float
        Largest speed [m/s] (each leg's speed is uniform in ``[0.3, 1] * speed_max_m_s``).
    turn_rate_hz : float
        Mean rate [1/s] of new random headings (a Poisson process per circle).
    dt_s : float
        Time step of the precomputed motion [s].
    """

    half_size_m: tuple = (4.5, 3.0)
    radius_m: float = 0.09
    speed_max_m_s: float = 2.0
    turn_rate_hz: float = 1.0
    dt_s: float = 0.005


class RandomOpponents:
    """``count`` circles moving straight at constant speed, bouncing off the field's edges and
    turning at random times, precomputed over ``duration_s`` (standing still after it).

    Parameters
    ----------
    count : int
    seed : int
    duration_s : float
        How long they move [s].
    field : OpponentField, optional
    keep_clear : list of (x, y), optional
        Points no circle starts within 0.6 m of (the robot's start and goal) [m].
    aim : list of ((x, y), t_s), optional
        Per circle, a point [m] it heads for at the start, to be there at ``t_s`` [s] if it went
        straight (its start position is that point less its velocity times ``t_s``, moved into the
        field); then it turns at random like the others.
    """

    def __init__(self, count: int, seed: int, duration_s: float, field: OpponentField | None = None,
                 keep_clear=(), aim=None):
        self.field = OpponentField() if field is None else field
        f = self.field
        rng = np.random.default_rng(seed)
        half = np.array(f.half_size_m, float) - f.radius_m
        xy = np.zeros((count, 2))
        v = np.array([self._velocity(rng) for _ in range(count)])
        for k in range(count):
            for _ in range(1000):
                if aim is None:
                    p = rng.uniform(-1.0, 1.0, 2) * half
                else:
                    point, t_meet = aim[k]
                    p = np.clip(np.asarray(point, float) - v[k] * float(t_meet), -half, half)
                if all(np.hypot(*(p - np.asarray(q, float))) > 0.6 for q in keep_clear):
                    break
                v[k] = self._velocity(rng)
            xy[k] = p
        steps = int(np.ceil(duration_s / f.dt_s)) + 1
        self.t_s = np.arange(steps) * f.dt_s
        self.xy = np.zeros((steps, count, 2))
        self.v = np.zeros((steps, count, 2))
        for i in range(steps):
            self.xy[i], self.v[i] = xy, v
            xy = xy + v * f.dt_s
            out = np.abs(xy) > half
            v = np.where(out, -v, v)
            xy = np.clip(xy, -half, half)
            for k in np.flatnonzero(rng.random(count) < f.turn_rate_hz * f.dt_s):
                v[k] = self._velocity(rng)
        self.v[-1] = 0.0

    def _velocity(self, rng) -> np.ndarray:
        a = rng.uniform(-np.pi, np.pi)
        speed = rng.uniform(0.3, 1.0) * self.field.speed_max_m_s
        return speed * np.array([np.cos(a), np.sin(a)])

    @property
    def radii_m(self) -> np.ndarray:
        """Radii [m], shape (K,)."""
        return np.full(self.xy.shape[1], self.field.radius_m)

    def _index(self, t_s) -> np.ndarray:
        return np.clip(np.floor(np.asarray(t_s, float) / self.field.dt_s + 1e-9).astype(int), 0, len(self.t_s) - 1)

    def at(self, t_s: float) -> tuple:
        """The circles at ``t_s`` [s] with their velocity then (a constant-velocity prediction)."""
        i = int(self._index(t_s))
        return tuple(CircleObstacle(center=tuple(p), radius_m=self.field.radius_m, velocity_m_s=tuple(v))
                     for p, v in zip(self.xy[i], self.v[i], strict=True))

    def changes_s(self, k: int) -> np.ndarray:
        """When circle ``k`` turned, bounced or stopped [s] (the steps whose velocity differs from the
        step before), sorted."""
        moved = np.any(self.v[1:, k] != self.v[:-1, k], axis=1)
        return self.t_s[1:][moved]

    def centers(self, t_s) -> np.ndarray:
        """Centres [m] at the times ``t_s`` (linear between steps), shape (n, K, 2)."""
        t = np.atleast_1d(np.asarray(t_s, float))
        i = self._index(t)
        frac = np.clip(t - self.t_s[i], 0.0, self.field.dt_s)[:, None, None]
        return self.xy[i] + self.v[i] * frac


def footprint_contact(t_s, xy_m, truth, footprint_radius_m: float, arrival_s: float = float("inf"),
                      accel_max_m_s2: float | None = None) -> dict:
    """The footprint's clearance from the truth's circles along a run.

    Parameters
    ----------
    t_s : array_like, shape (n,)
    xy_m : array_like, shape (n, 2)
        The robot's positions [m].
    truth : PredictedMotion or RandomOpponents
    footprint_radius_m : float
    arrival_s : float
        When the robot reached its goal [s]: the collisions that begin later are also counted apart.
    accel_max_m_s2 : float, optional
        A bound on the robot's world acceleration in any direction [m/s^2]
        (:func:`acceleration_bound_m_s2`). With it, the collisions that no motion could have avoided
        are counted apart (:func:`unavoidable_collision`).

    Returns
    -------
    dict
        ``min_clearance_m`` (``inf`` without circles; negative: overlap), ``collisions`` (the
        times, over all circles, that the footprint starts to overlap one, an overlap at ``t = 0``
        counted), ``collisions_after_arrival`` (those of them that begin after ``arrival_s``),
        ``overlap_s`` (time spent overlapping any circle) [s]; with ``accel_max_m_s2``,
        ``unavoidable_collisions`` (those of them that no motion could have avoided).
    """
    t = np.asarray(t_s, float)
    xy = np.asarray(xy_m, float)
    c = truth.centers(t)
    if c.shape[1] == 0:
        out = {"min_clearance_m": float("inf"), "collisions": 0, "collisions_after_arrival": 0, "overlap_s": 0.0}
        return out if accel_max_m_s2 is None else {**out, "unavoidable_collisions": 0}
    gap = np.hypot(*(xy[:, None, :] - c).transpose(2, 0, 1)) - truth.radii_m[None] - float(footprint_radius_m)
    inside = gap < 0.0
    began = np.vstack([inside[:1], inside[1:] & ~inside[:-1]])     # (n, K): an overlap begins at t[i]
    dt = np.diff(t, append=t[-1])
    out = {"min_clearance_m": float(gap.min()), "collisions": int(began.sum()),
           "collisions_after_arrival": int(began[t > float(arrival_s)].sum()),
           "overlap_s": float(np.sum(dt * inside.any(axis=1)))}
    if accel_max_m_s2 is not None:
        v = np.gradient(xy, t, axis=0) if len(t) > 1 else np.zeros_like(xy)
        out["unavoidable_collisions"] = sum(
            unavoidable_collision(t, xy, v, truth, k, float(t[i]), float(footprint_radius_m), float(accel_max_m_s2))
            for i, k in zip(*np.nonzero(began), strict=True))
    return out


def acceleration_bound_m_s2(robot) -> float:
    """A bound on the robot's world acceleration in any direction [m/s^2], whatever its motors:
    the largest ``|(a_x, a_y)|`` over the No-Slip Acceleration Cone's vertices (each wheel's
    ground force at most ``mu N_i`` along its roller axis, any rotation; the cone's projection onto
    the translations), with a load transfer ``mu g`` (the ground's forces sum to at most ``mu``
    times the weight)."""
    if robot.has_load_transfer:
        return float(robot.friction * robot.gravity_m_s2)
    from planner.cones.cones import no_slip_cone

    return float(np.hypot(*no_slip_cone(robot).vertices[:, :2].T).max())


def unavoidable_collision(t_s, xy_m, v_m_s, truth, k: int, onset_s: float, footprint_radius_m: float,
                          accel_max_m_s2: float) -> bool:
    """Whether no motion could have avoided circle ``k``'s collision that begins at ``onset_s`` [s].

    From the robot's position ``p0`` and velocity ``v0`` when the circle's motion last changed before
    the onset (``t0``, :meth:`RandomOpponents.changes_s`; 0 if never: a motion known from the start),
    every motion with ``|a| <= accel_max_m_s2`` is at ``t0 + tau`` within ``a tau^2 / 2`` of
    ``p0 + v0 tau``. If at some time before the circle's next change (or the run's end) that whole
    disc is inside the circle inflated by the footprint, ``|c - p0 - v0 tau| + a tau^2 / 2 <= r + R``,
    every motion meets the circle then: the collision was unavoidable. A sufficient condition (the
    disc over-states what the robot can reach), so what it flags surely was.

    Parameters
    ----------
    t_s : ndarray, shape (n,)
    xy_m, v_m_s : ndarray, shape (n, 2)
        The robot's positions [m] and world velocities [m/s] at ``t_s``.
    truth : PredictedMotion or RandomOpponents
    k : int
    onset_s, footprint_radius_m, accel_max_m_s2 : float
        [s], [m], [m/s^2].
    """
    changes = np.asarray(truth.changes_s(k), float)
    before, after = changes[changes <= onset_s], changes[changes > onset_s]
    t0 = float(before[-1]) if len(before) else 0.0
    t1 = float(after[0]) if len(after) else float(t_s[-1])
    tau = t_s[(t_s > t0) & (t_s <= t1)] - t0
    if not len(tau):
        return False
    p0 = np.array([np.interp(t0, t_s, xy_m[:, j]) for j in range(2)])
    v0 = np.array([np.interp(t0, t_s, v_m_s[:, j]) for j in range(2)])
    centre = truth.centers(t0 + tau)[:, k]
    reach = np.hypot(*(centre - p0 - v0 * tau[:, None]).T) + 0.5 * accel_max_m_s2 * tau * tau
    return bool(np.any(reach <= truth.radii_m[k] + footprint_radius_m))


__all__ = ["OpponentField", "PredictedMotion", "RandomOpponents", "acceleration_bound_m_s2", "footprint_contact",
           "unavoidable_collision"]
