"""Each update's problem and job (:class:`JobsMixin`, a part of
:class:`~planner.replan.replanner.Replanner`): the start, goal, circles and waypoints it is told, the
boundary test, the circles its start is inside and the escape out of them
(:mod:`planner.replan.escape`), and its :class:`~planner.replan.setup.ReplanJob`."""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.errors import InfeasibleProblem
from planner.problem.frozen import Problem
from planner.replan.escape import (
    check_later_points,
    overlapped_circles,
    plan_escape,
    reference_limits,
    renamed,
    without_circles,
)
from planner.replan.obstacles import circle_obstacles
from planner.replan.result import boundary_state
from planner.replan.setup import ReplanJob
from planner.replan.starts import ESCAPE_STRETCH
from planner.replan.waypoints import replan_waypoints
from planner.solve.preflight import check_boundaries, duration_lower_bound_s, speed_bound_m_s


class JobsMixin:
    """The problem and job of each update of a :class:`~planner.replan.replanner.Replanner` (its
    ``problem``, ``planner``, ``margins``, ``options``, ``method``, the circles and waypoints now, and
    the kept ``_point``)."""

    def _told(self, start, goal, obstacles, waypoints) -> Problem | None:
        """The problem from ``start`` to ``goal`` among the circles and waypoints now, those given
        (not None) taking the place of the last; None when a start or goal value is not finite.

        Raises
        ------
        ValueError
            A bad key, obstacle or waypoint entry (see :meth:`update`).
        """
        s = boundary_state(start, self.problem.start, "start")
        g = boundary_state(goal, self.problem.goal, "goal")
        if obstacles is not None:
            self.obstacles = circle_obstacles(obstacles, self.max_obstacles)
        if waypoints is not None:
            self.waypoints = replan_waypoints(waypoints, len(self.problem.field_layout.waypoints))
        values = np.array(s.pose + s.velocity + g.velocity + (g.pose[:2] if g.phi_free else g.pose), float)
        return self._current(s, g) if np.all(np.isfinite(values)) else None

    def _current(self, start, goal) -> Problem:
        """The problem from ``start`` to ``goal`` (:class:`BoundaryState`) among the circles and waypoints now."""
        layout = dataclasses.replace(self.problem.field_layout, obstacles=self._fixed + self.obstacles,
                                     waypoints=self.waypoints)
        return self.problem.replace(start=start, goal=goal, field_layout=layout)

    def _checked_escape(self, q: Problem):
        """The boundary test of ``q`` (the circles the start is inside left out, and named as in the
        whole field) and its start's :class:`~planner.replan.escape.Escape` (None when clear).

        Raises
        ------
        InfeasibleProblem
            A bad start or goal, or no way out of the circles the start is inside.
        """
        inside = self._overlapped(q)         # circles the start is inside: planned out of (escape)
        try:
            check_boundaries(without_circles(q, inside) if inside else q, self.planner.cset)
        except InfeasibleProblem as exc:    # named as in the whole field
            raise renamed(exc, inside, len(q.field_layout.obstacles)) if inside else exc from None
        if inside:
            check_later_points(q, inside)
        return self._escape_of(q, inside)

    def _overlapped(self, problem: Problem) -> tuple:
        """The circles in the obstacle places the start's footprint overlaps at ``t = 0`` (``()`` with
        ``escape`` off or no places: the fixed obstacles' rows are constant)."""
        if not (self.escape and self.max_obstacles) or problem.start is None:
            return ()          # with places, every circle is in one
        return overlapped_circles(problem.field_layout, problem.start.pose[:2], problem.robot.footprint_radius_m)

    def _escape_of(self, problem: Problem, circles: tuple):
        """The :class:`~planner.replan.escape.Escape` of ``problem``'s start from ``circles`` (None
        without any).

        Raises
        ------
        InfeasibleProblem
            No way out (:func:`~planner.replan.escape.plan_escape`).
        """
        if not circles:
            return None
        held = None if self.ramp else self._interval_estimate_s(problem)
        a, v = reference_limits(problem.robot, self.planner.cset, self.margins, problem.start, held)
        return plan_escape(problem, circles, a, v, self.options.obstacle_margin_m)

    def _interval_estimate_s(self, problem: Problem) -> float:
        """An interval length [s] the escaping plan's will hardly exceed: :data:`ESCAPE_STRETCH` times
        the kept plan's duration (or twice the duration's lower bound, before the first solve) over the
        intervals (the shortest phase's, with waypoints)."""
        if self._point is not None:
            T = ESCAPE_STRETCH * float(self.nlp.unpack(self._point[0])["T"])
        else:
            T = 2.0 * duration_lower_bound_s(problem, self.planner.cset, speed_bound_m_s(problem.robot))
        return max(T, 0.1) / min(self.method.phase_counts)

    def _job(self, problem: Problem, escape=False) -> ReplanJob:
        """The :class:`ReplanJob` of ``problem`` on the re-planner's NLP structure (obstacle slots,
        waypoints given per solve), with its start's ``escape`` (``False``: found here,
        :meth:`_escape_of`)."""
        if escape is False:
            escape = self._escape_of(problem, self._overlapped(problem))
        job = ReplanJob(self.planner, problem, obstacle_slots=self.max_obstacles, per_solve_waypoints=True,
                        escape_slots=escape is not None)
        job.escape = escape
        return job


__all__ = ["JobsMixin"]
