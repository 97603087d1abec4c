"""Where a re-planner's solve starts from when the warm restart does not serve: the cubic guess, the
main planner's plan among circles frozen where they meet, the escape's reference, a given plan, or
the kept point advanced in time; and the first solve, which starts the re-planner
(:class:`StartsMixin`, a part of :class:`~planner.replan.replanner.Replanner`)."""

from __future__ import annotations

import math
import time

import numpy as np

from planner.errors import InfeasibleProblem
from planner.problem.frozen import Problem
from planner.replan.escape import escape_samples
from planner.replan.library import WarmEntry, boundary_key
from planner.replan.seeding import guess_from_plan, plan_segment_durations_s
from planner.replan.solvers import converged
from planner.solve.attempt import guess_from_motion, guess_from_result
from planner.solve.compiled import Job

#: An escaping plan's duration is taken to be at most this many times the kept plan's when the
#: reference escape's acceleration is set for held voltages (:func:`~planner.replan.escape.held_share`).
ESCAPE_STRETCH = 1.5


class StartsMixin:
    """The first solve, the cold, escape and seeded solves and the shifted warm point of a
    :class:`~planner.replan.replanner.Replanner` (its ``nlp``, ``method``, ``_cold``, ``_bounds``,
    ``_clock`` and kept ``_point``)."""

    def _first_solve(self, problem: Problem, first_plan) -> None:
        """The first (cold) solve: from ``first_plan`` if given and it converges, else from the cubic
        (else, for a start inside the problem's own circles, from the escape's guess); keeps its point
        and measures the deadline's budget.

        Raises
        ------
        InfeasibleProblem
            None of them converged.
        """
        t0 = time.perf_counter()
        job = self._job(problem)                # with its start's escape, if it is inside its own circles
        if self._clock is not None:
            self._clock.reset()
        with self._on(job):
            first = None if first_plan is None else self._seeded_solve(job, first_plan)
            self.first_seeded = first is not None and converged(first[1])
            iterations = 0 if first is None else int(first[1].get("iter_count", 0))
            if not self.first_seeded:
                first = self._cold_solve(job)
                iterations += int(first[1].get("iter_count", 0))
                if not converged(first[1]) and job.escape is not None:   # the problem's start inside its circles
                    first = self._escape_solve(job, max(job.cubic().duration_s, 0.05))
                    iterations += int(first[1].get("iter_count", 0))
        if not converged(first[1]):
            raise InfeasibleProblem(f"{problem.name}: the first (cold) solve did not converge: "
                                    f"{first[1].get('return_status')}")
        iteration_s = (time.perf_counter() - t0) / max(iterations, 1)
        self._keep(first[0])
        self._first_point = self._point
        self._first_key = self._kept_key = boundary_key(problem, self.max_obstacles)
        self.library.add(WarmEntry(key=self._first_key, point=self._point))
        if self._clock is not None and job.escape is None:
            with self._on(job):
                probe = self._warm_iteration_s(job)
            if math.isfinite(probe):
                iteration_s = probe
        self.first_duration_s = float(self.nlp.unpack(first[0]["x"])["T"])
        self.budget = self._measured_budget(job, first[0], iteration_s)

    def _warm_iteration_s(self, job: Job) -> float:
        """IPOPT's time per iteration of a warm solve [s] (the clock's, set-up excluded): the first
        plan advanced by 5 % of its duration (:meth:`shifted`), solved warm back to its own start
        (what an update does), not kept. ``nan`` when it took fewer than two iterations.

        The first solve's own iterations are no measure of an update's: cold, with the linear
        solver's inertia corrections and, when it failed from the cubic, several solves in a row
        (measured on 100 Hermite-Simpson intervals: 5.5 ms against about 2 ms per warm iteration).
        """
        x, lam_x, lam_g = self._converged
        T = float(self.nlp.unpack(x)["T"])
        self._clock.reset()
        self._warm(x0=self.shifted(0.05 * T), lam_x0=lam_x, lam_g0=lam_g, **self._bounds(job, T))
        return self._clock.iteration_s

    def _escape_fallback(self, job: Job, T_s: float, frozen: bool = True):
        """The cold solves of an escape whose warm solve failed: from the escape's guess
        (:meth:`_escape_solve`), kept when its duration is within :data:`ESCAPE_STRETCH` of ``T_s``
        (the kept plan's); else also from the cubic (:meth:`_cold_solve`), the shorter of the two
        that converge (``frozen``: :meth:`_cold_solve`'s). ``(sol, stats)``, the iterations summed."""
        sol, stats = self._escape_solve(job, T_s)
        its = int(stats.get("iter_count", 0))
        if converged(stats) and float(self.nlp.unpack(sol["x"])["T"]) <= ESCAPE_STRETCH * T_s:
            return sol, stats
        sol2, stats2 = self._cold_solve(job, frozen=frozen)
        its += int(stats2.get("iter_count", 0))
        if converged(stats2) and (not converged(stats) or float(sol2["f"]) < float(sol["f"])):
            sol, stats = sol2, stats2
        return sol, {**stats, "iter_count": its}

    def _escape_solve(self, job: Job, T_s: float):
        """IPOPT (the cold solver) from the escape's guess (:func:`~planner.replan.escape.escape_samples`:
        the NLP's reference until it is out, then a cubic to the goal in the rest of ``T_s``):
        ``(sol, stats)``."""
        e = job.escape
        t_out = 1.2 * max(e.nlp_exit_s)
        samples = escape_samples(e, job.problem, t_out, max(T_s - t_out, 0.3 * T_s))
        T = float(samples.t[-1])
        b = self._bounds(job, T)
        X, U = self.nlp.model.guess_from_motion(samples)

        def interp(Y):
            return lambda tt: np.column_stack([np.interp(tt, samples.t, Y[:, i]) for i in range(Y.shape[1])])

        sol = self._cold(x0=self.nlp.guess(T, interp(X), interp(U)), **b)
        return sol, self._cold.stats()

    def _cold_solve(self, job: Job, frozen: bool = True):
        """IPOPT from the cubic guess of ``job``'s boundary conditions: ``(sol, stats)``. Among moving
        circles, when that fails and ``frozen``, from the main planner's plan among them frozen where
        they meet (:func:`planner.solve.moving.frozen_plans`: the cubic runs through them, and IPOPT
        fails from it on most random crossings measured; the main planner cannot be stopped by a
        deadline, so an update under one does without)."""
        T = max(job.cubic().duration_s, 0.05)
        b = self._bounds(job, T)
        x0 = guess_from_motion(self.nlp, job.cubic(), T, 0.0, b["p"])
        sol = self._cold(x0=x0, **b)
        stats = self._cold.stats()
        if not converged(stats) and frozen and job.layout.moving_obstacles:
            from planner.solve.moving import frozen_plans

            best = None   # the shortest of the plans from each slack time's frozen plan
            for plan in frozen_plans(job, self.method, 3):
                b = self._bounds(job, plan.duration_s)
                cand = self._cold(x0=guess_from_result(self.nlp, plan, b["p"]), **b)
                cand_stats = self._cold.stats()
                if converged(cand_stats) and (best is None or float(cand["f"]) < float(best[0]["f"])):
                    best = (cand, cand_stats)
            if best is not None:
                sol, stats = best
        return sol, stats

    def _seeded_solve(self, job: Job, plan):
        """IPOPT (the cold solver's options) from ``plan`` interpolated onto the mesh, each segment of
        the plan on its phase (:func:`~planner.replan.seeding.guess_from_plan`): ``(sol, stats)``."""
        T = float(plan.duration_s)
        counts = np.asarray(self.method.phase_counts)
        alpha = None
        if len(counts) > 1:    # each phase's intervals share the plan's duration of that segment
            alpha = np.repeat(plan_segment_durations_s(plan) / counts, counts) / T
        b = self._bounds(job, T)
        sol = self._cold(x0=guess_from_plan(self.nlp, plan, alpha), **b)
        return sol, self._cold.stats()

    def shifted(self, dt_s: float) -> np.ndarray:
        """The kept primal point advanced by ``dt_s`` [s]: the remaining motion on the same mesh."""
        v = self.nlp.unpack(self._point[0])
        T = v["T"]
        T_new = max(T - dt_s, 0.5 * T)
        tk, tc = self.nlp.node_times(T)
        t_all = np.concatenate([tk, tc])
        order = np.argsort(t_all, kind="stable")
        ts, Xs = t_all[order], np.vstack([v["X"], v["Xc"]])[order]
        U, times = v["U"], np.concatenate([[0.0], np.cumsum(v["H"])])

        def state_at(t):
            return np.column_stack([np.interp(t + dt_s, ts, Xs[:, i]) for i in range(Xs.shape[1])])

        def control_on(t):
            return U[np.clip(np.searchsorted(times, t + dt_s, side="right") - 1, 0, len(U) - 1)]

        return self.nlp.guess(T_new, state_at, control_on)


__all__ = ["ESCAPE_STRETCH", "StartsMixin"]
