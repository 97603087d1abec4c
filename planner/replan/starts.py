"""Where a re-planner's solve starts from when the warm restart does not serve: the cubic guess, the
main planner's plan among circles frozen where they meet, the escape's reference, a given plan, or
the kept point advanced in time (:class:`StartsMixin`, a part of
:class:`~planner.replan.replanner.Replanner`)."""

from __future__ import annotations

import numpy as np

from planner.replan.escape import escape_samples
from planner.replan.seeding import guess_from_plan, plan_segment_durations_s
from planner.replan.solvers import converged
from planner.solve.attempt import guess_from_motion, guess_from_result
from planner.solve.compiled import Job

#: An escaping plan's duration is taken to be at most this many times the kept plan's when the
#: reference escape's acceleration is set for held voltages (:func:`~planner.replan.escape.held_share`).
ESCAPE_STRETCH = 1.5


class StartsMixin:
    """The cold, escape and seeded solves and the shifted warm point of a
    :class:`~planner.replan.replanner.Replanner` (its ``nlp``, ``method``, ``_cold``, ``_bounds``
    and kept ``_point``)."""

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
