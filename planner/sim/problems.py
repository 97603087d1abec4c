"""A problem's motion, executed closed loop: :func:`plan_for`, :func:`simulate_problem` and ``omniplan simulate``."""

from __future__ import annotations

import math

import numpy as np

from planner.errors import InfeasibleProblem
from planner.problem.frozen import require_boundaries
from planner.sim.gains import ControllerGains
from planner.sim.loop import simulate
from planner.sim.reference import CircleReference
from planner.sim.result import SimulationResult
from planner.sim.settings import SimulationError, SimulationSettings

#: Motions :func:`plan_for` can make for a problem with a start and a goal.
PLAN_KINDS = ("optimal", "cubic", "trapezoid")


def _require_ends(problem, purpose: str) -> None:
    """:func:`~planner.solve.preflight.require_boundaries`, pointing a tracking problem at
    ``omniplan simulate FILE`` without ``--plan`` / ``--replan-hz`` (which executes its reference)."""
    require_boundaries(problem, purpose, use_note="without --plan or --replan-hz")


def _optimal(problem):
    """The planner's motion (:func:`planner.solve.api.solve`, imported only then)."""
    from planner.solve.api import solve

    result = solve(problem)
    if not (math.isfinite(result.duration_s) and len(getattr(result, "t_s", [0.0])) > 0):
        raise InfeasibleProblem(f"{problem.name}: the planner found no motion "
                                f"(status {getattr(result.status, 'value', result.status)})")
    return result


def _trapezoid(problem):
    """The Section 6.2 trapezoid between the problem's ends (rest to rest only)."""
    from planner.motion.baselines import Limits, TrapezoidTrajectory
    from planner.problem.frozen import goal_pose_array

    _require_ends(problem, "run a trapezoid between")
    if any(abs(x) > 0 for x in (*problem.start.velocity, *problem.goal.velocity)):
        raise InfeasibleProblem(f"{problem.name}: the trapezoid baseline is rest to rest, "
                                "but the start or goal velocity is not zero")
    b = problem.baseline
    limits = Limits.for_robot(problem.robot)
    v = b.v_max_m_s if b.v_max_m_s is not None else limits.velocity.radius
    a = b.a_max_m_s2 if b.a_max_m_s2 is not None else limits.acceleration.radius
    return TrapezoidTrajectory(np.array(problem.start.pose), goal_pose_array(problem), float(v), float(a))


def plan_for(problem, plan: str | None = None):
    """The motion to execute for a problem.

    Parameters
    ----------
    problem : planner.problem.Problem
    plan : {"optimal", "cubic", "trapezoid"} or None
        ``None``: the problem's tracking reference if it has one, else its baseline kind.
        ``"optimal"`` runs :func:`planner.solve.api.solve` (imported only then); the
        :class:`~planner.result.PlanResult` is the reference, its held voltages the feed-forward.

    Returns
    -------
    reference : object
        With ``duration_s`` and ``sample(t)``.
    kind : str
        ``"reference"``, ``"optimal"``, ``"cubic"`` or ``"trapezoid"``.

    Raises
    ------
    InfeasibleProblem
        A tracking problem asked for a plan between boundary states, a trapezoid asked for a
        motion that is not rest to rest, or the planner found no motion.
    SimulationError
        An unknown plan kind.
    """
    from planner.field.problem_baseline import baseline_motion, cubic_at_limits

    if plan is not None and plan not in PLAN_KINDS:
        raise SimulationError(f"unknown plan {plan!r}; expected one of {', '.join(PLAN_KINDS)}")
    if problem.reference is not None:
        if plan is None:
            return CircleReference.from_problem(problem.reference), "reference"
        _require_ends(problem, f"plan a{'n' if plan == 'optimal' else ''} {plan} motion between")
    kind = plan or problem.baseline.kind
    if kind == "optimal":
        return _optimal(problem), "optimal"
    if kind == problem.baseline.kind:
        return baseline_motion(problem), kind
    if kind == "cubic":
        b = problem.baseline
        return cubic_at_limits(problem, b.v_max_m_s, b.a_max_m_s2), "cubic"
    return _trapezoid(problem), "trapezoid"


def simulate_problem(problem, plan: str | None = None, gains: ControllerGains | None = None,
                     settings: SimulationSettings | None = None) -> SimulationResult:
    """Execute a problem's motion closed loop (:func:`plan_for`, then :func:`~planner.sim.loop.simulate`).

    The gains are the robot file's ``controller:`` section (:meth:`ControllerGains.for_problem`)
    unless given; the robot starts on the motion's initial pose and velocity. A tracking
    reference is simulated over its own duration (``settle_s = 0``) unless ``settings`` say otherwise.

    Returns
    -------
    SimulationResult
        Labelled ``"<problem>: <kind>"``.
    """
    reference, kind = plan_for(problem, plan)
    gains = ControllerGains.for_problem(problem) if gains is None else gains
    if settings is None and kind == "reference":
        settings = SimulationSettings(settle_s=0.0)  # a tracking problem is its reference's duration
    return simulate(problem.robot, reference, gains, settings, label=f"{problem.name}: {kind}")


def replanned(problem, plan, replan_hz: float, intervals: int, control: str = "hold", deadline_ms: float | None = None,
              follow_stops: bool | None = None):
    """:func:`planner.sim.replan.simulate_replanning` for the CLI (the re-planned motion is the optimal one;
    ``follow_stops`` None: its default, on among moving circles)."""
    from planner.sim.replan import simulate_replanning

    if plan not in (None, "optimal"):
        raise SimulationError(f"--replan-hz re-plans the optimal motion; --plan {plan} cannot be re-planned")
    _require_ends(problem, "re-plan between")
    try:
        return simulate_replanning(problem, replan_hz, intervals=intervals, control=control, deadline_ms=deadline_ms,
                                   follow_stops=follow_stops)
    except ValueError as exc:   # a constraint set the re-planner cannot hold (e.g. cones)
        raise SimulationError(f"{problem.name}: cannot re-plan: {exc}") from exc
