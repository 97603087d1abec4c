"""``omniplan bench``: optimal vs cubic durations over the shipped and random problems.

Every problem is solved on one fixed, documented mesh so runs are comparable:
:data:`BENCH_MESH` (40 Radau intervals of degree 3), one start, no refinement.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import time
from pathlib import Path

import numpy as np

from planner.errors import InfeasibleProblem, PlannerError
from planner.field.problem_baseline import baseline_motion, cubic_at_limits
from planner.ocp.meshes import BENCH_MESH
from planner.problem.frozen import BoundaryState, Problem, load_problem, load_robot


def random_problems(count: int, seed: int, robot_path) -> list[Problem]:
    """``count`` seeded random problems in a 4 m x 4 m field.

    Start and goal uniformly in ``[-2, 2]^2`` m, headings uniform in ``[-pi, pi]``, speeds up to
    60 % of the Velocity Cone's D' in random directions (inside every cone at any heading); one
    problem in three also requires a rotation (goal heading = start heading + U(-pi, pi)), the
    others keep the heading.
    """
    rng = np.random.default_rng(seed)
    robot = load_robot(robot_path)
    from planner.cones.cones import velocity_cone

    vmax = 0.6 * velocity_cone(robot).translational_max
    out = []
    for i in range(count):
        p0, p1 = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        phi0 = rng.uniform(-math.pi, math.pi)
        phi1 = phi0 + (rng.uniform(-math.pi, math.pi) if i % 3 == 0 else 0.0)

        def vel():
            s, h = rng.uniform(0, vmax), rng.uniform(-math.pi, math.pi)
            return (s * math.cos(h), s * math.sin(h), 0.0)

        out.append(Problem(name=f"random_{seed}_{i:03d}", robot=robot,
                           start=BoundaryState((*p0, phi0), vel()), goal=BoundaryState((*p1, phi1), vel()),
                           description="bench random problem", robot_path=str(robot_path)))
    return out


def bench_one(problem: Problem) -> dict:
    """Durations and checks of one problem on :data:`BENCH_MESH` (``cones`` and ``full``), each
    solved by this process's planner of its robot and set (:func:`planner.solve.api.shared_planner`)."""
    from planner.solve.api import shared_planner

    row = {"problem": problem.name}
    if problem.expect == "infeasible":
        row.update(skipped=True, reason="expected infeasible")
        return row
    try:
        row["baseline_duration_s"] = baseline_motion(problem).duration_s
        row["cubic_duration_s"] = row["baseline_duration_s"]
        row["cubic_cone_duration_s"] = cubic_at_limits(problem).duration_s
    except PlannerError as exc:
        row.update(skipped=True, reason=str(exc))
        return row
    for cs in ("cones", "full"):
        p = problem.with_settings(constraints=cs)
        try:
            r = shared_planner(p).solve(p, method=BENCH_MESH, starts=1, refine=False)
        except InfeasibleProblem as exc:
            row[f"{cs}_status"] = "infeasible"
            row[f"{cs}_reason"] = str(exc)
            continue
        row[f"{cs}_duration_s"] = r.duration_s
        row[f"{cs}_verified"] = r.verified
        row[f"{cs}_status"] = r.status.value
        row[f"{cs}_solve_time_s"] = r.solve_time_s
        row[f"{cs}_iterations"] = r.iterations
        row[f"{cs}_linear_solver_fallbacks"] = r.solver.linear_solver_fallbacks
    row["verified"] = bool(row.get("full_verified"))
    if row["verified"] and row.get("full_duration_s", 0) > 0:
        row["speedup"] = row["cubic_cone_duration_s"] / row["full_duration_s"]
        row["speedup_vs_baseline"] = row["baseline_duration_s"] / row["full_duration_s"]
    return row


def aggregate(rows: list[dict]) -> dict:
    """Success rate, median and minimum speedup, median and max solve time of ``full``."""
    ran = [r for r in rows if not r.get("skipped")]
    ok = [r for r in ran if r.get("verified")]
    sp = [r["speedup"] for r in ok if "speedup" in r]
    st = [r["full_solve_time_s"] for r in ran if "full_solve_time_s" in r]
    return {"problems": len(rows), "skipped": len(rows) - len(ran), "solved": len(ran), "verified": len(ok),
            "success_rate": len(ok) / len(ran) if ran else math.nan,
            "median_speedup": statistics.median(sp) if sp else math.nan,
            "min_speedup": min(sp) if sp else math.nan,
            "median_solve_time_s": statistics.median(st) if st else math.nan,
            "max_solve_time_s": max(st) if st else math.nan,
            "mesh": {"intervals": BENCH_MESH.intervals, "degree": BENCH_MESH.degree,
                     "scheme": BENCH_MESH.scheme, "starts": 1, "refine": False}}


def bench_run_info(seed: int, robot_path) -> dict:
    """What a benchmark run is, for ``run.json`` of a streamed run (compared on ``--resume``).

    The random problems' count is not part of it: problem ``i`` of a seed does not depend on the
    count, so a resumed run may add problems.
    """
    return {"command": "bench", "seed": int(seed), "robot": str(Path(robot_path).resolve()),
            "mesh": {"intervals": BENCH_MESH.intervals, "degree": BENCH_MESH.degree, "scheme": BENCH_MESH.scheme,
                     "starts": 1, "refine": False}}


def run_bench(paths, random_count: int, seed: int, robot_path, progress: bool = True, scheduler=None,
              stream=None, workers: int | None = None) -> dict:
    """Run the benchmark: :func:`bench_one` of the shipped and the random problems.

    Parameters
    ----------
    paths : sequence of path
        Problem files (those without both boundary states are left out).
    random_count, seed : int
        Random problems to add (:func:`random_problems`).
    robot_path : path
        Robot of the random problems.
    progress : bool
        tqdm progress bar on stderr.
    scheduler : str, optional
        ``processes[:N]`` (default), ``dask-local[:N]`` or ``tcp://HOST:PORT``
        (:func:`planner.runs.executors.make_executor`).
    stream : planner.runs.streaming.RowStream, optional
        Rows go to its ``rows.jsonl`` as they arrive; the problems it already holds are not re-run.
    workers : int, optional
        Worker count when the scheduler gives none (default: the CPU count).

    Returns
    -------
    dict
        ``rows`` (in problem order), ``aggregate`` (:func:`aggregate`), ``wall_time_s`` [s],
        ``scheduler`` (the spec run) and ``resumed`` (rows taken from ``stream``).
    """
    from planner.runs.executors import parse_scheduler
    from planner.runs.streaming import collect_rows

    spec = parse_scheduler(scheduler)
    t0 = time.perf_counter()
    problems = [load_problem(p) for p in paths]
    problems = [p for p in problems if p.start is not None and p.goal is not None] + \
        random_problems(random_count, seed, robot_path)
    # copies without the robots' cached CasADi functions: cheap to send to a worker
    tasks = [p.replace(robot=dataclasses.replace(p.robot)) for p in problems]
    names = [p.name for p in problems]
    resumed = sum(n in stream.done for n in names) if stream is not None else 0
    rows = collect_rows(bench_one, tasks, names, scheduler=spec, workers=workers, stream=stream,
                        progress=progress, desc="bench", unit="problem")
    return {"rows": rows, "aggregate": aggregate(rows), "wall_time_s": time.perf_counter() - t0,
            "scheduler": str(spec), "resumed": resumed}
