"""The robot's physical limits measured on a re-simulation: one ratio per grid point.

Each function takes the robot and a :class:`~planner.check.resimulate.Resimulation` (or anything
with its arrays) and returns, shape (n,), the largest use of that limit over the wheels at each
grid point, as a fraction of the physical limit (before planning margins): ``1`` is at the limit.
The limit classes of :mod:`planner.ocp.limits` measure themselves with these, and the verdict
reports them for every plan (:func:`planner.check.verdict.verify`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["PHYSICAL", "battery_current_ratios", "bus_voltage_ratios", "current_ratios", "normal_loads",
           "tip_ratios", "traction_ratios", "voltage_ratios", "wheel_speed_ratios"]


def _per_point(values: np.ndarray, limit: float) -> np.ndarray:
    values = np.asarray(values, float)
    if not values.size:
        return np.zeros(len(values))
    return np.abs(values).max(axis=1) / float(limit)


def voltage_ratios(robot, sim) -> np.ndarray:
    """``max_i |E_i| / e`` at each grid point, shape (n,)."""
    return _per_point(sim.voltages_V, robot.voltage_max_V)


def normal_loads(robot, sim) -> np.ndarray:
    """Each wheel's normal load [N] at each grid point, shape (n, N): the static loads, moved by the
    body acceleration ``R^T a_world`` when the centre of mass is above the floor."""
    n = len(sim.traction_N)
    if not robot.has_load_transfer:
        return np.broadcast_to(robot.static_loads_N, (n, robot.wheel_count))
    a = np.asarray(sim.accelerations, float)
    phi = np.asarray(sim.states, float)[:, 2]
    c, s = np.cos(phi), np.sin(phi)
    a_body = np.column_stack([c * a[:, 0] + s * a[:, 1], -s * a[:, 0] + c * a[:, 1]])
    return robot.normal_loads_N(a_body)


def traction_ratios(robot, sim) -> np.ndarray:
    """``max_i |T_i| / (mu N_i)`` at each grid point, shape (n,) (the traction from the EOM, each
    wheel's load from :func:`normal_loads`; ``inf`` where a wheel carries nothing)."""
    T = np.abs(np.asarray(sim.traction_N, float))
    if not T.size:
        return np.zeros(len(T))
    cap = robot.friction * normal_loads(robot, sim)
    with np.errstate(divide="ignore", invalid="ignore"):
        use = np.where(cap > 0, T / np.where(cap > 0, cap, 1.0), np.inf)
    return use.max(axis=1)


def tip_ratios(robot, sim) -> np.ndarray:
    """How far each wheel's load has dropped towards the least allowed, ``tip_margin m g / N``:
    ``max_i (N_static,i - N_i) / (N_static,i - N_min)`` at each grid point, shape (n,) (1: at it)."""
    static = robot.static_loads_N
    least = robot.tip_margin * robot.normal_load_N
    return ((static - normal_loads(robot, sim)) / (static - least)).max(axis=1)


def wheel_speed_ratios(robot, sim) -> np.ndarray:
    """``max_i |w_i| / u`` at each grid point, shape (n,)."""
    return _per_point(sim.wheel_speeds_rad_s, robot.wheel_speed_limit_rad_s)


def current_ratios(robot, sim) -> np.ndarray:
    """``max_i |E_i - k_E n w_i| / (R current_max)`` at each grid point, shape (n,) (zeros without a limit)."""
    if robot.current_max_A is None:
        return np.zeros(len(sim.voltages_V))
    return _per_point(robot.motor_currents_A(sim.wheel_speeds_rad_s, sim.voltages_V), robot.current_max_A)


def bus_voltage_ratios(robot, sim) -> np.ndarray:
    """``max_i |E_i| / V_bus`` at each grid point, shape (n,): ``V_bus`` the sagging bus of
    :meth:`Robot.bus_voltage_V <planner.robot.model.Robot.bus_voltage_V>` under the motors' power
    (``inf`` where the bus collapses)."""
    E = np.asarray(sim.voltages_V, float)
    if not E.size:
        return np.zeros(len(E))
    bus = robot.bus_voltage_V(robot.electrical_power_W(sim.wheel_speeds_rad_s, E))
    with np.errstate(invalid="ignore"):
        return np.where(np.isfinite(bus), np.abs(E).max(axis=1) / np.where(np.isfinite(bus), bus, 1.0), np.inf)


def battery_current_ratios(robot, sim) -> np.ndarray:
    """``(P / V_bus) / battery_current_max`` at each grid point, shape (n,) (the battery's current as a
    fraction of its limit; negative while regenerating; ``inf`` where the bus collapses)."""
    P = robot.electrical_power_W(sim.wheel_speeds_rad_s, sim.voltages_V)
    bus = robot.bus_voltage_V(P)
    with np.errstate(invalid="ignore"):
        current = np.where(np.isfinite(bus), P / np.where(np.isfinite(bus), bus, 1.0), np.inf)
    return current / robot.battery_current_max_A


#: The physical limits every plan's check reports, by name, in the order they are reported.
PHYSICAL = {"voltage": voltage_ratios, "traction": traction_ratios, "wheel_speed": wheel_speed_ratios}
