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

    def _solve(self, job: Job, t0: float, warm_shift_s, shift_s=None, t_end: float | None = None) -> ReplanResult:
        """One update's solve from the kept point (advanced by ``warm_shift_s`` [s]); ``shift_s``: how
        far the start is along the previous plan returned (the shifted fallback's), ``t_end``: the deadline."""
        x, lam_x, lam_g = self._point if t_end is not None else self._converged
        job.interval_scale = self._scale if job.escape is None else None
        b = self._bounds(job, float(self.nlp.unpack(x)["T"]), job.interval_scale)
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


__all__ = ["SWITCH_INTERVAL_S", "SolveMixin", "collector_held", "followed_of", "switching"]
