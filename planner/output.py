"""Writing results to disk: ``summary.json``, ``trajectory.csv`` and ``setpoints.csv``.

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

TRAJECTORY_COLUMNS = ["t", "x", "y", "phi", "vx", "vy", "omega", "w1", "w2", "w3",
                      "E1", "E2", "E3", "T1", "T2", "T3"]
SETPOINT_COLUMNS = ["t", "vx_body", "vy_body", "omega", "w1", "w2", "w3", "E1", "E2", "E3"]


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


def trajectory_rows(result) -> np.ndarray:
    """The rows of ``trajectory.csv``, shape (n, 16), in :data:`TRAJECTORY_COLUMNS` order.

    One row per check-grid point, each interval's end dropped except the last (the next
    interval's start, under its own voltage, follows at the same time), so a row's voltages
    hold until the next row's ``t`` and every control change has a row.
    """
    robot = result.robot
    t = result.t_s
    keep = np.ones(len(t), bool)
    keep[:-1] &= np.diff(t) > 0  # drop the interval-end duplicates
    keep[-1] = True
    X = result.states[keep]
    v = robot.world_velocity(X[:, 2], X[:, 3:])
    return np.column_stack([t[keep], X[:, :3], v, X[:, 3:], result.voltages_on_grid_V[keep],
                            result.traction_N[keep]])


def setpoint_rows(result, rate_hz: float) -> np.ndarray:
    """Setpoints resampled at ``rate_hz``, shape (n, 10), in :data:`SETPOINT_COLUMNS` order.

    Body-frame velocity [m/s, m/s, rad/s], wheel-speed setpoints [rad/s] and the feed-forward
    voltages [V] held at each sample time.
    """
    if not rate_hz > 0:
        raise ProblemFileError("--export-rate", "--export-rate", f"must be > 0 Hz, got {rate_hz}")
    robot = result.robot
    n = int(np.floor(result.duration_s * rate_hz + 1e-9)) + 1
    t = np.arange(n) / rate_hz
    X = result.sample_state(t)
    k = np.clip(np.searchsorted(result.times_s, t, side="right") - 1, 0, max(len(result.voltages_V) - 1, 0))
    E = result.voltages_V[k] if len(result.voltages_V) else np.zeros((n, 3))
    return np.column_stack([t, robot.body_velocity(X[:, 3:]), X[:, 3:], E])


def _write_csv(path: Path, columns, rows):
    np.savetxt(path, rows, delimiter=",", header=",".join(columns), comments="", fmt="%.10g")


def write_solution(directory, summary: dict, result, problem, force: bool = False,
                   export_rate_hz: float | None = None, plot: bool = False) -> Path:
    """Write ``summary.json``, and for a planner result ``trajectory.csv`` (and ``setpoints.csv``).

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
    """
    from .cli import _jsonable

    with atomic_directory(directory, force) as tmp:
        (tmp / "summary.json").write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
        if result is not None and len(result.t_s):
            _write_csv(tmp / "trajectory.csv", TRAJECTORY_COLUMNS, trajectory_rows(result))
            if export_rate_hz is not None:
                _write_csv(tmp / "setpoints.csv", SETPOINT_COLUMNS, setpoint_rows(result, export_rate_hz))
    return Path(directory)
