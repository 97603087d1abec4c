"""From a re-planner's solution to its result: the dense re-simulation, the verdict over the job's
limits and field, one back-off re-solve, and the result's fields (:class:`VerdictsMixin`, a part of
:class:`~planner.replan.replanner.Replanner`)."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from planner.check.field import check_field
from planner.check.verdict import verify
from planner.replan.escape import check_escape, without_circles
from planner.replan.result import ReplanResult, ReplanStatus
from planner.replan.solvers import converged
from planner.robot.model import HEADING, TWIST, to_world
from planner.solve.backoff import tightened_scales, tightened_slots
from planner.solve.compiled import Job


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Checked:
    """What the back-off reads of one checked solve (:func:`planner.solve.backoff.tightened_scales`)."""

    nlp: object
    intervals: int
    sim: object
    check: object
    phase_times_s: np.ndarray
    interval_scale: dict | None = None


#: Back-off rounds of an update whose plan the check rejects (each a warm re-solve; the main planner's
#: back-off runs as many): one round was measured too few among opponents, where pushing a clipped
#: circle's rows out moves the traction peak to other intervals.
BACKOFF_ROUNDS = 3


#: Each update relaxes the back-off factors it carries over to the next towards 1 by this power
#: (``f -> f ** CARRY_POWER``): a limit that bulged between the points of the previous plan bulges
#: where the next plan (one warm step on) does too, so its factors are the next solve's first bounds,
#: and the ones no longer needed fade out instead of keeping the plans conservative.
CARRY_POWER = 0.9
#: After an update whose plan the check rejected first, the factors it ended with are carried as they
#: are (not relaxed) for this many updates: relaxed at once they are rejected again (among opponents
#: on 20 ramped Radau intervals, whose last interval's traction bulges between the points, relaxing
#: every update cost a back-off round in 97 of 100 updates).
CARRY_HOLD = 10
#: Factors within this of 1 are dropped from the carried ones.
CARRY_DROP = 1e-3
#: The carried factors are clipped to this range (a limit at least half its value, a circle's rows
#: pushed out at most twofold): a run of rejected plans must not compound them without end.
CARRY_RANGE = (0.5, 2.0)


def carried_scale(scale: dict | None, filled_slots: int, power: float = CARRY_POWER) -> dict | None:
    """The back-off factors ``scale`` (``Boundary.interval_scale``: ``{key: (N,) factors}``) an update
    carries to the next: each relaxed towards 1 (``f ** power``), those of obstacle places
    ``obstacle_slot[k]`` with ``k >= filled_slots`` left out (an empty place's rows are the constant 1:
    a factor above 1 on their bound would make them infeasible), each clipped to :data:`CARRY_RANGE`,
    and keys whose factors are all within :data:`CARRY_DROP` of 1 dropped. None when nothing is left.
    """
    if not scale:
        return None
    out = {}
    for key, f in scale.items():
        if key.startswith("obstacle_slot[") and int(key[len("obstacle_slot["):-1]) >= filled_slots:
            continue
        g = np.clip(np.asarray(f, float) ** power, *CARRY_RANGE)
        if np.abs(g - 1.0).max() > CARRY_DROP:
            out[key] = g
    return out or None


def _goal_missed(ver, tol) -> bool:
    """Whether a verdict's re-simulated end is off the goal by more than the tolerances."""
    return not (ver.goal_position_error_m <= tol.position_m and ver.goal_phi_error_rad <= tol.phi_rad
                and ver.goal_velocity_error_m_s <= tol.velocity_m_s and ver.goal_omega_error_rad_s <= tol.omega_rad_s)


class VerdictsMixin:
    """The check, the back-off and the result of a :class:`~planner.replan.replanner.Replanner`'s
    solution (its ``nlp``, ``method``, ``checker``, ``budget`` and ``_warm``)."""

    def _start_voltages(self, v: dict):
        """A ramped plan's voltages at its start [V] (N,) (a state of the ramp model), else None."""
        return np.asarray(v["X"], float)[0, 6:] if self.ramp else None

    def _plan_controls(self, v: dict) -> dict:
        """The result's control fields: held voltages, or a ramp's node voltages and slew rates."""
        if not self.ramp:
            return {"voltages_V": v["U"]}
        nodes = np.asarray(v["X"], float)[:, 6:]                # (K+1, N) [V]
        return {"voltages_V": nodes[:-1], "node_voltages_V": nodes, "slew_V_s": np.asarray(v["U"], float)}

    def _plan_fields(self, v: dict) -> dict:
        """The result's fields of the NLP point ``v`` (unpacked): its duration [s], switching times
        [s] (K+1,), waypoint times [s] and controls."""
        times = np.concatenate([[0.0], np.cumsum(np.maximum(v["H"], 0.0))])
        return {"duration_s": float(v["T"]), "times_s": times, "waypoint_times_s": self._waypoint_times(times),
                **self._plan_controls(v)}

    def _result(self, job: Job, sol, t0: float, timings: dict, iterations: int, fell_back: bool,
                t_end: float | None = None) -> ReplanResult:
        v = self.nlp.unpack(sol["x"])
        common = {**self._plan_fields(v), "iterations": iterations, "fallback": fell_back, "source": "optimum"}
        times = common["times_s"]
        if not self.check:
            t, X, acc = self._mesh_states(v)
            timings["total"] = time.perf_counter() - t0
            return ReplanResult(status=ReplanStatus.OK, reason="check off", verified=False, t_s=t, states=X,
                                accelerations=acc, solve_time_s=timings["total"], timings_s=timings, **common)
        t1 = time.perf_counter()
        sim, ver = self._checked(job, times, v["U"], self._start_voltages(v))
        self.budget.observe("check", time.perf_counter() - t1)
        room = t_end is None or time.perf_counter() + self.budget.iteration_s * 5 + self.budget.reserve_s() < t_end
        scale = getattr(job, "interval_scale", None)    # the factors the solve was bounded by
        first_verified = ver.verified
        if not ver.verified and self.backoff and room:
            backed = self._backed_off(job, sol, sim, ver, times, t_end)
            if backed is not None:
                sol, v, times, sim, ver, scale = backed
                common.update(self._plan_fields(v))
                self._keep(sol)
        if not ver.verified and self.backoff:   # no room or no luck: the next update starts tightened
            scale = self._tightened(job, sim, ver, times, scale) or scale
        # held as they are for CARRY_HOLD updates after a plan the check rejected first, then relaxed
        self._scale_hold = CARRY_HOLD if not first_verified else max(self._scale_hold - 1, 0)
        self._scale = carried_scale(scale, len(getattr(job, "slotted", ())),
                                    power=1.0 if self._scale_hold else CARRY_POWER)
        timings["check"] = time.perf_counter() - t1
        timings["total"] = time.perf_counter() - t0
        status = ReplanStatus.OK if ver.verified else ReplanStatus.UNVERIFIED
        return ReplanResult(status=status, reason="; ".join(ver.reasons), verified=ver.verified, t_s=sim.t_s,
                            states=sim.states, accelerations=sim.accelerations, check=ver,
                            solve_time_s=timings["total"], timings_s=timings, **common)

    def _waypoint_times(self, times) -> tuple:
        """When a plan of switching times ``times`` [s] reaches each waypoint (its phases' starts) [s]."""
        return tuple(float(t) for t in np.asarray(times, float)[self.method.phase_starts[1:-1]])

    def _checked(self, job: Job, times, controls, start_voltages_V=None):
        """The dense re-simulation of the plan's controls (held voltages, or a ramp's slew rates from its
        start voltages) and its verdict over the job's constraint list."""
        x0 = job.x_start(self.nlp.model)[:6]
        if self.ramp and start_voltages_V is not None:
            sim = self.checker.run(np.concatenate([x0, start_voltages_V]), times, controls)
        else:
            sim = (self.checker if not self.ramp else self._stop_check.with_intervals(len(controls))).run(
                x0, times, controls)
        g = job.problem.goal
        phase_times = np.asarray(times, float)[self.method.phase_starts]
        ver = verify(self.problem.robot, sim, g.pose, g.velocity, g.phi_free, job.constraints,
                     self.options.tolerances, self.checker.description, job.problem.field, phase_times)
        escape = getattr(job, "escape", None)
        if escape is None:
            ver = check_field(ver, sim, job.problem, phase_times, self.options.tolerances)
        else:   # the circles the start was inside by the escape's rule, the rest as always
            ver = check_field(ver, sim, without_circles(job.problem, escape.circles), phase_times,
                              self.options.tolerances)
            ver = check_escape(ver, sim, escape, self.options.tolerances)
        return sim, ver

    def _tightened(self, job: Job, sim, ver, times, scale: dict | None) -> dict | None:
        """The factors ``scale`` with the limits the check ``ver`` (of ``sim``) found exceeded and the
        circles it found clipped between the points tightened where they were; None: nothing to tighten."""
        probe = _Checked(nlp=self.nlp, intervals=self.method.intervals, sim=sim, check=ver,
                         phase_times_s=np.asarray(times, float)[self.method.phase_starts], interval_scale=scale)
        limits = tightened_scales(job, probe)
        clear = tightened_slots(job, probe)           # the circles clipped between the points
        if limits is None and not clear:
            return None
        return {**(limits if limits is not None else (scale or {})), **clear}

    def _backed_off(self, job: Job, sol, sim, ver, times, t_end: float | None = None):
        """Up to :data:`BACKOFF_ROUNDS` warm re-solves, each with the limits the check found exceeded
        and the circles it found clipped between the points tightened where they were (on top of the
        round before's, starting from the factors the solve was bounded by, ``job.interval_scale``);
        ``(sol, values, times, sim, verdict, factors)`` of the first that verifies, else None
        (a re-solve that fails, nothing left to tighten, or, under a deadline ``t_end``, no room for
        another round). A plan that misses the goal gets one round: tightening does not move its end.
        """
        scale = getattr(job, "interval_scale", None)
        for k in range(BACKOFF_ROUNDS):
            if k and _goal_missed(ver, self.options.tolerances):
                return None
            scale = self._tightened(job, sim, ver, times, scale)
            if scale is None:
                return None
            b = self._bounds(job, float(times[-1]), scale)
            sol = self._warm(x0=sol["x"], lam_x0=sol["lam_x"], lam_g0=sol["lam_g"], **b)
            if not converged(self._warm.stats()):
                return None
            v = self.nlp.unpack(sol["x"])
            times = np.concatenate([[0.0], np.cumsum(np.maximum(v["H"], 0.0))])
            sim, ver = self._checked(job, times, v["U"], self._start_voltages(v))
            if ver.verified:
                return sol, v, times, sim, ver, scale
            late = time.perf_counter() + self.budget.iteration_s * 5 + self.budget.reserve_s()
            if t_end is not None and late >= t_end:
                return None
        return None

    def _mesh_states(self, v: dict):
        """Mesh and collocation states of a solution, sorted in time, and their world accelerations."""
        tk, tc = self.nlp.node_times(v["T"], v["H"] / v["H"].sum())
        t_all = np.concatenate([tk, tc])
        order = np.argsort(t_all, kind="stable")
        X = np.vstack([v["X"], v["Xc"]])[order]
        t = t_all[order]
        times = np.concatenate([[0.0], np.cumsum(v["H"])])
        U = v["U"][np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(v["U"]) - 1)]
        robot = self.problem.robot
        if self.ramp:                      # the voltages are states: the ramp's value at each point
            X, U = X[:, :6], X[:, 6:]
        xdot = robot.f(X, U)
        acc = to_world(X[:, HEADING], robot.body_acceleration(X[:, TWIST], xdot[:, TWIST]))
        return t, X, acc


__all__ = ["BACKOFF_ROUNDS", "CARRY_HOLD", "CARRY_POWER", "VerdictsMixin", "carried_scale"]
