"""Planning among moving obstacles, measured (not asserted): prints its figures.

``--count`` seeded random crossings, not in the repository: a move of 2-4 m in a random direction
from rest to rest with a random goal heading, on ``--robot`` (default the four-wheel robot), and
1-3 circles of radius 0.09-0.2 m at 0.3-2 m/s, each aimed at a point of the straight way at about
the time the robot could be there (a circle that would start within 0.5 m of the robot is left
out). Each is solved with the default ``solve(problem)``; a verified plan's clearance is
re-computed here from the plan's states against the circles' closed-form motion, and its duration
compared with the independent reference (:mod:`planner.runs.field_reference`: multiple shooting,
RK4, the circles' motion written there separately), started from the plan on 40 intervals with
2 RK4 steps each and the planner's obstacle margin.

Run: ``python benchmarks/moving_obstacles.py [--count 12] [--seed 1] [--robot ssl_4wheel]
[--no-reference] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from planner import load_problem
from planner.errors import InfeasibleProblem
from planner.runs.field_reference import reference_solve
from planner.solve import solve

ROOT = Path(__file__).resolve().parents[1]


def random_crossing(rng: np.random.Generator, index: int, robot: str) -> dict:
    """One problem file's dict: a move crossed by 1-3 moving circles."""
    length, direction = rng.uniform(2.0, 4.0), rng.uniform(-np.pi, np.pi)
    goal = length * np.array([np.cos(direction), np.sin(direction)])
    obstacles = []
    for _ in range(int(rng.integers(1, 4))):
        f = rng.uniform(0.3, 0.7)
        meet_s = rng.uniform(0.4, 1.4) * f * 1.6
        meet = f * goal + rng.normal(0.0, 0.1, 2)
        speed, heading = rng.uniform(0.3, 2.0), rng.uniform(-np.pi, np.pi)
        v = speed * np.array([np.cos(heading), np.sin(heading)])
        c0 = meet - v * meet_s
        if np.hypot(*c0) < 0.5:
            continue
        obstacles.append({"circle": {"x": float(c0[0]), "y": float(c0[1]), "radius": float(rng.uniform(0.09, 0.2))},
                          "velocity": {"x": float(v[0]), "y": float(v[1])}})
    return {"name": f"crossing_{index}", "robot": str(ROOT / "models" / f"{robot}.yaml"),
            "start": {"x": 0.0, "y": 0.0, "phi": 0.0},
            "goal": {"x": float(goal[0]), "y": float(goal[1]), "phi": float(rng.uniform(-1.0, 1.0))},
            "obstacles": obstacles}


def clearance_m(plan, problem) -> float:
    """The plan's smallest footprint clearance to the circles, from their closed-form motion (constant
    velocity: the circles here have no acceleration nor stop)."""
    R, xy, t = problem.robot.footprint_radius_m, plan.states[:, :2], plan.t_s
    gaps = [np.hypot(*(xy - (np.asarray(o.center) + np.outer(t, o.velocity_m_s))).T) - o.radius_m - R
            for o in problem.field_layout.obstacles]
    return float(np.min(gaps))


def run(count: int, seed: int, robot: str, reference: bool) -> dict:
    rng = np.random.default_rng(seed)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(count):
            path = Path(tmp) / f"crossing_{k}.yaml"
            path.write_text(yaml.safe_dump(random_crossing(rng, k, robot)))
            problem = load_problem(path)
            t0 = time.perf_counter()
            try:
                plan = solve(problem)
            except InfeasibleProblem as exc:
                rows.append({"name": problem.name, "status": "infeasible", "reason": str(exc)})
                continue
            row = {"name": problem.name, "status": plan.status.value, "duration_s": plan.duration_s,
                   "solve_time_s": time.perf_counter() - t0, "circles": len(problem.field_layout.obstacles),
                   "clearance_m": clearance_m(plan, problem)}
            if reference and plan.verified:
                ref = reference_solve(problem, plan=plan, substeps=2, obstacle_margin_m=0.003)
                row["reference_s"] = ref.duration_s if ref.converged else None
            rows.append(row)
            print(json.dumps(row), flush=True)
    times = np.array([r["solve_time_s"] for r in rows if "solve_time_s" in r])
    ratios = [r["duration_s"] / r["reference_s"] for r in rows if r.get("reference_s")]
    return {"machine": f"{platform.node()} ({platform.processor() or platform.machine()})",
            "command": f"python benchmarks/moving_obstacles.py --count {count} --seed {seed} --robot {robot}",
            "problems": count, "verified": sum(r["status"] == "verified" for r in rows),
            "solve_time_median_s": float(np.median(times)) if len(times) else None,
            "solve_time_max_s": float(times.max()) if len(times) else None,
            "min_clearance_m": min((r["clearance_m"] for r in rows if r["status"] == "verified"), default=None),
            "reference_compared": len(ratios),
            "duration_over_reference": [float(min(ratios)), float(max(ratios))] if ratios else None,
            "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=12)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--robot", default="ssl_4wheel")
    ap.add_argument("--no-reference", action="store_true")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout at the end")
    args = ap.parse_args()
    out = run(args.count, args.seed, args.robot, not args.no_reference)
    if args.json:
        print(json.dumps(out))
    else:
        print({k: v for k, v in out.items() if k != "rows"})


if __name__ == "__main__":
    main()
