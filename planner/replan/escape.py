"""Getting out of circles the start is already inside (the opponent moved onto the robot).

A start whose footprint overlaps inflated circles (static, or moving: where they stand at
``t = 0``) is planned anyway. The plan may stay inside each such circle for a while, by no more
than an *allowance* that shrinks to nothing by a time the robot can surely make, and must stay out
from then on.

**The reference escape.** One motion the robot can surely make: from the start's position ``p0`` and
velocity ``v0``, a constant world acceleration ``a_ref`` along one direction ``w``,
``q(t) = p0 + v0 t + a_ref w t^2 / 2``. ``a_ref`` is :data:`ACCEL_SHARE` of the acceleration the
robot has in *every* direction at zero angular acceleration (the inradius of the No-Slip cone's
zero-rotation section times one less the friction margin, and of the Dynamics cone at the start's
velocity less ``|omega| |v|``), with held voltages times what they keep of it along an interval
(:func:`held_share`): :func:`reference_limits`. ``w`` is chosen among :data:`DIRECTIONS` directions
and those away from each circle's centre (:func:`plan_escape`): the one whose reference is out of
every circle (by the NLP's safety distance ``s`` and :data:`EPS_M`) soonest and stays out over
:data:`HORIZON_S`, preferring one that goes deeper than the start into no circle, then the least
deep. One ``w`` for all the circles: one motion keeps every relaxed row at once.

**The NLP** (:class:`EscapeSlot`: an :class:`~planner.ocp.field_limits.ObstacleSlot` with 8 more
parameters). Each circle's rows are relaxed at every constraint point, at its own time (the NLP's
time variables), to ``|p - c(t)|^2 >= min(rho^2, |q(t) - c(t)|^2 - 2 rho EPS_M)``, ``rho = r + R + s``:
at least as far from the centre as the reference, until the reference is out for good
(``nlp_exit_s``), then the ordinary rows. The start itself is inside its relaxed rows. With the
escape parameters off the added term is exactly 0 with zero derivatives.

**The check** (:func:`check_escape`) measures each circle against its true motion on the
re-simulation. The allowance ``Ã_i(t)`` is the overlap of a reference at :data:`CHECK_SHARE` of
``a_ref`` along the same ``w`` (a margin for the overlap between the constraint points), never less
than the NLP's reference's, made non-increasing after its largest value, capped at the start's
overlap unless the NLP's reference goes deeper than that, and 0 after that reference is out
(``exit_s``). The re-simulated footprint's overlap ``e(t)`` may not exceed ``max(Ã_i(t), 0)`` plus the
clearance tolerance until the first grid point where the footprint is out (``e <= 0``), and from then
on the ordinary rule holds (``e <= tol``: no re-entry). So a plan is flagged that goes deeper than the
start (unless the start's velocity relative to the circle points into it: then every motion goes
deeper first, the velocity being continuous, and the plan may go as deep as the reference), comes
back in after leaving, or is still inside when the reference is out. A plan that leaves as fast as
the limits allow leaves before the reference and verifies.

The parts: the numbers, the records and the reference's limits and motion are in
:mod:`planner.replan.escape_reference`, the way out (:func:`plan_escape`) in
:mod:`planner.replan.escape_way`, the check and the notes in :mod:`planner.replan.escape_check`; the
circles the start is inside and the NLP's rows are here, and this module re-exports them all.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from planner.errors import InfeasibleProblem
from planner.ocp.field_limits import ObstacleSlot
from planner.ocp.limits import Boundary
from planner.problem.layout import CircleObstacle
from planner.replan.escape_check import EscapeNote, check_escape, escape_notes
from planner.replan.escape_reference import (
    ACCEL_SHARE,
    CHECK_SHARE,
    DIRECTIONS,
    EPS_M,
    HORIZON_S,
    SPEED_SHARE,
    START_TOL_M,
    Escape,
    EscapeCircle,
    escape_samples,
    held_share,
    reference_limits,
)
from planner.replan.escape_reference import MIN_CENTRE_DISTANCE_M as MIN_CENTRE_DISTANCE_M
from planner.replan.escape_reference import SEARCH_STEP_S as SEARCH_STEP_S
from planner.replan.escape_reference import STEP_S as STEP_S
from planner.replan.escape_way import plan_escape
from planner.robot.model import POSITION

__all__ = ["ACCEL_SHARE", "CHECK_SHARE", "DIRECTIONS", "EPS_M", "HORIZON_S", "SPEED_SHARE", "Escape", "EscapeBoundary",
           "EscapeCircle", "EscapeNote", "EscapeSlot", "check_escape", "check_later_points", "escape_notes",
           "escape_samples", "held_share", "overlapped_circles", "plan_escape", "reference_limits", "renamed",
           "without_circles"]


# ----------------------------------------------------------------------------- which circles

def overlapped_circles(layout, start_xy, footprint_radius_m: float) -> tuple:
    """The circles of ``layout.obstacles`` (where they stand at ``t = 0``) the footprint at
    ``start_xy`` overlaps by more than :data:`START_TOL_M`, as :class:`EscapeCircle` s."""
    p = np.asarray(start_xy, float)
    out = []
    for j, ob in enumerate(layout.obstacles):
        if isinstance(ob, CircleObstacle):
            depth = ob.radius_m + footprint_radius_m - float(np.hypot(*(p - np.asarray(ob.center, float))))
            if depth > START_TOL_M:
                out.append(EscapeCircle(j, ob, depth))
    return tuple(out)


def without_circles(problem, circles):
    """``problem`` without the obstacles ``circles`` (:class:`EscapeCircle` s): what the preflight
    checks the rest against, and the check measures the ordinary way."""
    gone = {c.index for c in circles}
    layout = problem.field_layout
    kept = tuple(o for j, o in enumerate(layout.obstacles) if j not in gone)
    return problem.replace(field_layout=dataclasses.replace(layout, obstacles=kept))


def renamed(exc: InfeasibleProblem, circles, count: int) -> InfeasibleProblem:
    """``exc`` (raised on :func:`without_circles`' problem, of ``count`` obstacles before) with its
    ``obstacles[i]`` numbered as in the whole field again."""
    import re

    gone = {c.index for c in circles}
    index = [j for j in range(count) if j not in gone]

    def fix(text):
        def one(m):
            k = int(m.group(1))
            return f"obstacles[{index[k]}]" if k < len(index) else m.group(0)

        return re.sub(r"obstacles\[(\d+)\]", one, text)

    details = {k: ([fix(x) for x in v] if isinstance(v, list) and all(isinstance(x, str) for x in v)
                   else fix(v) if isinstance(v, str) else v) for k, v in exc.details.items()}
    return InfeasibleProblem(fix(str(exc)), details)


def check_later_points(problem, circles) -> None:
    """Raise when the goal or a waypoint is inside one of ``circles`` (a static one; a moving one is
    not known to be there when the robot arrives, as for the preflight), as the preflight would.

    Raises
    ------
    InfeasibleProblem
        Naming the point and ``obstacles[i]``; ``details`` as the preflight's.
    """
    layout = problem.field_layout
    R = problem.robot.footprint_radius_m
    points = [(f"waypoints[{k}]", w.position) for k, w in enumerate(layout.waypoints)]
    points.append(("goal", problem.goal.pose[:2]))
    for where, xy in points:
        xy = np.asarray(xy, float)
        for c in circles:
            if c.obstacle.moving:
                continue
            clearance = float(np.hypot(*(xy - np.asarray(c.obstacle.center, float)))) - c.obstacle.radius_m - R
            if clearance < -START_TOL_M:
                raise InfeasibleProblem(
                    f"{problem.name}: {where} ({xy[0]:.3f}, {xy[1]:.3f}) m is inside {c.name} inflated by the "
                    f"footprint radius {R:.3f} m (clearance {clearance:.3f} m): move it at least {-clearance:.3f} m "
                    "away from the obstacle, or move or shrink the obstacle (the start is inside it too: the "
                    "plan would get out of it, but cannot end in it)",
                    {"where": where, "obstacle": c.name, "clearance_m": clearance, "point": xy.tolist(),
                     "footprint_radius_m": R})


# ----------------------------------------------------------------------------- the NLP's rows

@dataclasses.dataclass(frozen=True)
class EscapeBoundary(Boundary):
    """A :class:`~planner.ocp.limits.Boundary` with the escape parameters of each place.

    Attributes
    ----------
    escape_slots : tuple of (int, ndarray)
        ``(place, Escape.slot_parameters(i))`` of each circle the start is inside; the other places'
        escape parameters are off.
    """

    escape_slots: tuple = ()


class EscapeSlot(ObstacleSlot):
    """An :class:`~planner.ocp.field_limits.ObstacleSlot` whose rows a start inside its circle relaxes.

    Parameters ``(x, y, vx, vy, ax, ay, until_s, radius_m, used)`` as the slot's, then
    ``(escaping, p0 (2), v0 (2), a_ref w (2), exit_s)`` (:meth:`Escape.slot_parameters`): the rows are

        ``1 + used (|p - c(t)|^2 / rho^2 - 1 + escaping [t <= exit_s] max(1 + eps2 - |q(t) - c(t)|^2 / rho^2, 0)) >= 1``

    with ``rho = r + R + s``, ``eps2 = 2 EPS_M / rho`` and ``q(t) = p0 + v0 t + a_ref w t^2 / 2`` the
    reference escape: ``|p - c(t)|^2 >= min(rho^2, |q(t) - c(t)|^2 - 2 rho EPS_M)``, as far from the
    centre as the reference (less about ``EPS_M``) until it is out, then the slot's own rows. With
    ``escaping = 0`` the added term is exactly 0 with zero derivatives (the same values as the slot's
    rows), and it costs a few operations per row: no square root, no branch.

    Parameters
    ----------
    index : int
    footprint_radius_m : float
        ``R + s`` [m].
    """

    name = "obstacle_slot"
    parameters = ObstacleSlot.parameters + 8

    @classmethod
    def of(cls, slot: ObstacleSlot) -> "EscapeSlot":
        """The escape form of ``slot``."""
        return cls(slot.index, slot.footprint_radius_m)

    def expression(self, model, x, u, t=0.0, theta=None):
        n = ObstacleSlot.parameters
        c0, v, a, until, r, used = theta[0:2], theta[2:4], theta[4:6], theta[6], theta[7], theta[8]
        on, p0, v0, aw, exit_s = theta[n], theta[n + 1:n + 3], theta[n + 3:n + 5], theta[n + 5:n + 7], theta[n + 7]
        s = ca.fmax(ca.fmin(t, until), 0.0)
        c = c0 + v * s + 0.5 * a * s**2
        rho = r + self.footprint_radius_m
        rho2 = rho**2
        q = p0 + v0 * t + 0.5 * aw * t**2 - c
        relax = on * (t <= exit_s) * ca.fmax(1.0 + 2.0 * EPS_M / rho - ca.sumsqr(q) / rho2, 0.0)
        return 1.0 + used * (ca.sumsqr(x[POSITION] - c) / rho2 - 1.0 + relax)

    def parameter_values(self, boundary) -> np.ndarray:
        """The slot's numbers (:meth:`ObstacleSlot.parameter_values`) and its escape's (off unless
        ``boundary`` is an :class:`EscapeBoundary` naming this place)."""
        mine = dict(getattr(boundary, "escape_slots", ())).get(self.index)
        extra = np.zeros(8) if mine is None else np.asarray(mine, float)
        return np.concatenate([super().parameter_values(boundary), extra])
