"""The paper's cubic baseline on a field: one eq. (33) cubic per segment, stopping at every waypoint.

The cubic ignores obstacles and the keep-in region (the paper's baseline knows no field); it is
what the planner's duration is compared with in the benchmark.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.motion.baselines import Limits, PeakMixin, Samples, minimum_time_cubic

__all__ = ["SegmentedMotion", "waypoint_cubics"]


@dataclasses.dataclass(frozen=True)
class SegmentedMotion(PeakMixin):
    """Motions played one after the other (each starting where the previous one ends).

    Attributes
    ----------
    parts : tuple of CubicTrajectory
    kind : str
    """

    parts: tuple
    kind: str = "cubic (stop at each waypoint)"

    @property
    def phase_durations_s(self) -> tuple:
        """Each part's duration [s]."""
        return tuple(float(p.duration_s) for p in self.parts)

    @property
    def duration_s(self) -> float:
        """Total duration [s]."""
        return float(sum(self.phase_durations_s))

    @property
    def phase_times_s(self) -> np.ndarray:
        """Start of each part and the end [s], shape (K+1,)."""
        return np.concatenate([[0.0], np.cumsum(self.phase_durations_s)])

    def sample(self, t) -> Samples:
        """World samples at times ``t`` [s] (clipped to ``[0, duration_s]``)."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        starts = self.phase_times_s
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.parts) - 1)
        pose, vel, acc = np.zeros((len(t), 3)), np.zeros((len(t), 3)), np.zeros((len(t), 3))
        for i, part in enumerate(self.parts):
            m = k == i
            if m.any():
                s = part.sample(t[m] - starts[i])
                pose[m], vel[m], acc[m] = s.pose, s.velocity, s.acceleration
        return Samples(t, pose, vel, acc)

    def samples(self, n: int = 2001) -> Samples:
        """``n`` evenly spaced samples over the whole motion."""
        return self.sample(np.linspace(0.0, self.duration_s, n))


def waypoint_cubics(poses, v_start, v_goal, limits: Limits) -> SegmentedMotion:
    """Minimum-time cubics (eq. 33) through ``poses``, at rest at every intermediate pose.

    Parameters
    ----------
    poses : array_like, shape (K+1, 3)
        Start, waypoints and goal ``(x, y, phi)`` [m, m, rad].
    v_start, v_goal : array_like, shape (3,)
        World velocities at the start and the goal.
    limits : Limits

    Raises
    ------
    ValueError
        When a segment has no feasible cubic (see :func:`~planner.motion.baselines.minimum_time_cubic`).
    """
    poses = np.asarray(poses, float)
    K = len(poses) - 1
    parts = []
    for k in range(K):
        v0 = np.asarray(v_start, float) if k == 0 else np.zeros(3)
        v1 = np.asarray(v_goal, float) if k == K - 1 else np.zeros(3)
        parts.append(minimum_time_cubic(poses[k], v0, poses[k + 1], v1, limits))
    return SegmentedMotion(tuple(parts))


def field_poses(problem) -> np.ndarray:
    """``(x, y, phi)`` of the start, the waypoints and the goal, shape (K+1, 3); a free heading
    is the previous point's."""
    from planner.problem.frozen import goal_pose_array

    out = [np.array(problem.start.pose, float)]
    for w in problem.field_layout.waypoints:
        out.append(np.array([w.x_m, w.y_m, out[-1][2] if w.phi_rad is None else w.phi_rad]))
    g = goal_pose_array(problem)
    if problem.goal.phi_free:
        g[2] = out[-1][2]
    return np.vstack(out + [g])


__all__ += ["field_poses"]
