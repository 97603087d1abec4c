"""Design sweeps: the cones' limits over robot parameters, and optimal durations solved in parallel.

Section 5.5 of the paper remarks that the robot's motors are oversized for the friction
available: the Dynamics Acceleration Cone is far larger than the No-Slip Cone. This module
answers the questions that follow from it.

* :func:`cone_limits` / :func:`cone_limits_grid` -- ``D'`` (translation) and ``P'`` (rotation)
  of the three cones for a robot, or over a dense grid of robot parameters (cheap: closed-form
  cone computations, no solve).
* :func:`equal_cone_point` / :func:`equal_cone_points` -- the friction coefficient, supply
  voltage and gear ratio at which the Dynamics and No-Slip cones have equal ``D'`` (and equal
  ``P'``), by root finding (:func:`scipy.optimize.brentq`).
* :func:`sweep_durations` -- the optimal duration of one or more problems for each robot of a
  list, solved on one fixed coarse mesh (one start, no refinement) in parallel with a progress
  bar (tqdm): on local processes or a Dask cluster (``scheduler``, :mod:`planner.runs.executors`),
  the rows optionally streamed to a folder as they arrive (:mod:`planner.runs.streaming`).
* :func:`sweep_size` -- ``"ci"`` or ``"full"``, from the environment variable
  ``OMNIPLAN_SWEEP_SIZE`` (default ``"ci"`` when ``CI`` or ``OMNIPLAN_CI`` is set, else ``"full"``).

How the limits depend on the parameters (zero speed, Section 5.1-5.4)
--------------------------------------------------------------------
* No-Slip Cone: ``D' = mu g / 2`` and ``P' = mu g m L / J``, proportional to the friction ``mu``
  and independent of the motors (gear ratio ``n``, voltage ``e``).
* Dynamics Cone: ``G = e k_lr k_M r B^-T (n M_m)^-1`` with
  ``n M_m = (n J_m + J_L / n) I + (r^2 / n) B^-1 M B^-T``, so ``D'`` and ``P'`` are proportional
  to ``e`` and, as functions of ``n``, rise from 0, peak at the inertia-matching ratio
  ``n* = sqrt((J_L + r^2 lambda) / J_m)`` (``lambda = 2m/3`` for translation, ``J/(3 L^2)`` for
  rotation: about 51 and 28 for the shipped robot) and fall again. Below ``n*`` a larger gear
  ratio gives a *larger* dynamics ``D'``; above it, a smaller one.
* Velocity Cone: ``D' = r u`` and ``P' = r u / L`` with the no-load speed
  ``u = e / (n (k_E + k_3 / (k_lr k_M)))``: proportional to ``e / n``.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import time
from collections.abc import Callable, Iterable, Sequence

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from planner.cones.cones import dynamics_cone, no_slip_cone, velocity_cone
from planner.problem.frozen import Problem
from planner.robot.model import Robot
from planner.runs.executors import make_executor

#: The environment variable that chooses the sweep size (``"ci"`` or ``"full"``).
SWEEP_SIZE_ENV = "OMNIPLAN_SWEEP_SIZE"
#: The sweep sizes :func:`sweep_size` knows.
SWEEP_SIZES = ("ci", "full")
#: Keys of :func:`cone_limits`.
CONE_LIMIT_KEYS = ("velocity_D", "velocity_P", "dynamics_D", "dynamics_P", "no_slip_D", "no_slip_P")
#: Robot fields a sweep records in every row.
ROBOT_FIELDS = ("gear_ratio", "voltage_max_V", "friction", "current_max_A", "battery_resistance_ohm", "com_height_m")

_QUANTITIES = {"translation": "D", "rotation": "P"}


def _truthy(value: str | None) -> bool:
    return value is not None and value.strip().lower() not in ("", "0", "false", "no", "off")


def sweep_size(environ=None) -> str:
    """The sweep size to run: ``"ci"`` (a few solves) or ``"full"`` (the reader's sweep).

    Parameters
    ----------
    environ : mapping, optional
        The environment to read (default :data:`os.environ`).

    Returns
    -------
    str
        ``OMNIPLAN_SWEEP_SIZE`` when it is set; otherwise ``"ci"`` when ``CI`` or ``OMNIPLAN_CI``
        is set to a true value (anything but empty, ``0``, ``false``, ``no``, ``off``), else ``"full"``.

    Raises
    ------
    ValueError
        When ``OMNIPLAN_SWEEP_SIZE`` is set to something other than ``ci`` or ``full``.
    """
    env = os.environ if environ is None else environ
    size = env.get(SWEEP_SIZE_ENV)
    if size is not None and size.strip():
        size = size.strip().lower()
        if size not in SWEEP_SIZES:
            raise ValueError(f"{SWEEP_SIZE_ENV} must be one of {', '.join(SWEEP_SIZES)}, got {size!r}")
        return size
    return "ci" if _truthy(env.get("CI")) or _truthy(env.get("OMNIPLAN_CI")) else "full"


# ----------------------------------------------------------------------------- cone limits


def cone_limits(robot: Robot) -> dict:
    """``D'`` and ``P'`` of the three cones of a robot (at zero speed).

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    dict
        ``velocity_D`` [m/s], ``velocity_P`` [rad/s], ``dynamics_D`` [m/s^2], ``dynamics_P``
        [rad/s^2], ``no_slip_D`` [m/s^2], ``no_slip_P`` [rad/s^2] (floats, :data:`CONE_LIMIT_KEYS`).
    """
    out = {}
    for name, cone in (("velocity", velocity_cone(robot)), ("dynamics", dynamics_cone(robot)),
                       ("no_slip", no_slip_cone(robot))):
        out[f"{name}_D"] = cone.translational_max
        out[f"{name}_P"] = cone.rotational_max
    return out


def cone_limits_grid(robot: Robot, **axes: Sequence[float]) -> dict:
    """:func:`cone_limits` over the Cartesian product of robot parameter values.

    Parameters
    ----------
    robot : Robot
        The robot whose other fields are kept.
    **axes : sequence of float
        Robot field names (e.g. ``gear_ratio``, ``voltage_max_V``, ``friction``) and their values,
        in the order of the output's axes.

    Returns
    -------
    dict of str to ndarray
        One array per key of :data:`CONE_LIMIT_KEYS`, of shape ``(len(values_1), len(values_2), ...)``,
        plus each axis' values under its field name (1-D arrays).

    Examples
    --------
    >>> g = cone_limits_grid(robot, gear_ratio=np.geomspace(2, 100, 50), voltage_max_V=[6, 12, 24])
    >>> g["dynamics_D"].shape
    (50, 3)
    """
    if not axes:
        raise ValueError("give at least one robot field and its values")
    names = list(axes)
    values = [np.asarray(axes[n], float).ravel() for n in names]
    shape = tuple(len(v) for v in values)
    out = {k: np.empty(shape) for k in CONE_LIMIT_KEYS}
    for idx in itertools.product(*(range(s) for s in shape)):
        r = robot.replace(**{n: float(values[i][j]) for i, (n, j) in enumerate(zip(names, idx, strict=True))})
        for k, v in cone_limits(r).items():
            out[k][idx] = v
    for n, v in zip(names, values, strict=True):
        out[n] = v
    return out


def _difference(robot: Robot, field: str, quantity: str) -> Callable[[float], float]:
    key = _QUANTITIES[quantity]

    def f(x: float) -> float:
        lim = cone_limits(robot.replace(**{field: float(x)}))
        return lim[f"dynamics_{key}"] - lim[f"no_slip_{key}"]

    return f


def _check_quantity(quantity: str) -> None:
    if quantity not in _QUANTITIES:
        raise ValueError(f"quantity must be 'translation' or 'rotation', got {quantity!r}")


def dynamics_peak_gear_ratio(robot: Robot, quantity: str = "translation", bracket=(0.5, 2000.0)) -> float:
    """The gear ratio at which the Dynamics Cone's ``D'`` (or ``P'``) is largest.

    The inertia-matching ratio ``sqrt((J_L + r^2 lambda) / J_m)`` (module docstring), found
    numerically (bounded scalar minimisation in ``log n``).

    Parameters
    ----------
    robot : Robot
    quantity : {"translation", "rotation"}
        ``D'`` or ``P'``.
    bracket : (float, float)
        Search interval of the gear ratio.

    Returns
    -------
    float
    """
    _check_quantity(quantity)
    key = f"dynamics_{_QUANTITIES[quantity]}"

    def neg(log_n):
        return -cone_limits(robot.replace(gear_ratio=float(math.exp(log_n))))[key]

    res = minimize_scalar(neg, bounds=(math.log(bracket[0]), math.log(bracket[1])), method="bounded",
                          options={"xatol": 1e-10})
    return float(math.exp(res.x))


def equal_cone_point(robot: Robot, field: str, quantity: str = "translation", bracket=None,
                     xtol: float = 1e-10) -> float:
    """The value of one robot parameter at which the Dynamics and No-Slip cones' limits are equal.

    Solves ``dynamics(x) = no_slip(x)`` for ``D'`` (``quantity="translation"``) or ``P'``
    (``"rotation"``) with :func:`scipy.optimize.brentq`, the robot's other fields kept.

    Parameters
    ----------
    robot : Robot
    field : str
        A robot field: ``"friction"``, ``"voltage_max_V"`` or ``"gear_ratio"`` (any numeric field
        works when the difference changes sign over ``bracket``).
    quantity : {"translation", "rotation"}
    bracket : (float, float), optional
        Where to look. Defaults: friction ``(1e-3, 2)`` (the model's valid range), voltage
        ``(1e-3, 1e4)`` V, gear ratio ``(0.5, n*)`` where ``n*`` is
        :func:`dynamics_peak_gear_ratio` (the lower of the two crossings; pass ``(n*, 2000)``
        for the upper one).
    xtol : float
        Absolute tolerance of the root.

    Returns
    -------
    float
        The crossing, or ``nan`` when the difference does not change sign over ``bracket``
        (no crossing there).
    """
    _check_quantity(quantity)
    if bracket is None:
        if field == "friction":
            bracket = (1e-3, 2.0)
        elif field == "voltage_max_V":
            bracket = (1e-3, 1e4)
        elif field == "gear_ratio":
            bracket = (0.5, dynamics_peak_gear_ratio(robot, quantity))
        else:
            raise ValueError(f"no default bracket for {field!r}; pass bracket=(lo, hi)")
    f = _difference(robot, field, quantity)
    lo, hi = (float(b) for b in bracket)
    f_lo, f_hi = f(lo), f(hi)
    if f_lo == 0.0:
        return lo
    if f_hi == 0.0:
        return hi
    if np.sign(f_lo) == np.sign(f_hi):
        return math.nan
    return float(brentq(f, lo, hi, xtol=xtol))


def equal_cone_points(robot: Robot, gear_bracket=(0.5, 2000.0)) -> dict:
    """Where the Dynamics and No-Slip cones have equal ``D'`` and equal ``P'``, parameter by parameter.

    Each crossing varies one parameter of ``robot`` and keeps the others (see
    :func:`equal_cone_point`). Below a friction crossing (or above a voltage or gear-ratio one,
    within the rising branch) the No-Slip Cone is the smaller: the motors could slip the wheels.

    Parameters
    ----------
    robot : Robot
    gear_bracket : (float, float)
        Range of gear ratios searched.

    Returns
    -------
    dict
        ``{"translation": {...}, "rotation": {...}}``, each with

        * ``friction`` -- ``mu`` at which the two limits are equal (``nan`` above 2),
        * ``voltage_max_V`` -- ``e`` [V] at which they are equal,
        * ``gear_ratio_low``, ``gear_ratio_high`` -- the gear ratios below and above the peak at
          which they are equal (``nan`` when there is none in ``gear_bracket``),
        * ``gear_ratio_peak`` -- the gear ratio of the largest dynamics limit,
        * ``dynamics``, ``no_slip`` -- the two limits of ``robot`` itself, and ``ratio`` = dynamics / no_slip.
    """
    lim = cone_limits(robot)
    out = {}
    for quantity, key in _QUANTITIES.items():
        peak = dynamics_peak_gear_ratio(robot, quantity, gear_bracket)
        out[quantity] = {
            "friction": equal_cone_point(robot, "friction", quantity),
            "voltage_max_V": equal_cone_point(robot, "voltage_max_V", quantity),
            "gear_ratio_low": equal_cone_point(robot, "gear_ratio", quantity, (gear_bracket[0], peak)),
            "gear_ratio_high": equal_cone_point(robot, "gear_ratio", quantity, (peak, gear_bracket[1])),
            "gear_ratio_peak": peak,
            "dynamics": lim[f"dynamics_{key}"],
            "no_slip": lim[f"no_slip_{key}"],
            "ratio": lim[f"dynamics_{key}"] / lim[f"no_slip_{key}"],
        }
    return out


# ---------------------------------------------------------------------------- parallel solves


def grid_robots(robot: Robot, **axes: Sequence[float]) -> list[Robot]:
    """Robots over the Cartesian product of parameter values (the last axis varies fastest).

    Parameters
    ----------
    robot : Robot
    **axes : sequence of float
        Robot field names and their values, e.g. ``gear_ratio=[7, 14, 28], voltage_max_V=[12, 24]``.

    Returns
    -------
    list of Robot
        ``prod(len(values))`` robots, in :func:`itertools.product` order.
    """
    names = list(axes)
    return [robot.replace(**{n: float(v) for n, v in zip(names, combo, strict=True)})
            for combo in itertools.product(*(axes[n] for n in names))]


def _fresh(problem: Problem, robot: Robot | None = None) -> Problem:
    # a copy without the robot's cached properties (CasADi functions), cheap to pickle
    return problem.replace(robot=dataclasses.replace(robot if robot is not None else problem.robot))


def solve_row(problem: Problem, constraints: str = "full", intervals: int = 30, degree: int = 3,
              scheme: str = "radau", starts: int = 1) -> dict:
    """Solve one problem on a fixed mesh (no refinement) and return one flat row.

    The unit of work of :func:`sweep_durations`, run in a worker process; usable directly.

    Parameters
    ----------
    problem : Problem
    constraints : {"full", "cones", "no_slip_off"}
    intervals, degree : int
        The mesh: ``Collocation(intervals, degree, scheme)``.
    scheme : {"radau", "legendre"}
    starts : int
        Multi-start count.

    Returns
    -------
    dict
        ``problem``, the robot's :data:`ROBOT_FIELDS`, ``roller_deg`` (the largest ``|roller_deg|``),
        ``wheel_speed_limit_rad_s``, ``constraints``,
        ``intervals``, ``duration_s`` (``nan`` when infeasible or failed), ``status``,
        ``verified``, ``max_voltage_ratio``, ``max_traction_ratio``, ``max_wheel_speed_ratio``,
        ``solve_time_s``, ``reason`` (why there is no duration, else ``""``) and ``limits`` (each checked
        limit's ratio by name, ``{}`` without a plan).
    """
    from planner.errors import PlannerError
    from planner.ocp.transcription import Collocation
    from planner.solve.api import shared_planner

    robot = problem.robot
    row = {"problem": problem.name, **{f: getattr(robot, f) for f in ROBOT_FIELDS},
           "roller_deg": max(abs(w.roller_deg) for w in robot.wheels),
           "wheel_speed_limit_rad_s": robot.wheel_speed_limit_rad_s, "constraints": constraints,
           "intervals": intervals, "duration_s": math.nan, "status": "", "verified": False,
           "max_voltage_ratio": math.nan, "max_traction_ratio": math.nan, "max_wheel_speed_ratio": math.nan,
           "solve_time_s": math.nan, "reason": "", "limits": {}}
    t0 = time.perf_counter()
    try:
        p = problem.with_settings(constraints=constraints)
        res = shared_planner(p).solve(p, method=Collocation(intervals, degree, scheme), starts=starts, refine=False)
    except PlannerError as exc:
        row.update(status="infeasible", reason=str(exc), solve_time_s=time.perf_counter() - t0)
        return row
    c = res.check
    row.update(duration_s=res.duration_s if res.status.value != "solver_failed" else math.nan,
               status=res.status.value, verified=res.verified, max_voltage_ratio=c.max_voltage_ratio,
               max_traction_ratio=c.max_traction_ratio, max_wheel_speed_ratio=c.max_wheel_speed_ratio,
               solve_time_s=res.solve_time_s, reason="; ".join(c.reasons),
               limits={name: lim.ratio for name, lim in c.limits.items()})
    return row


def parallel_map(fn: Callable, items: Iterable, workers: int = 2, progress: bool = True, desc: str = "sweep",
                 mp_context: str | None = "spawn", scheduler=None) -> list:
    """``[fn(item) for item in items]`` on worker processes or a Dask cluster, in the order of ``items``.

    Parameters
    ----------
    fn : callable
        A module-level (picklable) function of one argument.
    items : iterable
        Picklable arguments.
    workers : int
        Worker processes of the default scheduler; ``1`` runs in this process (no pool).
    progress : bool
        Show a tqdm progress bar (on stderr), advanced as items finish.
    desc : str
        The progress bar's label.
    mp_context : str or None
        Start method of the process pool (``"spawn"``: fresh interpreters, safe in notebooks and
        with threaded libraries; ``None``: the platform default). With ``"spawn"`` a *script* that
        calls this must do so under ``if __name__ == "__main__":`` (the workers import the main
        module); notebooks and test runners need nothing.
    scheduler : str, optional
        ``processes[:N]`` (default, ``N = workers``), ``dask-local[:N]`` or ``tcp://HOST:PORT``
        (:func:`planner.runs.executors.make_executor`).

    Returns
    -------
    list
        The results, in the order of ``items``.
    """
    with make_executor(scheduler, workers=workers, mp_context=mp_context) as ex:
        return ex.map(fn, items, progress=progress, desc=desc, unit="solve")


@dataclasses.dataclass(frozen=True)
class _Job:
    problem: Problem
    constraints: str
    intervals: int
    degree: int
    scheme: str
    starts: int
    robot_index: int = 0


def sweep_task_key(problem_name: str, robot_index: int) -> str:
    """The name of one sweep task (its row's ``task``): ``"<problem>#<robot index>"``."""
    return f"{problem_name}#{int(robot_index)}"


def _run_job(job: _Job) -> dict:
    row = solve_row(job.problem, job.constraints, job.intervals, job.degree, job.scheme, job.starts)
    row.update(robot_index=job.robot_index, task=sweep_task_key(job.problem.name, job.robot_index))
    return row


def sweep_durations(problem: Problem | Sequence[Problem], robots: Sequence[Robot], constraints: str = "full",
                    intervals: int = 30, workers: int = 2, progress: bool = True, degree: int = 3,
                    scheme: str = "radau", starts: int = 1, scheduler=None, stream=None) -> list[dict]:
    """Optimal durations of a problem (or several) for each robot of a list, solved in parallel.

    Every solve uses the same fixed coarse mesh, one start and no refinement, so the durations
    are comparable across the sweep (but a few percent above the refined optimum: the coarse
    mesh's zero-order-hold controls cost time).

    Parameters
    ----------
    problem : Problem or sequence of Problem
        The boundary-condition problem(s); each is solved with each robot in place of its own.
    robots : sequence of Robot
        E.g. from :func:`grid_robots`.
    constraints : {"full", "cones", "no_slip_off"}
    intervals : int
        Collocation intervals of the fixed mesh.
    workers : int
        Worker processes of the default scheduler; ``1`` solves in this process.
    progress : bool
        Show a tqdm progress bar.
    degree : int
    scheme : {"radau", "legendre"}
    starts : int
        Multi-start count per solve.
    scheduler : str, optional
        ``processes[:N]`` (default), ``dask-local[:N]`` or ``tcp://HOST:PORT``
        (:func:`planner.runs.executors.make_executor`): the same rows on any of them.
    stream : planner.runs.streaming.RowStream, optional
        Rows streamed as they arrive (keyed by ``task``); the tasks it already holds are skipped.

    Returns
    -------
    list of dict
        One row per (problem, robot), problem-major, in the order given: the rows of
        :func:`solve_row` plus ``robot_index`` and ``task`` (:func:`sweep_task_key`). A problem the
        robot cannot do (a boundary speed outside its Velocity Cone) gives ``status = "infeasible"``
        and ``duration_s = nan`` (``None`` in streamed rows).
    """
    from planner.runs.streaming import collect_rows

    problems = [problem] if isinstance(problem, Problem) else list(problem)
    jobs = [_Job(_fresh(p, r), constraints, int(intervals), int(degree), scheme, int(starts), i)
            for p in problems for i, r in enumerate(robots)]
    keys = [sweep_task_key(j.problem.name, j.robot_index) for j in jobs]
    return collect_rows(_run_job, jobs, keys, scheduler=scheduler, workers=workers, stream=stream,
                        progress=progress, desc=f"sweep ({constraints})", unit="solve")


def bench_rows(problems: Sequence[Problem], workers: int = 2, progress: bool = True, scheduler=None) -> list[dict]:
    """:func:`planner.runs.bench.bench_one` of each problem, in parallel (order kept).

    Parameters
    ----------
    problems : sequence of Problem
    workers : int
        Worker processes of the default scheduler.
    progress : bool
    scheduler : str, optional
        ``processes[:N]`` (default), ``dask-local[:N]`` or ``tcp://HOST:PORT``.

    Returns
    -------
    list of dict
        The benchmark rows (``cones`` and ``full`` on :data:`~planner.ocp.meshes.BENCH_MESH`).
    """
    from planner.runs.bench import bench_one

    return parallel_map(bench_one, [_fresh(p) for p in problems], workers=workers, progress=progress,
                        desc="bench", scheduler=scheduler)
