"""Speed of the planner, measured (not asserted): prints its figures.

* cold: Table III ``full`` on the reference mesh (100 intervals, degree 3, one start, no
  refinement), from loading the model to a verified result, in a fresh process;
* re-solve: the same NLP (cached per robot and mesh) with only the boundary conditions changed
  (goal moved by up to 0.3 m), warm-started from the first plan (``solve(..., warm_start=)``),
  with ``SolverOptions(expand=True, check_integrator="cvodes", tol=1e-6)``; each re-solved
  duration is compared with a cold solve of the same problem (first re-solve builds the warm
  solver instance: that one-time cost shows in the max);
* the same two on Hermite-Simpson (degree 1, 100 intervals);
* the user's run: ``solve(table3)`` with the default multi-start and refinement.

Run: ``python benchmarks/speed.py [--repeat N] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

COLD = """
import time, json
t0 = time.perf_counter()
from planner.problem import load_problem
from planner.solve import solve
from planner.ocp.transcription import Collocation
p = load_problem({path!r})
r = solve(p, method=Collocation(100, {degree}, {scheme!r}), starts=1, refine=False)
print(json.dumps({{"wall_s": time.perf_counter() - t0, "solve_time_s": r.solve_time_s,
                   "iterations": r.iterations, "verified": r.verified, "duration_s": r.duration_s}}))
"""


def cold(repeat: int, degree: int = 3, scheme: str = "radau") -> dict:
    runs = []
    for _ in range(repeat):
        code = COLD.format(path=str(ROOT / "problems" / "table3.yaml"), degree=degree, scheme=scheme)
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return {"wall_s_median": statistics.median(r["wall_s"] for r in runs),
            "solve_time_s_median": statistics.median(r["solve_time_s"] for r in runs),
            "iterations": runs[0]["iterations"], "verified": all(r["verified"] for r in runs),
            "duration_s": runs[0]["duration_s"]}


def resolve(repeat: int, degree: int = 3, scheme: str = "radau") -> dict:
    import numpy as np

    from planner.ocp.transcription import Collocation
    from planner.problem import BoundaryState, load_problem
    from planner.solve.api import SolverOptions, solve

    REFERENCE_MESH = Collocation(100, degree, scheme)

    p = load_problem(ROOT / "problems" / "table3.yaml")
    # re-planning: pay the SX expansion once, evaluate faster after; the faster check integrator;
    # IPOPT to 1e-6 (the independent check still decides feasibility; the duration is compared
    # below with a cold solve to the default 1e-8)
    opts = SolverOptions(expand=True, check_integrator="cvodes", tol=1e-6)
    first = solve(p, opts, method=REFERENCE_MESH, starts=1, refine=False)  # builds and caches the NLP
    rng = np.random.default_rng(1)
    times, iters, ok, dT = [], [], [], []
    for _ in range(repeat):
        g = p.goal
        q = p.replace(goal=BoundaryState((g.pose[0] + rng.uniform(-0.3, 0.3), g.pose[1] + rng.uniform(-0.3, 0.3),
                                          g.pose[2]), g.velocity))
        t = time.perf_counter()
        r = solve(q, opts, method=REFERENCE_MESH, starts=1, refine=False, warm_start=first)
        times.append(time.perf_counter() - t)
        iters.append(r.iterations)
        ok.append(r.verified)
        tight = solve(q, method=REFERENCE_MESH, starts=1, refine=False)
        dT.append((r.duration_s - tight.duration_s) / tight.duration_s)
    return {"resolve_s_median": statistics.median(times), "resolve_s_max": max(times),
            "iterations_median": statistics.median(iters), "verified": sum(ok), "runs": repeat,
            "duration_change_vs_cold_min": min(dT), "duration_change_vs_cold_max": max(dT)}


def user_run() -> dict:
    from planner.problem import load_problem
    from planner.solve import solve

    t = time.perf_counter()
    r = solve(load_problem(ROOT / "problems" / "table3.yaml"))
    return {"wall_s": time.perf_counter() - t, "duration_s": r.duration_s, "verified": r.verified,
            "intervals": r.intervals, "mesh_change": r.mesh_change, "mesh_history": r.mesh_history,
            "starts_converged": r.starts_converged, "start_durations_s": r.solver.start_durations_s}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rep = {"cold_reference_mesh": cold(args.repeat), "resolve_reference_mesh": resolve(5 * args.repeat),
           "cold_hermite_simpson": cold(args.repeat, 1, "hermite_simpson"),
           "resolve_hermite_simpson": resolve(5 * args.repeat, 1, "hermite_simpson"),
           "user_run_table3": user_run()}
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        u = rep["user_run_table3"]
        for name, ck, rk in (("Radau degree 3", "cold_reference_mesh", "resolve_reference_mesh"),
                             ("Hermite-Simpson", "cold_hermite_simpson", "resolve_hermite_simpson")):
            c, r = rep[ck], rep[rk]
            print(f"[{name}] cold, Table III full, 100 intervals, 1 start: {c['wall_s_median']:.2f} s wall "
                  f"(fresh process, model to verified), solve {c['solve_time_s_median']:.2f} s, "
                  f"{c['iterations']} iterations, T = {c['duration_s']:.3f} s")
            print(f"[{name}] re-solve with new boundary conditions (cached NLP): median "
                  f"{r['resolve_s_median'] * 1e3:.0f} ms, max {r['resolve_s_max'] * 1e3:.0f} ms, median "
                  f"{r['iterations_median']:.0f} iterations, {r['verified']}/{r['runs']} verified, "
                  f"duration {100 * r['duration_change_vs_cold_min']:+.2f} % to "
                  f"{100 * r['duration_change_vs_cold_max']:+.2f} % "
                  f"against a cold solve from the cubic (a different local optimum of a non-convex problem)")
        print(f"user run `solve(table3)` (3 starts + refinement): {u['wall_s']:.2f} s, T = {u['duration_s']:.3f} s, "
              f"{u['intervals']} intervals, last mesh change {100 * u['mesh_change']:.2f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
