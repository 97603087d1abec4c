"""Robustness report: the planner over random problems, feasible and not.

Draws ``--count`` seeded random boundary-condition problems for the shipped robot, a third of
them deliberately hard (boundary speeds up to 1.1x the Velocity Cone's D', so some lie outside
it; rotations up to 2.5 turns; moves up to 8 m), solves each with the ``full`` constraint set on
one coarse mesh (30 Radau intervals of degree 3, one start, no refinement) and sorts the outcome
(:mod:`planner.runs.robustness`):

* verified -- the plan passed the independent re-simulation check;
* infeasible with a reason -- ``InfeasibleProblem`` with a message, or a returned plan that is
  not verified and says why (``check.reasons`` or ``notes``);
* crashed -- any other exception, or a failure without a reason (must be 0).

The solves run on ``--scheduler``: ``processes[:N]`` (default: a local process pool),
``dask-local[:N]`` (a Dask LocalCluster on 127.0.0.1) or ``tcp://HOST:8786`` (an existing Dask
cluster). With ``--out DIR`` each problem's row is appended to ``DIR/rows.jsonl`` as it arrives
and ``DIR/summary.json`` is written at the end; ``--resume`` skips the problems already there.

Usage::

    python benchmarks/robustness_report.py --count 20 --seed 0 [--json]
    python benchmarks/robustness_report.py --count 1000 --seed 0 --robot random --scheduler dask-local:2
    python benchmarks/robustness_report.py --count 10000 --scheduler tcp://HOST:8786 --out robust/ [--resume]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from planner.errors import PlannerError
from planner.io.jsonable import jsonable
from planner.problem import load_robot
from planner.runs.executors import SchedulerError, parse_scheduler
from planner.runs.robustness import MESH, classify, random_problems, report_run_info, run_report
from planner.runs.streaming import stream_from_args

__all__ = ["MESH", "classify", "main", "random_problems"]

ROOT = Path(__file__).resolve().parents[1]


def _scheduler(text: str):
    try:
        return parse_scheduler(text)
    except SchedulerError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=20, help="random problems to try (default 20)")
    ap.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    ap.add_argument("--robot", default=str(ROOT / "models" / "ou_phase6.yaml"),
                    help="robot file, or 'random': each problem its own seeded random robot (3-6 omni wheels or "
                         "mecanum; with or without a current limit, a battery, load transfer)")
    ap.add_argument("--scheduler", type=_scheduler, default="processes",
                    help="processes[:N] (default), dask-local[:N] or tcp://HOST:PORT")
    ap.add_argument("--out", metavar="DIR", help="stream rows to DIR/rows.jsonl, summary to DIR/summary.json")
    ap.add_argument("--force", action="store_true", help="replace an existing --out DIR")
    ap.add_argument("--resume", action="store_true", help="skip the problems already in DIR/rows.jsonl")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--verbose", action="store_true", help="one line per problem")
    return ap


def _print_table(rep: dict, verbose: bool) -> None:
    summary, rows = rep["summary"], rep["rows"]
    if verbose:
        for r in rows:
            d = "-" if r["duration_s"] is None else f"{r['duration_s']:.3f} s"
            print(f"{r['problem']:22s} {r['outcome']:10s} {d:>9s}  {r['reason'][:90]}")
        print()
    print(f"{'random problems tried':32s} {summary['tried']:5d}")
    print(f"{'verified':32s} {summary['verified']:5d}")
    print(f"{'infeasible, with a reason':32s} {summary['infeasible']:5d}")
    print(f"{'crashed':32s} {summary['crashed']:5d}")
    if len(summary.get("by_feature", {})) > 2:
        print(f"\n{'robots with':24s} {'tried':>6s} {'verified':>9s} {'infeasible':>11s} {'crashed':>8s}")
        for k, c in summary["by_feature"].items():
            print(f"{k:24s} {sum(c.values()):6d} {c['verified']:9d} {c['infeasible']:11d} {c['crashed']:8d}")
    if summary.get("max_verified_ratio") is not None:
        print(f"largest limit ratio of a verified plan: {summary['max_verified_ratio']:.4f}")
    print(f"(seed {summary['seed']}; full constraints, {MESH.intervals} x degree {MESH.degree} {MESH.scheme}, "
          f"1 start, no refinement; scheduler {summary['scheduler']}, {summary['resumed']} rows resumed; "
          f"wall {summary['wall_time_s']:.1f} s)")


def main(argv=None) -> int:
    """Run the report; prints the table (or JSON) and returns 1 if anything crashed (2: bad input)."""
    ap = _parser()
    args = ap.parse_args(argv)
    stream = None
    try:
        robot = None if args.robot == "random" else load_robot(args.robot)
        robot_id = "random" if robot is None else Path(args.robot).resolve()
        stream = stream_from_args(args, report_run_info(args.seed, robot_id))
        rep = run_report(args.count, args.seed, robot, scheduler=args.scheduler, stream=stream,
                         progress=not args.no_progress)
        if stream is not None:
            stream.write_json("summary.json", rep)
    except PlannerError as exc:
        print(f"robustness_report: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        if stream is not None:
            print(f"interrupted: the finished rows are in {stream.directory}/rows.jsonl (--resume continues)",
                  file=sys.stderr)
        return 130
    finally:
        if stream is not None:
            stream.close()
    if args.json:
        print(json.dumps(jsonable(rep), indent=2))
    else:
        _print_table(rep, args.verbose)
    return 1 if rep["summary"]["crashed"] else 0


if __name__ == "__main__":
    sys.exit(main())
