"""The rows of the CSV files and the bag: ``trajectory.csv`` on the check grid, ``setpoints.csv``
resampled at a fixed rate.

The columns depend on the number of wheels ``N`` (:func:`trajectory_columns`,
:func:`setpoint_columns`).
"""

from __future__ import annotations

import numpy as np

from planner.errors import ProblemFileError
from planner.robot.model import HEADING, POSE, TWIST, to_world


def trajectory_columns(n_wheels: int) -> list[str]:
    """Header of ``trajectory.csv`` for ``n_wheels`` wheels (``8 + 3 N`` columns).

    ``t`` [s]; the pose ``x, y`` [m], ``phi`` [rad]; the world-frame velocity ``vx, vy`` [m/s],
    ``omega`` [rad/s]; the wheel speeds ``w1..wN`` [rad/s]; the voltages ``E1..EN`` [V]; the
    traction forces ``T1..TN`` [N]; last, ``segment`` (integer, dimensionless): the segment the
    row lies in (0 from the start to the first waypoint, ``k`` from waypoint ``k`` to ``k + 1``;
    a waypoint's own row belongs to the segment that starts there; 0 everywhere without waypoints).
    """
    wheels = range(1, int(n_wheels) + 1)
    return (["t", "x", "y", "phi", "vx", "vy", "omega"] + [f"w{i}" for i in wheels]
            + [f"E{i}" for i in wheels] + [f"T{i}" for i in wheels] + ["segment"])


def setpoint_columns(n_wheels: int) -> list[str]:
    """Header of ``setpoints.csv`` for ``n_wheels`` wheels (``4 + 2 N`` columns).

    ``t`` [s]; the body-frame velocity ``vx_body, vy_body`` [m/s], ``omega`` [rad/s]; the
    wheel-speed setpoints ``w1..wN`` [rad/s]; the feed-forward voltages ``E1..EN`` [V].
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


def trajectory_rows(result) -> np.ndarray:
    """The rows of ``trajectory.csv``, shape (n, 8 + 3 N), in :func:`trajectory_columns` order.

    One row per check-grid point of :func:`trajectory_keep`, so a row's voltages hold until the
    next row's ``t`` and every control change has a row. The velocity is world-frame
    (:func:`~planner.robot.model.to_world` of the state's body velocity). The last column is the
    segment index of the row's time (:func:`row_segments`), written as an integer.
    """
    keep = trajectory_keep(result)
    t = result.t_s
    X = result.states[keep]
    v_world = to_world(X[:, HEADING], X[:, TWIST])
    return np.column_stack([t[keep], X[:, POSE], v_world, result.wheel_speeds_rad_s[keep],
                            result.voltages_on_grid_V[keep], result.traction_N[keep],
                            row_segments(result, t[keep])])



def setpoint_rows(result, rate_hz: float) -> np.ndarray:
    """Setpoints resampled at ``rate_hz``, shape (n, 4 + 2 N), in :func:`setpoint_columns` order.

    Body-frame velocity [m/s, m/s, rad/s] (linear interpolation of the check grid), the wheel
    speeds of rolling wheels at that velocity [rad/s] and the feed-forward voltages [V] held at
    each sample time.
    """
    if not rate_hz > 0:
        raise ProblemFileError("--export-rate", "--export-rate", f"must be > 0 Hz, got {rate_hz}")
    robot = result.robot
    n = int(np.floor(result.duration_s * rate_hz + 1e-9)) + 1
    t = np.arange(n) / rate_hz
    v_body = result.sample_state(t)[:, TWIST]
    if not len(result.voltages_V):
        E = np.zeros((n, robot.wheel_count))
    else:   # held, or the ramp's value at each sample
        E = result.controls.voltages_at(t)
    return np.column_stack([t, v_body, robot.wheel_speeds(v_body), E])
