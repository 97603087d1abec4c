"""The planner's entry point for scripts: :func:`solve`, a thin wrapper around :class:`~planner.solve.compiled.Planner`.

``solve(problem)`` builds a :class:`~planner.solve.compiled.Planner` for the problem's robot and
constraint set and runs it (multi-start, back-off, mesh refinement, independent check; see
:mod:`planner.solve.strategy`). To solve many problems with the same robot, or to re-plan, keep a
``Planner`` (it owns the compiled NLPs); ``solve(problem, warm_start=result)`` reuses the planner
of ``result`` when it accepts the problem.
"""

from __future__ import annotations

import functools

import numpy as np

from planner.cones.cones import no_slip_cone, velocity_cone
from planner.ocp.transcription import Collocation
from planner.problem.frozen import Problem
from planner.result import PlanResult
from planner.solve.compiled import Planner
from planner.solve.options import SolverOptions
from planner.solve.preflight import check_boundaries
from planner.solve.strategy import orientation_offsets, refine_mesh

__all__ = ["SolverOptions", "check_boundaries", "orientation_offsets", "refine_mesh", "relaxation_lower_bound",
           "shared_planner", "solve"]


def solve(problem: Problem, options: SolverOptions | None = None, method: Collocation | None = None,
          starts: int | None = None, refine: bool | None = None,
          warm_start: PlanResult | None = None, extra_limits: tuple = ()) -> PlanResult:
    """Plan the fastest motion of ``problem`` and verify it independently (see :meth:`Planner.solve`).

    ``extra_limits``: limits of your own (:class:`~planner.ocp.limits.Constraint` objects), planned,
    checked and backed off like the robot's (:class:`~planner.solve.compiled.Planner`). With
    ``warm_start`` from a planner that accepts ``problem`` and has the same options and limits,
    that planner (and its compiled NLPs) is reused.
    """
    options = SolverOptions() if options is None else options
    extra_limits = tuple(extra_limits)
    state = None if warm_start is None else warm_start.solver_state
    planner = getattr(state, "planner", None)
    if (planner is None or not planner.accepts(problem) or planner.options != options
            or getattr(planner, "extra_limits", ()) != extra_limits):
        planner = Planner.for_problem(problem, options, extra_limits)
    return planner.solve(problem, method=method, starts=starts, refine=refine, warm_start=warm_start)


@functools.lru_cache(maxsize=16)
def _planner(robot, constraints: str, facets: int, control: str, smooth_V_s) -> Planner:
    return Planner(robot, constraints, facets=facets, control=control, slew_V_s=smooth_V_s)


def shared_planner(problem: Problem) -> Planner:
    """This process's planner (default options) of ``problem``'s robot, constraint set, facets and
    voltage control, built once per process and kept (at most 16: least recently used first out).

    For the batch tasks (the benchmark, the robustness report, sweeps): problems of one robot share
    its compiled NLPs, their derivatives and IPOPT's solvers instead of building them per problem.
    A planner's plan of a problem does not depend on what it solved before (tested: bit-identical
    rows).
    """
    ps = problem.settings
    return _planner(problem.robot, ps.constraints, ps.facets, ps.control, ps.smooth_V_s)


def relaxation_lower_bound(problem: Problem) -> float:
    """Lower bound [s] for ``full``: a point mass with the largest translational speed
    (``4 r u / 3``) and acceleration (``2 mu g / 3``) of the whole Velocity and No-Slip polytopes
    (see :func:`planner.cones.bounds.point_mass_lower_bound`).
    """
    from planner.cones.bounds import point_mass_lower_bound

    robot = problem.robot
    vmax = float(np.hypot(*velocity_cone(robot).vertices[:, :2].T).max())
    amax = float(np.hypot(*no_slip_cone(robot).vertices[:, :2].T).max())
    return point_mass_lower_bound(problem.start.pose[:2], problem.start.velocity[:2],
                                  problem.goal.pose[:2], problem.goal.velocity[:2], vmax, amax)
