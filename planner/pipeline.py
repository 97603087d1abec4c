"""The data flow of a problem: file -> problem -> baseline (-> planner -> check)."""

from __future__ import annotations

import numpy as np

from .baselines import CubicTrajectory, Limits, TrapezoidTrajectory, minimum_time_cubic
from .errors import InfeasibleProblem
from .problem import Problem, goal_pose_array


def _ends(problem: Problem):
    if problem.start is None or problem.goal is None:
        raise InfeasibleProblem(f"problem {problem.name!r} has no start and goal (a tracking problem)")
    return (np.array(problem.start.pose), np.array(problem.start.velocity),
            goal_pose_array(problem), np.array(problem.goal.velocity))


def cubic_at_limits(problem: Problem, v_max_m_s=None, a_max_m_s2=None) -> CubicTrajectory:
    """Minimum-time cubic (eq. 33) of a problem at the given limits (``None``: the cones' own).

    With waypoints: one cubic per segment, at rest at every waypoint
    (:class:`~planner.field_baseline.SegmentedMotion`; obstacles ignored, as in the paper).

    Raises
    ------
    InfeasibleProblem
        When no cubic satisfies the limits (a boundary velocity outside them).
    """
    p0, v0, p1, v1 = _ends(problem)
    limits = Limits.for_robot(problem.robot, v_max_m_s, a_max_m_s2)
    try:
        if problem.field_layout.waypoints:   # one cubic per segment, at rest at every waypoint
            from .field_baseline import field_poses, waypoint_cubics

            return waypoint_cubics(field_poses(problem), v0, v1, limits)
        return minimum_time_cubic(p0, v0, p1, v1, limits)
    except ValueError as exc:
        raise InfeasibleProblem(f"{problem.name}: {exc}") from None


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
