"""The rows of the CSV files and the bag: ``trajectory.csv`` on the check grid, ``setpoints.csv``
resampled at a fixed rate.

The columns depend on the number of wheels ``N`` (:func:`trajectory_columns`,
:func:`setpoint_columns`).
"""

from __future__ import annotations

import numpy as np

from planner.errors import ProblemFileError
from planner.robot.model import HEADING, POSE, TWIST, to_world


def trajectory_columns(n_wheels: int, battery: bool = False) -> list[str]:
    """Header of ``trajectory.csv`` for ``n_wheels`` wheels (``8 + 4 N`` columns, one more with a battery).

    ``t`` [s]; the pose ``x, y`` [m], ``phi`` [rad]; the world-frame velocity ``vx, vy`` [m/s],
    ``omega`` [rad/s]; the wheel speeds ``w1..wN`` [rad/s]; the voltages ``E1..EN`` [V]; the
    traction forces ``T1..TN`` [N]; the motor currents ``I1..IN`` [A]; with ``battery``, the bus
    voltage ``V_bus`` [V] under the motors' power; last, ``segment`` (integer,
    dimensionless): the segment the row lies in (0 from the start to the first waypoint, ``k`` from
    waypoint ``k`` to ``k + 1``; a waypoint's own row belongs to the segment that starts there; 0
    everywhere without waypoints).

    The pose, velocities, wheel speeds and traction are the plan's (re-simulated) values at the
    row's ``t``. ``E1..EN`` are the voltages to apply from the row's ``t`` until the next row's
    ``t``, held (a zero-order hold): the plan's average voltage over that span
    (:func:`trajectory_rows`); the last row's (``t`` = the duration) are the final voltages.
    """
    wheels = range(1, int(n_wheels) + 1)
    return (["t", "x", "y", "phi", "vx", "vy", "omega"] + [f"w{i}" for i in wheels]
            + [f"E{i}" for i in wheels] + [f"T{i}" for i in wheels] + [f"I{i}" for i in wheels]
            + (["V_bus"] if battery else []) + ["segment"])


def setpoint_columns(n_wheels: int) -> list[str]:
    """Header of ``setpoints.csv`` for ``n_wheels`` wheels (``4 + 2 N`` columns).

    ``t`` [s]; the body-frame velocity ``vx_body, vy_body`` [m/s], ``omega`` [rad/s]; the
    wheel-speed setpoints ``w1..wN`` [rad/s]; the feed-forward voltages ``E1..EN`` [V], to hold for
    one sample period from ``t`` (:func:`setpoint_rows`).
    """
    wheels = range(1, int(n_wheels) + 1)
    return ["t", "vx_body", "vy_body", "omega"] + [f"w{i}" for i in wheels] + [f"E{i}" for i in wheels]


def trajectory_keep(result) -> np.ndarray:
    """Which check-grid points are rows of ``trajectory.csv``: bool mask, shape (n,).

    Each interval's end is dropped except the last (the next interval's start, under its own
    voltage, follows at the same time).
    """
    t = result.t_s
    keep = np.ones(len(t), bool)
    keep[:-1] &= np.diff(t) > 0  # drop the interval-end duplicates
    keep[-1] = True
    return keep


def row_segments(result, t) -> np.ndarray:
    """The segment index at times ``t`` [s], shape (n,) int: ``result.segment_of(t)``, else zeros.

    A result without ``segment_of`` (made before waypoints existed) is one segment.
    """
    t = np.atleast_1d(np.asarray(t, float))
    segment_of = getattr(result, "segment_of", None)
    return np.zeros(t.shape, int) if segment_of is None else np.asarray(segment_of(t), int)


def row_voltages(result) -> np.ndarray:
    """The ``E1..EN`` columns [V] of the rows of ``trajectory.csv`` (:func:`trajectory_keep`), shape (n, N).

    Ramped voltages (``result.controls.continuous``): row ``k`` carries the ramp's average over
    ``[t_k, t_{k+1})`` (for a linear ramp, its value at the span's midpoint), so that held until the
    next row it gives the plan's impulse over each span, without the half-row lag of the ramp's value
    at ``t_k``; the last row carries the final voltage. Held voltages and the ``cones`` set: the
    voltages in force at each row's time on the check grid (``result.voltages_on_grid_V``), as
    always (for held voltages that is the average too: each span lies within one interval).
    """
    keep = trajectory_keep(result)
    t, grid = result.t_s[keep], result.voltages_on_grid_V[keep]
    controls = getattr(result, "controls", None)
    if controls is None or not getattr(controls, "continuous", False) or len(t) < 2:
        return grid
    E = np.array(grid, float)
    E[:-1] = controls.span_average_V(t[:-1], t[1:])
    return E


def trajectory_rows(result) -> np.ndarray:
    """The rows of ``trajectory.csv``, shape (n, 8 + 4 N) (one more with a battery: ``V_bus``), in
    :func:`trajectory_columns` order.

    One row per check-grid point of :func:`trajectory_keep`, so every control change has a row.
    The velocity is world-frame (:func:`~planner.robot.model.to_world` of the state's body
    velocity). The last column is the segment index of the row's time (:func:`row_segments`),
    written as an integer.

    The voltage columns ``E1..EN`` [V] are a zero-order hold: apply each row's ``E`` from its ``t``
    until the next row's ``t`` (the last row's, at the duration, are the final voltages; nothing
    is held after them). With ramped voltages (``control: ramp``) each row carries the ramp's average
    over its span ``[t_k, t_{k+1})`` (:func:`row_voltages`), so that holding the rows reproduces the
    plan without lag: the ramp's value at ``t_k``, held, would lag the plan by half a row. Within a
    span the held voltage still differs from the ramp by up to half a row's change, and so does the
    traction (the rows are dense, >= ``SolverOptions.ramp_rows_hz``, to keep that small). With held
    voltages (``control: hold``) and the ``cones`` set, each row carries the voltage in force at its
    time (a row at an interval's start: that interval's held voltage). The states, wheel speeds,
    traction ``T1..TN`` [N] and motor currents ``I1..IN = (E - k_E n w) / R`` [A] are the plan's at
    the row's ``t`` (under the plan's own voltage there, which for a ramp is the ramp's value at ``t``).
    """
    keep = trajectory_keep(result)
    t = result.t_s
    X = result.states[keep]
    v_world = to_world(X[:, HEADING], X[:, TWIST])
    w, robot = result.wheel_speeds_rad_s[keep], result.robot
    E = result.voltages_on_grid_V[keep]
    bus = ([robot.bus_voltage_V(robot.electrical_power_W(w, E))] if robot.has_battery else [])
    return np.column_stack([t[keep], X[:, POSE], v_world, w, row_voltages(result), result.traction_N[keep],
                            robot.motor_currents_A(w, E), *bus, row_segments(result, t[keep])])


def setpoint_rows(result, rate_hz: float) -> np.ndarray:
    """Setpoints resampled at ``rate_hz``, shape (n, 4 + 2 N), in :func:`setpoint_columns` order.

    Sample ``j`` at ``t_j = j / rate_hz`` [s] (up to the duration): the body-frame velocity
    [m/s, m/s, rad/s] at ``t_j`` (linear interpolation of the check grid), the wheel speeds of
    rolling wheels at that velocity [rad/s] and the feed-forward voltages [V], which a controller
    holds for one period ``[t_j, t_j + 1/rate_hz)``:

    * ramped voltages: the ramp's average over that period (the last sample's period is cut at the
      duration; a sample at the duration itself carries the final voltage), for the same reason as
      the rows of ``trajectory.csv`` (:func:`trajectory_rows`): the ramp's value at ``t_j``, held
      for a period, lags the plan by half a period (at 50 Hz, 10 ms);
    * held voltages and the ``cones`` set: the voltages in force at ``t_j``, as the plan holds them
      (equal to the period's average whenever no switching time falls inside the period; the
      plan's switching times are not on the rate's grid, so an average there would blend two of
      the plan's voltages instead of keeping them).

    The velocity and wheel-speed setpoints stay the plan's values at ``t_j`` (references to track,
    not held inputs).
    """
    if not rate_hz > 0:
        raise ProblemFileError("--export-rate", "--export-rate", f"must be > 0 Hz, got {rate_hz}")
    robot = result.robot
    n = int(np.floor(result.duration_s * rate_hz + 1e-9)) + 1
    t = np.arange(n) / rate_hz
    v_body = result.sample_state(t)[:, TWIST]
    if not len(result.voltages_V):
        E = np.zeros((n, robot.wheel_count))
    elif result.controls.continuous:   # the ramp's average over each sample period
        E = result.controls.span_average_V(t, np.minimum(t + 1.0 / rate_hz, result.duration_s))
    else:                              # held: the voltages in force at each sample
        E = result.controls.voltages_at(t)
    return np.column_stack([t, v_body, robot.wheel_speeds(v_body), E])
