"""First guesses among moving obstacles: plans among the same obstacles frozen where they meet.

A guess motion is a path timed at the cones' limits; where a moving obstacle will be depends on that
timing, which the optimum changes. Started from such a guess, IPOPT can spend a thousand iterations
trading the duration against where the obstacles then stand. Here the guesses are plans instead:
the problem is solved among its static obstacles only (one start, no refinement: a fraction of a
second), each moving obstacle that plan runs into is frozen as a static disc where it stands at the
closest approach (grown by its travel in a slack time either side, :data:`MEETING_SLACK_S`), and
the problem is solved again with them, up to :data:`FREEZE_ROUNDS` times. The last such plan is
dynamically feasible, nearly as fast as the optimum and passes the obstacles at about the right
time: the moving-obstacle NLP starts from it (a homotopy from frozen to moving obstacles), one
start per slack time.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.errors import InfeasibleProblem
from planner.problem.layout import CircleObstacle
from planner.result import Status

__all__ = ["FREEZE_ROUNDS", "MEETING_SLACK_S", "frozen_plans", "meetings", "plan_alpha"]

#: At most this many re-plans with more obstacles frozen.
FREEZE_ROUNDS = 3

#: How long [s] either side of the meeting a moving obstacle is taken to stay where it is frozen
#: (the optimum's timing differs from the frozen plan's): its frozen disc grows by its travel then.
#: One chain of frozen plans per value: they pass the circles differently (a wider berth, the other
#: side), and the moving-obstacle NLP starts from each (the non-convex problem's local optima differ
#: by a few per cent).
MEETING_SLACK_S = (0.0, 0.2, 0.5)


def meetings(t_s, xy, layout, footprint_radius_m: float, margin_m: float = 0.0, slack_s: float = 0.2) -> tuple:
    """The moving obstacles a motion runs into, frozen where they stand at its closest approach.

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        The motion's times [s].
    xy : ndarray, shape (n, 2)
        Its positions [m].
    layout : FieldLayout
    footprint_radius_m : float
    margin_m : float
        A pass closer than this [m] counts as meeting.
    slack_s : float
        The frozen disc's radius grows by the obstacle's travel in this time [s].

    Returns
    -------
    tuple of CircleObstacle
        Static discs.
    """
    out = []
    for ob in layout.moving_obstacles:
        c = ob.center_at(t_s)
        gap = np.hypot(*(xy - c).T) - ob.radius_m - footprint_radius_m
        i = int(np.argmin(gap))
        if gap[i] < margin_m:
            speed = float(np.hypot(*(ob.center_at(t_s[i] + 1e-3) - c[i]))) / 1e-3
            out.append(CircleObstacle(center=tuple(float(v) for v in c[i]),
                                      radius_m=ob.radius_m + speed * slack_s))
    return tuple(out)


def frozen_plans(job, method, count: int) -> list:
    """Up to ``count`` plans of ``job``'s problem among its static obstacles and its moving ones
    frozen where the previous plan met them: for each of :data:`MEETING_SLACK_S`, the last of its
    chain (distinct durations only); ``[]`` without moving obstacles or when no such plan converges."""
    if not job.layout.moving_obstacles:
        return []
    out = []
    for slack in MEETING_SLACK_S[:max(count, 1)]:
        plan = _chain(job, method, slack)
        if plan is not None and all(abs(plan.duration_s - p.duration_s) > 1e-6 for p in out):
            out.append(plan)
    return out


def _chain(job, method, slack_s: float):
    """The last plan of one chain of frozen plans (``None`` when none converges)."""
    layout, problem = job.layout, job.problem
    static = layout.without_moving()
    R = problem.robot.footprint_radius_m
    frozen, last = (), None
    for _ in range(FREEZE_ROUNDS + 1):
        sub = problem.replace(field_layout=dataclasses.replace(static, obstacles=static.obstacles + frozen))
        try:
            plan = job.planner.solve(sub, method=method, starts=1, refine=False)
        except InfeasibleProblem:   # a frozen disc covers the start or the goal, or walls the way off
            break
        if plan.status not in (Status.VERIFIED, Status.UNVERIFIED):
            break
        last = plan
        met = meetings(plan.t_s, plan.states[:, :2], layout, R, job.options.obstacle_margin_m, slack_s)
        if not met:
            break
        frozen += met
    return last


def plan_alpha(method, plan) -> np.ndarray | None:
    """Mesh fractions on ``method``'s phases matching ``plan``'s segment durations (``None``: one phase)."""
    if len(method.phase_counts) == 1:
        return None
    times = [0.0, *plan.waypoint_times_s, plan.duration_s]
    durations = np.maximum(np.diff(np.asarray(times, float)), 1e-9)
    counts = np.asarray(method.phase_counts)
    return np.repeat(durations / counts, counts) / durations.sum()
