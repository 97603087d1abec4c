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
