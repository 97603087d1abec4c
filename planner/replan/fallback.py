"""A re-planner's answers under a deadline when the optimum is not there in time: the stopped
iterate when it verifies, the shifted previous plan or the fastest stop, and the budget measured at
construction (:class:`FallbackMixin`, a part of :class:`~planner.replan.replanner.Replanner`; the
pieces are in :mod:`planner.replan.deadline`)."""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import time

import numpy as np

from planner.check.field import check_field
from planner.problem.layout import CircleObstacle, FieldLayout
from planner.replan.deadline import (
    SWERVES_RAD,
    DeadlineBudget,
    limits_kept,
    shifted_ramp_schedule,
    shifted_schedule,
    stopping_plan,
)
from planner.replan.result import ReplanResult, ReplanStatus
from planner.solve.compiled import Job


@dataclasses.dataclass
class FallbackParts:
    """What :meth:`FallbackMixin._fallback_parts` found: the shifted plan's ``(schedule, sim, verdict)``
    when it was tried, the stop (``_stopping``'s ``(times, U, sim, verdict)``, None: none keeps the
    limits) when the shifted plan was not tried or failed, and their times [s]."""

    shifted: tuple | None = None
    shift_check_s: float = math.nan
    stop: tuple | None = None
    swerve_rad: float = 0.0
    stop_s: float = math.nan
    total_s: float = math.nan


class FallbackMixin:
    """The deadline's fallbacks of a :class:`~planner.replan.replanner.Replanner` (its ``_stop`` sweep,
    ``_stop_check``, ``budget`` and the plan it returned last, ``_followed``)."""

    def _measured_budget(self, job: Job, sol, iteration_s: float) -> DeadlineBudget:
        """A :class:`DeadlineBudget` from one check of the first plan and one stop from its middle."""
        v = self.nlp.unpack(sol["x"])
        times = np.concatenate([[0.0], np.cumsum(np.maximum(v["H"], 0.0))])
        t0 = time.perf_counter()
        sim, _ = self._checked(job, times, v["U"], self._start_voltages(v))
        t1 = time.perf_counter()
        self._stopping(job, sim.states[len(sim.states) // 2])
        return DeadlineBudget(iteration_s=iteration_s, check_s=t1 - t0, stop_s=time.perf_counter() - t1)

    def _stopping(self, job: Job, x0, swerve_rad: float = 0.0):
        """:func:`~planner.replan.deadline.stopping_plan` from ``x0`` under the problem's margins, its
        verdict with the footprint's clearance from the obstacles and the keep-in edge (a moving
        circle where it stands at each re-simulated time; the stop reaches no waypoint, so none is
        checked). ``swerve_rad``: :func:`~planner.replan.deadline.fastest_stop`'s."""
        robot, m = self.problem.robot, self.problem.settings.margins
        # the least wheel's static limit (the stop's rows are one number; its check measures each wheel's)
        traction = float(robot.traction_limits_N.min()) * (1.0 - m.friction) if self.planner.cset.traction else None
        out = stopping_plan(robot, self._stop, self._stop_check, x0, job.constraints, traction,
                            robot.voltage_max_V * (1.0 - m.voltage), self.options.tolerances, swerve_rad)
        layout = job.problem.field_layout
        if out is None or not (layout.obstacles or layout.keep_in):
            return out
        times, U, sim, ver = out
        area = FieldLayout(obstacles=layout.obstacles, keep_in=layout.keep_in)
        ver = check_field(ver, sim, job.problem.replace(field_layout=area), np.array([0.0, times[-1]]),
                          self.options.tolerances)
        return times, U, sim, ver

    def _stopped_iterate(self, job: Job, sol, t0: float, timings: dict, iterations: int, why: str):
        """The plan of IPOPT's last iterate when a deadline stopped it, if its re-simulation verifies
        (every limit, the field, the goal), as ``source`` ``"iterate"``; else None."""
        v = self.nlp.unpack(sol["x"])
        plan = self._plan_fields(v)
        t1 = time.perf_counter()
        sim, ver = self._checked(job, plan["times_s"], v["U"], self._start_voltages(v))
        self.budget.observe("check", time.perf_counter() - t1)
        if not ver.verified:
            return None
        timings["check"] = time.perf_counter() - t1
        timings["total"] = time.perf_counter() - t0
        return ReplanResult(status=ReplanStatus.OK, reason=f"{why}; its last iterate verifies", verified=True,
                            solve_time_s=timings["total"], t_s=sim.t_s, states=sim.states,
                            accelerations=sim.accelerations, check=ver, source="iterate", iterations=iterations,
                            timings_s=timings, **plan)

    def _shift_worth(self, job: Job, shift_s) -> bool:
        """Whether the shifted previous plan is a fallback to try (and reserve a check for): a plan
        to shift (held or ramped voltages), ``shift_s`` given, no waypoints, and
        :attr:`ShiftRecord.worth_trying <planner.replan.deadline.ShiftRecord.worth_trying>`."""
        return (self._followed is not None and bool(shift_s) and not job.problem.field_layout.waypoints
                and self.shift_record.worth_trying)

    def _clear_stop(self, job: Job, x0, stop, t_end: float | None):
        """``stop`` (:meth:`_stopping`'s), or when it meets an obstacle the first swerving stop
        (:data:`~planner.replan.deadline.SWERVES_RAD`) that keeps its limits and the clearance, tried
        while one more stop fits before ``t_end``; of none such, the stop that keeps its limits and
        comes nearest to clear. The swerves away from the circle the straight stop comes nearest go
        first. ``(stop, swerve_rad)``."""
        tol = self.options.tolerances

        def clear(st):
            return not st[3].min_clearance_m < -tol.clearance_m

        def kept(st):
            return limits_kept(st[3], tol.ratio) and st[3].goal_velocity_error_m_s <= tol.velocity_m_s

        if stop is None or clear(stop):
            return stop, 0.0
        best, best_swerve = stop, 0.0
        for swerve in _away_first(job, stop[2], SWERVES_RAD):
            if t_end is not None and time.perf_counter() + self.budget.stop_s > t_end:
                break
            other = self._stopping(job, x0, swerve)
            if other is None or not kept(other):
                continue
            if clear(other):
                return other, swerve
            if other[3].min_clearance_m > best[3].min_clearance_m:
                best, best_swerve = other, swerve
        return best, best_swerve

    def _worker(self) -> concurrent.futures.ThreadPoolExecutor:
        """The second thread of :attr:`parallel_fallback` (started at the first update under a deadline)."""
        if self._executor is None:
            self._executor = concurrent.futures.ThreadPoolExecutor(max_workers=1,
                                                                   thread_name_prefix="omniplan-fallback")
        return self._executor

    def _fallback_parts(self, job: Job, x0, shift_s, t_end: float | None) -> FallbackParts:
        """The fallbacks' work, without a side effect on the re-planner (so that it can run on a second
        thread while IPOPT solves, :attr:`parallel_fallback`): the shifted previous plan's check when
        it is worth trying, else (or when it fails) the fastest stop from ``x0``, swerving while one
        more stop fits before ``t_end``."""
        t0 = time.perf_counter()
        parts = FallbackParts()
        if self._shift_worth(job, shift_s):
            shift = shifted_ramp_schedule if self.ramp else shifted_schedule
            sched = shift(*self._followed, float(shift_s), self.method.intervals)
            if sched is not None:   # a ramp: its slew rates from its first node's voltages
                sim, ver = (self._checked(job, sched[0], sched[2], sched[1][0]) if self.ramp
                            else self._checked(job, *sched))
                parts.shifted, parts.shift_check_s = (sched, sim, ver), time.perf_counter() - t0
                if ver.verified:
                    parts.total_s = time.perf_counter() - t0
                    return parts
        t1 = time.perf_counter()
        stop = self._stopping(job, x0)
        parts.stop_s = time.perf_counter() - t1
        parts.stop, parts.swerve_rad = self._clear_stop(job, x0, stop, t_end)
        parts.total_s = time.perf_counter() - t0
        return parts

    def _deadline_fallback(self, job: Job, t0: float, shift_s, timings: dict, iterations: int,
                           why: str, t_end: float | None = None, parts: FallbackParts | None = None) -> ReplanResult:
        """The shifted previous plan if it verifies, else the fastest stop: what an update returns
        without the optimum, under a deadline (``update(deadline_ms=)``, ``t_end``) or, with
        ``stop_on_failure``, when no plan was found (``t_end`` None: no time limit on the swerves).
        ``parts``: :meth:`_fallback_parts` done already (on the second thread); else done here."""
        t1 = time.perf_counter()
        if parts is None:
            parts = self._fallback_parts(job, job.x_start(self.nlp.model), shift_s, t_end)
        else:
            timings["fallback_ahead"] = parts.total_s
        common = {"iterations": iterations, "timings_s": timings}
        if parts.shifted is not None:
            sched, sim, ver = parts.shifted
            self.budget.observe("check", parts.shift_check_s)
            self.shift_record.note(ver.verified)
            if ver.verified:
                timings["check"] = time.perf_counter() - t1
                timings["total"] = time.perf_counter() - t0
                controls = ({"voltages_V": sched[1][:-1], "node_voltages_V": sched[1], "slew_V_s": sched[2]}
                            if self.ramp else {"voltages_V": sched[1]})
                return ReplanResult(status=ReplanStatus.OK, reason=why, duration_s=float(sched[0][-1]),
                                    verified=True, solve_time_s=timings["total"], times_s=sched[0],
                                    t_s=sim.t_s, states=sim.states, accelerations=sim.accelerations, check=ver,
                                    source="shifted", **controls, **common)
            why = f"{why}; the shifted plan: {'; '.join(ver.reasons)}"
        self.budget.observe("stop", parts.stop_s)
        timings["check"] = time.perf_counter() - t1
        timings["total"] = time.perf_counter() - t0
        if parts.stop is None:
            return ReplanResult(status=ReplanStatus.STOPPING, reason=f"{why}; no stop keeps the limits from here",
                                solve_time_s=timings["total"], **common)
        times, U, sim, ver = parts.stop
        tol = self.options.tolerances
        clear = not ver.min_clearance_m < -tol.clearance_m
        kept = limits_kept(ver, tol.ratio) and clear
        if parts.swerve_rad:
            why = f"{why}; the straight stop met an obstacle: a stop swerving {parts.swerve_rad:+.2f} rad"
        if not clear:
            why = f"{why}; the stop meets an obstacle: {ver.reasons[-1]}"
        return ReplanResult(status=ReplanStatus.STOPPING, reason=f"{why}; a stop (reaches no goal)",
                            duration_s=float(times[-1]), verified=kept, solve_time_s=timings["total"],
                            times_s=times, voltages_V=U, t_s=sim.t_s, states=sim.states,
                            accelerations=sim.accelerations, check=ver, source="stop", **common)


def _away_first(job: Job, sim, swerves) -> tuple:
    """``swerves`` [rad] ordered so that those curving away from the circle that the stop re-simulated
    in ``sim`` comes nearest (where it stands at each time) go first: a positive swerve curves to the
    right of the motion, away from a circle on the left."""
    circles = [o for o in job.problem.field_layout.obstacles if isinstance(o, CircleObstacle)]
    if not circles or len(sim.t_s) < 2:
        return tuple(swerves)
    from planner.field.geometry import _obstacle_distances  # field problems only (shapely)

    xy = np.asarray(sim.states, float)[:, :2]
    gaps = _obstacle_distances(xy, circles, sim.t_s)            # (points, circles) [m]
    i, k = np.unravel_index(int(np.argmin(gaps)), gaps.shape)
    heading = xy[-1] - xy[0]
    to_circle = circles[k].center_at(sim.t_s[i]) - xy[0]
    left = heading[0] * to_circle[1] - heading[1] * to_circle[0] > 0.0
    return tuple(sorted(swerves, key=lambda s: (s > 0) != left))


__all__ = ["FallbackMixin"]
