"""What the browser draws of a plan: the robot's footprint, the path and the limits over time, as JSON.

Every array is sampled at most :data:`MAX_SAMPLES` times, uniformly in time, from the plan's own
re-simulated grid (the check's); the limits are the robot's physical ones (before planning margins),
the same that the check measures (:mod:`planner.check.measures`).
"""

from __future__ import annotations

import math
import types

import numpy as np

from planner.check.measures import normal_loads
from planner.cones.cones import velocity_cone
from planner.field.geometry import clearance_m

__all__ = ["BINDS_WITHIN", "DECIMALS", "MAX_SAMPLES", "baseline_view", "plan_view", "robot_view", "speed_limits_m_s"]

#: The most samples a plan's arrays carry to the page.
MAX_SAMPLES = 400
#: A limit binds where it is used to within this fraction (1 %).
BINDS_WITHIN = 0.01
#: The arrays are rounded to this many decimals (10 um, 10 us, 10 uV ...: far below what is drawn; the
#: JSON is a third of the unrounded size).
DECIMALS = 5


def robot_view(robot) -> dict:
    """The robot as the page draws it: ``name``, ``footprint_radius_m``, ``wheel_radius_m`` and each
    wheel's contact point and directions in the body frame (``x_m``, ``y_m``, ``drive_deg``, ``roller_deg``)."""
    xy = np.asarray(robot.wheel_positions_m, float)
    return {"name": robot.name, "footprint_radius_m": float(robot.footprint_radius_m),
            "wheel_radius_m": float(robot.wheel_radius_m),
            "wheels": [{"x_m": float(p[0]), "y_m": float(p[1]), "drive_deg": float(w.drive_deg),
                        "roller_deg": float(w.roller_deg)} for p, w in zip(xy, robot.wheels, strict=True)]}


def speed_limits_m_s(robot, states) -> np.ndarray:
    """The Velocity Cone's largest translational speed [m/s] in each state's direction of motion at its turn
    rate, shape (n,): ``max s`` with ``|J (s d, omega)| <= r u`` row by row (``d`` the unit body-frame
    velocity, the body x axis at rest); 0 where no speed in that direction is inside the cone at that
    turn rate.

    Parameters
    ----------
    states : ndarray, shape (n, 6)
        ``(x, y, phi, vx_body, vy_body, omega)``.
    """
    X = np.atleast_2d(np.asarray(states, float))
    v = X[:, 3:5]
    speed = np.hypot(v[:, 0], v[:, 1])
    d = np.where(speed[:, None] > 1e-9, v / np.where(speed > 1e-9, speed, 1.0)[:, None], [1.0, 0.0])
    rows = velocity_cone(robot).rows                    # |rows (vx, vy, omega)| <= 1
    along = d @ rows[:, :2].T                           # (n, h)
    turn = X[:, 5:6] * rows[:, 2][None, :]              # (n, h)
    with np.errstate(divide="ignore", invalid="ignore"):     # each row: -1 <= along s + turn <= 1
        hi = np.where(along > 0, (1.0 - turn) / along, np.where(along < 0, (-1.0 - turn) / along, np.inf))
        lo = np.where(along > 0, (-1.0 - turn) / along, np.where(along < 0, (1.0 - turn) / along, -np.inf))
    upper, lower = hi.min(axis=1), lo.max(axis=1)
    feasible = (upper >= lower) & ~((along == 0) & (np.abs(turn) > 1.0)).any(axis=1)
    return np.where(feasible, np.clip(upper, 0.0, None), 0.0)


def _uniform(t_s: np.ndarray, count: int) -> np.ndarray:
    """Indices of at most ``count`` grid points spread evenly in time (the first and last kept)."""
    if len(t_s) <= count:
        return np.arange(len(t_s))
    targets = np.linspace(t_s[0], t_s[-1], count)
    return np.unique(np.clip(np.searchsorted(t_s, targets), 0, len(t_s) - 1))


def _grid(result, robot):
    """The plan on its re-simulated grid: ``t_s``, ``states``, ``accelerations``, ``voltages_V``,
    ``wheel_speeds_rad_s``, ``traction_N`` (a :class:`PlanResult`'s own; for a re-planner's
    :class:`ReplanResult`, the voltages from its controls and the traction through the EOM)."""
    t = np.asarray(result.t_s, float)
    X = np.asarray(result.states, float)
    if hasattr(result, "traction_N"):
        E, w, T = result.voltages_on_grid_V, result.wheel_speeds_rad_s, result.traction_N
    else:
        E = result.controls.voltages_at(np.clip(t, 0.0, result.duration_s))
        w = robot.wheel_speeds(X[:, 3:6])
        T = robot.traction_from_controls(X, E)
    return types.SimpleNamespace(t_s=t, states=X, accelerations=np.asarray(result.accelerations, float),
                                 voltages_V=np.asarray(E, float), wheel_speeds_rad_s=np.asarray(w, float),
                                 traction_N=np.asarray(T, float))


def _binds(use: np.ndarray) -> bool:
    return bool(len(use)) and bool(np.nanmax(use) >= 1.0 - BINDS_WITHIN)


def plan_view(problem, result, source: str = "solve", max_samples: int = MAX_SAMPLES) -> dict | None:
    """The page's ``plan``: the path and the limits over time (see the API reference in ``docs/serve.md``).

    Parameters
    ----------
    problem : Problem
        Its robot and field (the clearance is measured against its obstacles' motion).
    result : PlanResult or ReplanResult
        A plan with a re-simulated grid; ``None`` (or no grid): ``None``.
    source : str
        ``"solve"`` (the main planner's) or ``"replan"`` (a live re-plan's).

    Returns
    -------
    dict or None
        ``t_s``, ``x_m``, ``y_m``, ``phi_rad``, ``speed_m_s``, ``speed_limit_m_s``, ``omega_rad_s`` (n);
        ``voltages_V``, ``traction_N`` (``|T_i|``), ``traction_limit_N`` (``mu N_i``), ``wheel_speeds_rad_s``
        (n x N); ``voltage_limit_V`` (n: ``min(V_bus, e)`` with a battery, else ``e``);
        ``wheel_speed_limit_rad_s``; ``clearance_m`` (n, or ``None`` without obstacles or keep-in);
        ``waypoint_times_s``; ``binding`` (which limits come within 1 % of theirs); ``verified``,
        ``reasons``, ``duration_s``, ``solve_time_s``, ``source``.
    """
    if result is None or len(getattr(result, "t_s", ())) < 2:
        return None
    robot = problem.robot
    g = _grid(result, robot)
    keep = _uniform(g.t_s, max_samples)
    X = g.states[keep]
    speed = np.hypot(X[:, 3], X[:, 4])
    limit = speed_limits_m_s(robot, X)
    E, w = g.voltages_V[keep], g.wheel_speeds_rad_s[keep]
    T = np.abs(g.traction_N[keep])
    cap = robot.friction * np.asarray(normal_loads(robot, g), float)[keep]
    e = np.full(len(keep), float(robot.voltage_max_V))
    if robot.has_battery:
        e = np.minimum(e, robot.bus_voltage_V(robot.electrical_power_W(w, E)))
    layout = problem.field_layout
    has_field = bool(layout.obstacles) or layout.keep_in is not None
    clearance = (clearance_m(X[:, :2], layout, robot.footprint_radius_m, g.t_s[keep]) if has_field else None)
    u = float(robot.wheel_speed_limit_rad_s)
    check = getattr(result, "check", None)
    with np.errstate(divide="ignore", invalid="ignore"):
        binding = {"voltage": _binds(np.abs(E).max(axis=1) / e),
                   "traction": _binds(np.where(cap > 0, T / np.where(cap > 0, cap, 1.0), np.inf).max(axis=1)),
                   "wheel_speed": _binds(np.abs(w).max(axis=1) / u),
                   "speed": _binds(np.where(limit > 0, speed / np.where(limit > 0, limit, 1.0), 0.0))}
    reasons = list(getattr(check, "reasons", ()) or ())
    if not reasons and getattr(result, "reason", ""):
        reasons = [result.reason]
    arrays = {"t_s": g.t_s[keep], "x_m": X[:, 0], "y_m": X[:, 1], "phi_rad": X[:, 2], "speed_m_s": speed,
              "speed_limit_m_s": limit, "omega_rad_s": X[:, 5], "voltages_V": E, "voltage_limit_V": e,
              "traction_N": T, "traction_limit_N": cap, "wheel_speeds_rad_s": w,
              "clearance_m": clearance}
    return {"source": source, "verified": bool(result.verified), "reasons": reasons,
            "duration_s": float(result.duration_s), "solve_time_s": float(result.solve_time_s),
            **{k: None if a is None else np.round(np.asarray(a, float), DECIMALS) for k, a in arrays.items()},
            "wheel_speed_limit_rad_s": u, "waypoint_times_s": [float(x) for x in _waypoint_times(result)],
            "binding": binding}


def _waypoint_times(result) -> tuple:
    times = getattr(result, "waypoint_times_s", None)
    if times is not None:
        return tuple(times)
    return ()


def baseline_view(base, max_samples: int = MAX_SAMPLES) -> dict | None:
    """The baseline motion the page draws dashed: ``kind``, ``duration_s`` and its path ``t_s``, ``x_m``, ``y_m``
    (``max_samples`` points)."""
    if base is None or not math.isfinite(getattr(base, "duration_s", math.nan)):
        return None
    samples = base.samples(max_samples)   # every baseline (the cubic, the trapezoid, the segmented cubic)
    t, pose = np.asarray(samples.t, float), np.asarray(samples.pose, float)
    return {"kind": base.kind, "duration_s": float(base.duration_s), "t_s": np.round(t, DECIMALS),
            "x_m": np.round(pose[:, 0], DECIMALS), "y_m": np.round(pose[:, 1], DECIMALS)}
