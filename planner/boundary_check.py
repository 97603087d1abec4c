"""Boundary conditions no motion can meet, rejected before any solve."""

from __future__ import annotations

import numpy as np

from .constraints import ConstraintSet
from .errors import InfeasibleProblem
from .model import HEADING, to_body
from .problem import Problem


def check_boundaries(problem: Problem, cset: ConstraintSet) -> None:
    """Reject boundary conditions no motion can meet, before any solve.

    Raises
    ------
    InfeasibleProblem
        A start or goal velocity outside the Velocity Cone (exact polytope at its heading, or at the
        best heading when it is free, for the dynamic sets; the inscribed polygon of the
        rotation-invariant cone for ``cones``), with the margins kept in reserve, or a field bound
        that excludes the start or goal.
    """
    robot = problem.robot
    m = problem.planner.margins
    u = robot.wheel_speed_limit_rad_s
    for which, b in (("start", problem.start), ("goal", problem.goal)):
        v = np.asarray(b.velocity, float)
        if cset.dynamic and not b.phi_free:
            ratio = float(np.abs(robot.wheel_speeds(to_body(b.pose[HEADING], v))).max() / u)
            cone = "Velocity Cone (exact polytope at its heading)"
        elif cset.dynamic:  # free heading: the polytope at the best heading
            phis = np.linspace(0.0, 2.0 * np.pi, 721)
            w = robot.wheel_speeds(to_body(phis, np.broadcast_to(v, (len(phis), 3))))
            ratio = float(np.abs(w).max(axis=1).min() / u)
            cone = "Velocity Cone (exact polytope at the best heading)"
        else:  # the polygon the cones model imposes
            from .cones import velocity_cone

            A, bb = velocity_cone(robot).invariant.polygon(problem.planner.facets)
            ratio = float(np.max(A @ v / bb))
            cone = f"rotation-invariant Velocity Cone ({problem.planner.facets}-facet inscribed polygon)"
        allowed = 1.0 - m.wheel_speed
        if ratio > allowed + 1e-12:
            raise InfeasibleProblem(
                f"{problem.name}: the {which} velocity lies outside the {cone}: it uses {ratio:.4f} of the "
                f"limit, {allowed:.4f} allowed (wheel-speed margin {m.wheel_speed}); lower the {which} speed "
                f"or omega, or the margin",
                {"where": which, "cone": "velocity", "ratio": ratio, "allowed": allowed,
                 "margin": allowed - ratio})
        if problem.field is not None:
            for i, axis in enumerate("xy"):
                lo, hi = problem.field[i]
                if not lo <= b.pose[i] <= hi:
                    raise InfeasibleProblem(
                        f"{problem.name}: the {which} {axis} = {b.pose[i]} lies outside the field "
                        f"[{lo}, {hi}]; widen field.{axis} or move the {which}",
                        {"where": which, "field": axis})
