"""An update's solve (:class:`SolveMixin`, a part of :class:`~planner.replan.replanner.Replanner`):
IPOPT from the kept point under the deadline's clock, with the fallbacks on a second thread, the
cold fallback solves, and the result or the deadline's fallback; and the process settings an update
under a deadline runs with (Python's garbage collector held, a short thread switch interval)."""

from __future__ import annotations

import contextlib
import gc
import math
import sys
import time

from planner.replan.result import ReplanResult, ReplanStatus
from planner.replan.solvers import converged
from planner.solve.compiled import Job

#: Python's thread switch interval [s] while the fallback's thread runs beside IPOPT (default 5 ms).
SWITCH_INTERVAL_S = 1e-4

#: An update without a deadline whose warm optimum is longer than this many times both the
#: duration's lower bound (:func:`~planner.solve.preflight.duration_lower_bound_s`, which knows no
#: circles) and what was left of the plan it started from is solved once more from the cubic, and
#: the shorter kept. Among moving circles a warm start from a plan of other boundary conditions can
#: end in a detour: on the uneven three-wheel robot (``models/uneven_3wheel.yaml``, friction 0.25)
#: the first update of a crossing not in the repository planned 27.8 s where the cubic's cold
#: solve planned 5.36 s (lower bound 3.47 s), in 0.2 s. (The lower bound alone is no test: among
#: opponents on ``ssl4_cross.yaml`` the plans are 1.8-2.1 times it.)
DETOUR_FACTOR = 2.0
#: The wall time the detour's cold solve is given [s] (:data:`DETOUR_FACTOR`): uncapped, on the
#: four-wheel mecanum robot's first crossing among circles (100 held intervals) it took 74 and 91 s
#: in two runs, after a warm solve of 29 s that had ended in a 22.4 s detour; on a four-wheel robot
#: not in the repository it took 3.4-4.2 s to 2.79 s where the warm solve ended at 7.79 s,
#: unverified (1 s was too little for it).
DETOUR_SOLVE_S = 5.0


class SolveMixin:
    """One update's solve of a :class:`~planner.replan.replanner.Replanner` (its warm solver ``_warm``,
    deadline clock ``_clock``, ``budget``, kept points and fallbacks)."""

    @contextlib.contextmanager
    def _clocked(self, stop_at_s: float):
        """IPOPT's solves (warm and cold) stop at the first iteration that ends after ``stop_at_s``
        (``time.perf_counter()`` [s]) inside the block (:class:`~planner.replan.deadline.WallClockStop`)."""
        if self._clock is None:
            yield
            return
        self._clock.reset(stop_at_s)
        try:
            yield
        finally:
            self._clock.stop_at_s = math.inf

    def _solve(self, job: Job, t0: float, warm_shift_s, shift_s=None, t_end: float | None = None,
               bound_s: float | None = None) -> ReplanResult:
        """One update's solve from the kept point (advanced by ``warm_shift_s`` [s]); ``shift_s``: how
        far the start is along the previous plan returned (the shifted fallback's), ``t_end``: the
        deadline, ``bound_s``: the duration's lower bound [s] (:data:`DETOUR_FACTOR`)."""
        x, lam_x, lam_g = self._point if t_end is not None else self._converged
        job.interval_scale = self._scale if job.escape is None else None
        kept_s = float(self.nlp.unpack(x)["T"])
        b = self._bounds(job, kept_s, job.interval_scale)
        if warm_shift_s and x is self._point[0]:    # (shifted() advances the kept point)
            x = self.shifted(float(warm_shift_s))
        t1 = time.perf_counter()
        stop_at, ahead = math.inf, None
        if self._clock is not None and t_end is not None:
            shifted = self._shift_worth(job, shift_s)
            if self.parallel_fallback:    # the fallbacks on the second thread, while IPOPT solves
                ahead = self._worker().submit(self._fallback_parts, job, job.x_start(self.nlp.model), shift_s,
                                              t_end - self.budget.check_s - 1e-3)
            stop_at = t_end - self.budget.reserve_s(shifted, ahead=ahead is not None)
        with self._clocked(stop_at), switching(ahead is not None):
            sol = self._warm(x0=x, lam_x0=lam_x, lam_g0=lam_g, **b)
            parts = None if ahead is None else ahead.result()
        stats = self._warm.stats()
        iterations, fell_back = int(stats.get("iter_count", 0)), False
        if self._clock is not None and t_end is not None:   # an update's iterations (a new task's are slower);
            self.budget.observe("iteration", self._clock.iteration_s if self._clock.calls > 1 else 0.0)
            # none done (stopped at the first): the estimate decays, else a slow one would stop all that follow
        if not converged(stats) and self.fallback and t_end is None:
            capped = self.fallback_max_s is not None
            with self._clocked(t0 + self.fallback_max_s if capped else math.inf):
                sol, stats = (self._cold_solve(job, frozen=not capped) if job.escape is None
                              else self._escape_fallback(job, float(self.nlp.unpack(self._point[0])["T"]),
                                                         frozen=not capped))
            iterations, fell_back = iterations + int(stats.get("iter_count", 0)), True
        elif (not converged(stats) and self.fallback and job.escape is None
              and stats.get("return_status") != "User_Requested_Stop" and time.perf_counter() < stop_at):
            with self._clocked(stop_at):    # time left under the deadline: the cubic's cold solve, on the same clock
                sol, stats = self._cold_solve(job, frozen=False)
            iterations, fell_back = iterations + int(stats.get("iter_count", 0)), True
        elif (t_end is None and self.fallback and bound_s and job.escape is None and converged(stats)
              and float(self.nlp.unpack(sol["x"])["T"]) > DETOUR_FACTOR * max(bound_s, kept_s - (warm_shift_s or 0.0))):
            sol, stats, extra = self._shorter_cold(job, sol, stats)
            iterations, fell_back = iterations + extra, bool(stats.get("cold"))
        if fell_back:
            job.interval_scale = None        # the cold solves' bounds carry no factors
        t2 = time.perf_counter()
        timings = {"bounds": t1 - t0, "solve": t2 - t1, "check": 0.0}
        if not converged(stats):
            reason = f"solver: {stats.get('return_status')}"
            if t_end is None and fell_back and stats.get("return_status") == "User_Requested_Stop":
                reason = f"the fallback ran out of its time (fallback_max_s = {self.fallback_max_s:g} s)"
            if t_end is not None:
                if stats.get("return_status") == "User_Requested_Stop":
                    if self.resume_stopped:
                        self._keep(sol, stopped=True)   # the next update under a deadline goes on from here
                    reason = f"the optimum was not reached by the deadline ({iterations} iterations)"
                    iterate = self._stopped_iterate(job, sol, t0, timings, iterations, reason)
                    if iterate is not None:
                        return iterate
                return self._deadline_fallback(job, t0, shift_s, timings, iterations, reason, t_end, parts)
            if self.stop_on_failure:
                return self._deadline_fallback(job, t0, shift_s, timings, iterations, reason)
            return ReplanResult(status=ReplanStatus.NOT_CONVERGED, reason=reason,
                                iterations=iterations, solve_time_s=time.perf_counter() - t0, timings_s=timings,
                                fallback=fell_back)
        self._keep(sol)
        res = self._result(job, sol, t0, timings, iterations, fell_back, t_end)
        if t_end is not None and res.status != ReplanStatus.OK:
            return self._deadline_fallback(job, t0, shift_s, timings, iterations, f"the optimum: {res.reason}",
                                           t_end, parts)
        return res

    def _shorter_cold(self, job: Job, sol, stats) -> tuple:
        """The shorter of the warm optimum ``sol`` and a cold solve from the cubic (:data:`DETOUR_FACTOR`,
        at most :data:`DETOUR_SOLVE_S` of it): ``(sol, stats, cold iterations)``, the stats of a cold one
        marked ``"cold"``."""
        with self._clocked(time.perf_counter() + DETOUR_SOLVE_S):
            cold, cold_stats = self._cold_solve(job, frozen=False)
        extra = int(cold_stats.get("iter_count", 0))
        if converged(cold_stats) and float(cold["f"]) < float(sol["f"]):
            return cold, {**cold_stats, "cold": True}, extra
        return sol, stats, extra


def followed_of(res: ReplanResult) -> tuple | None:
    """What the shifted fallback re-runs of a plan returned: ``(times_s, held voltages_V (K, N))``, or of
    a ramped plan ``(times_s, node_voltages_V (K+1, N))``; None unless the plan is OK (a stop is not)."""
    if res.status != ReplanStatus.OK:
        return None
    return (res.times_s, res.voltages_V if res.node_voltages_V is None else res.node_voltages_V)


@contextlib.contextmanager
def collector_held():
    """Python's cyclic garbage collector off inside the block (an update under a deadline), as it was
    after it. A full collection of a process that imported omniplan (about 44,000 objects, most of
    them from the imports) took 30-35 ms on the 2-core machine of the benchmarks: longer than a 20 ms
    deadline, and it came in the middle of an update once in 150 (measured: 37 ms of bounds). The
    collection then runs at the caller's next allocation, outside the update; ``gc.freeze()`` after
    the set-up (docs/replanning.md) makes it take well under 1 ms."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


@contextlib.contextmanager
def switching(often: bool):
    """Python's thread switch interval at :data:`SWITCH_INTERVAL_S` inside the block (``often``), so
    that IPOPT's iteration callback does not wait for the fallback's thread to let go of Python's lock
    (by default up to 5 ms: as long as two iterations)."""
    if not often:
        yield
        return
    saved = sys.getswitchinterval()
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    try:
        yield
    finally:
        sys.setswitchinterval(saved)


__all__ = ["DETOUR_FACTOR", "DETOUR_SOLVE_S", "SWITCH_INTERVAL_S", "SolveMixin", "collector_held", "followed_of",
           "switching"]
