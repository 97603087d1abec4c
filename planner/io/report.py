"""The report of ``omniplan solve``: the JSON object of ``--json`` and its text lines, made once for the
command line and for the web application (``POST /api/plan``), so that both give the same object."""

from __future__ import annotations

import dataclasses

from planner.problem.frozen import Problem, require_boundaries

__all__ = ["METHODS", "SolveReport", "solve_report"]

#: ``omniplan solve --method``: the cubic baseline, the optimal plan, or both.
METHODS = ("cubic", "optimal", "both")


@dataclasses.dataclass(frozen=True)
class SolveReport:
    """What ``omniplan solve`` found.

    Attributes
    ----------
    summary : dict
        The JSON object of ``omniplan solve --json``: ``problem``; ``baseline`` (with the cubic);
        ``optimal`` (:meth:`PlanResult.summary <planner.result.PlanResult.summary>`); ``speedup``
        (the baseline's duration over the plan's, when verified).
    lines : tuple of str
        The command's text output, line by line.
    result : PlanResult or None
        The optimal plan (``None`` for ``method="cubic"``).
    baseline : Samples or None
        The baseline motion (``None`` for ``method="optimal"``).
    exit_code : int
        0, or 3 when no verified plan was found.
    """

    summary: dict
    lines: tuple
    result: object = None
    baseline: object = None
    exit_code: int = 0


def solve_report(problem: Problem, method: str = "both") -> SolveReport:
    """Solve ``problem`` as ``omniplan solve --method METHOD`` does and report it.

    Raises
    ------
    InfeasibleProblem
        The boundary conditions fail the preflight (before any solve), or a tracking problem.
    ValueError
        An unknown ``method``.
    """
    from planner.field.problem_baseline import baseline_motion, baseline_summary

    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    require_boundaries(problem)  # a tracking problem: before the cubic's or the preflight's vaguer error
    if method in ("optimal", "both"):
        from planner.ocp.models import constraint_set
        from planner.solve.api import check_boundaries

        check_boundaries(problem, constraint_set(problem.settings.constraints))  # before the cubic's vaguer error
    summary: dict = {"problem": problem.name}
    lines = []
    base = result = None
    if method in ("cubic", "both"):
        base = baseline_motion(problem)
        summary["baseline"] = baseline_summary(base)
        lines.append(f"{problem.name}: baseline {base.kind}: duration {base.duration_s:.3f} s, "
                     f"peak speed {base.peak_speed_m_s:.3f} m/s, peak acceleration {base.peak_accel_m_s2:.3f} m/s^2")
    code = 0
    if method in ("optimal", "both"):
        from planner.solve.api import solve

        result = solve(problem)
        summary["optimal"] = result.summary()
        lines.append(result.describe())
        if base is not None and result.verified and result.duration_s > 0:
            summary["speedup"] = base.duration_s / result.duration_s
            lines.append(f"speedup over the baseline: {summary['speedup']:.3f}x")
        if not result.verified:
            code = 3
    return SolveReport(summary=summary, lines=tuple(lines), result=result, baseline=base, exit_code=code)
