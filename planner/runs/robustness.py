"""The robustness report's problems and its unit of work (used by ``benchmarks/robustness_report.py``).

Draws seeded random boundary-condition problems for a robot, a third of them deliberately hard
(boundary speeds up to 1.1x the Velocity Cone's D', so some lie outside it; rotations up to 2.5
turns; moves up to 8 m), solves each with the ``full`` constraint set on one coarse mesh
(:data:`MESH`: 30 Radau intervals of degree 3, one start, no refinement) and sorts the outcome:

* verified -- the plan passed the independent re-simulation check;
* infeasible with a reason -- ``InfeasibleProblem`` with a message, or a returned plan that is
  not verified and says why (``check.reasons`` or ``notes``);
* crashed -- any other exception, or a failure without a reason (must be 0).

:func:`classify` is a pure module-level function so that a process pool or a Dask cluster
(:mod:`planner.runs.executors`) runs it by name; :func:`run_report` runs it over the problems.
"""

from __future__ import annotations

import dataclasses
import math
import time
import traceback

import numpy as np

from planner.cones.cones import velocity_cone
from planner.errors import InfeasibleProblem
from planner.ocp.transcription import Collocation
from planner.problem.frozen import BoundaryState, Problem

#: The mesh of every solve of the report.
MESH = Collocation(30, 3)
#: The outcomes a row can have.
OUTCOMES = ("verified", "infeasible", "crashed")


def random_problems(count: int, seed: int, robot=None) -> list[Problem]:
    """``count`` seeded random problems; every third one is deliberately hard.

    Problem ``i`` depends only on ``seed`` and ``i`` (not on ``count``), so a larger count extends
    a run.

    Parameters
    ----------
    count : int
        Number of problems.
    seed : int
        Seed of ``numpy.random.default_rng``.
    robot : Robot or None
        The robot of every problem; ``None``: each problem its own random robot
        (:func:`planner.runs.random_robots.random_robot`, seeded by ``(seed, i)``): 3-6 omni wheels
        or mecanum, with or without a current limit, a battery and load transfer.

    Returns
    -------
    list of Problem
        Named ``robust_<seed>_<i>`` (``_hard`` appended for the hard ones).
    """
    from planner.runs.random_robots import random_robot

    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        bot = robot if robot is not None else random_robot(np.random.default_rng([seed, i]))[0]
        d_v = velocity_cone(bot).translational_max
        hard = i % 3 == 2
        reach = 4.0 if hard else 1.5
        p0 = rng.uniform(-reach, reach, 2)
        p1 = rng.uniform(-reach, reach, 2)
        phi0 = float(rng.uniform(-math.pi, math.pi))
        turn = rng.uniform(-5 * math.pi, 5 * math.pi) if hard else rng.uniform(-math.pi, math.pi) * (i % 2)
        vmax = (1.1 if hard else 0.6) * d_v

        def velocity(vmax=vmax):
            s, h = rng.uniform(0, vmax), rng.uniform(-math.pi, math.pi)
            return (s * math.cos(h), s * math.sin(h), 0.0)

        out.append(Problem(name=f"robust_{seed}_{i:03d}{'_hard' if hard else ''}", robot=bot,
                           start=BoundaryState((*p0, phi0), velocity()),
                           goal=BoundaryState((*p1, phi0 + float(turn)), velocity())))
    return out


def classify(problem: Problem) -> dict:
    """Solve one problem on :data:`MESH` and sort its outcome (``verified``, ``infeasible``, ``crashed``).

    Returns
    -------
    dict
        ``problem``, ``outcome``, ``reason``, ``duration_s`` [s] (``None`` without a plan),
        ``solve_time_s`` [s] (wall time of this call), ``robot`` (its features:
        :func:`planner.runs.random_robots.features_of`), ``limits`` (each checked limit's ratio of a
        returned plan, ``{}`` without one) and, for a crash, ``traceback``.
    """
    from planner.runs.random_robots import features_of
    from planner.solve.api import shared_planner

    t0 = time.perf_counter()
    row = {"problem": problem.name, "duration_s": None, "robot": features_of(problem.robot), "limits": {}}
    try:
        r = shared_planner(problem).solve(problem, method=MESH, starts=1, refine=False)
    except InfeasibleProblem as exc:
        ok = bool(str(exc).strip())
        row.update(outcome="infeasible" if ok else "crashed", reason=str(exc) or "InfeasibleProblem without a message")
    except Exception as exc:  # what the report exists to count
        row.update(outcome="crashed", reason=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc())
    else:
        row["duration_s"] = r.duration_s
        row["limits"] = {name: float(lim.ratio) for name, lim in r.check.limits.items() if lim.checked}
        if r.verified:
            row.update(outcome="verified", reason="")
        elif r.check.reasons or r.notes:
            row.update(outcome="infeasible", reason=f"{r.status.value}: " + "; ".join(r.check.reasons or r.notes))
        else:
            row.update(outcome="crashed", reason=f"{r.status.value} without a reason")
    row["solve_time_s"] = time.perf_counter() - t0
    return row


def report_run_info(seed: int, robot_path) -> dict:
    """What a robustness run is, for ``run.json`` of a streamed run (compared on ``--resume``)."""
    return {"command": "robustness", "seed": int(seed), "robot": str(robot_path),
            "mesh": {"intervals": MESH.intervals, "degree": MESH.degree, "scheme": MESH.scheme,
                     "starts": 1, "refine": False, "constraints": "full"}}


def summarize(rows: list[dict], seed: int) -> dict:
    """Counts of the outcomes: ``tried``, ``verified``, ``infeasible``, ``crashed``, ``seed``, ``mesh``;
    ``by_feature`` (the same counts over the rows whose robot has each feature, and ``wheels=N``) and
    ``max_verified_ratio`` (the largest limit ratio of any verified plan)."""
    counts = {k: sum(r["outcome"] == k for r in rows) for k in OUTCOMES}
    by_feature = {}
    for r in rows:
        feats = r.get("robot") or {}
        keys = [k for k, v in feats.items() if k != "wheels" and v] + [f"wheels={feats.get('wheels')}"]
        for k in keys:
            c = by_feature.setdefault(k, {o: 0 for o in OUTCOMES})
            c[r["outcome"]] += 1
    ratios = [max(r["limits"].values()) for r in rows if r["outcome"] == "verified" and r.get("limits")]
    return {"tried": len(rows), **counts, "seed": seed, "by_feature": dict(sorted(by_feature.items())),
            "max_verified_ratio": max(ratios) if ratios else None,
            "mesh": {"intervals": MESH.intervals, "degree": MESH.degree, "scheme": MESH.scheme,
                     "starts": 1, "refine": False, "constraints": "full"}}


def run_report(count: int, seed: int, robot, scheduler=None, stream=None, progress: bool = True,
               workers: int | None = None) -> dict:
    """:func:`classify` over :func:`random_problems` on a scheduler.

    Parameters
    ----------
    count, seed : int
    robot : Robot
    scheduler : str, optional
        ``processes[:N]`` (default), ``dask-local[:N]`` or ``tcp://HOST:PORT``.
    stream : planner.runs.streaming.RowStream, optional
        Rows go to its ``rows.jsonl`` as they arrive; the problems it holds are not re-run.
    progress : bool
        tqdm progress bar on stderr.
    workers : int, optional
        Worker count when the scheduler gives none.

    Returns
    -------
    dict
        ``summary`` (:func:`summarize` plus ``wall_time_s``, ``scheduler``, ``resumed``) and
        ``rows`` (in problem order).
    """
    from planner.runs.executors import parse_scheduler
    from planner.runs.streaming import collect_rows

    spec = parse_scheduler(scheduler)
    t0 = time.perf_counter()
    problems = random_problems(count, seed, robot)
    names = [p.name for p in problems]
    tasks = [p.replace(robot=dataclasses.replace(p.robot)) for p in problems]
    resumed = sum(n in stream.done for n in names) if stream is not None else 0
    rows = collect_rows(classify, tasks, names, scheduler=spec, workers=workers, stream=stream,
                        progress=progress, desc="robustness", unit="problem")
    summary = {**summarize(rows, seed), "wall_time_s": time.perf_counter() - t0, "scheduler": str(spec),
               "resumed": resumed}
    return {"summary": summary, "rows": rows}
