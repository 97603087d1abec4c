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
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np

from planner.errors import InfeasibleProblem
from planner.ocp.field_limits import ObstacleSlot
from planner.ocp.limits import Boundary
from planner.problem.layout import CircleObstacle
from planner.robot.model import POSITION

__all__ = ["ACCEL_SHARE", "CHECK_SHARE", "DIRECTIONS", "EPS_M", "HORIZON_S", "SPEED_SHARE", "Escape", "EscapeBoundary",
           "EscapeCircle", "EscapeNote", "EscapeSlot", "check_escape", "check_later_points", "escape_notes",
           "held_share", "overlapped_circles", "plan_escape", "reference_limits", "renamed", "without_circles"]

#: The reference's share of the acceleration the robot has in every direction.
ACCEL_SHARE = 0.9
#: The check's allowance is that of a reference at this share of the NLP's acceleration: a margin
#: for the overlap between the constraint points, growing as ``(1 - CHECK_SHARE) a_ref t^2 / 2``.
CHECK_SHARE = 0.9
#: The reference's speed when it is out may be at most this share of the Velocity Cone's inradius.
SPEED_SHARE = 0.9
#: How far inside its relaxed rows the start is, and how much deeper than the reference the rows let
#: the plan be [m].
EPS_M = 1e-4
#: The reference must be out of every overlapped circle within this time, and stay out until then [s].
HORIZON_S = 4.0
#: Time step of the direction search [s].
SEARCH_STEP_S = 5e-3
#: Time step of the chosen reference's tables (the exit times and the check's allowance) [s].
STEP_S = 1e-3
#: Directions of the reference tried (uniform), besides those away from each circle's centre.
DIRECTIONS = 72
#: A start whose centre is nearer a circle's centre than this [m] has no direction out.
MIN_CENTRE_DISTANCE_M = 1e-3
#: A start this far inside (at most) is not inside [m] (as the field's own check, 1e-9 m).
START_TOL_M = 1e-9


@dataclasses.dataclass(frozen=True)
class EscapeCircle:
    """One circle the start's footprint overlaps.

    Attributes
    ----------
    index : int
        Its place in the field's obstacles (``obstacles[index]``, as the preflight names them: the
        problem's fixed obstacles first, then the circles of the places).
    obstacle : CircleObstacle
    depth_m : float
        How far the start's footprint is inside it at ``t = 0`` [m] (> 0).
    """

    index: int
    obstacle: CircleObstacle
    depth_m: float

    @property
    def name(self) -> str:
        return f"obstacles[{self.index}]"


@dataclasses.dataclass(frozen=True, kw_only=True)
class EscapeNote:
    """What a plan did about one circle its start was inside (:attr:`ReplanResult.escape
    <planner.replan.result.ReplanResult.escape>`).

    Attributes
    ----------
    obstacle : str
        ``"obstacles[i]"``.
    depth_m : float
        How far the start's footprint was inside [m].
    left_s : float
        When the re-simulated footprint is first out of it [s] (``nan``: never, or no plan).
    reference_s : float
        When the reference escape is out of it (the allowance is 0 from then on) [s].
    peak_depth_m : float
        The re-simulated footprint's largest overlap with it [m] (``nan`` without a plan).
    """

    obstacle: str
    depth_m: float
    left_s: float = math.nan
    reference_s: float = math.nan
    peak_depth_m: float = math.nan

    def describe(self) -> str:
        out = f"escaping {self.obstacle}: the start is {self.depth_m:.3f} m inside"
        if math.isfinite(self.left_s):
            out += f", out at t = {self.left_s:.3f} s (the reference by {self.reference_s:.3f} s)"
        return out


@dataclasses.dataclass(frozen=True, eq=False)
class Escape:
    """The escape of one start from the circles it overlaps: the reference and the allowances.

    Attributes
    ----------
    circles : tuple of EscapeCircle
    start_m, start_velocity_m_s : ndarray, shape (2,)
        The start's position and world velocity.
    direction : ndarray, shape (2,)
        The reference's direction ``w`` (unit, world frame).
    acceleration_m_s2 : float
        ``a_ref`` (the NLP's reference).
    nlp_exit_s : tuple of float
        When the NLP's reference is out of each circle by ``s + EPS_M`` for good (within
        :data:`HORIZON_S`) [s].
    exit_s : tuple of float
        The same for the check's reference (``CHECK_SHARE a_ref``, along ``w``): the allowance is 0
        from then on [s].
    footprint_radius_m, margin_m : float
        The robot's ``R`` and the NLP's safety distance ``s`` [m].
    grid_s : ndarray, shape (n,)
    allowance_table_m : ndarray, shape (m, n)
        Each circle's ``Ã_i`` on ``grid_s`` [m] (up to its ``exit_s``).
    """

    circles: tuple
    start_m: np.ndarray
    start_velocity_m_s: np.ndarray
    direction: np.ndarray
    acceleration_m_s2: float
    nlp_exit_s: tuple
    exit_s: tuple
    footprint_radius_m: float
    margin_m: float
    grid_s: np.ndarray
    allowance_table_m: np.ndarray

    def reference_m(self, t_s) -> np.ndarray:
        """The NLP's reference's positions at times ``t_s`` (n,) [m], shape (n, 2)."""
        t = np.asarray(t_s, float).ravel()[:, None]
        return self.start_m + self.start_velocity_m_s * t + 0.5 * self.acceleration_m_s2 * self.direction * t * t

    def reference_overlap_m(self, i: int, t_s) -> np.ndarray:
        """The NLP's reference's overlap with circle ``i`` at times ``t_s`` [m] (what its relaxed rows
        let the plan have, about ``EPS_M`` more, until ``nlp_exit_s[i]``)."""
        ob = self.circles[i].obstacle
        t = np.asarray(t_s, float).ravel()
        return ob.radius_m + self.footprint_radius_m - np.hypot(*(self.reference_m(t) - ob.center_at(t)).T)

    def allowance_m(self, i: int, t_s) -> np.ndarray:
        """The overlap circle ``i`` may have at times ``t_s`` [s] by the check: ``max(Ã_i(t), 0)``,
        0 after its ``exit_s`` [m]."""
        t = np.asarray(t_s, float).ravel()
        a = np.maximum(np.interp(t, self.grid_s, self.allowance_table_m[i]), self.reference_overlap_m(i, t))
        return np.where(t <= self.exit_s[i], np.maximum(a, 0.0), 0.0)

    def slot_parameters(self, i: int) -> np.ndarray:
        """Circle ``i``'s escape parameters of its :class:`EscapeSlot`: ``(1, p0, v0, a_ref w,
        nlp_exit_s[i])``, shape (8,)."""
        return np.array([1.0, *self.start_m, *self.start_velocity_m_s, *(self.acceleration_m_s2 * self.direction),
                         self.nlp_exit_s[i]], float)

    def describe(self) -> str:
        """``"escaping obstacles[0]: the start is 0.052 m inside"`` (each circle, ``; ``-joined)."""
        return "; ".join(f"escaping {c.name}: the start is {c.depth_m:.3f} m inside" for c in self.circles)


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


# ----------------------------------------------------------------------------- the reference

def held_share(robot, start, interval_s: float) -> float:
    """The share of an acceleration held voltages keep on average over an interval of ``interval_s``
    [s] when it is the largest at the interval's start: ``(1 - exp(-lam h)) / (lam h)``, ``lam`` the
    fastest decay rate of the translational velocity at held voltages (the back EMF and damping:
    the largest eigenvalue of ``-d(dv_xy/dt)/d(v_xy)`` at the start's body velocity).

    On the four-wheel SSL robot ``lam`` is 26 /s, and on 30 ms intervals the share is 0.69: a held
    plan cannot follow a reference at the cone's acceleration (its traction falls along each interval)."""
    from planner.robot.geometry import to_body
    from planner.robot.model import STATE_DIM, TWIST

    x = np.zeros(STATE_DIM)
    x[TWIST] = to_body(float(start.pose[2]), np.asarray(start.velocity, float))
    E = np.zeros(robot.wheel_count)
    jac = np.zeros((2, 2))
    for j in range(2):
        dx = np.zeros(STATE_DIM)
        dx[TWIST.start + j] = 1e-6
        df = np.asarray(robot.f(x + dx, E), float).ravel() - np.asarray(robot.f(x - dx, E), float).ravel()
        jac[:, j] = df[TWIST.start:TWIST.start + 2] / 2e-6
    lam = float(np.max(np.abs(np.linalg.eigvals(jac).real)))
    lh = lam * float(interval_s)
    return 1.0 if lh < 1e-9 else float((1.0 - math.exp(-lh)) / lh)


def reference_limits(robot, cset, margins, start, held_interval_s: float | None = None) -> tuple[float, float]:
    """``(a_ref [m/s^2], v_ref [m/s])`` of the reference escape from ``start`` (:class:`BoundaryState`).

    ``a_ref``: :data:`ACCEL_SHARE` of the smaller of the No-Slip cone's translational inradius
    (with load transfer, its transfer cone's) times ``1 - margins.friction`` (when traction is
    planned) and the Dynamics cone's at the start's body velocity times ``1 - margins.voltage``
    less ``|omega| |v|`` (that cone is over ``d/dt v_body``); with held voltages on intervals of
    ``held_interval_s`` [s], times :func:`held_share`. ``v_ref``, the reference's top speed:
    :data:`SPEED_SHARE` of the Velocity Cone's inradius at the start's turn rate times
    ``1 - margins.wheel_speed``.
    """
    from planner.cones.cones import dynamics_cone, no_slip_cone, velocity_cone
    from planner.robot.geometry import to_body

    v_body = to_body(float(start.pose[2]), np.asarray(start.velocity, float))
    omega = float(v_body[2])
    a = math.inf
    if getattr(cset, "traction", True):
        if getattr(robot, "com_height_m", 0.0) > 0:
            from planner.cones.transfer import no_slip_transfer_cone

            a = no_slip_transfer_cone(robot).translational_max
        else:
            a = no_slip_cone(robot).translational_max
        a *= 1.0 - margins.friction
    try:
        volt = dynamics_cone(robot, v_body).translational_max * (1.0 - margins.voltage)
    except ValueError:       # a wheel beyond what the current limit lets the driver hold
        volt = 0.0
    a = min(a, volt - abs(omega) * math.hypot(v_body[0], v_body[1]))
    if held_interval_s is not None:
        a *= held_share(robot, start, held_interval_s)
    v_top = float(velocity_cone(robot).inradius_at(omega)[0]) * (1.0 - margins.wheel_speed)
    return ACCEL_SHARE * a, SPEED_SHARE * v_top


def _directions(away) -> np.ndarray:
    ang = np.linspace(0.0, 2 * np.pi, DIRECTIONS, endpoint=False)
    W = [np.asarray(away, float), np.column_stack([np.cos(ang), np.sin(ang)])]
    mean = np.sum(away, axis=0)
    if np.hypot(*mean) > 1e-9:
        W.insert(1, (mean / np.hypot(*mean))[None])
    return np.vstack(W)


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
    away = []
    for c in circles:
        d = p0 - np.asarray(c.obstacle.center, float)
        if np.hypot(*d) < MIN_CENTRE_DISTANCE_M:
            raise InfeasibleProblem(
                f"{name}: the start ({p0[0]:.3f}, {p0[1]:.3f}) m is inside {c.name} inflated by the footprint "
                f"radius {R:.3f} m, on its centre: no way out is defined; move the start or the obstacle",
                {"where": "start", "obstacle": c.name, "clearance_m": -c.depth_m})
        away.append(d / np.hypot(*d))
    if not acceleration_m_s2 > 0:
        raise InfeasibleProblem(f"{name}: the start is inside {names} and the robot has no acceleration to "
                                "get out with at the start's velocity", {"where": "start", "obstacle": names})
    W = _directions(np.array(away))
    rho = np.array([c.obstacle.radius_m + R for c in circles])[:, None, None]
    depth = np.array([c.depth_m for c in circles])[:, None]

    def overlaps(W, t):    # (m, D, n): the references' overlaps at times t [m]
        P = p0 + v0 * t[None, :, None] + 0.5 * acceleration_m_s2 * W[:, None, :] * (t * t)[None, :, None]
        return rho - np.stack([np.hypot(*(P - c.obstacle.center_at(t)[None]).transpose(2, 0, 1)) for c in circles])

    def exits(A):          # (m, D) steps after the last with the relaxed rows acting; len(t): never out
        n = A.shape[-1]
        last = n - 1 - np.argmax((A > -(margin_m + EPS_M))[:, :, ::-1], axis=2)
        return np.where(last >= n - 1, n, last + 1)

    t = np.arange(0.0, HORIZON_S + 0.5 * SEARCH_STEP_S, SEARCH_STEP_S)    # the search, on a coarse grid
    n = len(t)
    A = overlaps(W, t)
    k_out = exits(A)
    worst = k_out.max(axis=0)                                                # (D,)
    speed = np.hypot(*(v0[None] + acceleration_m_s2 * W * t[np.minimum(worst, n - 1)][:, None]).T)
    inside = A > -(margin_m + EPS_M)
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
    d = int(np.lexsort((np.where(forced_any, worst, peak), first, forced_any, ~ok))[0])
    t = np.arange(0.0, HORIZON_S + 0.5 * STEP_S, STEP_S)                   # its tables, on the fine grid
    n = len(t)
    A = overlaps(W[d:d + 1], t)[:, 0]                                        # (m, n): the NLP's reference
    k_out = exits(A[:, None])[:, 0]
    forced = np.where(A > -(margin_m + EPS_M), A, -np.inf).max(axis=1) > depth[:, 0] + 1e-9
    # the check's reference: the same direction at CHECK_SHARE of the acceleration (deeper, later out)
    Q = p0 + v0 * t[:, None] + 0.5 * CHECK_SHARE * acceleration_m_s2 * W[d] * (t * t)[:, None]
    table = np.empty((len(circles), n))
    nlp_exits, exits_s = [], []
    for i, c in enumerate(circles):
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
    return Escape(circles=tuple(circles), start_m=p0, start_velocity_m_s=v0, direction=W[d],
                  acceleration_m_s2=float(acceleration_m_s2), nlp_exit_s=tuple(nlp_exits), exit_s=tuple(exits_s),
                  footprint_radius_m=float(R), margin_m=float(margin_m), grid_s=t, allowance_table_m=table)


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


# ----------------------------------------------------------------------------- the check

def _overlap(escape: Escape, i: int, t_s, states) -> np.ndarray:
    ob = escape.circles[i].obstacle
    p = np.asarray(states)[:, POSITION]
    return ob.radius_m + escape.footprint_radius_m - np.hypot(*(p - ob.center_at(t_s)).T)


def check_escape(check, sim, escape: Escape, tol):
    """``check`` with the circles the start was inside measured by the escape's rule (module
    docstring): the overlap ``e(t)`` within ``max(Ã_i(t), 0) + tol.clearance_m`` until the footprint
    is first out, then within ``tol.clearance_m``; ``min_clearance_m`` the smaller of ``check``'s and
    the overlapped circles' (negative: the start was inside).

    Parameters
    ----------
    check : Verification
        The verdict on everything else (the other obstacles measured by
        :func:`planner.check.field.check_field`).
    sim : Resimulation
    escape : Escape
    tol : Tolerances
    """
    if not len(sim.t_s):
        return check
    t = np.asarray(sim.t_s, float)
    reasons = list(check.reasons)
    c_min = check.min_clearance_m
    for i, c in enumerate(escape.circles):
        e = _overlap(escape, i, t, sim.states)
        out = np.maximum.accumulate(e <= 0.0)
        allow = np.where(out, 0.0, escape.allowance_m(i, t))
        excess = e - allow
        k = int(np.argmax(excess))
        if excess[k] > tol.clearance_m:
            where = f"at t = {t[k]:.3f} s ({sim.states[k, 0]:.3f}, {sim.states[k, 1]:.3f})"
            if out[k]:
                why = f"re-enters {c.name} by {1000 * e[k]:.2f} mm {where} after leaving it"
            elif t[k] > escape.exit_s[i]:
                why = (f"is still {1000 * e[k]:.2f} mm inside {c.name} {where}, after the reference escape "
                       f"left it (t = {escape.exit_s[i]:.3f} s)")
            else:
                why = (f"is {1000 * e[k]:.2f} mm inside {c.name} {where}, deeper than the escape allows "
                       f"({1000 * allow[k]:.2f} mm; the start was {1000 * c.depth_m:.2f} mm inside)")
            reasons.append(f"the footprint {why}")
        c_min = min(c_min, float(-e.max()))
    return dataclasses.replace(check, verified=not reasons, reasons=tuple(reasons), min_clearance_m=c_min)


def escape_notes(escape: Escape, t_s, states) -> tuple:
    """One :class:`EscapeNote` per circle: when the re-simulated footprint (``t_s`` (n,), ``states``
    (n, >= 2)) is first out of it, and its largest overlap; without states, the start's depth only."""
    notes = []
    for i, c in enumerate(escape.circles):
        left = peak = math.nan
        if len(t_s):
            e = _overlap(escape, i, np.asarray(t_s, float), states)
            k = np.flatnonzero(e <= 0.0)
            left = float(np.asarray(t_s)[k[0]]) if len(k) else math.nan
            peak = float(e.max())
        notes.append(EscapeNote(obstacle=c.name, depth_m=c.depth_m, left_s=left, reference_s=escape.exit_s[i],
                                peak_depth_m=peak))
    return tuple(notes)


def escape_samples(escape: Escape, problem, t_exit_s: float, rest_duration_s: float):
    """A kinematic motion (:class:`~planner.motion.baselines.Samples`) that follows the NLP's
    reference escape up to ``t_exit_s`` [s] (the start's turn rate held), then a cubic to the goal
    in ``rest_duration_s`` [s]: the escape's guess."""
    from planner.motion.baselines import CubicTrajectory, Samples

    s = problem.start
    t1 = np.linspace(0.0, t_exit_s, max(2, int(t_exit_s / 0.005) + 1))
    p = escape.reference_m(t1)
    v = escape.start_velocity_m_s + escape.acceleration_m_s2 * escape.direction * t1[:, None]
    phi = s.pose[2] + s.velocity[2] * t1
    pose1 = np.column_stack([p, phi])
    vel1 = np.column_stack([v, np.full(len(t1), s.velocity[2])])
    acc1 = np.column_stack([np.tile(escape.acceleration_m_s2 * escape.direction, (len(t1), 1)), np.zeros(len(t1))])
    g = problem.goal
    goal_pose = np.array(g.pose, float)
    if g.phi_free:
        goal_pose[2] = pose1[-1, 2]
    cubic = CubicTrajectory.through(pose1[-1], vel1[-1], goal_pose, g.velocity, max(rest_duration_s, 1e-3))
    t2 = np.linspace(0.0, cubic.duration_s, 401)[1:]
    c = cubic.sample(t2)
    return Samples(np.concatenate([t1, t_exit_s + t2]), np.vstack([pose1, c.pose]), np.vstack([vel1, c.velocity]),
                   np.vstack([acc1, c.acceleration]))
