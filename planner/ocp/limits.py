"""Constraint objects: each limit is a small class that says what it bounds and where.

A constraint reduces to one of two canonical forms, which the transcription
(:class:`planner.ocp.transcription.NLP`) walks without knowing what the limit is:

* **rows** -- ``lo <= g(x, u) <= hi`` with ``g`` a CasADi expression of one state and the
  control in force (:meth:`Constraint.expression`, :meth:`Constraint.bounds`), imposed
  ``where`` the constraint says (:class:`Where`): at every constraint point of every interval,
  once per interval on the control, at the start or at the goal. Rows are normalised so that
  the physical limit is ``|g| <= 1``; a planning margin ``m`` keeps ``|g| <= 1 - m``.
* **box** -- bounds on the decision variables themselves (:meth:`Constraint.narrow`): a
  voltage limit, the field, the boundary states.

The expressions depend only on the robot and the constraint's structure; the numbers that
change between solves (margins, boundary values, field bounds) enter through the bounds, so an
NLP built once is solved many times.

A limit also carries its own check (:meth:`Constraint.ratios`): how much of it a re-simulated
plan uses at each grid point, as a fraction of the limit (1 = at the limit, before margins). The
verdict (:func:`planner.check.verdict.verify`) and the back-off (:mod:`planner.solve.backoff`)
loop over the constraint list and ask each limit; neither names a limit. A new limit is one new
small class -- its rows or bounds, its measure, the power of the ratio in its rows -- given to
``solve(..., extra_limits=...)``, a :class:`~planner.solve.compiled.Planner` or a
:class:`~planner.replan.replanner.Replanner`; nothing else changes.

The contract (:class:`Constraint`, :class:`Where`, :class:`Box`, :class:`Boundary`) is in
:mod:`planner.ocp.constraint`, the robot's physical limits in :mod:`planner.ocp.physical_limits`,
the start, goal and field bounds in :mod:`planner.ocp.boundary_limits`; this module re-exports them
all (the field's own constraints are in :mod:`planner.ocp.field_limits`).
"""

from __future__ import annotations

from planner.ocp.boundary_limits import FieldLimit, GoalState, StartState
from planner.ocp.constraint import Boundary, Box, Constraint, Where
from planner.ocp.physical_limits import (
    BatteryCurrentLimit,
    BusVoltageLimit,
    ControlBox,
    CurrentLimit,
    PolygonLimit,
    SlewLimit,
    TipLimit,
    TractionLimit,
    VoltageLimit,
    WheelSpeedLimit,
)

__all__ = [
    "BatteryCurrentLimit", "Boundary", "Box", "BusVoltageLimit", "Constraint", "ControlBox", "CurrentLimit",
    "FieldLimit", "GoalState", "PolygonLimit", "SlewLimit", "StartState", "TipLimit", "TractionLimit",
    "VoltageLimit", "WheelSpeedLimit", "Where",
]
