"""Closed loop among opponents, measured (not asserted): prints its figures.

``--count`` seeded crossings of an SSL division B field (9 m x 6 m), not in the repository: the
four-wheel robot (``models/ssl_4wheel.yaml``) from rest at ``(-3.5, y0)`` to rest at ``(3.5, y1)``,
``y0, y1`` uniform in [-2, 2] m, heading 0, among 3-6 circles of radius 0.09 m, each first heading
for a point of the robot's straight way (at 20-80 % of it, when a robot taking 3.4 s would be
there), then moving straight at 0.6-2 m/s, bouncing off the field's edges and turning at random
(on average once a second):
:class:`planner.sim.opponents.RandomOpponents`, a truth that the constant-velocity prediction the
planner is given does not know. Three ways to drive each crossing, all executed by the same
closed-loop simulator (the paper's PI controller, voltage saturation and wheel slip, 1 kHz):

``replan``
    ``simulate_replanning(problem, 50 Hz, truth=...)``: every 20 ms the re-planner is told where the
    circles are and how fast they move, and re-plans from the measured state.
``once``
    The verified time-optimal plan among the circles as predicted at ``t = 0``, followed to its end.
``kinematic``
    The straight trapezoid at 2.5 m/s and 3 m/s^2 (``baseline: {kind: trapezoid, v_max, a_max}``;
    the kinematic baseline SSL planners start from: |v|, |a| bounds, no motor model, no
    obstacles), followed closed loop: the simulator shows where it saturates and slips.

Each run's footprint is measured against the circles' true motion
(:func:`planner.sim.opponents.footprint_contact`): collisions (times a footprint starts to overlap a
circle), the smallest clearance, and the collisions no motion could have avoided (from the robot's
state when the circle last turned, every motion within the acceleration no wheel forces can exceed
meets it: :func:`planner.sim.opponents.unavoidable_collision`, a sufficient condition).

Run: ``python benchmarks/opponents.py [--count 100] [--seed 0] [--intervals K] [--control hold|ramp]
[--deadline-ms D] [--obstacle-margin-m M] [--fallback-max-s S] [--json]`` (one line per crossing, on
stderr with ``--json``).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from planner import load_problem
from planner.replan.deadline import SOURCES
from planner.sim.opponents import RandomOpponents, acceleration_bound_m_s2, footprint_contact
from planner.sim.problems import simulate_problem
from planner.sim.replan import simulate_replanning

ROOT = Path(__file__).resolve().parents[1]


def crossing(rng: np.random.Generator, index: int) -> tuple[dict, RandomOpponents]:
    """One crossing's problem dict (the circles as predicted at ``t = 0``) and the circles' truth."""
    y0, y1 = rng.uniform(-2.0, 2.0, 2)
    start, goal = (-3.5, float(y0)), (3.5, float(y1))
    n = int(rng.integers(3, 7))
    f = rng.uniform(0.2, 0.8, n)     # each circle heads for a point of the straight way, when the robot is there
    aim = [((start[0] + fk * (goal[0] - start[0]), start[1] + fk * (goal[1] - start[1])), 0.4 + fk * 3.0) for fk in f]
    truth = RandomOpponents(n, seed=int(rng.integers(2**31)), duration_s=20.0, keep_clear=[start, goal], aim=aim)
    obstacles = [{"circle": {"x": c.center[0], "y": c.center[1], "radius": c.radius_m},
                  "velocity": {"x": c.velocity_m_s[0], "y": c.velocity_m_s[1]}} for c in truth.at(0.0)]
    problem = {"name": f"opponents_{index}", "robot": str(ROOT / "models" / "ssl_4wheel.yaml"),
               "start": {"x": start[0], "y": start[1], "phi": 0.0},
               "goal": {"x": goal[0], "y": goal[1], "phi": 0.0}, "obstacles": obstacles,
               "baseline": {"kind": "trapezoid", "v_max": 2.5, "a_max": 3.0}}
    return problem, truth


def _contact(result, truth, robot) -> dict:
    return footprint_contact(result.t_s, result.pose[:, :2], truth, robot.footprint_radius_m,
                             arrival_s=result.reference_duration_s, accel_max_m_s2=acceleration_bound_m_s2(robot))


def run_one(path: Path, truth, intervals: int, deadline_ms: float | None = None,
            obstacle_margin_m: float | None = None, fallback_max_s: float | None = None,
            control: str = "hold") -> dict:
    """The three drives of one crossing."""
    problem = load_problem(path)
    out = {"name": problem.name, "circles": len(truth.at(0.0))}
    t0 = time.perf_counter()
    try:
        run = simulate_replanning(problem, 50.0, intervals=intervals, truth=truth, deadline_ms=deadline_ms,
                                  obstacle_margin_m=obstacle_margin_m, fallback_max_s=fallback_max_s,
                                  control=control)
        s = run.summary()
        out["replan"] = {**run.contact, "arrival_s": run.planned_arrival_s, "p50_ms": s["p50_ms"],
                         "source_counts": s["source_counts"], "outcomes": s["outcomes"],
                         "p99_ms": s["p99_ms"], "max_ms": s["max_ms"], "verified_fraction": s["verified_fraction"],
                         "final_position_error_m": run.result.final_position_error_m,
                         "saturation_time_s": run.result.saturation_time_s,
                         "slip_time_s": float(np.max(run.result.slip_time_s)),
                         "wall_s": time.perf_counter() - t0}
    except Exception as exc:   # noqa: BLE001 -- a benchmark reports every outcome
        out["replan"] = {"error": f"{type(exc).__name__}: {exc}"}
    for kind, plan in (("once", "optimal"), ("kinematic", "trapezoid")):
        t0 = time.perf_counter()
        try:
            res = simulate_problem(problem, plan)
            out[kind] = {**_contact(res, truth, problem.robot), "arrival_s": res.reference_duration_s,
                         "saturation_time_s": res.saturation_time_s, "slip_time_s": float(np.max(res.slip_time_s)),
                         "max_traction_ratio": res.max_traction_ratio, "wall_s": time.perf_counter() - t0}
        except Exception as exc:   # noqa: BLE001
            out[kind] = {"error": f"{type(exc).__name__}: {exc}"}
    return out


def summarise(rows: list) -> dict:
    """Per drive: crossings that ran, with a collision, collisions, clearance, arrival, saturation, slip
    (the wheel that slipped longest)."""
    out = {}
    for kind in ("replan", "once", "kinematic"):
        ok = [r[kind] for r in rows if "error" not in r[kind]]
        if not ok:
            out[kind] = {"ran": 0, "errors": len(rows)}
            continue
        out[kind] = {"ran": len(ok), "errors": len(rows) - len(ok),
                     "crossings_with_collision": sum(r["collisions"] > 0 for r in ok),
                     "collisions": sum(r["collisions"] for r in ok),
                     "crossings_with_collision_before_arrival": sum(
                         r["collisions"] - r["collisions_after_arrival"] > 0 for r in ok),
                     "unavoidable_collisions": sum(r["unavoidable_collisions"] for r in ok),
                     "crossings_with_avoidable_collision": sum(
                         r["collisions"] - r["unavoidable_collisions"] > 0 for r in ok),
                     "min_clearance_m": float(min(r["min_clearance_m"] for r in ok)),
                     "arrival_median_s": float(np.median([r["arrival_s"] for r in ok])),
                     "saturation_time_median_s": float(np.median([r["saturation_time_s"] for r in ok])),
                     "slip_time_median_s": float(np.median([r["slip_time_s"] for r in ok])),
                     "crossings_that_slipped": sum(r["slip_time_s"] > 0.01 for r in ok)}
        if kind == "replan":
            out[kind].update(solve_p50_ms_median=float(np.median([r["p50_ms"] for r in ok])),
                             solve_p99_ms_max=float(max(r["p99_ms"] for r in ok)),
                             solve_max_ms=float(max(r["max_ms"] for r in ok)),
                             verified_fraction_min=float(min(r["verified_fraction"] for r in ok)),
                             source_counts={k: sum(r["source_counts"][k] for r in ok)
                                            for k in SOURCES})
    return out


def _line(r: dict) -> str:
    return (f"{r['collisions']} collisions ({r['collisions_after_arrival']} after arrival, "
            f"{r['unavoidable_collisions']} unavoidable), "
            f"clearance {1e3 * r['min_clearance_m']:.0f} mm, "
            f"arrival {r['arrival_s']:.2f} s, slip {r['slip_time_s']:.2f} s ({r['wall_s']:.0f} s wall)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--intervals", type=int, default=30, help="the re-planner's mesh (default 30, degree-3 Radau)")
    ap.add_argument("--deadline-ms", type=float, default=None,
                    help="each re-plan's deadline [ms] (default: none; each re-plan runs to convergence)")
    ap.add_argument("--obstacle-margin-m", type=float, default=None,
                    help="the re-planner's distance from each obstacle [m] (default: SolverOptions', 3 mm)")
    ap.add_argument("--fallback-max-s", type=float, default=None,
                    help="wall time [s] a re-plan may spend in its fallback (default: no limit)")
    ap.add_argument("--control", choices=("hold", "ramp"), default="hold",
                    help="the re-planner's voltages: held per interval (default) or ramped")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    rows, t0 = [], time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.count):
            data, truth = crossing(rng, k)
            path = Path(tmp) / f"opponents_{k}.yaml"
            path.write_text(yaml.safe_dump(data))
            rows.append(run_one(path, truth, args.intervals, args.deadline_ms, args.obstacle_margin_m,
                                args.fallback_max_s, args.control))
            r = rows[-1]
            print(f"{r['name']}: {r['circles']} circles; " + "; ".join(
                f"{kind} " + (r[kind]["error"][:60] if "error" in r[kind] else _line(r[kind]))
                for kind in ("replan", "once", "kinematic")), flush=True, file=sys.stderr if args.json else sys.stdout)
    report = {"machine": f"{platform.node()} ({platform.processor() or platform.machine()})",
              "command": f"python benchmarks/opponents.py --count {args.count} --seed {args.seed} "
                         f"--intervals {args.intervals} --control {args.control}"
                         + ("" if args.deadline_ms is None else f" --deadline-ms {args.deadline_ms:g}")
                         + ("" if args.obstacle_margin_m is None
                            else f" --obstacle-margin-m {args.obstacle_margin_m:g}")
                         + ("" if args.fallback_max_s is None else f" --fallback-max-s {args.fallback_max_s:g}"),
              "wall_s": time.perf_counter() - t0,
              "summary": summarise(rows), "crossings": rows}
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        print(json.dumps(report["summary"], indent=1))


if __name__ == "__main__":
    main()
