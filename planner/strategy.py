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
    points, the margin of that limit is tightened by the excess and the mesh re-solved (three
    rounds at most). A goal missed on re-simulation gets one re-solve on a twice finer mesh.
Race (:func:`race`)
    Every distinct converged start is refined to about ``race_intervals`` intervals (the coarse
    mesh ranks local optima poorly); the shortest verified one goes on.
Refinement (:func:`refine`, :func:`refine_mesh`)
    The kept solution is re-solved on meshes whose flagged intervals are halved until the duration
    changes by less than ``mesh_tolerance`` or ``max_intervals`` is reached.

Every step writes what it did to the job's :class:`SolveLog`; nothing is captured in closures.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .transcription import Collocation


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


def first_attempts(job, method: Collocation, starts: int, warm_start=None) -> list:
    """The multi-start on the first mesh, or one start from a previous plan (same robot and set)."""
    if _usable(job, warm_start):
        w = warm_start.solver
        meth = Collocation(w.intervals, w.degree, w.scheme)
        alpha = np.diff(warm_start.times_s) / warm_start.duration_s  # the previous plan's own mesh
        job.log.note("warm-started from a previous plan")
        return [job.attempt(meth, warm_start.duration_s, previous=warm_start, alpha=alpha)]
    return [job.attempt(method, max(m.duration_s, 0.05), amplitude=a, motion=m) for m, a in job.guesses(starts)]


def with_fallbacks(job, method: Collocation, attempts: list) -> list:
    """The attempts plus the fallback ladder's, when none converged."""
    if any(a.success for a in attempts):
        return attempts
    T_guess = max(job.first_motion().duration_s, 0.05)
    job.log.note(f"no start converged from the first guess (T = {T_guess:.3f} s); tried 1.5x duration guess")
    attempts = attempts + [job.attempt(method, 1.5 * T_guess, amplitude=a) for a in orientation_offsets(2)]
    if not any(a.success for a in attempts) and method.intervals >= 8:
        coarse = method.scaled(0.5)
        job.log.note(f"tried a coarser mesh of {coarse.intervals} intervals")
        attempts = attempts + [job.attempt(coarse, T_guess)]
    return attempts


def pick_best(attempts: list):
    """The shortest verified attempt, else the shortest converged one, else the first."""
    converged = [a for a in attempts if a.success]
    pool = [a for a in converged if a.check.verified] or converged or attempts
    return min(pool, key=lambda a: (not a.success, a.T))


def _finer_for_goal(job, att, method: Collocation):
    """One re-solve on a twice finer mesh when the re-simulation missed the goal or a waypoint, or
    crossed a segment limit or an obstacle between the collocation points."""
    c = att.check
    between = ("goal", "waypoint", "segment", "the footprint")
    if not any(r.startswith(between) for r in c.reasons) or att.intervals * 2 > job.options.max_intervals:
        return att
    finer = att.nlp.method.scaled(2)
    nxt = job.attempt(finer, att.T, warm=att, alpha=np.repeat(att.alpha_used / 2, 2), margins=att.margins)
    job.log.note(f"goal missed on re-simulation ({'; '.join(c.reasons)}): re-solved on {finer.intervals} intervals")
    return nxt if nxt.success and nxt.check.verified else att


def tightened_margins(job, att):
    """Margins with each limit found exceeded between points tightened by its excess (+0.1 %); or None.

    A limit counts as exceeded when the check finds it above the problem's own reserve by more
    than the ratio tolerance (``(1 - margin) * 1.005``), so that the user's margins hold between
    the collocation points too.
    """
    c, m = att.check, att.margins
    tol = job.options.tolerances.ratio
    over = {"traction": c.max_traction_ratio, "wheel_speed": c.max_wheel_speed_ratio}
    user = job.problem.planner.margins
    kept = {"traction": 1.0 - user.friction, "wheel_speed": 1.0 - user.wheel_speed}
    limits = job.cset.checked_limits
    if not any(over[k] > tol * kept[k] for k in over if k in limits):
        return None
    new = m
    for name, field in (("traction", "friction"), ("wheel_speed", "wheel_speed")):
        if name in limits and over[name] > tol * kept[name]:
            allowed = 1.0 - getattr(m, field)
            new = dataclasses.replace(new, **{field: 1.0 - allowed / (over[name] / kept[name]) + 0.001})
    return new


def back_off(job, att, method: Collocation):
    """Re-solve with the limits the check found exceeded between grid points tightened (<= 3 rounds).

    Also when the plan is verified but eats into the problem's own margins between points; a
    verified plan is never traded for an unverified one.
    """
    for _ in range(3):
        if not att.success:
            return att
        new = tightened_margins(job, att)
        if new is None:  # nothing crossed between points, or the mesh is too coarse for the dynamics
            return att if att.check.verified else _finer_for_goal(job, att, method)
        c = att.check
        job.log.note(f"back-off: re-solved {att.intervals} intervals with margins {new} (check found traction "
                     f"{c.max_traction_ratio:.4f}, wheel speed {c.max_wheel_speed_ratio:.4f})")
        nxt = job.attempt(att.nlp.method, att.T, warm=att, alpha=att.alpha_used, margins=new)
        if not nxt.success or (att.check.verified and not nxt.check.verified):
            return att
        att = nxt
    return att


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
    r_t = np.abs(sim.traction_N).max(axis=1) / robot.traction_limit_N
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


def refine(job, best, method: Collocation, history: list, until_intervals: int | None = None):
    """Refine the mesh of ``best`` until the duration settles.

    Parameters
    ----------
    job : Job
    best : Attempt
    method : Collocation
        Degree and scheme of the meshes.
    history : list
        ``(intervals, duration_s)`` of each mesh solved is appended here.
    until_intervals : int, optional
        Also stop once the mesh has at least 90 % of this many intervals (a race's first leg).

    Returns
    -------
    best : Attempt
    change : float
        The last relative change of the duration (``nan`` when no mesh was refined).
    """
    opts = job.options
    change = math.nan
    while until_intervals is None or best.intervals < 0.9 * until_intervals:
        meth, alpha = refined(best, job.robot)
        if len(alpha) > opts.max_intervals:
            job.log.note(f"refinement stopped at the {opts.max_intervals}-interval cap")
            break
        nxt = back_off(job, job.attempt(meth, best.T, warm=best, alpha=alpha), method)
        if not nxt.success:
            job.log.note(f"refinement to {meth.intervals} intervals did not converge ({nxt.status}); "
                         f"kept {best.intervals}")
            break
        change = abs(nxt.T - best.T) / nxt.T
        history.append((nxt.intervals, nxt.T))
        if not nxt.check.verified and best.check.verified:
            job.log.note(f"the {meth.intervals}-interval solution failed the check; kept {best.intervals}")
            break
        best = nxt
        if change < opts.mesh_tolerance:
            break
    if until_intervals is None and not math.isnan(change) and change >= opts.mesh_tolerance:
        job.log.note(f"mesh change {100 * change:.2f} % still above {100 * opts.mesh_tolerance:.1f} % "
                     f"at {best.intervals} intervals")
    return best, change


def distinct(attempts: list, rel_tol: float = 1e-6) -> list:
    """The converged attempts with distinct durations (one per local optimum), shortest first."""
    out = []
    for a in sorted((a for a in attempts if a.success), key=lambda a: a.T):
        if not out or abs(a.T - out[-1].T) > rel_tol * a.T:
            out.append(a)
    return out


def race(job, attempts: list, method: Collocation, until_intervals: int):
    """Refine every distinct converged start to about ``until_intervals`` intervals; keep the best.

    The coarse mesh ranks local optima poorly (on Table III the start that is slowest on 40
    intervals is the fastest once refined), so the starts race through the cheap meshes first.

    Returns
    -------
    best : Attempt
    history : list of (int, float)
        The winner's meshes, from its first.
    """
    legs = []
    for a in distinct(attempts):
        a = back_off(job, a, method)
        history = [(a.intervals, a.T)]
        if a.success:
            a, _ = refine(job, a, method, history, until_intervals)
        legs.append((a, history))
    if len(legs) > 1:
        job.log.note(f"raced {len(legs)} distinct starts to ~{until_intervals} intervals: "
                     + ", ".join(f"{h[-1][1]:.4f} s" for _, h in legs))
    verified = [leg for leg in legs if leg[0].verified] or legs
    return min(verified, key=lambda leg: leg[0].T)


def duration_error_estimate(history, order: int) -> tuple[float, float]:
    """Richardson's estimate of the last mesh's duration error, from its last two meshes.

    With ``T(N) = T* + C N^-p`` (``p`` the observed convergence order: 2 for ramped voltages, 1 for
    held ones), ``T* ~ T_N - (T_M - T_N) / ((N / M)^p - 1)`` for the last two meshes ``M < N``.

    Parameters
    ----------
    history : sequence of (int, float)
        ``(intervals, duration_s)`` of the meshes solved, in order.
    order : int

    Returns
    -------
    error_s : float
        ``T_N - T*`` [s] (``nan`` with fewer than two distinct meshes).
    extrapolated_s : float
        ``T*`` [s].
    """
    pts = [(int(n), float(t)) for n, t in history]
    if len(pts) < 2 or pts[-1][0] <= pts[-2][0]:
        return math.nan, math.nan
    (m, tm), (n, tn) = pts[-2], pts[-1]
    err = (tm - tn) / ((n / m) ** order - 1.0)
    return abs(err), tn - err
