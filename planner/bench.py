"""``omniplan bench``: optimal vs cubic durations over the shipped and random problems.

Every problem is solved on one fixed, documented mesh so runs are comparable:
:data:`BENCH_MESH` (40 Radau intervals of degree 3), one start, no refinement.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from .collocation_defaults import BENCH_MESH
from .errors import InfeasibleProblem, PlannerError
from .pipeline import baseline_motion, cubic_at_limits
from .problem import BoundaryState, Problem, load_problem, load_robot


def random_problems(count: int, seed: int, robot_path) -> list[Problem]:
    """``count`` seeded random problems in a 4 m x 4 m field.

    Start and goal uniformly in ``[-2, 2]^2`` m, headings uniform in ``[-pi, pi]``, speeds up to
    60 % of the Velocity Cone's D' in random directions (inside every cone at any heading); one
    problem in three also requires a rotation (goal heading = start heading + U(-pi, pi)), the
    others keep the heading.
    """
    rng = np.random.default_rng(seed)
    robot = load_robot(robot_path)
    from .cones import velocity_cone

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
    """Durations and checks of one problem on :data:`BENCH_MESH` (``cones`` and ``full``)."""
    from .solve import solve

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
        p = problem.with_planner(constraints=cs)
        try:
            r = solve(p, method=BENCH_MESH, starts=1, refine=False)
        except InfeasibleProblem as exc:
            row[f"{cs}_status"] = "infeasible"
            row[f"{cs}_reason"] = str(exc)
            continue
        row[f"{cs}_duration_s"] = r.duration_s
        row[f"{cs}_verified"] = r.verified
        row[f"{cs}_status"] = r.status.value
        row[f"{cs}_solve_time_s"] = r.solve_time_s
        row[f"{cs}_iterations"] = r.iterations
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


def run_bench(paths, random_count: int, seed: int, robot_path, progress: bool = True) -> dict:
    """Run the benchmark; returns ``{"rows": [...], "aggregate": {...}, "wall_time_s": ...}``."""
    t0 = time.perf_counter()
    problems = [load_problem(p) for p in paths]
    problems = [p for p in problems if p.start is not None and p.goal is not None] + \
        random_problems(random_count, seed, robot_path)
    rows = []
    iterator = problems
    if progress:
        from tqdm import tqdm

        iterator = tqdm(problems, desc="bench", unit="problem", leave=False)
    for p in iterator:
        rows.append(bench_one(p))
    return {"rows": rows, "aggregate": aggregate(rows), "wall_time_s": time.perf_counter() - t0}
