"""Seeded random robots for the robustness report: 3 to 6 omni wheels or a four-wheel mecanum
chassis, each with or without a current-limited driver, a sagging battery (with or without a
current limit) and load transfer.

Every robot is physical: its static loads keep every wheel on the floor, its top speed ``r u``
lies in 0.5-6 m/s, and its motors can slip its wheels at stall (the traction limit binds
somewhere). Robot ``i`` depends only on the seed and ``i``.
"""

from __future__ import annotations

import math

import numpy as np

from planner.errors import ModelError
from planner.robot.model import Robot, Wheel

#: The features a random robot may have, each drawn with probability 1/2.
FEATURES = ("mecanum", "current_limit", "battery", "battery_current_limit", "load_transfer")


def _wheels(rng, mecanum: bool):
    """A wheel layout: a mecanum rectangle (rollers alternating +-g) or 3-6 omni wheels, drives tilted."""
    if mecanum:
        lx, ly = rng.uniform(0.08, 0.25), rng.uniform(0.08, 0.25)
        g = float(rng.uniform(30.0, 50.0))
        corners = [(lx, ly, -g), (-lx, ly, g), (-lx, -ly, -g), (lx, -ly, g)]
        return tuple(Wheel(math.degrees(math.atan2(y, x)), math.hypot(x, y), 0.0, r) for x, y, r in corners)
    n = int(rng.integers(3, 7))
    while True:
        angles = np.sort(rng.uniform(0.0, 360.0, n))
        gaps = np.diff(np.append(angles, angles[0] + 360.0))
        if gaps.min() > 25.0 and gaps.max() < 160.0:
            break
    L = rng.uniform(0.06, 0.2)
    return tuple(Wheel(float(a), float(L * rng.uniform(0.8, 1.2)), float(a + 90.0 + rng.uniform(-25.0, 25.0)))
                 for a in angles)


def random_robot(rng) -> tuple[Robot, dict]:
    """One random robot and which of :data:`FEATURES` it has (``{name: bool}``)."""
    while True:
        has = {f: bool(rng.random() < 0.5) for f in FEATURES}
        wheels = _wheels(rng, has["mecanum"])
        L = max(w.distance_m for w in wheels)
        mass = float(rng.uniform(1.5, 15.0))
        e = float(rng.choice([12.0, 24.0]))
        R = float(rng.uniform(0.5, 4.0))
        k = float(rng.uniform(0.01, 0.04))
        fields = dict(mass_kg=mass, inertia_kg_m2=mass * L**2 * float(rng.uniform(0.3, 0.6)),
                      wheel_radius_m=float(rng.uniform(0.02, 0.05)), wheel_inertia_kg_m2=float(rng.uniform(2e-5, 3e-4)),
                      wheel_damping_N_m_s=0.0, motor_inertia_kg_m2=float(rng.uniform(1e-6, 1e-5)),
                      motor_damping_N_m_s=float(rng.uniform(0.0, 1e-5)), gear_ratio=float(rng.uniform(4.0, 25.0)),
                      resistance_ohm=R, torque_constant_N_m_A=k, back_emf_V_s_rad=k, voltage_max_V=e,
                      friction=float(rng.uniform(0.4, 1.0)), wheels=wheels, name="random")
        stall_A = e / R
        if has["current_limit"]:
            fields["current_max_A"] = float(rng.uniform(0.3, 0.8)) * stall_A
        if has["battery"]:
            V = e * float(rng.uniform(0.95, 1.05))
            stall_W = len(wheels) * e * stall_A          # every motor at stall
            Rb = float(rng.uniform(0.3, 1.5)) * V**2 / (4 * stall_W)     # the bus collapses at 0.3-1.5x that
            fields.update(battery_voltage_V=V, battery_resistance_ohm=Rb)
            if has["battery_current_limit"]:
                fields["battery_current_max_A"] = float(rng.uniform(0.2, 0.6)) * len(wheels) * stall_A
        has["battery_current_limit"] &= has["battery"]
        if has["load_transfer"]:
            fields.update(com_height_m=float(rng.uniform(0.2, 0.8)) * L, tip_margin=float(rng.choice([0.0, 0.1])))
        try:
            robot = Robot(**fields)
        except ModelError:
            continue
        top = robot.wheel_radius_m * robot.wheel_speed_limit_rad_s
        stall_force_N = robot.torque_per_volt_N_m_V * e / robot.wheel_radius_m
        if 0.5 <= top <= 6.0 and stall_force_N > robot.traction_limit_N:
            return robot, has


def features_of(robot: Robot) -> dict:
    """Which of :data:`FEATURES` a robot has (from its fields), and its wheel count ``wheels``."""
    return {"mecanum": robot.has_rollers, "current_limit": robot.current_max_A is not None,
            "battery": robot.has_battery, "battery_current_limit": robot.battery_current_max_A is not None,
            "load_transfer": robot.has_load_transfer, "wheels": robot.wheel_count}


def random_robots(count: int, seed: int) -> list[tuple[Robot, dict]]:
    """``count`` random robots (:func:`random_robot`); robot ``i`` depends only on ``seed`` and ``i``."""
    return [random_robot(np.random.default_rng([seed, i])) for i in range(count)]


__all__ = ["FEATURES", "features_of", "random_robot", "random_robots"]
