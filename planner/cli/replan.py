"""``omniplan replan-bench``: the re-planner's latency, verification and optimality on one problem.

The command-line face of :func:`planner.runs.replan_bench.run_benchmark`::

    omniplan replan-bench problems/table3.yaml --count 1000 --scenario goal_moves --json
"""

from __future__ import annotations

import argparse
import json
import math

from planner.io.jsonable import jsonable


def _positive(text: str) -> int:
    """An argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def _tolerance(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {value}")
    return value


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``replan-bench`` on an ``argparse`` subparsers object; returns its parser."""
    from planner.replan.solvers import VARIANTS
    from planner.runs.replan_bench import SCENARIOS

    r = subparsers.add_parser("replan-bench", help="the re-planner on one problem: latency, verification and "
                                                     "optimality of N warm updates on one compiled NLP")
    r.add_argument("problem", help="problem file (problems/*.yaml)")
    r.add_argument("--count", type=_positive, default=1000, help="updates to time (default 1000)")
    r.add_argument("--scenario", choices=SCENARIOS, default="goal_moves",
                   help="goal_moves: the goal walks by up to 0.3 m / 0.3 rad per update; goal_jumps: an "
                        "independent goal every update; mpc: the start advances 20 ms; moving_start: the "
                        "start advances 20 ms and the goal jumps every 10 updates; opponents: crossings of a "
                        "9 m x 6 m field among 3-6 circles moving at up to 2 m/s (max_obstacles 6)")
    r.add_argument("--intervals", type=_positive, default=100, help="mesh intervals (default 100)")
    r.add_argument("--scheme", choices=["radau", "hermite_simpson", "legendre"], default=None,
                   help="the re-planner's transcription (default: hermite_simpson, degree 1, from 60 intervals "
                        "on; radau, degree 3, below)")
    r.add_argument("--solver", choices=[v for v in VARIANTS if v != "fatrop"], default="ipopt")
    r.add_argument("--linear-solver", choices=["auto", "ldl", "mumps"], default="auto",
                   help="IPOPT's linear solver (planner.linsolve.kkt; default auto: ldl where it was built)")
    r.add_argument("--tol", type=_tolerance, default=None,
                   help="IPOPT's tolerance of the warm updates (default planner.replan.solvers.WARM_TOL, 1e-4)")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--reference-every", type=int, default=50, metavar="N",
                   help="compare every N-th update with a cold multi-start solve (0: never; default 50)")
    r.add_argument("--check-backend", choices=["rk4", "cvodes"], default="rk4", help="integrator of the check")
    r.add_argument("--no-check", action="store_true", help="switch the re-simulation check off")
    r.add_argument("--shift", action=argparse.BooleanOptionalAction, default=True,
                   help="mpc, moving_start, opponents: shift the warm point by the scenario's 20 ms advance "
                        "(default; --no-shift: start from the previous point as it was)")
    r.add_argument("--deadline-ms", type=_tolerance, default=None, metavar="D",
                   help="return every update within D ms: the optimum, else the shifted previous plan, else a "
                        "stop (counted in source_counts)")
    r.add_argument("--control", choices=["hold", "ramp"], default="hold",
                   help="voltages held per interval (default) or ramped (the main planner's default)")
    r.add_argument("--json", action="store_true", help="one JSON object on stdout")
    r.set_defaults(func=run)
    return r


def run(args) -> int:
    """Run ``omniplan replan-bench``; returns the exit status (0)."""
    from planner.cli.files import load_problem_file
    from planner.problem.frozen import require_boundaries
    from planner.replan.replanner import replanner_options
    from planner.runs.replan_bench import run_benchmark
    from planner.solve.options import SolverOptions

    problem = load_problem_file(args.problem, "replan-bench")
    require_boundaries(problem, "re-plan between")
    options = replanner_options(SolverOptions(linear_solver=args.linear_solver))
    rep = run_benchmark(problem, count=args.count, scenario=args.scenario,
                        intervals=args.intervals, solver=args.solver, seed=args.seed,
                        reference_every=args.reference_every, check=not args.no_check, shift=args.shift,
                        check_backend=args.check_backend, scheme=args.scheme, options=options,
                        deadline_ms=args.deadline_ms, control=args.control,
                        **({} if args.tol is None else {"tol": args.tol}))
    if args.json:
        print(json.dumps(jsonable(rep), indent=2))
    else:
        ratio = rep["duration_ratio_median"]
        print(f"{rep['problem']} {rep['scenario']}: {rep['count']} updates ({rep['solver']}, {rep['intervals']} "
              f"{rep['scheme']} intervals): p50 {rep['p50_ms']:.1f} ms, p90 {rep['p90_ms']:.1f} ms, "
              f"p99 {rep['p99_ms']:.1f} ms, "
              f"max {rep['max_ms']:.1f} ms; verified {100 * rep['verified_fraction']:.1f} %; "
              f"{rep['iterations_median']:.0f} iterations (median); duration / cold "
              f"{'n/a' if ratio is None else f'{ratio:.4f}'} (median of {rep['duration_ratio_samples']['count']})")
        d = rep["deadline"]
        if d is not None and d["updates"]:
            print(f"  deadline {d['deadline_ms']:g} ms, {d['updates']} updates ({d['exempt']} new tasks without): "
                  f"p50 {d['p50_ms']:.1f} ms, max {d['max_ms']:.1f} ms; sources "
                  + ", ".join(f"{k} {v}" for k, v in d["source_counts"].items()))
    return 0


__all__ = ["add_parser", "run"]
