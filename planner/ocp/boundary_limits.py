"""Boundary conditions and the field box: the fixed start state, the goal, and the field's bounds on
the position.

Box constraints (and, for a goal with a free heading, rows at the goal) whose numbers come from the
solve's :class:`~planner.ocp.constraint.Boundary`. Re-exported by :mod:`planner.ocp.limits`.
"""

from __future__ import annotations

import numpy as np

from planner.ocp.constraint import Constraint, Where
from planner.robot.model import HEADING, POSE, POSITION, TWIST

__all__ = ["FieldLimit", "GoalState", "StartState"]


class StartState(Constraint):
    """The start state is fixed."""

    name = "start"

    def narrow(self, model, box, boundary):
        box.fix(slice(0, len(boundary.x_start)), boundary.x_start, 0)   # a ramp model's voltages stay free


class GoalState(Constraint):
    """The goal: position always; heading unless free; velocity.

    With a fixed heading (or a model whose state holds the world velocity) every goal component
    is a bound. With a free heading and the body velocity in the state, the goal's world velocity
    ``R(phi) v_body`` is a row constraint at the goal (an equality).

    Parameters
    ----------
    heading_free : bool
        The goal heading is left to the optimizer.
    """

    name = "goal"
    where = Where.GOAL

    def __init__(self, heading_free: bool = False):
        self.heading_free = bool(heading_free)

    def _velocity_rows(self, model) -> bool:
        return self.heading_free and not model.world_velocity_in_state

    def expression(self, model, x, u):
        return model.world_velocity_expr(x) if self._velocity_rows(model) else None

    def bounds(self, boundary, m):
        v = np.asarray(boundary.goal_velocity_world, float)
        return v, v

    def narrow(self, model, box, boundary):
        N = box.X_lo.shape[1] - 1
        goal = np.asarray(boundary.x_goal, float)
        box.fix(POSITION, goal[POSITION], N)
        if not self.heading_free:
            box.fix(HEADING, goal[HEADING], N)
        if not self._velocity_rows(model):
            box.fix(TWIST, goal[TWIST], N)


class FieldLimit(Constraint):
    """The position stays inside the field ``x_min <= x <= x_max``, ``y_min <= y <= y_max``
    (bounds at every mesh and collocation point; the values come from :attr:`Boundary.field`)."""

    name = "field"

    def narrow(self, model, box, boundary):
        if boundary.field is None:
            return
        for i, (lo, hi) in zip(range(POSE.start, POSITION.stop), boundary.field, strict=True):
            box.states(i, lo, hi)
