"""Solving a problem: options, the pre-solve test, attempts, the strategy, the back-off, the
:class:`~planner.solve.compiled.Planner` and :func:`solve` (``from planner.solve import solve``)."""

from planner.solve.api import relaxation_lower_bound, shared_planner, solve

__all__ = ["relaxation_lower_bound", "shared_planner", "solve"]
