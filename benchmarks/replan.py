"""Re-planning latency per solver variant and scenario, measured (not asserted): a Markdown table.

For each solver variant (:data:`planner.replan.solvers.VARIANTS`) and each scenario
(``goal_moves``, ``mpc``; :mod:`planner.runs.replan_bench`) it runs ``--count`` updates of Table III on
``--intervals`` intervals and prints median / p99 latency, median iterations, the verified fraction,
the duration against cold multi-start solves and the median time split. A plain cold IPOPT solve
(one start, no refinement, the default options) of the problem on the same mesh is timed in the
same run as the reference, and each median is also given as a fraction of it.

Run: ``python benchmarks/replan.py [--count 200] [--intervals 100] [--variants ipopt,ipopt-assembled,ipopt-mx]``.
(``sqp-qrqp`` and ``rti-qrqp`` did not finish one update within 150 s at 40 intervals here.)
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def cold_reference_s(problem, intervals: int) -> float:
    """Wall time [s] of one plain cold IPOPT solve (default options, held voltages, one start, no refinement),
    the NLP already compiled (its first solve is discarded)."""
    from planner.ocp.transcription import Collocation
    from planner.replan.replanner import held_planner, held_problem

    problem = held_problem(problem)
    planner = held_planner(problem)
    method = Collocation(intervals, 3, "radau")
    planner.solve(problem, method=method, starts=1, refine=False)
    t = time.perf_counter()
    planner.solve(problem, method=method, starts=1, refine=False)
    return time.perf_counter() - t


def table(rows: list, cold_s: float) -> str:
    """The Markdown table of the benchmark rows."""
    lines = ["| solver | scenario | median ms | p99 ms | max ms | median / cold | iterations (median) | verified "
             "| duration / cold (median, n) | split bounds / solve / check ms |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['solver']} | {r['scenario']} | - | - | - | - | - | - | - | {r['error']} |")
            continue
        s = r["time_split_ms_median"]
        ratio = r["duration_ratio_median"]
        lines.append(f"| {r['solver']} | {r['scenario']} | {r['p50_ms']:.0f} | {r['p99_ms']:.0f} | {r['max_ms']:.0f} "
                     f"| {r['p50_ms'] / (1e3 * cold_s):.3f} | {r['iterations_median']:.0f} "
                     f"| {100 * r['verified_fraction']:.1f} % "
                     f"| {'-' if ratio is None else f'{ratio:.4f}'} ({r['duration_ratio_samples']['count']}) "
                     f"| {s['bounds']:.1f} / {s['solve']:.0f} / {s['check']:.1f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    from planner.problem import load_problem
    from planner.runs.replan_bench import run_benchmark

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=str(ROOT / "problems" / "table3.yaml"))
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--intervals", type=int, default=100)
    ap.add_argument("--variants", default="ipopt,ipopt-assembled,ipopt-mx")
    ap.add_argument("--scenarios", default="goal_moves,mpc")
    ap.add_argument("--reference-every", type=int, default=50)
    ap.add_argument("--json", action="store_true", help="also print the rows as JSON")
    args = ap.parse_args(argv)
    problem = load_problem(args.problem)
    cold_s = cold_reference_s(problem, args.intervals)
    rows = []
    for variant in args.variants.split(","):
        for scenario in args.scenarios.split(","):
            try:
                rows.append(run_benchmark(problem, count=args.count, scenario=scenario, intervals=args.intervals,
                                          solver=variant, reference_every=args.reference_every))
            except NotImplementedError as exc:
                rows.append({"solver": variant, "scenario": scenario, "error": str(exc).split(":")[0] +
                             ": not available on this NLP's variable ordering"})
    print(f"{problem.name}, {args.intervals} intervals, {args.count} updates per row; reference: one cold IPOPT "
          f"solve (1 start, no refinement) {1e3 * cold_s:.0f} ms in the same run. Wall times: 2 cores, shared.\n")
    print(table(rows, cold_s))
    if args.json:
        print(json.dumps({"cold_reference_s": cold_s, "rows": rows}, indent=2, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
