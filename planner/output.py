"""Writing results to disk: ``summary.json``, ``trajectory.csv`` and ``setpoints.csv``.

The CSV columns depend on the number of wheels ``N`` (:func:`trajectory_columns`,
:func:`setpoint_columns`): ``trajectory.csv`` has ``t, x, y, phi, vx, vy, omega`` (world-frame
velocity), ``w1..wN``, ``E1..EN``, ``T1..TN`` and ``segment`` (the index of the segment between
waypoints each row lies in, :meth:`~planner.result.PlanResult.segment_of`); ``setpoints.csv`` has ``t, vx_body, vy_body,
omega, w1..wN, E1..EN``.

With ``rosbag=True`` the folder also holds ``plan_bag/``, the plan as a ROS 2 bag
(:mod:`planner.rosbag_out`).

An output folder is written atomically: everything goes into a temporary folder beside the
target, which is renamed into place only when complete, so an interrupted or failed run
leaves neither partial files nor the folder.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .errors import ProblemFileError
from .jsonio import jsonable
from .model import HEADING, POSE, TWIST, to_world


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


def ensure_writable(directory, force: bool) -> Path:
    """Refuse an existing output folder unless ``force`` (checked before any work is done)."""
    d = Path(directory)
    if d.exists() and not force:
        raise ProblemFileError(str(d), "--out", "the output folder exists; pass --force to replace it")
    if d.exists() and not d.is_dir():
        raise ProblemFileError(str(d), "--out", "exists and is not a folder")
    return d


@contextlib.contextmanager
def atomic_directory(directory, force: bool = False):
    """Context manager yielding a temporary folder that replaces ``directory`` on success.

    On any exception the temporary folder is removed and ``directory`` is left as it was.
    """
    target = ensure_writable(directory, force)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
    try:
        yield tmp
        if target.exists():
            trash = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
            os.replace(target, trash / target.name)
            os.replace(tmp, target)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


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
    (:func:`~planner.model.to_world` of the state's body velocity). The last column is the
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


def _write_csv(path: Path, columns, rows):
    """Write ``rows`` (n, len(columns)) with a header line, 12 significant digits per value."""
    np.savetxt(path, rows, delimiter=",", header=",".join(columns), comments="", fmt="%.12g")


def write_solution(directory, summary: dict, result, problem, force: bool = False,
                   export_rate_hz: float | None = None, plot: bool = False, rosbag: bool = False,
                   stamp_s: float = 0.0) -> Path:
    """Write ``summary.json``, and for a planner result ``trajectory.csv`` (and ``setpoints.csv``, ``plan_bag/``).

    Parameters
    ----------
    directory : path
        Output folder (replaced atomically; refused if it exists unless ``force``).
    summary : dict
        The JSON object of ``omniplan solve``.
    result : PlanResult or None
    problem : Problem
    export_rate_hz : float, optional
        Also write ``setpoints.csv`` at this rate [Hz].
    rosbag : bool
        Also write the ROS 2 bag ``plan_bag/`` (:func:`planner.rosbag_out.write_plan_bag`), its
        ``/plan/cmd_vel`` and ``/plan/wheels`` at ``export_rate_hz`` (default
        :data:`~planner.rosbag_out.DEFAULT_BAG_RATE_HZ`, and ``setpoints.csv`` is written at that rate).
    stamp_s : float
        The bag's start time [s].
    """
    if rosbag and export_rate_hz is None:
        from .rosbag_out import DEFAULT_BAG_RATE_HZ

        export_rate_hz = DEFAULT_BAG_RATE_HZ
    with atomic_directory(directory, force) as tmp:
        (tmp / "summary.json").write_text(json.dumps(jsonable(summary), indent=2) + "\n")
        if result is not None and len(result.t_s):
            n_wheels = result.robot.wheel_count
            _write_csv(tmp / "trajectory.csv", trajectory_columns(n_wheels), trajectory_rows(result))
            if export_rate_hz is not None:
                _write_csv(tmp / "setpoints.csv", setpoint_columns(n_wheels), setpoint_rows(result, export_rate_hz))
            if rosbag:
                from .rosbag_out import BAG_DIR, write_plan_bag

                write_plan_bag(tmp / BAG_DIR, result, export_rate_hz, stamp_s)
    return Path(directory)
