"""The local back-off: limits found crossed between the collocation points, tightened where they
were crossed (see :mod:`planner.solve.strategy`, "Back-off").

:func:`back_off` re-solves an attempt with the limits the check found exceeded between points
tightened in the intervals where they were (:func:`tightened_scales`; through the margins for a
limit without per-interval rows, :func:`tightened_margins`) and the obstacle rows pushed out where
the footprint clipped an obstacle (:func:`tightened_clearance`); a plan still unverified gets one
re-solve on a twice finer mesh, backed off in its turn.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.ocp.transcription import Collocation
from planner.problem.layout import CircleObstacle, PolygonObstacle

__all__ = ["back_off", "tightened_clearance", "tightened_margins", "tightened_scales", "tightened_slots"]


def _bulged(job, att) -> bool:
    """Whether the check found something that bulges between the collocation points and shrinks
    with the interval: the goal or a waypoint missed, the footprint on an obstacle, a point-at
    limit, or a checked limit that is not exact between points exceeded."""
    c = att.check
    tol = job.options.tolerances.ratio
    if any(r.startswith(("goal", "waypoint", "segment", "the footprint")) for r in c.reasons):
        return True
    for k in job.constraints:
        e = c.limits.get(getattr(k, "label", None))
        if e is not None and e.checked and e.ratio > tol and not k.exact_between_points:
            return True
    return False


def _finer_for_goal(job, att, method: Collocation):
    """One re-solve on a twice finer mesh when the re-simulation missed the goal or a waypoint, or
    crossed a limit or an obstacle between the collocation points (what bulges between points
    shrinks with the interval); that mesh is backed off in its turn (once: it goes no finer)."""
    c = att.check
    if not _bulged(job, att) or att.intervals * 2 > job.options.max_intervals:
        return att
    finer = att.nlp.method.scaled(2)
    nxt = job.attempt(finer, att.T, warm=att, alpha=np.repeat(att.alpha_used / 2, 2), margins=att.margins,
                      dense=att.dense)
    job.log.note(f"unverified after the back-off ({'; '.join(c.reasons)}): re-solved on {finer.intervals} intervals")
    if nxt.success and not nxt.check.verified:
        nxt = back_off(job, nxt, method, finer=False)
    return nxt if nxt.success and nxt.check.verified else att


def _kept(job, limit) -> float:
    """The fraction of ``limit`` the problem's own margins keep (1 for a limit without a margin)."""
    return 1.0 - getattr(job.problem.settings.margins, limit.margin) if limit.margin else 1.0


def _exceeded(job, att) -> dict:
    """``{limit name: (per-interval check ratio (N,), kept fraction, power)}`` of each checked limit
    found above the problem's own reserve by more than the ratio tolerance somewhere; ``power``: of
    the ratio in the limit's rows. A limit on one segment counts on that segment's intervals only;
    limits sharing a name share one row of factors (the larger ratio counts)."""
    sim, N = att.sim, att.intervals
    tol = job.options.tolerances.ratio
    starts = att.nlp.method.phase_starts
    out = {}
    for c in job.constraints:   # every planned limit that measures itself is checked
        r = c.ratios(job.robot, sim, att.phase_times_s)
        if r is None:
            continue
        r = r.reshape(N, -1).max(axis=1)
        if c.phase is not None:
            a, b = int(starts[c.phase]), int(starts[c.phase + 1])
            r = np.where((np.arange(N) >= a) & (np.arange(N) < b), r, 0.0)
        kept = _kept(job, c)
        if r.max() > tol * kept:
            prev = out.get(c.name)
            out[c.name] = (r if prev is None else np.maximum(prev[0], r), kept, c.ratio_power)
    return out


def _rows_per_interval(nlp) -> set:
    """Names of the limits a local back-off can tighten in ``nlp``: those with rows per mesh interval,
    and the box limits that read their per-interval factors themselves (the segment turn rate)."""
    return ({b.constraint.name for b in nlp.blocks if b.intervals is not None}
            | {c.name for c in nlp.constraints if c.reads_interval_scale})


def tightened_margins(job, att, limits=None):
    """Margins with each limit found exceeded between points tightened by its excess (+0.1 %); or None.

    A limit counts as exceeded when the check finds it above the problem's own reserve by more
    than the ratio tolerance (``(1 - margin) * 1.005``), so that the user's margins hold between
    the collocation points too. Only limits with a margin (:attr:`Constraint.margin`) are
    tightened this way. ``limits``: the names to consider (default: all).
    """
    c, m = att.check, att.margins
    tol = job.options.tolerances.ratio
    over = {}   # margin field -> (ratio, kept)
    for k in job.constraints:
        e = c.limits.get(getattr(k, "label", None))
        if not k.margin or e is None or not e.checked or (limits is not None and k.name not in limits):
            continue
        kept = _kept(job, k)
        if e.ratio > tol * kept and e.ratio > over.get(k.margin, (0.0,))[0]:   # a shared margin: the worse counts
            over[k.margin] = (e.ratio, kept)
    if not over:
        return None
    new = m
    for field, (ratio, kept) in over.items():
        allowed = 1.0 - getattr(m, field)
        new = dataclasses.replace(new, **{field: 1.0 - allowed / (ratio / kept) + 0.001})
    return new


def _with_neighbours(f: np.ndarray, tighter) -> None:
    """Give each interval's neighbours its factor where that is ``tighter`` (``np.minimum`` for
    upper bounds, ``np.maximum`` for lower ones), in place: the interval before ends at its start."""
    f[:-1] = tighter(f[:-1], f[1:])
    f[1:] = tighter(f[1:], f[:-1].copy())


def tightened_scales(job, att, exceeded: dict | None = None):
    """Per-interval factors on the limits found exceeded between points, or None.

    In each interval where the check finds a limit above the problem's own reserve ``kept`` by more
    than the ratio tolerance, that interval's factor ``s_k`` and its neighbours' (the interval
    before ends at its start) are multiplied by ``kept / r_k - 0.001``, at least 0.1 (``r_k`` the
    interval's largest ratio on the check grid): the limit is tightened where the plan bulges between the collocation
    points, not along the whole plan. Limits whose rows the NLP
    does not hold per interval (the ``cones`` set) are left to :func:`tightened_margins`.
    ``exceeded``: :func:`_exceeded` of ``att`` when already computed.
    """
    N = att.intervals
    old = att.interval_scale or {}
    local = _rows_per_interval(att.nlp)
    new, changed = dict(old), False
    for name, (r, kept, power) in (_exceeded(job, att) if exceeded is None else exceeded).items():
        if name not in local:
            continue
        over = r > job.options.tolerances.ratio * kept
        # at most a tenfold tightening per round: a factor must stay positive (a ratio may be inf,
        # e.g. the traction of a wheel whose load the acceleration took away between points)
        f = np.where(over, np.maximum((kept / np.maximum(r, 1e-12)) ** power - 0.001, 0.1), 1.0)
        _with_neighbours(f, np.minimum)
        new[name], changed = np.array(old.get(name, np.ones(N)), float) * f, True
    return new if changed else None


def _pushed_out(c: np.ndarray, rho, m: float, old) -> np.ndarray:
    """Per-interval factors on an obstacle row's lower bound ``d^2 / rho^2 >= 1``: where the
    footprint's clearance ``c`` (N,) [m] is negative inside an interval, ``(1 + (m - c) / rho)^2``
    for it and its neighbours (the margin ``m`` [m] then holds between the points too), else 1;
    times the attempt's factors ``old`` ((N,) or None)."""
    f = np.where(c < 0, (1.0 + (m - c) / rho) ** 2, 1.0)
    _with_neighbours(f, np.maximum)
    return np.array(old if old is not None else np.ones(len(c)), float) * f


#: The obstacle rows a local back-off can push out, and the obstacles they keep out.
_CLEARANCE_ROWS = (("obstacle_circle", CircleObstacle), ("obstacle_polygon", PolygonObstacle))


def tightened_clearance(job, att) -> dict:
    """Per-interval factors (>= 1) on the lower bounds of the obstacle rows where the footprint
    clips an obstacle between the collocation points; ``{}`` when it nowhere does.

    The rows keep the footprint ``obstacle_margin_m`` (``m``) off each obstacle at the collocation
    points; where the check finds the clearance ``c_k < 0`` inside interval ``k``, the plan dips by
    ``m - c_k`` between them. That interval's and its neighbours' rows are pushed out by the dip:
    a row ``d^2 / rho^2 >= 1`` (``rho``: the nearest obstacle's radius plus the footprint and
    ``m``; a polygon's edge rows ``rho = R + m``) gets the lower bound ``(1 + (m - c_k) / rho)^2``,
    so that the margin holds between the points too. All obstacles of a kind share one factor per
    interval (the others are far away where one is clipped). Multiplies the attempt's own factors.
    A moving obstacle is measured where it stands at each grid point's time.
    """
    from planner.field.geometry import _obstacle_distances  # field problems only (shapely)

    obstacles = job.layout.obstacles
    if not obstacles:
        return {}
    N, R, m = att.intervals, job.robot.footprint_radius_m, job.options.obstacle_margin_m
    xy = att.sim.states[:, :2]
    old = att.interval_scale or {}
    out = {}
    for name, kind in _CLEARANCE_ROWS:
        obs = [o for o in obstacles if isinstance(o, kind)]
        if not obs:
            continue
        t = att.sim.t_s if job.layout.moving_obstacles else None
        c = (_obstacle_distances(xy, obs, t) - R).reshape(N, -1, len(obs)).min(axis=1)   # (N, n_obs)
        nearest = c.argmin(axis=1)
        ck = c[np.arange(N), nearest]
        if not (ck < 0).any():
            continue
        rho = np.array([(o.radius_m if kind is CircleObstacle else 0.0) + R + m for o in obs])[nearest]
        out[name] = _pushed_out(ck, rho, m, old.get(name))
    return out


def tightened_slots(job, att) -> dict:
    """Per-interval factors (>= 1) on each obstacle slot's rows (the re-planner's circles given per
    solve, :class:`~planner.ocp.field_limits.ObstacleSlot`) where the footprint clips its circle
    between the constraint points; ``{}`` when it nowhere does.

    As :func:`tightened_clearance`, one circle at a time: where the check finds the footprint's
    clearance from slot ``k``'s circle (where it stands at each grid point's time) ``c < 0`` inside
    an interval, that interval's and its neighbours' rows ``d^2 / rho^2 >= 1`` get the lower bound
    ``(1 + (m - c) / rho)^2``, ``rho`` the circle's radius plus the footprint and the margin ``m``.
    Keys ``obstacle_slot[k]`` (:attr:`~planner.ocp.limits.Constraint.scale_key`); the circles a
    start escapes from (``job.escape``) are measured by their own rule and left alone. Multiplies
    the attempt's own factors.
    """
    circles = tuple(getattr(job, "slotted", ()))
    if not circles:
        return {}
    escaping = getattr(job, "escape", None)
    skip = {c.index for c in escaping.circles} if escaping is not None else set()
    layout_index = [j for j, o in enumerate(job.layout.obstacles) if isinstance(o, CircleObstacle)]
    N, R, m = att.intervals, job.robot.footprint_radius_m, job.options.obstacle_margin_m
    t = np.asarray(att.sim.t_s, float)
    xy = np.asarray(att.sim.states, float)[:, :2]
    old = att.interval_scale or {}
    out = {}
    for k, ob in enumerate(circles):
        if layout_index[k] in skip:
            continue
        c = (np.hypot(*(xy - ob.center_at(t)).T) - ob.radius_m - R).reshape(N, -1).min(axis=1)   # (N,)
        if not (c < 0).any():
            continue
        key = f"obstacle_slot[{k}]"
        out[key] = _pushed_out(c, ob.radius_m + R + m, m, old.get(key))
    return out


def back_off(job, att, method: Collocation, finer: bool = True):
    """Re-solve with the limits the check found exceeded between grid points tightened (<= 3 rounds).

    Tightened in the intervals where they were exceeded (:func:`tightened_scales`), else (a limit
    without per-interval rows) through its margin (:func:`tightened_margins`). Also when the plan
    is verified but eats into the problem's own margins between points; a verified plan is never
    traded for an unverified one. A plan still unverified then gets one re-solve on a twice finer
    mesh, itself backed off (``finer``; :func:`_finer_for_goal`).
    """
    for _ in range(3):
        if not att.success:
            return att
        exceeded = _exceeded(job, att)
        scale = tightened_scales(job, att, exceeded)
        clear = tightened_clearance(job, att)
        if clear:
            scale = {**(scale if scale is not None else (att.interval_scale or {})), **clear}
        new = tightened_margins(job, att, limits=set(exceeded) - _rows_per_interval(att.nlp))
        if scale is None and new is None:  # nothing crossed between points, or the mesh is too coarse
            return att if att.check.verified or not finer else _finer_for_goal(job, att, method)
        c = att.check
        tight = ", ".join(f"{k} in {int((v != 1).sum())} intervals ({'up' if k in clear else 'down'} to "
                          f"{(v.max() if k in clear else v.min()):.4f})" for k, v in (scale or {}).items()
                          if k in clear or k in exceeded)
        job.log.note(f"back-off: re-solved {att.intervals} intervals with " + (tight or f"margins {new}")
                     + f" (check found {', '.join(f'{k} {v.ratio:.4f}' for k, v in c.limits.items() if v.checked)})")
        nxt = job.attempt(att.nlp.method, att.T, warm=att, alpha=att.alpha_used, margins=new or att.margins,
                          dense=att.dense, interval_scale=scale if scale is not None else att.interval_scale)
        if not nxt.success or (att.check.verified and not nxt.check.verified):
            return att
        att = nxt
    return att if att.check.verified or not finer else _finer_for_goal(job, att, method)
