"""Speed of the planner on a field, measured (not asserted): prints its figures.

The issue's benchmark, ``problems/field_benchmark.yaml``: the four-wheel robot crosses a 6 m x 4 m
keep-in rectangle, rest to rest, through three pass-through waypoints (about 10 m in all), past five
circular obstacles. Planned

* with the default pipeline (what ``omniplan solve`` runs: ``solve(problem)``, multi-start over the
  distinct ways around the obstacles and mesh refinement);
* quick: ``solve(problem, starts=1, refine=False)`` on the problem's own first mesh
  (``planner.intervals``);

each repeat a ``solve()`` call, i.e. a fresh :class:`~planner.solve.compiled.Planner` that transcribes its
NLPs again. The first call of the process also pays the one-time costs (loading IPOPT, importing
shapely ...): it is reported separately from the median of the calls after it. Also, as the
reference measured in the same run (so that ratios hold on any machine): a plain IPOPT solve of
Table III ``full`` at 100 intervals (``solve(p, method=Collocation(100, 3), starts=1,
refine=False)``); and, once each, the durations of the cubic baseline on the field (one eq. (33)
cubic per segment, at rest at every waypoint, obstacles ignored) and of the ``cones`` set (default
pipeline).

Run: ``python benchmarks/field.py [--repeat N] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FIELD = ROOT / "problems" / "field_benchmark.yaml"
REFERENCE = ROOT / "problems" / "table3.yaml"
REFERENCE_INTERVALS = 100


def _finite_or_none(x: float) -> float | None:
    """``x`` as a float, or ``None`` when it is not finite (JSON has no infinity)."""
    return float(x) if np.isfinite(x) else None


def timed_solves(problem, repeat: int, **kwargs) -> dict:
    """``repeat`` calls of ``solve(problem, **kwargs)``, each with a fresh planner.

    Parameters
    ----------
    problem : Problem
    repeat : int
        Number of calls (>= 1).
    **kwargs
        Passed to :func:`planner.solve.api.solve` (``method``, ``starts``, ``refine``).

    Returns
    -------
    dict
        ``wall_s`` (each call's wall time [s], in order), ``wall_first_s``, ``wall_median_s`` (of
        all calls), ``wall_median_after_first_s`` (``None`` with one call), and the figures of the
        last plan: ``duration_s``, ``status``, ``verified``, ``min_clearance_m``, ``intervals``,
        ``phase_intervals``, ``starts_converged``, ``starts_tried``, ``iterations``,
        ``mesh_change``, ``mesh_history``, ``waypoint_times_s``, ``solve_time_s``.
    """
    from planner.solve import solve

    walls, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = solve(problem, **kwargs)
        walls.append(time.perf_counter() - t0)
    s = result.solver
    return {"wall_s": walls, "wall_first_s": walls[0], "wall_median_s": statistics.median(walls),
            "wall_median_after_first_s": statistics.median(walls[1:]) if len(walls) > 1 else None,
            "duration_s": result.duration_s, "status": result.status.value, "verified": result.verified,
            "min_clearance_m": _finite_or_none(result.check.min_clearance_m), "intervals": s.intervals,
            "phase_intervals": list(s.phase_intervals), "starts_converged": s.starts_converged,
            "starts_tried": s.starts_tried, "iterations": s.iterations, "mesh_change": s.mesh_change,
            "mesh_history": [list(m) for m in s.mesh_history],
            "waypoint_times_s": list(result.waypoint_times_s), "solve_time_s": s.solve_time_s}


def machine() -> dict:
    """The machine and the software versions the figures were measured with."""
    import casadi

    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(), "casadi": casadi.__version__, "cpu_count": os.cpu_count()}


def run(repeat: int) -> dict:
    """All figures of the benchmark (see the module docstring).

    Parameters
    ----------
    repeat : int
        Calls per timed configuration.

    Returns
    -------
    dict
        ``machine``, ``problem`` (name, waypoints, obstacles, first mesh), ``field_default``,
        ``field_quick``, ``reference_table3`` (each from :func:`timed_solves`), ``cubic`` and
        ``cones`` (durations [s]) and ``ratios`` (wall times over the reference's median).
    """
    from planner.field.problem_baseline import cubic_at_limits
    from planner.ocp.transcription import Collocation
    from planner.problem import load_problem

    field = load_problem(FIELD)
    reference = load_problem(REFERENCE)
    layout = field.field_layout
    rep = {"machine": machine(),
           "problem": {"name": field.name, "file": str(FIELD.relative_to(ROOT)), "waypoints": len(layout.waypoints),
                       "obstacles": len(layout.obstacles), "first_mesh_intervals": field.settings.intervals,
                       "robot": field.robot.name, "wheels": int(field.robot.wheel_count)},
           "repeat": repeat}
    # the field's default pipeline first: its first call is the first solve of the process
    rep["field_default"] = timed_solves(field, repeat)
    rep["field_quick"] = timed_solves(field, repeat, starts=1, refine=False)
    rep["reference_table3"] = timed_solves(reference, repeat, method=Collocation(REFERENCE_INTERVALS, 3),
                                           starts=1, refine=False)
    cubic = cubic_at_limits(field)
    rep["cubic"] = {"duration_s": float(cubic.duration_s),
                    "segment_durations_s": [float(d) for d in getattr(cubic, "phase_durations_s", ())]}
    cones = timed_solves(field.with_settings(constraints="cones"), 1)
    rep["cones"] = {k: cones[k] for k in ("duration_s", "status", "verified", "min_clearance_m", "intervals",
                                          "starts_converged", "starts_tried", "wall_first_s")}
    ref_s = rep["reference_table3"]["wall_median_s"]
    rep["ratios"] = {"default_over_reference": rep["field_default"]["wall_median_s"] / ref_s,
                     "quick_over_reference": rep["field_quick"]["wall_median_s"] / ref_s,
                     "cubic_over_default_duration": rep["cubic"]["duration_s"] / rep["field_default"]["duration_s"],
                     "cones_over_default_duration": rep["cones"]["duration_s"] / rep["field_default"]["duration_s"]}
    return rep


def _s(x: float | None, spec: str = ".2f") -> str:
    return "–" if x is None else format(x, spec)


def _mm(x: float | None) -> str:
    return "–" if x is None else f"{1e3 * x:.1f}"


def markdown(rep: dict) -> str:
    """The report as Markdown: a line on the machine and the problem, then the table."""
    m, p, ref_s = rep["machine"], rep["problem"], rep["reference_table3"]["wall_median_s"]
    lines = [f"Machine: {m['platform']} ({m['processor']}), os.cpu_count() = {m['cpu_count']}, "
             f"Python {m['python']}, CasADi {m['casadi']}; {rep['repeat']} call(s) per timed row, each a fresh "
             f"Planner (shared machine: wall times are noisy).",
             f"Problem: `{p['file']}` ({p['robot']}, {p['wheels']} wheels, {p['waypoints']} waypoints, "
             f"{p['obstacles']} circular obstacles, first mesh {p['first_mesh_intervals']} intervals).", "",
             "| run | wall, first call [s] | wall, median [s] | median / reference | T [s] | verified "
             "| min clearance [mm] | intervals (per segment) | starts converged |",
             "|---|---|---|---|---|---|---|---|---|"]
    rows = (("field, default `solve(problem)`", rep["field_default"]),
            (f"field, `starts=1, refine=False` ({p['first_mesh_intervals']} intervals)", rep["field_quick"]),
            (f"reference: Table III `full`, {REFERENCE_INTERVALS} intervals, 1 start, no refinement",
             rep["reference_table3"]))
    for name, r in rows:
        phases = "" if len(r["phase_intervals"]) <= 1 else f" ({'+'.join(map(str, r['phase_intervals']))})"
        lines.append(f"| {name} | {r['wall_first_s']:.2f} | {r['wall_median_s']:.2f} | "
                     f"{r['wall_median_s'] / ref_s:.1f} | {r['duration_s']:.3f} | {'yes' if r['verified'] else 'no'} "
                     f"| {_mm(r['min_clearance_m'])} | {r['intervals']}{phases} | "
                     f"{r['starts_converged']}/{r['starts_tried']} |")
    c, k = rep["cones"], rep["cubic"]
    lines.append(f"| field, `cones` set, default pipeline (1 call) | {c['wall_first_s']:.2f} | – | – | "
                 f"{c['duration_s']:.3f} | {'yes' if c['verified'] else 'no'} | {_mm(c['min_clearance_m'])} | "
                 f"{c['intervals']} | {c['starts_converged']}/{c['starts_tried']} |")
    lines.append(f"| field, cubic baseline (stops at every waypoint, ignores obstacles) | – | – | – | "
                 f"{k['duration_s']:.3f} | – | – | – | – |")
    r = rep["ratios"]
    d = rep["field_default"]
    lines += ["", f"Durations over the default plan's: cubic {r['cubic_over_default_duration']:.2f}x, "
              f"`cones` {r['cones_over_default_duration']:.2f}x. Default plan: mesh history "
              f"{', '.join(f'{int(n)}: {T:.3f} s' for n, T in d['mesh_history'])}; last mesh change "
              f"{100 * d['mesh_change']:.2f} %; waypoint times "
              f"{', '.join(f'{t:.3f}' for t in d['waypoint_times_s'])} s."]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="calls per timed configuration (default 3)")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON instead of Markdown")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")
    rep = run(args.repeat)
    print(json.dumps(rep, indent=2) if args.json else markdown(rep))
    return 0


if __name__ == "__main__":
    sys.exit(main())
