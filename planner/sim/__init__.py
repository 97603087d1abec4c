"""Closed-loop simulation: the paper's controller (Figures 3-4) on a robot with N wheels, with
voltage saturation and wheel slip.

This module is a facade: the simulator lives in

* :mod:`planner.sim.settings` -- :class:`SimulationSettings`, :class:`SimulationError`;
* :mod:`planner.sim.gains` -- :class:`ControllerGains` (the default gains and their criterion),
  :data:`CONTROLLER_KEYS`, :func:`translational_mode`, :func:`translational_response`;
* :mod:`planner.sim.reference` -- :class:`CircleReference`, references on the control grid and
  their feed-forward voltages;
* :mod:`planner.sim.plant` -- :class:`SlipPlant` (the stick/slip contact model);
* :mod:`planner.sim.loop` -- :func:`simulate` (the controller and the loop);
* :mod:`planner.sim.result` -- :class:`SimulationResult`;
* :mod:`planner.sim.problems` -- :func:`plan_for`, :func:`simulate_problem` (the command
  ``omniplan simulate`` is :mod:`planner.cli.simulate`);
* :mod:`planner.plots.sim` -- its figures.
"""

from planner.sim.gains import CONTROLLER_KEYS, ControllerGains, WheelMode, translational_mode, translational_response
from planner.sim.loop import PIController, simulate
from planner.sim.plant import SlipPlant, StepOutput
from planner.sim.problems import PLAN_KINDS, plan_for, simulate_problem
from planner.sim.reference import CircleReference, body_reference, feedforward_voltages, reference_on_grid
from planner.sim.result import SimulationResult
from planner.sim.settings import SimulationError, SimulationSettings

__all__ = [
    "CONTROLLER_KEYS", "PLAN_KINDS", "CircleReference", "ControllerGains", "PIController", "SimulationError",
    "SimulationResult", "SimulationSettings", "SlipPlant", "StepOutput", "WheelMode", "body_reference",
    "feedforward_voltages", "plan_for", "reference_on_grid", "simulate",
    "simulate_problem", "translational_mode", "translational_response",
]
