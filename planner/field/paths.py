"""First guesses of a field problem: each distinct collision-free way through the waypoints,
as a smooth kinematic motion (:class:`~planner.field.guess.PathMotion`)."""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.field.guess import PathMotion
from planner.field.visibility import candidate_paths
from planner.motion.baselines import Limits, Samples

__all__ = ["path_motions"]

#: fraction of the cones' speed and acceleration (D') the guess moves at
GUESS_FRACTION = 0.6


def path_motions(problem, max_paths: int = 3) -> list:
    """Guess motions of ``problem``, shortest way first.

    The ways are the visibility-graph paths of :func:`~planner.field.visibility.candidate_paths`
    through the start, the waypoints and the goal; each is timed at ``GUESS_FRACTION`` of the
    Velocity and No-Slip Cones' ``D'`` (the cubic baseline's own limits).

    Parameters
    ----------
    problem : Problem
    max_paths : int
        At most this many distinct ways around.

    Returns
    -------
    list of PathMotion
    """
    layout, robot = problem.field_layout, problem.robot
    s, g = problem.start, problem.goal
    points = [s.pose[:2]] + [w.position for w in layout.waypoints] + [g.pose[:2]]
    lim = Limits.for_robot(robot)
    # the ways around the static obstacles: where the moving ones will be depends on the timing
    # (the solver's first guesses among them are plans, :mod:`planner.solve.moving`)
    paths = candidate_paths(np.asarray(points, float), layout.without_moving(), robot.footprint_radius_m,
                            max_paths=max_paths)
    motions = [PathMotion.build(p, v_start=np.asarray(s.velocity[:2], float), v_goal=np.asarray(g.velocity[:2], float),
                             phi_start=float(s.pose[2]), phi_goal=None if g.phi_free else float(g.pose[2]),
                             waypoints=tuple(layout.waypoints), cruise_speed_m_s=GUESS_FRACTION * lim.velocity.radius,
                             accel_m_s2=GUESS_FRACTION * lim.acceleration.radius)
            for p in paths]
    aims = tuple((seg.index, seg.point_at) for seg in layout.segments if seg.point_at is not None)
    motions = [PointingMotion(base=m, aims=aims) if aims else m for m in motions]
    return [at_limits(m, lim) for m in motions]


def at_limits(motion, limits: Limits, grid_points: int = 2001):
    """``motion`` slowed down or sped up uniformly in time until it just fits ``limits`` (the
    rotation-invariant cones, curvature included), like the cubic baseline at its limits."""
    s = motion.sample(np.linspace(0.0, motion.duration_s, grid_points))
    vlim = limits.velocity.limit(s.velocity[:, 2])
    alim = limits.acceleration.limit(s.acceleration[:, 2])
    with np.errstate(divide="ignore", invalid="ignore"):
        rv = np.nanmax(np.where(vlim > 0, s.speed_m_s / vlim, 0.0))
        ra = np.nanmax(np.where(alim > 0, s.accel_m_s2 / alim, 0.0))
    factor = float(max(rv, np.sqrt(ra), 1e-3))
    return TimeScaled(base=motion, factor=factor) if np.isfinite(factor) else motion


@dataclasses.dataclass(frozen=True, kw_only=True)
class TimeScaled:
    """``base`` played ``factor`` times slower (same path): ``t -> base(t / factor)``.

    Attributes
    ----------
    base : object
        A motion with ``duration_s``, ``phase_durations_s`` and ``sample``.
    factor : float
        > 1 slows down.
    """

    base: object
    factor: float

    @property
    def duration_s(self) -> float:
        return self.base.duration_s * self.factor

    @property
    def phase_durations_s(self) -> tuple:
        return tuple(d * self.factor for d in self.base.phase_durations_s)

    @property
    def phase_times_s(self) -> tuple:
        return tuple(t * self.factor for t in self.base.phase_times_s)

    def sample(self, t) -> Samples:
        """World samples at ``t`` [s]."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        s = self.base.sample(t / self.factor)
        return Samples(t, s.pose, s.velocity / self.factor, s.acceleration / self.factor**2)


@dataclasses.dataclass(frozen=True, kw_only=True)
class PointingMotion:
    """A guess motion whose heading faces each ``point_at`` target during its segment.

    Attributes
    ----------
    base : PathMotion
        The motion whose path and timing are kept.
    aims : tuple of (int, PointAt)
        The segments with a point-at target.
    """

    base: object
    aims: tuple

    @property
    def duration_s(self) -> float:
        return self.base.duration_s

    @property
    def phase_durations_s(self) -> tuple:
        return self.base.phase_durations_s

    @property
    def phase_times_s(self) -> tuple:
        return self.base.phase_times_s

    def _heading(self, t: np.ndarray) -> np.ndarray:
        s = self.base.sample(t)
        phi = s.pose[:, 2].copy()
        times = np.asarray(self.phase_times_s)
        for k, aim in self.aims:
            m = (t >= times[k]) & (t <= times[k + 1])
            phi[m] = np.arctan2(aim.y_m - s.pose[m, 1], aim.x_m - s.pose[m, 0])
        return np.unwrap(phi)

    def sample(self, t) -> Samples:
        """World samples at ``t`` [s]; the heading's derivatives by central differences (a guess)."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        s = self.base.sample(t)
        h = 1e-4
        p0, pm, pp = self._heading(t), self._heading(np.maximum(t - h, 0)), self._heading(t + h)
        pose, vel, acc = s.pose.copy(), s.velocity.copy(), s.acceleration.copy()
        pose[:, 2] = p0
        vel[:, 2] = (pp - pm) / (2 * h)
        acc[:, 2] = (pp - 2 * p0 + pm) / h**2
        return Samples(t, pose, vel, acc)
