"""The planner's solve strategy, one separately testable function per step.

Multi-start (:func:`first_attempts`)
    The problem is non-convex: rotating during the motion can put a fast direction of the
    velocity polytope along the path. Start ``j`` takes the cubic baseline at the cones' limits
    as its guess, with the heading profile bent by ``A_j sin(pi t / T)``,
    ``A = 0, +pi/6, -pi/6, +pi/3, -pi/3, ...`` (:func:`orientation_offsets`). With a previous
    plan (re-planning) one start from it replaces the multi-start.
Fallbacks (:func:`with_fallbacks`)
    If no start converges: a 1.5x longer duration guess, then a mesh half as fine.
Back-off (:func:`back_off`)
    The collocation enforces limits at its points only; when the check finds one crossed between
    points, that limit is tightened by the excess in the intervals where it was crossed and their
    neighbours (:func:`planner.solve.backoff.tightened_scales`; through its margin for a limit without
    per-interval rows; obstacle rows pushed out where the footprint clips an obstacle) and the mesh
    re-solved (three rounds at most). A plan still unverified, or a goal missed on re-simulation,
    gets one re-solve on a twice finer mesh, backed off in its turn (:mod:`planner.solve.backoff`).
Race (:func:`race`)
    Every distinct converged start is re-solved on a mesh ``race_factor`` times finer (the first
    mesh ranks local optima poorly); the shortest goes on. The multi-start and the race are checked
    on the collocation grid only, the meshes after them on the returned plan's dense grid.
Refinement (:func:`refine`)
    The kept solution is re-solved on meshes twice as fine (uniform within each segment, warm)
    until the Richardson estimate of the duration's error (:func:`duration_error_estimate`, at
    the order the meshes show) is at most ``mesh_tolerance`` or ``max_intervals`` is reached.
    :func:`refine_mesh` (halve the intervals where the held control costs time) is kept for
    adaptive meshes built by hand.

Every step writes what it did to the job's :class:`SolveLog`; nothing is captured in closures.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.check.measures import traction_ratios
from planner.ocp.transcription import Collocation
from planner.solve.backoff import back_off


@dataclasses.dataclass
class SolveLog:
    """What a solve did: notes for the user."""

    notes: list = dataclasses.field(default_factory=list)

    def note(self, text: str) -> None:
        """Record one note."""
        self.notes.append(text)


def orientation_offsets(starts: int) -> list[float]:
    """Heading-profile amplitudes [rad] of the multi-start: 0, +pi/6, -pi/6, +pi/3, -pi/3, ..."""
    out = [0.0]
    k = 1
    while len(out) < starts:
        out += [k * math.pi / 6, -k * math.pi / 6]
        k += 1
    return out[:starts]


def _usable(job, warm_start) -> bool:
    return (warm_start is not None and warm_start.constraints == job.cset.name and warm_start.robot == job.robot
            and job.layout.segment_count == 1 and len(warm_start.segments) <= 1
            and warm_start.duration_s > 0 and len(warm_start.t_s) > 1)


def first_attempts(job, method: Collocation, starts: int, warm_start=None, prepare: bool = False) -> list:
    """The multi-start on the first mesh, or one start from a previous plan (same robot and set);
    ``prepare``: build the next meshes' NLPs while forked processes solve (:meth:`Job.attempts`)."""
    if _usable(job, warm_start):
        w = warm_start.solver
        meth = Collocation(w.intervals, w.degree, w.scheme)
        alpha = np.diff(warm_start.times_s) / warm_start.duration_s  # the previous plan's own mesh
        job.log.note("warm-started from a previous plan")
        return [job.attempt(meth, warm_start.duration_s, previous=warm_start, alpha=alpha, dense=False)]
    from planner.solve.moving import frozen_plans, plan_alpha

    plans = frozen_plans(job, method, starts)   # among moving obstacles: plans among them frozen
    if plans:   # a guess motion's timing puts the moving obstacles elsewhere: IPOPT may crawl for long
        job.log.note(f"started from {len(plans)} plan(s) among the moving obstacles frozen where they meet")
        return job.attempts(method, [{"T": p.duration_s, "previous": p, "alpha": plan_alpha(method, p)}
                                     for p in plans], dense=False, prepare=prepare)
    return job.attempts(method, [{"T": max(m.duration_s, 0.05), "amplitude": a, "motion": m}
                                 for m, a in job.guesses(starts)], dense=False, prepare=prepare)


def with_fallbacks(job, method: Collocation, attempts: list) -> list:
    """The attempts plus the fallback ladder's, when none converged."""
    if any(a.success for a in attempts):
        return attempts
    T_guess = max(job.first_motion().duration_s, 0.05)
    job.log.note(f"no start converged from the first guess (T = {T_guess:.3f} s); tried 1.5x duration guess")
    attempts = attempts + [job.attempt(method, 1.5 * T_guess, amplitude=a, dense=False) for a in orientation_offsets(2)]
    if not any(a.success for a in attempts) and method.intervals >= 8:
        coarse = method.scaled(0.5)
        job.log.note(f"tried a coarser mesh of {coarse.intervals} intervals")
        attempts = attempts + [job.attempt(coarse, T_guess, dense=False)]
    return attempts


def pick_best(attempts: list):
    """The shortest verified attempt, else the shortest converged one, else the first."""
    converged = [a for a in attempts if a.success]
    pool = [a for a in converged if a.check.verified] or converged or attempts
    return min(pool, key=lambda a: (not a.success, a.T))


def refine_mesh(att, robot) -> np.ndarray:
    """New mesh fractions: halve the intervals where the held control costs time.

    An interval is split when a state-dependent limit (traction or wheel speed) is active in it
    (>= 0.98 of the limit) and varies across it (the held control can use the limit only at one
    point of the interval), or when the control switches there (a jump of more than 20 % of its
    range to a neighbour). When nothing is flagged, every interval is split.
    """
    return refined(att, robot)[1]


def refined(att, robot) -> tuple[Collocation, np.ndarray]:
    """:func:`refine_mesh`'s mesh fractions and its method (each phase gains its split intervals)."""
    method = att.nlp.method
    flags = refine_flags(att, robot)
    alpha = []
    for a, f in zip(att.alpha, flags, strict=True):
        alpha += [a / 2, a / 2] if f else [a]
    counts = [c + int(flags[method.phase_of_interval == k].sum()) for k, c in enumerate(method.phase_counts)]
    return method.with_phases(counts), np.array(alpha)


def refine_flags(att, robot) -> np.ndarray:
    """The intervals :func:`refine_mesh` splits, shape (N,) bool."""
    sim, N, ppi = att.sim, att.intervals, att.ppi
    r_t = traction_ratios(robot, sim)
    r_w = np.abs(sim.wheel_speeds_rad_s).max(axis=1) / robot.wheel_speed_limit_rad_s
    r = np.maximum(r_t, r_w).reshape(N, ppi)
    flagged = (r.max(axis=1) >= 0.98) & (np.ptp(r, axis=1) > 0.005)
    U = att.values["U"] / att.nlp.model.u_scale
    jump = np.abs(np.diff(U, axis=0)).max(axis=1) > 0.4
    flagged[1:] |= jump
    flagged[:-1] |= jump
    if not flagged.any():
        flagged[:] = True
    return flagged


def rescaled(att, factor: float) -> tuple[Collocation, np.ndarray]:
    """``att``'s mesh with every phase's interval count times ``factor``, uniform within each phase
    at ``att``'s phase durations: the method and its mesh fractions, shape (N',)."""
    method = att.nlp.method.scaled(factor)
    durations = np.maximum(np.diff(att.phase_times_s), 1e-9)
    counts = np.asarray(method.phase_counts)
    return method, np.repeat(durations / counts, counts) / durations.sum()


#: How much finer each refinement mesh is than the one before.
REFINE_FACTOR = 2.0


def refine(job, best, method: Collocation, history: list):
    """Solve ``best`` on meshes twice as fine until the Richardson error estimate is small enough.

    Each mesh is warm-started from the previous one and backed off (:func:`back_off`); it is
    checked on the returned plan's dense grid. Refinement stops when
    :func:`duration_error_estimate` over the meshes solved is at most ``mesh_tolerance`` of the
    duration, or at ``max_intervals``. At least one mesh is solved (the estimate then rests on the
    two finest meshes, past the race).

    Parameters
    ----------
    job : Job
    best : Attempt
    method : Collocation
        Degree and scheme of the meshes.
    history : list
        ``(intervals, duration_s)`` of each mesh solved is appended here.

    Returns
    -------
    best : Attempt
    change : float
        The last relative change of the duration (``nan`` when no mesh was refined).
    """
    opts = job.options
    order = job.planner.convergence_order
    change = math.nan
    while True:
        meth, alpha = rescaled(best, REFINE_FACTOR)
        if meth.intervals > opts.max_intervals:
            job.log.note(f"refinement stopped at the {opts.max_intervals}-interval cap")
            break
        nxt = back_off(job, job.attempt(meth, best.T, warm=best, alpha=alpha, dense=False), method)
        if not nxt.success:
            job.log.note(f"refinement to {meth.intervals} intervals did not converge ({nxt.status}); "
                         f"kept {best.intervals}")
            break
        change = abs(nxt.T - best.T) / nxt.T
        history.append((nxt.intervals, nxt.T))
        if not nxt.check.verified:
            kept = best.rechecked(job)
            if kept.check.verified:
                job.log.note(f"the {meth.intervals}-interval solution failed the check; kept {best.intervals}")
                return kept, change
        best = nxt
        if duration_error_estimate(history, order)[0] <= opts.mesh_tolerance * best.T:
            break
    err = duration_error_estimate(history, order)[0]
    if not err <= opts.mesh_tolerance * best.T:
        job.log.note(f"error estimate {err:.4f} s still above {100 * opts.mesh_tolerance:.2f} % "
                     f"at {best.intervals} intervals")
    return best, change


def distinct(attempts: list, rel_tol: float = 1e-6) -> list:
    """The converged attempts with distinct durations (one per local optimum), shortest first."""
    out = []
    for a in sorted((a for a in attempts if a.success), key=lambda a: a.T):
        if not out or abs(a.T - out[-1].T) > rel_tol * a.T:
            out.append(a)
    return out


def race(job, attempts: list, factor: float):
    """Solve every distinct converged start on a mesh ``factor`` times finer; keep the shortest.

    The first mesh ranks close local optima poorly (on Table III with held voltages the start that
    was slowest on 40 intervals, by 0.01 %, was the fastest once refined), so each distinct start
    (durations apart by more than ``race_distinct``) within ``race_window`` of the fastest is
    re-solved, warm, on the race mesh before one is kept.
    The race is checked on the collocation grid only; the shortest converged leg goes on
    (verified ones first when they are within 0.5 % of it).

    Returns
    -------
    best : Attempt
    history : list of (int, float)
        The winner's meshes, from its first.
    """
    legs = []
    starts = distinct(attempts, job.options.race_distinct)
    window = (1.0 + job.options.race_window) * starts[0].T
    if len(starts) > 1 and starts[-1].T > window:
        job.log.note(f"{sum(a.T > window for a in starts)} of {len(starts)} distinct starts more than "
                     f"{100 * job.options.race_window:g} % slower than the fastest: not raced")
    for a in (a for a in starts if a.T <= window):
        leg = race_leg(job, a, factor)
        legs.append((leg, [(a.intervals, a.T), (leg.intervals, leg.T)]) if leg.success else (a, [(a.intervals, a.T)]))
    if len(legs) > 1:
        job.log.note(f"raced {len(legs)} distinct starts on ~{legs[0][0].intervals} intervals: "
                     + ", ".join(f"{h[-1][1]:.4f} s" for _, h in legs))
    fastest = min(leg[0].T for leg in legs)
    verified = [leg for leg in legs if leg[0].verified and leg[0].T <= 1.005 * fastest] or legs
    return min(verified, key=lambda leg: leg[0].T)


def race_leg(job, start, factor: float):
    """``start`` solved, warm, on a mesh ``factor`` times finer (checked on the collocation grid):
    one leg of :func:`race`. Kept on the start, so a leg solved ahead (:class:`StartsIdle`) is reused."""
    if factor not in start.race_legs:
        meth, alpha = rescaled(start, factor)
        start.race_legs[factor] = job.attempt(meth, start.T, warm=start, alpha=alpha, dense=False)
    return start.race_legs[factor]


class StartsIdle:
    """Work for the parent process while a forked process still solves a start (the ``idle`` of
    :func:`planner.solve.parallel.solve_all`): first the race and refinement meshes' NLPs and solvers
    (:meth:`Job.prepare_meshes <planner.solve.compiled.Job.prepare_meshes>`), then the race leg of the
    fastest start solved so far (:func:`race_leg`). Both are what the solve does next anyway, with
    the same inputs, so the plan does not change; a leg whose start turns out not to be raced (a
    faster start came in later) is work the idle core did for nothing.

    Parameters
    ----------
    job : Job
    method : Collocation
        The mesh of the starts.
    calls : list of SolveCall
        The starts' calls, in order.
    attempts : dict
        ``{index: Attempt}`` of the starts, filled here and by the caller (one Attempt per start).
    dense : bool
        The starts' check grid (:class:`~planner.solve.attempt.Attempt`).
    """

    def __init__(self, job, method: Collocation, calls: list, attempts: dict, dense: bool = False):
        self.job, self.method, self.calls, self.attempts, self.dense = job, method, calls, attempts, bool(dense)
        self.prepared = False

    def __call__(self, results: dict) -> bool:
        """Do one piece of work; False when there is nothing left to do with ``results``."""
        if not self.prepared:
            self.job.prepare_meshes(self.method)
            self.prepared = True
            return True
        for i, (sol, stats) in results.items():
            if i not in self.attempts:
                self.attempts[i] = self.calls[i].attempt(self.job, sol, stats, self.dense)
        factor = self.job.options.race_factor
        done = [a for a in self.attempts.values() if a.success]
        if not done:
            return False
        fastest = min(done, key=lambda a: a.T)
        if factor in fastest.race_legs:
            return False
        race_leg(self.job, fastest, factor)
        return True


def finish(job, best, method: Collocation):
    """``best`` checked on the dense grid; backed off there when only the coarser check passed."""
    dense = best.rechecked(job)
    if dense is best or dense.check.verified or not best.check.verified:
        return dense
    job.log.note(f"the dense check found {'; '.join(dense.check.reasons)}: backed off")
    return back_off(job, dense, method)


def observed_order(history, nominal: int) -> float:
    """The convergence order the last three meshes show, clipped to ``[1, nominal]``; ``nominal``
    with fewer than three meshes.

    With ``T(N) = T* + C N^-p``, ``p`` solves ``(M^-p - N^-p) / (N^-p - K^-p) = (T_M - T_N) / (T_N - T_K)``
    for meshes ``M < N < K`` (bisection). Changes of different signs or a ratio outside the
    range give 1 (the most cautious estimate).
    """
    pts = [(int(n), float(t)) for n, t in history]
    if len(pts) < 3 or not pts[-3][0] < pts[-2][0] < pts[-1][0]:
        return float(nominal)
    (m, tm), (n, tn), (k, tk) = pts[-3:]
    d1, d2 = tm - tn, tn - tk
    if d1 * d2 <= 0:
        return 1.0

    def ratio(p):
        return (m ** -p - n ** -p) / (n ** -p - k ** -p)

    target = d1 / d2
    lo, hi = 1.0, float(nominal)
    if target <= ratio(lo):
        return lo
    if target >= ratio(hi):
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ratio(mid) < target else (lo, mid)
    return 0.5 * (lo + hi)


def duration_error_estimate(history, order: int) -> tuple[float, float]:
    """Richardson's estimate of the last mesh's duration error, from its last two meshes.

    With ``T(N) = T* + C N^-p``, ``T* ~ T_N - (T_M - T_N) / ((N / M)^p - 1)`` for the last two
    meshes ``M < N``. ``p`` is the order the last three meshes show (:func:`observed_order`),
    never above ``order`` (2 for ramped voltages, 1 for held ones) nor below 1: a lower order gives
    a larger, more cautious estimate.

    Parameters
    ----------
    history : sequence of (int, float)
        ``(intervals, duration_s)`` of the meshes solved, in order.
    order : int
        The nominal convergence order.

    Returns
    -------
    error_s : float
        ``|T_N - T*|`` [s] (``nan`` with fewer than two distinct meshes).
    extrapolated_s : float
        ``T*`` [s].
    """
    pts = [(int(n), float(t)) for n, t in history]
    if len(pts) < 2 or pts[-1][0] <= pts[-2][0]:
        return math.nan, math.nan
    p = observed_order(pts, order)
    (m, tm), (n, tn) = pts[-2], pts[-1]
    err = (tm - tn) / ((n / m) ** p - 1.0)
    return abs(err), tn - err
