"""Waypoints and time windows: reaching a waypoint at its phase boundary (:class:`WaypointLimit`)
and arriving at a waypoint or the goal within a window (:class:`ArrivalWindow`, one row on the
arrival time). Their numbers may be the solve's (:attr:`Boundary.waypoints
<planner.ocp.constraint.Boundary.waypoints>`). Re-exported by :mod:`planner.ocp.field_limits`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from planner.ocp.constraint import Constraint, Where
from planner.problem.layout import TimeWindow, Waypoint
from planner.robot.model import HEADING, POSITION, TWIST

__all__ = ["ArrivalWindow", "WaypointLimit"]


class ArrivalWindow(Constraint):
    """Reach a waypoint (or the goal) within a time window: ``not_before_s <= t <= not_after_s``.

    One row, the arrival time [s]: the sum of the interval lengths before the waypoint's mesh point.
    An open side is an infinite bound, so a window given per solve (:attr:`Boundary.waypoints
    <planner.ocp.limits.Boundary.waypoints>`) may open, close or move on the same NLP.

    Parameters
    ----------
    waypoint : int or None
        The phase boundary (1 = the first waypoint); ``None``: the goal.
    window : TimeWindow
        The window when the solve gives no waypoints of its own (and always at the goal).
    """

    name = "time_window"
    uses_control = False
    uses_time = True

    def __init__(self, waypoint: int | None, window: TimeWindow):
        self.waypoint = None if waypoint is None else int(waypoint)
        self.where = Where.GOAL if waypoint is None else Where.WAYPOINT
        self.window = window

    @property
    def label(self) -> str:
        return "goal_time_window" if self.waypoint is None else f"time_window[{self.waypoint}]"

    def expression(self, model, x, u, t=0.0):
        return ca.vertcat(t)

    def current(self, boundary) -> TimeWindow:
        """The window of this solve: its waypoint's in ``boundary.waypoints`` when given, else its own."""
        waypoints = getattr(boundary, "waypoints", ())
        if self.waypoint is None or not waypoints:
            return self.window
        return waypoints[self.waypoint - 1].window

    def bounds(self, boundary, m):
        w = self.current(boundary)
        return (np.array([-np.inf if w.not_before_s is None else w.not_before_s]),
                np.array([np.inf if w.not_after_s is None else w.not_after_s]))


class WaypointLimit(Constraint):
    """Reach a waypoint at the boundary where phase ``waypoint`` starts.

    Bounds fix what is exact: the position (without a tolerance), the heading when given, the
    body velocity and turn rate when ``stop``, the body velocity when the world velocity and the
    heading are both given. Rows carry the rest: ``|p - w|^2 <= tol^2`` for a tolerance, and the
    world velocity ``R(phi) v_body`` when it is given but the heading is free.

    With ``per_solve`` the waypoint's numbers are the solve's (:attr:`Boundary.waypoints
    <planner.ocp.limits.Boundary.waypoints>`, the re-planner's moving waypoints) and the rows are
    always there: the distance row ``|p - theta|^2 <= tol^2`` with its centre ``theta`` two NLP
    parameters (:attr:`parameters`), and the world-velocity rows. A row the solve's waypoint does
    not need is free (infinite bounds: a tolerance 0 fixes the position by bounds instead; a stop
    or a velocity with a given heading fixes the body velocity by bounds), so the position,
    tolerance, heading, stop, velocity and window may all change from solve to solve on one NLP.

    Parameters
    ----------
    waypoint : int
        The phase boundary (1 = the first waypoint).
    point : Waypoint
        The waypoint (without ``per_solve``, the one of every solve; with it, the one of a solve
        whose boundary gives none).
    per_solve : bool
        Read the waypoint of each solve from ``boundary.waypoints`` (default False: ``point``,
        and a different one in ``boundary.waypoints`` is a ``ValueError``).
    """

    name = "waypoint"
    where = Where.WAYPOINT

    def __init__(self, waypoint: int, point: Waypoint, per_solve: bool = False):
        self.waypoint = int(waypoint)
        self.point = point
        self.per_solve = bool(per_solve)
        #: the distance row's centre ``(x, y)`` [m] when the waypoints are the solve's
        self.parameters = 2 if self.per_solve else 0

    def current(self, boundary) -> Waypoint:
        """The waypoint of this solve: ``boundary.waypoints[waypoint - 1]`` when given, else :attr:`point`.

        Raises
        ------
        ValueError
            Without ``per_solve``, a waypoint in ``boundary.waypoints`` that is not :attr:`point`
            (its numbers are built into this NLP's rows).
        """
        waypoints = getattr(boundary, "waypoints", ())
        if not waypoints:
            return self.point
        w = waypoints[self.waypoint - 1]
        if not self.per_solve and w != self.point:
            raise ValueError(f"waypoint {self.waypoint}: {w!r} given to an NLP built for {self.point!r} "
                             "(WaypointLimit(..., per_solve=True) reads the waypoints of each solve)")
        return w

    @staticmethod
    def _velocity_by_rows(p: Waypoint) -> bool:
        """A world velocity to meet with the heading free: with the body velocity in the state, bounds
        cannot fix it (rows do)."""
        return not p.stop and p.velocity_world is not None and p.phi_rad is None

    def _velocity_rows(self, model) -> bool:
        """Whether the NLP has the world-velocity rows (with ``per_solve``: always, free when unused)."""
        return not model.world_velocity_in_state and (self.per_solve or self._velocity_by_rows(self.point))

    def _distance_row(self) -> bool:
        return self.per_solve or self.point.tolerance_m > 0

    def expression(self, model, x, u, t=0.0, theta=None):
        rows = []
        if self._distance_row():
            center = theta[0:2] if theta is not None else ca.DM(self.point.position)
            rows.append(ca.sumsqr(x[POSITION] - center))
        if self._velocity_rows(model):
            rows.append(model.world_velocity_expr(x)[:2])
        return ca.vertcat(*rows) if rows else None

    def parameter_values(self, boundary) -> np.ndarray:
        """The distance row's centre ``(x, y)`` [m] of this solve's waypoint."""
        return np.array(self.current(boundary).position, float)

    def bounds(self, boundary, m):
        w = self.current(boundary)
        lo, hi = [], []
        if self._distance_row():
            lo.append(-np.inf)
            hi.append(w.tolerance_m**2 if w.tolerance_m > 0 else np.inf)   # 0: fixed by bounds (narrow)
        if m > len(lo) and self._velocity_by_rows(w):   # the world-velocity rows
            v = [float(c) for c in w.velocity_world]
            lo, hi = lo + v, hi + v
        elif m > len(lo):   # free: the bounds fix the velocity (narrow), or it is free
            lo, hi = lo + [-np.inf, -np.inf], hi + [np.inf, np.inf]
        return np.array(lo), np.array(hi)

    def narrow(self, model, box, boundary):
        p, k = self.current(boundary), box.node(self.waypoint)
        if p.tolerance_m == 0:
            box.fix(POSITION, np.array(p.position), k)
        if p.phi_rad is not None:
            box.fix(HEADING, p.phi_rad, k)
        if p.stop:
            box.fix(TWIST, np.zeros(3), k)
        elif p.velocity_world is not None and not (self._velocity_rows(model) and self._velocity_by_rows(p)):
            v = np.array([*p.velocity_world, 0.0])
            b = model.boundary_state(np.array([0.0, 0.0, p.phi_rad or 0.0]), v)
            box.fix(slice(TWIST.start, TWIST.stop - 1), b[TWIST][:2], k)
