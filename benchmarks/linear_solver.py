"""IPOPT's linear solver: omniplan's LDLᵀ (``ldl``) against MUMPS, in one run (measured, not asserted).

For each solver, alternating which goes first in each repeat:

* ``table3``: the default ``solve()`` of ``problems/table3.yaml`` (multi-start, race, refinement,
  check), in this process after a first call that is not timed (CasADi's imports, the NLPs' builds);
* ``cold``: one plain cold solve (one start, no refinement, 40 Radau intervals, check) of every
  shipped problem without a field, summed;
* ``replan``: ``--count`` re-planner updates of Table III (100 Hermite-Simpson intervals, the
  ``goal_moves`` walk of ``omniplan replan-bench``), median and 99th percentile.

It prints a Markdown table (``--json``: the rows) with each figure's ratio ldl / mumps, the durations
and the verified counts: the two solvers must find the same plans for the speed to compare.

Run: ``python benchmarks/linear_solver.py [--repeat 2] [--count 200] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOLVERS = ("mumps", "ldl")


def _table3(problem, options) -> dict:
    from planner.solve import solve

    t = time.perf_counter()
    r = solve(problem, options=options)
    return {"wall_s": time.perf_counter() - t, "duration_s": r.duration_s, "verified": int(r.verified)}


def _cold(problems, options) -> dict:
    from planner import Planner
    from planner.ocp.transcription import Collocation

    wall, durations, verified, fallbacks = 0.0, [], 0, 0
    for p in problems:
        planner = Planner.for_problem(p, options)
        t = time.perf_counter()
        r = planner.solve(p, method=Collocation(40, 3, "radau"), starts=1, refine=False)
        wall += time.perf_counter() - t
        durations.append(r.duration_s)
        verified += int(r.verified)
        fallbacks += r.solver.linear_solver_fallbacks
    return {"wall_s": wall, "duration_sum_s": float(sum(durations)), "verified": verified, "count": len(problems),
            "fallbacks": fallbacks}


def _feasible(problem) -> bool:
    """Whether the problem passes the planner's up-front boundary checks (the ``hard_*`` problems need not)."""
    from planner.errors import InfeasibleProblem
    from planner.ocp.models import constraint_set
    from planner.solve.preflight import check_boundaries

    try:
        check_boundaries(problem, constraint_set(problem.settings.constraints))
    except InfeasibleProblem:
        return False
    return True


def _replan(problem, options, count: int) -> dict:
    from planner.runs.replan_bench import run_benchmark

    rep = run_benchmark(problem, count=count, scenario="goal_moves", intervals=100, reference_every=0,
                        options=options)
    return {"p50_ms": rep["p50_ms"], "p99_ms": rep["p99_ms"], "verified_fraction": rep["verified_fraction"],
            "iterations_median": rep["iterations_median"]}


def measure(repeat: int, count: int) -> dict:
    """Every figure for each solver, ``repeat`` times: ``{solver: [row, ...]}``."""
    from planner import load_problem
    from planner.replan.replanner import replanner_options
    from planner.solve.options import SolverOptions

    table3 = load_problem(ROOT / "problems" / "table3.yaml")
    shipped = [load_problem(p) for p in sorted((ROOT / "problems").glob("*.yaml"))]
    shipped = [p for p in shipped if p.start is not None and p.goal is not None and p.field_layout.empty
               and _feasible(p)]
    rows = {s: [] for s in SOLVERS}
    for s in SOLVERS:  # first calls, not timed
        _table3(table3, SolverOptions(linear_solver=s))
    for k in range(repeat):
        for s in SOLVERS if k % 2 == 0 else SOLVERS[::-1]:
            options = SolverOptions(linear_solver=s)
            rows[s].append({"table3": _table3(table3, options), "cold": _cold(shipped, options),
                            "replan": _replan(table3, replanner_options(options), count)})
    return rows


def table(rows: dict) -> str:
    """The Markdown table: medians over the repeats, and ldl / mumps."""
    import numpy as np

    def med(s, part, key):
        return float(np.median([r[part][key] for r in rows[s]]))

    figures = [("table3", "wall_s", "Table III default solve, wall [s]"), ("cold", "wall_s", "cold solves, sum [s]"),
               ("replan", "p50_ms", "re-plan p50 [ms]"), ("replan", "p99_ms", "re-plan p99 [ms]"),
               ("replan", "iterations_median", "re-plan iterations (median)")]
    lines = ["| figure | mumps | ldl | ldl / mumps |", "|---|---|---|---|"]
    for part, key, label in figures:
        m, d = med("mumps", part, key), med("ldl", part, key)
        lines.append(f"| {label} | {m:.3f} | {d:.3f} | {d / m:.2f} |")
    for s in SOLVERS:
        r = rows[s][-1]
        lines.append(f"| {s}: Table III duration, verified | {r['table3']['duration_s']:.7f} s, "
                     f"{r['table3']['verified']} | cold: {r['cold']['verified']}/{r['cold']['count']} verified, "
                     f"durations sum {r['cold']['duration_sum_s']:.6f} s, {r['cold']['fallbacks']} fallbacks "
                     f"to MUMPS | re-plan verified "
                     f"{100 * r['replan']['verified_fraction']:.1f} % |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="repeats per solver (default 2)")
    ap.add_argument("--count", type=int, default=200, help="re-planner updates per repeat (default 200)")
    ap.add_argument("--json", action="store_true", help="the rows as JSON")
    args = ap.parse_args(argv)
    rows = measure(args.repeat, args.count)
    print(json.dumps(rows, indent=2) if args.json else table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
