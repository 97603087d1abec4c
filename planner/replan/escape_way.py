"""The way out of the circles a start is inside (:mod:`planner.replan.escape`): the reference's
direction, searched among :data:`~planner.replan.escape_reference.DIRECTIONS` directions and those away
from each circle's centre, and the chosen reference's tables (the exit times and the check's
allowances): :func:`plan_escape`."""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.errors import InfeasibleProblem
from planner.replan.escape_reference import (
    CHECK_SHARE,
    DIRECTIONS,
    EPS_M,
    HORIZON_S,
    MIN_CENTRE_DISTANCE_M,
    SEARCH_STEP_S,
    STEP_S,
    Escape,
)

__all__ = ["plan_escape"]


def _directions(away) -> np.ndarray:
    ang = np.linspace(0.0, 2 * np.pi, DIRECTIONS, endpoint=False)
    W = [np.asarray(away, float), np.column_stack([np.cos(ang), np.sin(ang)])]
    mean = np.sum(away, axis=0)
    if np.hypot(*mean) > 1e-9:
        W.insert(1, (mean / np.hypot(*mean))[None])
    return np.vstack(W)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class _References:
    """The references of one start along any directions: ``q(t) = p0 + v0 t + a_ref w t^2 / 2``.

    Attributes
    ----------
    circles : tuple of EscapeCircle
    p0, v0 : ndarray, shape (2,)
        The start's position and world velocity.
    acceleration_m_s2 : float
        ``a_ref``.
    rho : ndarray, shape (m, 1, 1)
        Each circle's radius plus the footprint's [m].
    margin_m : float
        The NLP's safety distance ``s`` [m].
    """

    circles: tuple
    p0: np.ndarray
    v0: np.ndarray
    acceleration_m_s2: float
    rho: np.ndarray
    margin_m: float

    def overlaps(self, W, t) -> np.ndarray:
        """(m, D, n): the references' overlaps at times t [m]."""
        P = self.p0 + self.v0 * t[None, :, None] + 0.5 * self.acceleration_m_s2 * W[:, None, :] * (t * t)[None, :, None]
        return self.rho - np.stack([np.hypot(*(P - c.obstacle.center_at(t)[None]).transpose(2, 0, 1))
                                    for c in self.circles])

    def exits(self, A) -> np.ndarray:
        """(m, D) steps after the last with the relaxed rows acting; len(t): never out."""
        n = A.shape[-1]
        last = n - 1 - np.argmax((A > -(self.margin_m + EPS_M))[:, :, ::-1], axis=2)
        return np.where(last >= n - 1, n, last + 1)


def _away(problem, circles, p0) -> list:
    """The unit directions from each circle's centre to the start.

    Raises
    ------
    InfeasibleProblem
        The start's centre on a circle's centre (no way out is defined).
    """
    name = problem.name
    R = problem.robot.footprint_radius_m
    away = []
    for c in circles:
        d = p0 - np.asarray(c.obstacle.center, float)
        if np.hypot(*d) < MIN_CENTRE_DISTANCE_M:
            raise InfeasibleProblem(
                f"{name}: the start ({p0[0]:.3f}, {p0[1]:.3f}) m is inside {c.name} inflated by the footprint "
                f"radius {R:.3f} m, on its centre: no way out is defined; move the start or the obstacle",
                {"where": "start", "obstacle": c.name, "clearance_m": -c.depth_m})
        away.append(d / np.hypot(*d))
    return away


def _chosen_direction(refs: _References, W, depth, speed_m_s: float, name: str, names: str) -> int:
    """The index in ``W`` (D, 2) of the reference direction out of every circle (``depth`` (m, 1):
    the start's depths) on the search's coarse grid (:func:`plan_escape`).

    Raises
    ------
    InfeasibleProblem
        No direction out of every circle (and staying out) within :data:`HORIZON_S` at most at
        ``speed_m_s`` (or the start's speed, if faster), or only ones that pass within
        :data:`MIN_CENTRE_DISTANCE_M` of a centre.
    """
    v0, acceleration_m_s2, rho = refs.v0, refs.acceleration_m_s2, refs.rho
    t = np.arange(0.0, HORIZON_S + 0.5 * SEARCH_STEP_S, SEARCH_STEP_S)    # the search, on a coarse grid
    n = len(t)
    A = refs.overlaps(W, t)
    k_out = refs.exits(A)
    worst = k_out.max(axis=0)                                                # (D,)
    speed = np.hypot(*(v0[None] + acceleration_m_s2 * W * t[np.minimum(worst, n - 1)][:, None]).T)
    inside = A > -(refs.margin_m + EPS_M)
    closest = np.where(inside, rho - A, np.inf).min(axis=(0, 2))             # (D,) nearest a centre, inside
    ok = (worst < n) & (speed <= max(speed_m_s, float(np.hypot(*v0)))) & (closest >= MIN_CENTRE_DISTANCE_M)
    if not ok.any():
        raise InfeasibleProblem(
            f"{name}: the start is inside {names} and no escape at {acceleration_m_s2:.2f} m/s^2 in any direction "
            f"is out of it within {HORIZON_S:g} s at most at {speed_m_s:.2f} m/s and stays out (the obstacle "
            "keeps up with the robot or runs over it); move the start or the obstacle",
            {"where": "start", "obstacle": names})
    deeper = np.where(inside, A, -np.inf).max(axis=2) - depth               # (m, D): beyond the start's depth
    peak = np.where(inside, A, -np.inf).max(axis=(0, 2))                     # (D,) the deepest it gets
    # one that works; deeper than the start into no circle if it can, then out soonest; when every one
    # goes deeper (the start moves in), the least deep, then out soonest
    forced_any = (deeper > 1e-9).any(axis=0)
    first = np.where(forced_any, peak, worst * SEARCH_STEP_S)
    return int(np.lexsort((np.where(forced_any, worst, peak), first, forced_any, ~ok))[0])


def _tables(refs: _References, W, d: int, depth):
    """The chosen reference's (``W[d]``) tables on the fine grid: ``(t, allowance table (m, n),
    nlp_exit_s, exit_s)`` (:class:`~planner.replan.escape_reference.Escape`)."""
    p0, v0, acceleration_m_s2, rho, margin_m = refs.p0, refs.v0, refs.acceleration_m_s2, refs.rho, refs.margin_m
    t = np.arange(0.0, HORIZON_S + 0.5 * STEP_S, STEP_S)                   # its tables, on the fine grid
    n = len(t)
    A = refs.overlaps(W[d:d + 1], t)[:, 0]                                   # (m, n): the NLP's reference
    k_out = refs.exits(A[:, None])[:, 0]
    forced = np.where(A > -(margin_m + EPS_M), A, -np.inf).max(axis=1) > depth[:, 0] + 1e-9
    # the check's reference: the same direction at CHECK_SHARE of the acceleration (deeper, later out)
    Q = p0 + v0 * t[:, None] + 0.5 * CHECK_SHARE * acceleration_m_s2 * W[d] * (t * t)[:, None]
    table = np.empty((len(refs.circles), n))
    nlp_exits, exits_s = [], []
    for i, c in enumerate(refs.circles):
        a = np.maximum(rho[i, 0, 0] - np.hypot(*(Q - c.obstacle.center_at(t)).T), A[i])   # never below the NLP's
        inside_i = a > -(margin_m + EPS_M)
        k = int(n - np.argmax(inside_i[::-1])) if inside_i.any() else 0     # after the last step inside
        k = min(max(k, int(k_out[i])), n - 1)
        kp = int(np.argmax(a[:k + 1]))                                       # its largest value, up to the exit
        a[kp:k + 1] = np.maximum.accumulate(a[kp:k + 1][::-1])[::-1]         # non-increasing after it
        if not forced[i]:              # the NLP's reference is never deeper than the start: nor is the allowance
            a = np.minimum(a, c.depth_m)
        table[i] = a
        exits_s.append(float(t[k]))
        nlp_exits.append(float(t[min(int(k_out[i]), n - 1)]))
    return t, table, nlp_exits, exits_s


def plan_escape(problem, circles, acceleration_m_s2: float, speed_m_s: float, margin_m: float) -> Escape:
    """The :class:`Escape` of ``problem.start`` from ``circles`` (:func:`overlapped_circles`).

    Raises
    ------
    InfeasibleProblem
        The start's centre on a circle's centre (no way out is defined), no acceleration to get out
        with, or no reference direction out of every circle (and staying out) within
        :data:`HORIZON_S` at most at ``speed_m_s`` (or the start's speed, if faster), or only ones
        that pass within :data:`MIN_CENTRE_DISTANCE_M` of a centre; naming the circle(s).
    """
    name = problem.name
    R = problem.robot.footprint_radius_m
    p0 = np.asarray(problem.start.pose[:2], float)
    v0 = np.asarray(problem.start.velocity[:2], float)
    names = ", ".join(c.name for c in circles)
    away = _away(problem, circles, p0)
    if not acceleration_m_s2 > 0:
        raise InfeasibleProblem(f"{name}: the start is inside {names} and the robot has no acceleration to "
                                "get out with at the start's velocity", {"where": "start", "obstacle": names})
    W = _directions(np.array(away))
    rho = np.array([c.obstacle.radius_m + R for c in circles])[:, None, None]
    depth = np.array([c.depth_m for c in circles])[:, None]
    refs = _References(circles=circles, p0=p0, v0=v0, acceleration_m_s2=acceleration_m_s2, rho=rho,
                       margin_m=margin_m)
    d = _chosen_direction(refs, W, depth, speed_m_s, name, names)
    t, table, nlp_exits, exits_s = _tables(refs, W, d, depth)
    return Escape(circles=tuple(circles), start_m=p0, start_velocity_m_s=v0, direction=W[d],
                  acceleration_m_s2=float(acceleration_m_s2), nlp_exit_s=tuple(nlp_exits), exit_s=tuple(exits_s),
                  footprint_radius_m=float(R), margin_m=float(margin_m), grid_s=t, allowance_table_m=table)
