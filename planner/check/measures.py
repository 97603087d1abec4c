"""The robot's physical limits measured on a re-simulation: one ratio per grid point.

Each function takes the robot and a :class:`~planner.check.resimulate.Resimulation` (or anything
with its arrays) and returns, shape (n,), the largest use of that limit over the wheels at each
grid point, as a fraction of the physical limit (before planning margins): ``1`` is at the limit.
The limit classes of :mod:`planner.ocp.limits` measure themselves with these, and the verdict
reports them for every plan (:func:`planner.check.verdict.verify`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["PHYSICAL", "current_ratios", "traction_ratios", "voltage_ratios", "wheel_speed_ratios"]


def _per_point(values: np.ndarray, limit: float) -> np.ndarray:
    values = np.asarray(values, float)
    if not values.size:
        return np.zeros(len(values))
    return np.abs(values).max(axis=1) / float(limit)


def voltage_ratios(robot, sim) -> np.ndarray:
    """``max_i |E_i| / e`` at each grid point, shape (n,)."""
    return _per_point(sim.voltages_V, robot.voltage_max_V)


def traction_ratios(robot, sim) -> np.ndarray:
    """``max_i |T_i| / (mu N_i)`` at each grid point, shape (n,) (the traction from the EOM)."""
    return _per_point(sim.traction_N, robot.traction_limit_N)


def wheel_speed_ratios(robot, sim) -> np.ndarray:
    """``max_i |w_i| / u`` at each grid point, shape (n,)."""
    return _per_point(sim.wheel_speeds_rad_s, robot.wheel_speed_limit_rad_s)


def current_ratios(robot, sim) -> np.ndarray:
    """``max_i |E_i - k_E n w_i| / (R current_max)`` at each grid point, shape (n,) (zeros without a limit)."""
    if robot.current_max_A is None:
        return np.zeros(len(sim.voltages_V))
    return _per_point(robot.motor_currents_A(sim.wheel_speeds_rad_s, sim.voltages_V), robot.current_max_A)


#: The physical limits every plan's check reports, by name, in the order they are reported.
PHYSICAL = {"voltage": voltage_ratios, "traction": traction_ratios, "wheel_speed": wheel_speed_ratios}
