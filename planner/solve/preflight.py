"""Boundary conditions no motion can meet, rejected before any solve."""

from __future__ import annotations

import numpy as np

from planner.errors import InfeasibleProblem
from planner.ocp.models import ConstraintSet
from planner.problem.frozen import Problem, require_boundaries
from planner.robot.model import HEADING, to_body


def velocity_cone_ratio(problem: Problem, cset: ConstraintSet, velocity, phi: float | None) -> tuple[float, str]:
    """How much of the Velocity Cone a world velocity uses, and which cone was asked.

    Parameters
    ----------
    problem : Problem
    cset : ConstraintSet
    velocity : array_like, shape (3,)
        ``(xdot, ydot, phidot)`` [m/s, m/s, rad/s], world frame.
    phi : float or None
        The heading [rad]; ``None``: free (the best heading is taken).

    Returns
    -------
    ratio : float
        Largest wheel-speed use (dynamic sets) or polygon use (``cones``); <= 1 inside.
    cone : str
        A description for messages.
    """
    robot = problem.robot
    v = np.asarray(velocity, float)
    u = robot.wheel_speed_limit_rad_s
    if cset.dynamic and phi is not None:
        return (float(np.abs(robot.wheel_speeds(to_body(phi, v))).max() / u),
                "Velocity Cone (exact polytope at its heading)")
    if cset.dynamic:
        phis = np.linspace(0.0, 2.0 * np.pi, 721)
        w = robot.wheel_speeds(to_body(phis, np.broadcast_to(v, (len(phis), 3))))
        return float(np.abs(w).max(axis=1).min() / u), "Velocity Cone (exact polytope at the best heading)"
    from planner.cones.cones import velocity_cone

    A, bb = velocity_cone(robot).invariant.polygon(problem.settings.facets)
    return (float(np.max(A @ v / bb)),
            f"rotation-invariant Velocity Cone ({problem.settings.facets}-facet inscribed polygon)")


def _velocities(problem: Problem):
    """``(name, world velocity (3,), heading or None)`` of every boundary with a fixed velocity."""
    for which, b in (("start", problem.start), ("goal", problem.goal)):
        yield which, np.asarray(b.velocity, float), None if b.phi_free else b.pose[HEADING]
    for k, w in enumerate(problem.field_layout.waypoints):
        if w.velocity_world is not None:
            yield f"waypoints[{k}]", np.array([*w.velocity_world, 0.0]), w.phi_rad


def check_boundaries(problem: Problem, cset: ConstraintSet) -> None:
    """Reject boundary conditions no motion can meet, before any solve.

    Raises
    ------
    InfeasibleProblem
        A problem without a start and a goal (a tracking problem, :func:`require_boundaries`);
        a start, goal or waypoint velocity outside the Velocity Cone (exact polytope at its
        heading, or at the best heading when it is free, for the dynamic sets; the inscribed
        polygon of the rotation-invariant cone for ``cones``), with the margins kept in reserve;
        a field bound that excludes the start or goal; a start, goal or waypoint inside an
        obstacle (inflated by the footprint) or outside the keep-in region, or no way around the
        obstacles between consecutive points (:func:`planner.field.geometry.check_field`).
    """
    require_boundaries(problem)
    m = problem.settings.margins
    for which, v, phi in _velocities(problem):
        ratio, cone = velocity_cone_ratio(problem, cset, v, phi)
        allowed = 1.0 - m.wheel_speed
        if ratio > allowed + 1e-12:
            raise InfeasibleProblem(
                f"{problem.name}: the {which} velocity lies outside the {cone}: it uses {ratio:.4f} of the "
                f"limit, {allowed:.4f} allowed (wheel-speed margin {m.wheel_speed}); lower the {which} speed "
                f"or omega, or the margin",
                {"where": which, "cone": "velocity", "ratio": ratio, "allowed": allowed,
                 "margin": allowed - ratio})
    for which, b in (("start", problem.start), ("goal", problem.goal)):
        if problem.field is not None:
            for i, axis in enumerate("xy"):
                lo, hi = problem.field[i]
                if not lo <= b.pose[i] <= hi:
                    raise InfeasibleProblem(
                        f"{problem.name}: the {which} {axis} = {b.pose[i]} lies outside the field "
                        f"[{lo}, {hi}]; widen field.{axis} or move the {which}",
                        {"where": which, "field": axis})
    if not problem.field_layout.empty:
        from planner.field.geometry import check_field

        check_field(problem.start.pose[:2], problem.goal.pose[:2], problem.field_layout,
                    problem.robot.footprint_radius_m, name=problem.name)
    check_windows(problem, cset)


def speed_bound_m_s(robot) -> float:
    """The robot's top translational speed [m/s] under its wheel-speed limit, at any turn rate.

    The twists with every wheel within its limit, ``|B (vx, vy, omega)| <= u``, form a convex
    polytope; the largest ``|(vx, vy)|`` over it (a convex function) is at one of its vertices,
    each where three wheels are at ``+-u``: every such point is solved for and kept when the other
    wheels are within their limit. Exact, not a sample.
    """
    import itertools

    B, u = np.asarray(robot.body_to_wheel, float), float(robot.wheel_speed_limit_rad_s)
    best = 0.0
    for rows in itertools.combinations(range(len(B)), 3):
        A = B[list(rows)]
        if abs(np.linalg.det(A)) < 1e-12:
            continue
        for signs in itertools.product((-u, u), repeat=3):
            x = np.linalg.solve(A, np.array(signs))
            if np.all(np.abs(B @ x) <= u * (1.0 + 1e-9)):
                best = max(best, float(np.hypot(x[0], x[1])))
    return best


def _time_bound_s(distance_m: float, v_max: float, v0: float, a_max: float) -> float:
    """A lower bound [s] on the time to cover ``distance_m`` from speed ``v0`` with speed <= ``v_max``
    and acceleration <= ``a_max`` (``inf``: not limited): ``d / v_max``, and the root of
    ``v0 t + a_max t^2 / 2 = d``."""
    bound = distance_m / v_max
    if np.isfinite(a_max) and a_max > 0:
        bound = max(bound, (-v0 + np.sqrt(v0 * v0 + 2.0 * a_max * distance_m)) / a_max)
    return float(bound)


def _accel_bound(robot, cset: ConstraintSet) -> float:
    """The largest translational acceleration [m/s^2] the tyres give when traction is planned
    (``mu g``: each wheel's ground force at most ``mu m g / N``), else ``inf``."""
    return (robot.wheel_count * robot.traction_limit_N / robot.mass_kg if cset.name != "no_slip_off"
            else float("inf"))


def arrival_bounds(problem: Problem, cset: ConstraintSet, v_max_m_s: float | None = None):
    """Lower bounds on the arrival time at each waypoint and at the goal, in order.

    The straight-line distance through the earlier points (less their tolerances) at most at
    ``v_max_m_s`` (default :func:`speed_bound_m_s`), and from the start's speed with at most
    :func:`_accel_bound`: no motion gets there sooner.

    Yields
    ------
    (where, window, distance_m, bound_s) : str, TimeWindow, float, float
        ``"waypoints[k]"`` or ``"goal"``, its time window, the distance [m] and the bound [s].
    """
    layout = problem.field_layout
    robot = problem.robot
    v_max = speed_bound_m_s(robot) if v_max_m_s is None else float(v_max_m_s)
    a_max = _accel_bound(robot, cset)
    v0 = problem.start.speed_m_s
    points = [(f"waypoints[{k}]", np.array(w.position), w.tolerance_m, w.window)
              for k, w in enumerate(layout.waypoints)]
    points.append(("goal", np.asarray(problem.goal.pose[:2], float), 0.0, layout.goal_window))
    here, distance = np.asarray(problem.start.pose[:2], float), 0.0
    for where, p, tol, window in points:
        distance += max(0.0, float(np.hypot(*(p - here))) - tol)
        here = p
        yield where, window, distance, _time_bound_s(distance, v_max, v0, a_max)


def duration_lower_bound_s(problem: Problem, cset: ConstraintSet, v_max_m_s: float | None = None) -> float:
    """A lower bound [s] on the duration of any motion of ``problem`` (its goal's
    :func:`arrival_bounds`): what a time-optimal plan is measured against."""
    return float(list(arrival_bounds(problem, cset, v_max_m_s))[-1][3])


def check_windows(problem: Problem, cset: ConstraintSet) -> None:
    """Reject a waypoint's or the goal's ``not_after_s`` below a lower bound on the time to get there.

    The bound: the straight-line distance through the earlier points (less their tolerances) at
    most at :func:`speed_bound_m_s`, and from the start's speed with at most the acceleration the
    tyres can give the body when traction is planned (``mu g``: each wheel's ground force is at
    most ``mu m g / N``): no motion gets there sooner (:func:`arrival_bounds`).

    Raises
    ------
    InfeasibleProblem
        Naming the point, its window and the bound; ``details`` has ``"where"``, ``"not_after_s"``
        and ``"lower_bound_s"``.
    """
    layout = problem.field_layout
    if all(w.window.not_after_s is None for w in layout.waypoints) and layout.goal_window.not_after_s is None:
        return
    robot = problem.robot
    v_max = speed_bound_m_s(robot)
    a_max = _accel_bound(robot, cset)
    for where, window, distance, bound in arrival_bounds(problem, cset, v_max):
        if window.not_after_s is not None and window.not_after_s < bound:
            accel = f" and accelerates at most {a_max:.2f} m/s^2" if np.isfinite(a_max) else ""
            raise InfeasibleProblem(
                f"{problem.name}: {where} cannot be reached by not_after_s = {window.not_after_s:g} s: it is "
                f"{distance:.3f} m away along the points before it and the robot moves at most {v_max:.3f} m/s"
                f"{accel}, so it takes at least {bound:.3f} s; raise not_after_s or move the point",
                {"where": where, "not_after_s": window.not_after_s, "lower_bound_s": bound})
