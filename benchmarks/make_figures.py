"""Regenerate the README figures in docs/figures/.

Writes five PNG files:

* ``velocity_cone_views.png`` -- top and side views of the Velocity Cone (the paper's Figure 10);
* ``table3_path.png`` -- the Table III path with the robot's outline (Figure 16);
* ``table3_speed_accel.png`` -- its speed and acceleration norms with their limits (Figure 17);
* ``ssl4_velocity_cone_3d.png`` -- the four-wheel robot's Velocity Cone (8 facets);
* ``ssl4_cross_path.png`` -- the four-wheel robot's ``ssl4_cross`` problem, cubic and optimal.

The Table III figures show the paper's cubic, the cubic at the cones' own limits and, when
``planner.solve.api`` is importable and its solve succeeds, the time-optimal motion.

Usage::

    python benchmarks/make_figures.py [--out DIR] [--no-optimal]
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from planner import plots as plotting  # noqa: E402
from planner.cones.cones import velocity_cone  # noqa: E402
from planner.field.problem_baseline import baseline_motion, cubic_at_limits  # noqa: E402
from planner.problem import load_problem, load_robot  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def optimal_motion(problem):
    """The time-optimal motion of ``problem``, or ``None`` when the planner is missing or fails."""
    if importlib.util.find_spec("planner.solve.api") is None:
        print("planner.solve.api is not available: figures without the optimal motion", file=sys.stderr)
        return None
    try:
        from planner.solve import solve

        result = solve(problem)
    except Exception as exc:  # a figure script: report and go on without it
        print(f"the optimal solve failed ({type(exc).__name__}: {exc}); figures without it", file=sys.stderr)
        return None
    if not getattr(result, "verified", False):
        print(f"the optimal motion is not verified ({getattr(result, 'status', '?')}); figures without it",
              file=sys.stderr)
        return None
    return result


def make_figures(out: Path, optimal: bool = True) -> list[Path]:
    """Write the five figures into ``out`` and return their paths."""
    out.mkdir(parents=True, exist_ok=True)
    robot = load_robot(ROOT / "models" / "ou_phase6.yaml")
    problem = load_problem(ROOT / "problems" / "table3.yaml")
    motions = {"cubic (Table III: 0.8 m/s, 1.2 m/s²)": baseline_motion(problem),
               "cubic at the cones' limits": cubic_at_limits(problem)}
    if optimal:
        result = optimal_motion(problem)
        if result is not None:
            motions[f"time-optimal ({result.constraints})"] = result
    b = problem.baseline
    ssl = load_problem(ROOT / "problems" / "ssl4_cross.yaml")
    ssl_motions = {"cubic at the cones' limits": baseline_motion(ssl)}
    if optimal:
        result = optimal_motion(ssl)
        if result is not None:
            ssl_motions[f"time-optimal ({result.constraints})"] = result
    figures = {
        "velocity_cone_views.png": plotting.plot_cone_views(velocity_cone(robot)),
        "table3_path.png": plotting.plot_paths(motions, robot, problem=problem),
        "table3_speed_accel.png": plotting.plot_speed_accel(motions, robot, b.v_max_m_s, b.a_max_m_s2),
        "ssl4_velocity_cone_3d.png": plotting.plot_cone_3d(velocity_cone(ssl.robot), ssl.robot),
        "ssl4_cross_path.png": plotting.plot_paths(ssl_motions, ssl.robot, problem=ssl),
    }
    paths = []
    for name, fig in figures.items():
        path = out / name
        fig.savefig(path, dpi=100)
        paths.append(path)
    return paths


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures", help="output folder")
    parser.add_argument("--no-optimal", action="store_true", help="leave out the time-optimal motion")
    args = parser.parse_args(argv)
    for path in make_figures(args.out, optimal=not args.no_optimal):
        print(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
