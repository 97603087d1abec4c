"""The data flow of a problem: file -> problem -> baseline (-> planner -> check)."""

from __future__ import annotations

import functools

import numpy as np

from planner.errors import InfeasibleProblem
from planner.motion.baselines import CubicTrajectory, Limits, TrapezoidTrajectory, minimum_time_cubic
from planner.problem.frozen import Problem, goal_pose_array, require_boundaries


def _ends(problem: Problem):
    require_boundaries(problem, "draw a baseline between")
    return (np.array(problem.start.pose), np.array(problem.start.velocity),
            goal_pose_array(problem), np.array(problem.goal.velocity))


def cubic_at_limits(problem: Problem, v_max_m_s=None, a_max_m_s2=None) -> CubicTrajectory:
    """Minimum-time cubic (eq. 33) of a problem at the given limits (``None``: the cones' own).

    With waypoints: one cubic per segment, at rest at every waypoint
    (:class:`~planner.field.baseline.SegmentedMotion`; obstacles ignored, as in the paper).

    Raises
    ------
    InfeasibleProblem
        When no cubic satisfies the limits (a boundary velocity outside them).
    """
    p0, v0, p1, v1 = _ends(problem)
    try:
        if problem.field_layout.waypoints:   # one cubic per segment, at rest at every waypoint
            from planner.field.baseline import field_poses, waypoint_cubics

            limits = Limits.for_robot(problem.robot, v_max_m_s, a_max_m_s2)
            return waypoint_cubics(field_poses(problem), v0, v1, limits)
        return _cubic(problem.robot, v_max_m_s, a_max_m_s2, *(tuple(map(float, a)) for a in (p0, v0, p1, v1)))
    except ValueError as exc:
        raise InfeasibleProblem(f"{problem.name}: {exc}") from None


@functools.lru_cache(maxsize=64)
def _cubic(robot, v_max_m_s, a_max_m_s2, p0: tuple, v0: tuple, p1: tuple, v1: tuple) -> CubicTrajectory:
    """:func:`minimum_time_cubic` at ``robot``'s limits, kept per value: a benchmark row needs the
    same cubic four times (its baseline, its speedup's reference and each set's first guess);
    0.017 s each on the paper's robot. The cubic's arrays are read-only."""
    limits = Limits.for_robot(robot, v_max_m_s, a_max_m_s2)
    cubic = minimum_time_cubic(np.array(p0), np.array(v0), np.array(p1), np.array(v1), limits)
    cubic.coefficients.setflags(write=False)   # shared by every caller
    return cubic


def baseline_motion(problem: Problem):
    """The problem's own baseline: the cubic at its limits, or the Section 6.2 trapezoid.

    Returns
    -------
    CubicTrajectory or TrapezoidTrajectory
    """
    b = problem.baseline
    if b.kind == "trapezoid":
        p0, _, p1, _ = _ends(problem)
        limits = Limits.for_robot(problem.robot)
        v = b.v_max_m_s if b.v_max_m_s is not None else limits.velocity.radius
        a = b.a_max_m_s2 if b.a_max_m_s2 is not None else limits.acceleration.radius
        return TrapezoidTrajectory(p0, p1, float(v), float(a))
    return cubic_at_limits(problem, b.v_max_m_s, b.a_max_m_s2)


def baseline_summary(motion) -> dict:
    """JSON-ready summary of a baseline motion."""
    return {"kind": motion.kind, "duration_s": float(motion.duration_s),
            "peak_speed_m_s": float(motion.peak_speed_m_s),
            "peak_accel_m_s2": float(motion.peak_accel_m_s2)}
