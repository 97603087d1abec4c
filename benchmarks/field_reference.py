"""The planner's field durations against an independent solver (measured, not asserted): prints its figures.

For each field problem (the shipped ``problems/field_*.yaml`` and ``--random K`` seeded layouts
that are not in the repository, over three robots) and each of the ``HIDDEN`` robots with issue 27's
limits (built here from ``models/*.yaml`` with a driver's current limit, a sagging battery, load
transfer; not in the repository either), the default ``solve(problem)`` is compared
with :mod:`planner.runs.field_reference` (direct multiple shooting, RK4, limits at every RK4 step,
polygons through separating lines), warm-started from the planner's plan (same way around) on
``--meshes`` intervals per segment and extrapolated to the mesh limit, with the planner's own
obstacle margin; and once cold from straight lines through the waypoints (another way around may
come out). ``ratio`` is the planner's duration over the reference's limit: above 1 by what the
planner's back-offs and its segment-limit share cost, or by a worse local optimum. The hidden
robots' warm references start IPOPT with a small barrier (``mu_init`` 1e-3: from IPOPT's default
0.1 the sagging-battery case leaves the plan's basin on 30-50 intervals for a turning motion 3 %
longer); their second table gives the new limits' largest use in the finest reference (1: at its
bound) and the reference on the robot without them (same plan, same way around), which says how much
those limits cost.

Run: ``python benchmarks/field_reference.py [--random K] [--seed S] [--meshes 40 80] [--max-iter N]
[--only NAME ...] [--no-hidden] [--json]``.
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

from planner import SolverOptions, load_problem
from planner.errors import InfeasibleProblem, ProblemFileError
from planner.runs.field_reference import reference_extrapolated, reference_solve
from planner.solve import solve

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ("ssl_4wheel", "ou_phase6", "uneven_3wheel")

#: Robots with issue 27's limits, not in the repository: name -> (model, edits of its YAML sections, start
#: pose, goal pose, ``planner.margins``, the new limits). Rest to rest. The same robots as
#: ``tests/integration/test_reference_new_limits.py`` (which builds them with ``Robot.replace``).
HIDDEN = {
    "hidden_mecanum_2p5A": ("mecanum_4wheel", {"motor": {"current_max": 2.5}},
                            (0.0, 0.0, 0.0), (1.2, 0.9, 0.8), {}, ("current",)),
    "hidden_omni4_sagging_battery": ("ssl_4wheel", {"battery": {"voltage": 14.8, "internal_resistance": 1.0}},
                                     (-1.5, 0.0, 0.0), (1.5, 0.5, 0.0), {}, ("bus_voltage",)),
    "hidden_tall_uneven3": ("uneven_3wheel", {"body": {"com_height": 0.06, "tip_margin": 0.2},
                                              "ground": {"friction": 0.5}},
                            (-0.6, 0.0, 0.0), (0.6, 0.3, 0.0), {}, ("normal_load",)),
    "hidden_mecanum_everything": ("mecanum_4wheel", {"motor": {"current_max": 4.0},
                                                     "battery": {"voltage": 12.6, "internal_resistance": 0.3,
                                                                 "current_max": 9.0},
                                                     "body": {"com_height": 0.3, "tip_margin": 0.3}},
                                  (0.0, 0.0, 0.0), (2.0, -0.6, 1.2),
                                  {"current": 0.05, "friction": 0.05, "voltage": 0.02},
                                  ("current", "normal_load", "bus_voltage", "battery_current")),
}
#: IPOPT's options for the hidden robots' warm references (the module docstring)
HIDDEN_IPOPT = {"mu_init": 1e-3}


def random_layout(rng: np.random.Generator, index: int) -> dict:
    """One field problem (a problem file's dict): a 6 m x 4 m keep-in rectangle, rest to rest from
    the left to the right edge through one or two waypoints, 3-4 circles of radius 0.12-0.25 m near
    the straight legs, and in one layout of two a triangle."""
    robot = ROBOTS[index % len(ROBOTS)]
    start = [-2.4, float(rng.uniform(-1.4, 1.4))]
    goal = [2.4, float(rng.uniform(-1.4, 1.4))]
    wps = [[float(x), float(rng.uniform(-1.3, 1.3))] for x in sorted(rng.uniform(-1.2, 1.2, int(rng.integers(1, 3))))]
    pts = [start] + wps + [goal]
    circles = []
    for _ in range(int(rng.integers(3, 5))):
        k = int(rng.integers(0, len(pts) - 1))
        a, b = np.array(pts[k]), np.array(pts[k + 1])
        d = b - a
        normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)
        c = a + rng.uniform(0.3, 0.7) * d + rng.uniform(-0.15, 0.15) * normal
        circles.append({"circle": {"x": round(float(c[0]), 3), "y": round(float(c[1]), 3),
                                   "radius": round(float(rng.uniform(0.12, 0.25)), 3)}})
    obstacles = circles
    if index % 2 == 1:
        c = np.array([float(rng.uniform(-1.5, 1.5)), float(rng.uniform(-1.5, 1.5))])
        tri = [[round(float(c[0] + 0.25 * np.cos(t)), 3), round(float(c[1] + 0.25 * np.sin(t)), 3)]
               for t in rng.uniform(0, 2 * np.pi) + np.array([0.0, 2.1, 4.2])]
        obstacles = obstacles + [{"polygon": tri}]
    return {"name": f"random_field_{index:02d}", "robot": str(ROOT / "models" / f"{robot}.yaml"),
            "start": {"x": start[0], "y": start[1], "phi": 0.0},
            "goal": {"x": goal[0], "y": goal[1], "phi": round(float(rng.uniform(-1.5, 1.5)), 3)},
            "waypoints": [{"x": round(w[0], 3), "y": round(w[1], 3)} for w in wps],
            "obstacles": obstacles,
            "keep_in": {"polygon": [[-3, -2], [3, -2], [3, 2], [-3, 2]]}}


#: The keys of issue 27's limits in a robot file: without them a hidden robot is its base robot
NEW_LIMIT_KEYS = {"motor": ("current_max",), "battery": ("voltage", "internal_resistance", "current_max"),
                  "body": ("com_height", "tip_margin")}


def hidden_files(name: str, folder: Path, base: bool = False) -> Path:
    """The robot and problem files of ``HIDDEN[name]`` written to ``folder / name`` (the problem's path);
    ``base``: the same robot without issue 27's limits (``NEW_LIMIT_KEYS``; its other edits kept)."""
    model, edits, start, goal, margins, _ = HIDDEN[name]
    robot = yaml.safe_load((ROOT / "models" / f"{model}.yaml").read_text())
    for section, fields in edits.items():
        fields = {k: v for k, v in fields.items() if not (base and k in NEW_LIMIT_KEYS.get(section, ()))}
        if fields:
            robot[section] = {**robot.get(section, {}), **fields}
    robot["name"] = f"{name}{' (base)' if base else ''}"
    stem = "base" if base else "hidden"
    (folder / name).mkdir(exist_ok=True)
    (folder / name / f"{model}_{stem}.yaml").write_text(yaml.safe_dump(robot, sort_keys=False))
    problem = {"name": name, "robot": f"{model}_{stem}.yaml",
               "start": dict(zip(("x", "y", "phi"), start, strict=True)),
               "goal": dict(zip(("x", "y", "phi"), goal, strict=True))}
    if margins:
        problem["planner"] = {"margins": dict(margins)}
    path = folder / name / f"problem_{stem}.yaml"
    path.write_text(yaml.safe_dump(problem, sort_keys=False))
    return path


def problems(random: int, seed: int, folder: Path, hidden: bool = True) -> list:
    """The shipped field problems, ``random`` generated layouts and (``hidden``) the ``HIDDEN`` robots'
    problems (written to ``folder``, loaded)."""
    out = [load_problem(p) for p in sorted((ROOT / "problems").glob("field_*.yaml"))]
    rng = np.random.default_rng(seed)
    for i in range(random):
        path = folder / f"random_field_{i:02d}.yaml"
        path.write_text(yaml.safe_dump(random_layout(rng, i), sort_keys=False))
        out.append(load_problem(path))
    if hidden:
        out += [load_problem(hidden_files(name, folder)) for name in HIDDEN]
    return out


def compare(problem, meshes, options: SolverOptions, max_iter: int = 500, ipopt: dict | None = None,
            base=None) -> dict:
    """One problem: the planner's default solve and the references (warm, extrapolated; cold); ``ipopt``:
    more IPOPT options for the warm references; ``base``: the same problem on the robot without its new
    limits (a hidden robot's), solved by the reference from the same plan on the finest mesh."""
    row = {"problem": problem.name, "robot": Path(problem.robot_path).stem}
    t = time.perf_counter()
    try:
        plan = solve(problem, options)
    except InfeasibleProblem as exc:
        return {**row, "skipped": f"infeasible up front: {exc}"}
    row.update(planner_s=plan.duration_s, verified=plan.verified, planner_wall_s=time.perf_counter() - t,
               error_estimate_s=plan.solver.duration_error_estimate_s, clearance_m=plan.check.min_clearance_m)
    refs, limit = reference_extrapolated(problem, plan, meshes=meshes, obstacle_margin_m=options.obstacle_margin_m,
                                         max_iter=max_iter, ipopt=ipopt)
    row.update(reference_s={str(n): r.duration_s for n, r in zip(meshes, refs, strict=True)}, reference_limit_s=limit,
               reference_wall_s=sum(r.solve_time_s for r in refs), ratio=plan.duration_s / limit,
               reference_wall_by_mesh_s={str(n): r.solve_time_s for n, r in zip(meshes, refs, strict=True)},
               limit_use=refs[-1].limit_use)
    cold = reference_solve(problem, None, intervals=meshes[0], obstacle_margin_m=options.obstacle_margin_m,
                           max_iter=max_iter)
    row.update(cold_reference_s=cold.duration_s, cold_over_warm=cold.duration_s / refs[0].duration_s)
    if base is not None:
        relaxed = reference_solve(base, plan, intervals=meshes[-1], obstacle_margin_m=options.obstacle_margin_m,
                                  max_iter=max_iter, ipopt=ipopt)
        row.update(base_reference_s=relaxed.duration_s)
    return row


def markdown(rows: list, meshes) -> str:
    mesh = " / ".join(map(str, meshes))
    head = (f"| problem | robot | planner T [s] | verified | error est. [s] | reference {mesh} "
            "[s] | reference limit [s] | planner / limit | planner - limit [%] | planner wall [s] "
            f"| reference wall {mesh} [s] | cold reference / warm |\n" + "|---" * 12 + "|")
    lines = [head]
    for r in rows:
        if "skipped" in r:
            lines.append(f"| {r['problem']} | {r['robot']} | {r['skipped']} |" + " |" * 9)
            continue
        refs = " / ".join(f"{v:.4f}" for v in r["reference_s"].values())
        walls = " / ".join(f"{v:.1f}" for v in r["reference_wall_by_mesh_s"].values())
        lines.append(f"| {r['problem']} | {r['robot']} | {r['planner_s']:.4f} | {'yes' if r['verified'] else 'no'} "
                     f"| {r['error_estimate_s']:.4f} | {refs} | {r['reference_limit_s']:.4f} | {r['ratio']:.4f} "
                     f"| {100 * (r['ratio'] - 1):+.2f} | {r['planner_wall_s']:.1f} | {walls} "
                     f"| {r['cold_over_warm']:.4f} |")
    hidden = [r for r in rows if "base_reference_s" in r]
    if hidden:
        lines += ["", f"| hidden robot | new limits' use in the reference ({meshes[-1]}) | reference without them "
                      f"({meshes[-1]}) [s] | planner / it |", "|---|---|---|---|"]
        for r in hidden:
            use = ", ".join(f"{k} {r['limit_use'].get(k, float('nan')):.4f}" for k in HIDDEN[r["problem"]][-1])
            lines.append(f"| {r['problem']} | {use} | {r['base_reference_s']:.4f} "
                         f"| {r['planner_s'] / r['base_reference_s']:.4f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=6, help="generated layouts (default 6)")
    ap.add_argument("--seed", type=int, default=0, help="their seed (default 0)")
    ap.add_argument("--meshes", type=int, nargs="+", default=[40, 80], help="reference intervals per segment")
    ap.add_argument("--max-iter", type=int, default=500, help="IPOPT iterations per reference solve (default 500)")
    ap.add_argument("--only", nargs="+", default=None, help="run only the problems of these names")
    ap.add_argument("--no-hidden", action="store_true", help="leave out the HIDDEN robots with issue 27's limits")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    a = ap.parse_args(argv)
    options = SolverOptions()
    with tempfile.TemporaryDirectory() as tmp:
        try:
            probs = problems(a.random, a.seed, Path(tmp), hidden=not a.no_hidden)
        except ProblemFileError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        rows = []
        for p in (p for p in probs if a.only is None or p.name in a.only):
            extra = {}
            if p.name in HIDDEN:
                extra = {"ipopt": HIDDEN_IPOPT, "base": load_problem(hidden_files(p.name, Path(tmp), base=True))}
            rows.append(compare(p, tuple(a.meshes), options, a.max_iter, **extra))
            print(f"{p.name}: {rows[-1].get('ratio', rows[-1].get('skipped'))}", file=sys.stderr, flush=True)
    rep = {"machine": {"platform": platform.platform(), "python": platform.python_version()}, "meshes": a.meshes,
           "rows": rows}
    if a.json:
        print(json.dumps(rep, default=float))
    else:
        print(markdown(rows, a.meshes))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
