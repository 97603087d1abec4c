"""The reference escape (:mod:`planner.replan.escape`): its numbers, the records of an escape (the
circles the start is inside, the reference and the check's allowances), the acceleration and speed the
reference is planned at, and its motion as the escaping solve's guess."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.problem.layout import CircleObstacle

__all__ = ["ACCEL_SHARE", "CHECK_SHARE", "DIRECTIONS", "EPS_M", "HORIZON_S", "MIN_CENTRE_DISTANCE_M", "SEARCH_STEP_S",
           "SPEED_SHARE", "START_TOL_M", "STEP_S", "Escape", "EscapeCircle", "escape_samples", "held_share",
           "reference_limits"]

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
