"""Writing results to disk: ``summary.json``, ``trajectory.csv`` and ``setpoints.csv``.

The CSV columns depend on the number of wheels ``N`` (:func:`trajectory_columns`,
:func:`setpoint_columns`): ``trajectory.csv`` has ``t, x, y, phi, vx, vy, omega`` (world-frame
velocity), ``w1..wN``, ``E1..EN``, ``T1..TN``, ``I1..IN`` (motor currents [A]) and ``segment``
(the index of the segment between waypoints each row lies in,
:meth:`~planner.result.PlanResult.segment_of`); ``setpoints.csv`` has ``t, vx_body, vy_body, omega,
w1..wN, E1..EN``.

The voltages ``E1..EN`` [V] of both files are held values: apply each row's until the next row's
``t`` (``trajectory.csv``) or for one sample period (``setpoints.csv``). With ramped voltages they
are the ramp's average over that span, so that holding them reproduces the plan without lag
(:func:`~planner.io.rows.trajectory_rows`, :func:`~planner.io.rows.setpoint_rows`).

With ``rosbag=True`` the folder also holds ``plan_bag/``, the plan as a ROS 2 bag
(:mod:`planner.io.bag`).

An output folder is written atomically: everything goes into a temporary folder beside the
target, which is renamed into place only when complete, so an interrupted or failed run
leaves neither partial files nor the folder.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from planner.errors import ProblemFileError
from planner.io.bag import BAG_DIR, DEFAULT_BAG_RATE_HZ, write_plan_bag
from planner.io.jsonable import jsonable
from planner.io.rows import setpoint_columns, setpoint_rows, trajectory_columns, trajectory_rows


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


def csv_text(columns, rows) -> str:
    """``rows`` (n, len(columns)) as CSV text with a header line, 12 significant digits per value."""
    buf = io.StringIO()
    np.savetxt(buf, rows, delimiter=",", header=",".join(columns), comments="", fmt="%.12g")
    return buf.getvalue()


def _write_csv(path: Path, columns, rows):
    """Write ``rows`` (n, len(columns)) with a header line, 12 significant digits per value."""
    Path(path).write_text(csv_text(columns, rows))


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
        Also write the ROS 2 bag ``plan_bag/`` (:func:`planner.io.bag.write_plan_bag`), its
        ``/plan/cmd_vel`` and ``/plan/wheels`` at ``export_rate_hz`` (default
        :data:`~planner.io.bag.DEFAULT_BAG_RATE_HZ`, and ``setpoints.csv`` is written at that rate).
    stamp_s : float
        The bag's start time [s].
    """
    if rosbag and export_rate_hz is None:
        export_rate_hz = DEFAULT_BAG_RATE_HZ
    with atomic_directory(directory, force) as tmp:
        (tmp / "summary.json").write_text(json.dumps(jsonable(summary), indent=2) + "\n")
        if result is not None and len(result.t_s):
            n_wheels = result.robot.wheel_count
            battery = bool(getattr(result.robot, "has_battery", False))
            _write_csv(tmp / "trajectory.csv", trajectory_columns(n_wheels, battery), trajectory_rows(result))
            if export_rate_hz is not None:
                _write_csv(tmp / "setpoints.csv", setpoint_columns(n_wheels), setpoint_rows(result, export_rate_hz))
            if rosbag:
                write_plan_bag(tmp / BAG_DIR, result, export_rate_hz, stamp_s)
    return Path(directory)
