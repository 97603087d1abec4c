"""Robustness report: the planner over random problems, feasible and not.

Draws ``--count`` seeded random boundary-condition problems for the shipped robot, a third of
them deliberately hard (boundary speeds up to 1.1x the Velocity Cone's D', so some lie outside
it; rotations up to 2.5 turns; moves up to 8 m), solves each with the ``full`` constraint set on
one coarse mesh (30 Radau intervals of degree 3, one start, no refinement) and sorts the outcome:

* verified -- the plan passed the independent re-simulation check;
* infeasible with a reason -- ``InfeasibleProblem`` with a message, or a returned plan that is
  not verified and says why (``check.reasons`` or ``notes``);
* crashed -- any other exception, or a failure without a reason (must be 0).

Usage::

    python benchmarks/robustness_report.py --count 20 --seed 0 [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from planner.cones import velocity_cone
from planner.errors import InfeasibleProblem
from planner.problem import BoundaryState, Problem, load_robot
from planner.solve import solve
from planner.transcription import Collocation

ROOT = Path(__file__).resolve().parents[1]

MESH = Collocation(30, 3)


def random_problems(count: int, seed: int, robot) -> list[Problem]:
    """``count`` seeded random problems; every third one is deliberately hard.

    Parameters
    ----------
    count : int
        Number of problems.
    seed : int
        Seed of ``numpy.random.default_rng``.
    robot : Robot

    Returns
    -------
    list of Problem
    """
    rng = np.random.default_rng(seed)
    d_v = velocity_cone(robot).translational_max
    out = []
    for i in range(count):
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

        out.append(Problem(name=f"robust_{seed}_{i:03d}{'_hard' if hard else ''}", robot=robot,
                           start=BoundaryState((*p0, phi0), velocity()),
                           goal=BoundaryState((*p1, phi0 + float(turn)), velocity())))
    return out


def classify(problem: Problem) -> dict:
    """Solve one problem and sort its outcome (``verified``, ``infeasible``, ``crashed``).

    Returns
    -------
    dict
        ``problem``, ``outcome``, ``reason``, ``duration_s``, ``solve_time_s``.
    """
    t0 = time.perf_counter()
    row = {"problem": problem.name, "duration_s": None}
    try:
        r = solve(problem, method=MESH, starts=1, refine=False)
    except InfeasibleProblem as exc:
        ok = bool(str(exc).strip())
        row.update(outcome="infeasible" if ok else "crashed", reason=str(exc) or "InfeasibleProblem without a message")
    except Exception as exc:  # what the report exists to count
        row.update(outcome="crashed", reason=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc())
    else:
        row["duration_s"] = r.duration_s
        if r.verified:
            row.update(outcome="verified", reason="")
        elif r.check.reasons or r.notes:
            row.update(outcome="infeasible", reason=f"{r.status.value}: " + "; ".join(r.check.reasons or r.notes))
        else:
            row.update(outcome="crashed", reason=f"{r.status.value} without a reason")
    row["solve_time_s"] = time.perf_counter() - t0
    return row


def main(argv=None) -> int:
    """Run the report; prints the table (or JSON) and returns 1 if anything crashed."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=20, help="random problems to try (default 20)")
    ap.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    ap.add_argument("--robot", default=str(ROOT / "models" / "ou_phase6.yaml"), help="robot file")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--verbose", action="store_true", help="one line per problem")
    args = ap.parse_args(argv)
    robot = load_robot(args.robot)
    t0 = time.perf_counter()
    rows = [classify(p) for p in random_problems(args.count, args.seed, robot)]
    counts = {k: sum(r["outcome"] == k for r in rows) for k in ("verified", "infeasible", "crashed")}
    summary = {"tried": len(rows), **counts, "seed": args.seed,
               "mesh": {"intervals": MESH.intervals, "degree": MESH.degree, "scheme": MESH.scheme,
                        "starts": 1, "refine": False, "constraints": "full"},
               "wall_time_s": time.perf_counter() - t0}
    if args.json:
        print(json.dumps({"summary": summary, "rows": rows}, indent=2))
    else:
        if args.verbose:
            for r in rows:
                d = "-" if r["duration_s"] is None else f"{r['duration_s']:.3f} s"
                print(f"{r['problem']:22s} {r['outcome']:10s} {d:>9s}  {r['reason'][:90]}")
            print()
        print(f"{'random problems tried':32s} {summary['tried']:5d}")
        print(f"{'verified':32s} {counts['verified']:5d}")
        print(f"{'infeasible, with a reason':32s} {counts['infeasible']:5d}")
        print(f"{'crashed':32s} {counts['crashed']:5d}")
        print(f"(seed {args.seed}; full constraints, {MESH.intervals} x degree {MESH.degree} {MESH.scheme}, "
              f"1 start, no refinement; wall {summary['wall_time_s']:.1f} s)")
    return 1 if counts["crashed"] else 0


if __name__ == "__main__":
    sys.exit(main())
