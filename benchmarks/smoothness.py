"""Held against ramped voltages on Table III: duration, accuracy and chatter, measured (not asserted).

For each voltage control (``hold``: the voltage held per interval; ``ramp``: the voltage a state
ramping linearly, the default) the default pipeline (``solve(problem)``: multi-start, race,
refinement, check) is run on ``problems/table3.yaml`` and the plan is written as ``trajectory.csv``;
from the CSV rows (as the issue measured them) it reports the total variation of the traction
forces summed over the wheels [N] and of the voltages [V], the duration and its error estimate,
the final mesh and the wall time. A figure of traction and voltage against time, both plans,
is written with ``--figure PATH``.

Run: ``python benchmarks/smoothness.py [--json] [--figure docs/figures/table3_hold_vs_ramp.png]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def measure(control: str) -> dict:
    """One default solve of Table III with ``control`` and the CSV figures of its plan."""
    from planner.io.output import write_solution
    from planner.io.rows import trajectory_columns
    from planner.problem import load_problem
    from planner.solve import solve

    p = load_problem(ROOT / "problems" / "table3.yaml").with_settings(control=control)
    t0 = time.perf_counter()
    r = solve(p)
    wall = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        out = write_solution(Path(tmp) / "out", r.summary(), r, p)
        rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    n = r.robot.wheel_count
    cols = trajectory_columns(n)
    E = rows[:, cols.index("E1"):cols.index("E1") + n]
    T = rows[:, cols.index("T1"):cols.index("T1") + n]
    return {"control": control, "duration_s": r.duration_s, "verified": r.verified,
            "duration_error_estimate_s": r.solver.duration_error_estimate_s, "intervals": r.intervals,
            "mesh_history": [list(m) for m in r.mesh_history], "wall_s": wall, "rows": len(rows),
            "traction_tv_N": float(np.abs(np.diff(T, axis=0)).sum()),
            "voltage_tv_V": float(np.abs(np.diff(E, axis=0)).sum()),
            "t_s": rows[:, 0].tolist(), "traction_N": T.tolist(), "voltages_V": E.tolist()}


def figure(runs: list, path: Path) -> None:
    """Traction and voltage of each plan against time."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 6), constrained_layout=True)
    axes = fig.subplots(2, len(runs), sharex=True, squeeze=False)
    for j, run in enumerate(runs):
        t = np.asarray(run["t_s"])
        axes[0, j].plot(t, np.asarray(run["traction_N"]))
        axes[0, j].set_title(f"{run['control']}: T = {run['duration_s']:.4f} s, "
                             f"traction TV {run['traction_tv_N']:.0f} N")
        axes[1, j].step(t, np.asarray(run["voltages_V"]), where="post")
        axes[1, j].set_title(f"voltage TV {run['voltage_tv_V']:.0f} V")
        axes[0, j].set_ylabel("traction T_i [N]")
        axes[1, j].set_ylabel("voltage E_i [V]")
        axes[1, j].set_xlabel("t [s]")
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--figure", type=Path)
    args = ap.parse_args(argv)
    runs = [measure("hold"), measure("ramp")]
    if args.figure:
        figure(runs, args.figure)
    table = [{k: v for k, v in r.items() if k not in ("t_s", "traction_N", "voltages_V")} for r in runs]
    if args.json:
        print(json.dumps({"machine": platform.platform(), "cpus": os.cpu_count(), "runs": table}, indent=1))
        return 0
    print(f"Machine: {platform.platform()}, {os.cpu_count()} CPUs; Table III, default pipeline")
    print("| control | T [s] | error estimate [s] | verified | intervals | traction TV [N] | voltage TV [V] "
          "| wall [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for r in table:
        print(f"| {r['control']} | {r['duration_s']:.4f} | {r['duration_error_estimate_s']:.4f} | {r['verified']} "
              f"| {r['intervals']} | {r['traction_tv_N']:.1f} | {r['voltage_tv_V']:.1f} | {r['wall_s']:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
