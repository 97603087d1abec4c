"""One-shot against closed-loop re-planned execution of a problem's time-optimal motion: a Markdown table.

Both runs use the default simulator (:class:`~planner.sim.settings.SimulationSettings`: 1 kHz,
ideal pose measurement, slip on) and the robot file's controller gains (voltage feed-forward
off unless ``--feedforward`` says otherwise):

* one-shot: ``simulate_problem(problem, "optimal")`` -- the planner's plan, tracked by the PI loop;
* re-planned: :func:`planner.sim.replan.simulate_replanning` at ``--hz`` on ``--intervals``
  mesh intervals (from the measured state, to the goal; see that module for the semantics).

Columns (the same computation on both runs):

* planned [s]: the plan's duration; re-planned: the planned arrival (start of the last accepted
  plan plus its duration);
* arrival [s]: :func:`goal_arrival_s` with a 5 mm tolerance, from the actual positions only; "-": never;
* final error [mm]: distance from the run's reference at its end (the goal, moved on at the goal
  velocity since the planned arrival); final heading [rad]: actual minus goal heading at the end;
* tracking RMS / max [mm]: position error to the reference being followed (a re-plan resets it
  to the measured pose, so these are small by construction for the re-planned run);
* traction: largest ``|T_i| / (mu m g / N)``; updates, p50 / p99 [ms]: re-plans and their wall time;
* wall [s]: the whole run (plan and simulation) on this machine.

Run: ``python benchmarks/replan_loop.py [--problem problems/table3.yaml] [--hz 50] [--intervals 30]
[--feedforward 0] [--json]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: Position tolerance of the arrival time [m].
ARRIVAL_TOL_M = 0.005


def goal_arrival_s(result, goal, tol_m: float = ARRIVAL_TOL_M) -> float:
    """When a run reaches a goal and keeps it, judged on the actual positions only [s].

    Rest goal (zero linear velocity): the first instant from which the distance to the goal
    position stays ``<= tol_m``. Moving goal (velocity ``v_g``, e.g. table3's 0.3 m/s): the first
    instant at which the robot has crossed the line through the goal position perpendicular to
    ``v_g`` and from which on its distance to the goal's line of motion stays ``<= tol_m`` (it
    passes within ``tol_m`` of the goal and goes on along ``v_g``). ``nan`` if never in the run.

    Parameters
    ----------
    result : SimulationResult
    goal : BoundaryState
        Goal pose [m, m, rad] and world velocity [m/s, m/s, rad/s].
    tol_m : float
        Position tolerance [m].
    """
    d = result.pose[:, :2] - np.asarray(goal.pose[:2], float)
    v = np.asarray(goal.velocity[:2], float)
    speed = float(np.hypot(*v))
    if speed < 1e-9:
        off, crossed = np.hypot(d[:, 0], d[:, 1]), np.ones(len(d), bool)
    else:
        u = v / speed
        off, crossed = np.abs(d[:, 0] * u[1] - d[:, 1] * u[0]), d @ u >= 0.0
    bad = np.flatnonzero(off > tol_m)
    first_ok = bad[-1] + 1 if len(bad) else 0          # from here on the error stays within tol_m
    hits = np.flatnonzero(crossed[first_ok:])
    return float(result.t_s[first_ok + hits[0]]) if len(hits) else math.nan


def row(name: str, result, goal, planned_s: float, wall_s: float, run=None) -> dict:
    """The figures of one run (JSON-ready; None for what does not apply)."""
    from planner.sim.result import wrap_angle

    arrival = goal_arrival_s(result, goal)
    rep = run.summary() if run is not None else {}
    return {"run": name, "planned_s": planned_s, "arrival_s": None if math.isnan(arrival) else arrival,
            "final_error_mm": 1e3 * result.final_position_error_m,
            "final_heading_rad": float(wrap_angle(result.pose[-1, 2] - goal.pose[2])),
            "tracking_rms_mm": 1e3 * result.tracking_error_rms_m, "tracking_max_mm": 1e3 * result.tracking_error_max_m,
            "max_traction_ratio": result.max_traction_ratio, "updates": rep.get("updates"),
            "p50_ms": rep.get("p50_ms"), "p99_ms": rep.get("p99_ms"), "wall_s": wall_s,
            "replan": rep or None}


def table(rows: list) -> str:
    """The rows as a Markdown table."""
    def f(v, fmt):
        return "-" if v is None else format(v, fmt)

    lines = ["| run | planned [s] | arrival [s] | final error [mm] | final heading [rad] | tracking RMS / max [mm] "
             "| max traction | updates | solve p50 / p99 [ms] | wall [s] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['run']} | {r['planned_s']:.3f} | {f(r['arrival_s'], '.3f')} | {r['final_error_mm']:.2f} "
                     f"| {r['final_heading_rad']:+.4f} | {r['tracking_rms_mm']:.2f} / {r['tracking_max_mm']:.2f} "
                     f"| {r['max_traction_ratio']:.3f} | {f(r['updates'], 'd')} "
                     f"| {f(r['p50_ms'], '.1f')} / {f(r['p99_ms'], '.1f')} | {r['wall_s']:.1f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=str(ROOT / "problems" / "table3.yaml"))
    ap.add_argument("--hz", type=float, default=50.0, help="re-plan rate [Hz] (default 50)")
    ap.add_argument("--intervals", type=int, default=30, help="re-planner mesh intervals (default 30)")
    ap.add_argument("--feedforward", type=float, default=None,
                    help="voltage feed-forward weight 0..1 for both runs (default: the robot file's)")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = ap.parse_args(argv)

    from planner.problem import load_problem
    from planner.sim.gains import ControllerGains
    from planner.sim.problems import simulate_problem
    from planner.sim.replan import simulate_replanning

    problem = load_problem(args.problem)
    gains = ControllerGains.for_problem(problem)
    if args.feedforward is not None:
        gains = dataclasses.replace(gains, voltage_feedforward=float(args.feedforward))
    t0 = time.perf_counter()
    one = simulate_problem(problem, "optimal", gains=gains)
    t1 = time.perf_counter()
    run = simulate_replanning(problem, args.hz, intervals=args.intervals, gains=gains)
    t2 = time.perf_counter()
    rows = [row("one-shot", one, problem.goal, one.reference_duration_s, t1 - t0),
            row(f"re-planned {args.hz:g} Hz ({args.intervals} int.)", run.result, problem.goal,
                run.planned_arrival_s, t2 - t1, run)]
    if args.json:
        print(json.dumps({"problem": problem.name, "voltage_feedforward": gains.voltage_feedforward,
                          "arrival_tol_m": ARRIVAL_TOL_M, "rows": rows}))
    else:
        print(f"{problem.name}, voltage feed-forward {gains.voltage_feedforward:g}\n")
        print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
