"""Closed-loop simulation: the paper's controller (Figures 3-4) on a robot with N wheels, with
voltage saturation and wheel slip.

This module is a facade: the simulator lives in

* :mod:`planner.sim_settings` -- :class:`SimulationSettings`, :class:`SimulationError`;
* :mod:`planner.sim_gains` -- :class:`ControllerGains` (the default gains and their criterion),
  :data:`CONTROLLER_KEYS`, :func:`translational_mode`, :func:`translational_response`;
* :mod:`planner.sim_reference` -- :class:`CircleReference`, references on the control grid and
  their feed-forward voltages;
* :mod:`planner.sim_plant` -- :class:`SlipPlant` (the stick/slip contact model);
* :mod:`planner.sim_loop` -- :func:`simulate` (the controller and the loop);
* :mod:`planner.sim_result` -- :class:`SimulationResult`;
* :mod:`planner.sim_cli` -- :func:`plan_for`, :func:`simulate_problem`, ``omniplan simulate``;
* :mod:`planner.sim_plots` -- its figures.
"""

from .sim_cli import PLAN_KINDS, cli_simulate, plan_for, register_cli, simulate_problem
from .sim_gains import CONTROLLER_KEYS, ControllerGains, WheelMode, translational_mode, translational_response
from .sim_loop import PIController, simulate
from .sim_plant import SlipPlant, StepOutput
from .sim_reference import CircleReference, body_reference, feedforward_voltages, reference_on_grid
from .sim_result import SimulationResult
from .sim_settings import SimulationError, SimulationSettings

__all__ = [
    "CONTROLLER_KEYS", "PLAN_KINDS", "CircleReference", "ControllerGains", "PIController", "SimulationError",
    "SimulationResult", "SimulationSettings", "SlipPlant", "StepOutput", "WheelMode", "body_reference",
    "cli_simulate", "feedforward_voltages", "plan_for", "reference_on_grid", "register_cli", "simulate",
    "simulate_problem", "translational_mode", "translational_response",
]
