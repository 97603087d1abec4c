"""The ``omniplan`` command line.

Exit status: 0 success; 1 internal error; 2 bad input (one line naming file, field, reason; a robot
file given where a problem file is expected, :mod:`planner.cli.files`); 3 no feasible motion
(``check`` on a motion that leaves a cone; ``solve`` with no verified trajectory) or not applicable
(a tracking problem, which has no start and goal, given to a planning command: the message names
``omniplan simulate``). With ``--json`` each command prints one JSON object on stdout, errors included.
"""

from __future__ import annotations

import argparse
import json
import sys
import traceback

import numpy as np

from planner import __version__
from planner.cli.common import _emit, _floats, _Parser, _UsageError
from planner.cli.solve import _cmd_solve
from planner.cones.cones import dynamics_cone, no_slip_cone, velocity_cone
from planner.errors import InfeasibleProblem, PlannerError, ProblemFileError
from planner.io.jsonable import jsonable as _jsonable

# ---------------------------------------------------------------------------- cones


def cones_report(robot) -> dict:
    """Table II and the three cones of a robot with N wheels, as a JSON-ready dict.

    Returns
    -------
    dict
        ``robot``, ``wheels`` (N), ``coefficients`` (Table II; ``None`` unless the paper's three-wheel layout),
        ``velocity``, ``dynamics`` (zero speed), ``no_slip`` (each: D', P', the limit line, the
        best zero-rotation translation ``v_best_m_s`` / ``a_best_m_s2``, vertices, ``A``, ``b``)
        ``traction_limit_N`` (``mu m g / N``), ``current_max_A`` (the driver's limit, ``None``: none;
        the dynamics cone includes it), ``roller_deg`` (each wheel's roller angle, 0 for omni wheels),
        ``static_loads_N`` (each wheel's load at rest; ``no_slip`` uses them) and ``no_slip_transfer``
        (with load transfer: D', P', the largest accelerations straight ahead and back, vertices,
        ``A a <= b``; else ``None``).
    """
    vc, dc, nc = velocity_cone(robot), dynamics_cone(robot), no_slip_cone(robot)

    def cone(c, trans, rot, best):
        return {trans: c.translational_max, rot: c.rotational_max, best: c.best_translation,
                "D_prime": c.D_prime, "P_prime": c.P_prime, "limit_line": c.limit_line(),
                "vertices": c.vertices, "A": c.A, "b": c.b}

    v = cone(vc, "v_max_m_s", "omega_max_rad_s", "v_best_m_s")
    v["wheel_speed_max_rad_s"] = robot.wheel_speed_limit_rad_s
    return {"robot": robot.name, "wheels": robot.wheel_count,
            "coefficients": robot.coefficients() if robot.has_paper_coefficients else None, "velocity": v,
            "dynamics": cone(dc, "a_max_m_s2", "alpha_max_rad_s2", "a_best_m_s2"),
            "no_slip": cone(nc, "a_max_m_s2", "alpha_max_rad_s2", "a_best_m_s2"),
            "traction_limit_N": robot.traction_limit_N, "current_max_A": robot.current_max_A,
            "roller_deg": [float(w.roller_deg) for w in robot.wheels],
            "static_loads_N": robot.static_loads_N, "no_slip_transfer": _transfer_report(robot)}


def _transfer_report(robot):
    """The No-Slip Cone with load transfer (:func:`planner.cones.transfer.no_slip_transfer_cone`), or None."""
    if not robot.has_load_transfer:
        return None
    from planner.cones.transfer import no_slip_transfer_cone

    c = no_slip_transfer_cone(robot)
    forward, backward = c.forward_backward_m_s2()
    return {"a_max_m_s2": c.translational_max, "alpha_max_rad_s2": c.rotational_max, "forward_m_s2": forward,
            "backward_m_s2": backward, "vertices": c.vertices, "A": c.A, "b": c.b}


def _cmd_cones(args):
    from planner.cli.files import load_robot_or_problem_robot

    robot, problem = load_robot_or_problem_robot(args.model, "cones")
    rep = cones_report(robot)
    c = rep["coefficients"]
    lines = [f"robot: {robot.name} ({rep['wheels']} wheels)"]
    if problem is not None:  # a problem file: the cones of its robot
        rep["from_problem"] = {"problem": problem.name, "file": str(args.model), "robot_file": problem.robot_path}
        lines[0] += f", the robot of problem {problem.name} ({problem.robot_path})"
    if c is not None:
        lines += ["Table II: k1 = {k1:.4g}, k2 = {k2:.4g}, k3 = {k3:.4g}, k4 = {k4:.4g}".format(**c),
                  "  scaled: k1/(klr kM) = {k1_scaled:.4g}, k2/(klr kM) = {k2_scaled:.4g}, "
                  "k3/(klr kM)+kE = {k3_scaled:.4g}, k4/(klr kM) = {k4_scaled:.4g}".format(**c)]
    for key, title, tu, ru in (("velocity", "Velocity Cone", "m/s", "rad/s"),
                               ("dynamics", "Dynamics Acceleration Cone (zero speed)", "m/s^2", "rad/s^2"),
                               ("no_slip", "No-Slip Acceleration Cone", "m/s^2", "rad/s^2")):
        d = rep[key]
        t = d.get("v_max_m_s", d.get("a_max_m_s2"))
        r = d.get("omega_max_rad_s", d.get("alpha_max_rad_s2"))
        best = d.get("v_best_m_s", d.get("a_best_m_s2"))
        ll = d["limit_line"]
        lines.append(f"{title}: D' = {t:.4g} {tu}, P' = {r:.4g} {ru}; "
                     f"limit line: rot + {ll['slope']:.4g} * trans = {ll['intercept']:.4g}; "
                     f"best translation {best:.4g} {tu}")
    lines.append(f"wheel speed limit u = {robot.wheel_speed_limit_rad_s:.4g} rad/s; "
                 f"traction limit mu m g/N = {robot.traction_limit_N:.4g} N"
                 + ("" if robot.current_max_A is None else f"; driver current limit {robot.current_max_A:.4g} A"))
    if robot.has_rollers:
        lines.append("rollers [deg]: " + ", ".join(f"{w.roller_deg:g}" for w in robot.wheels))
    lines.append("static loads [N]: " + ", ".join(f"{n:.3f}" for n in robot.static_loads_N))
    t = rep["no_slip_transfer"]
    if t is not None:
        lines.append(f"No-Slip Acceleration Cone with load transfer (h = {robot.com_height_m:g} m): "
                     f"D' = {t['a_max_m_s2']:.4g} m/s^2, P' = {t['alpha_max_rad_s2']:.4g} rad/s^2; "
                     f"straight ahead {t['forward_m_s2']:.4g} m/s^2, straight back {t['backward_m_s2']:.4g} m/s^2")
    if args.plot:
        from planner.plots import write_cone_plots

        paths = write_cone_plots(robot, args.plot)
        rep["plots"] = [str(p) for p in paths]
        lines.append("plots: " + ", ".join(str(p) for p in paths))
    _emit(args, rep, "\n".join(lines))
    return 0


# ---------------------------------------------------------------------------- check


def _cmd_check(args):
    from planner.cli.files import load_problem_file
    from planner.field.problem_baseline import baseline_motion, baseline_summary
    from planner.motion.membership import check_motion
    from planner.problem.frozen import require_boundaries

    problem = load_problem_file(args.problem, "check")
    require_boundaries(problem, "check a baseline motion between")
    motion = baseline_motion(problem)
    t = np.linspace(0.0, motion.duration_s, 4001)
    res = check_motion(problem.robot, motion.sample(t))
    rep = {"problem": problem.name, "baseline": baseline_summary(motion), **res.to_dict()}
    lines = [f"{problem.name}: {motion.kind} baseline, duration {motion.duration_s:.3f} s, "
             f"peak speed {res.peak_speed_m_s:.3f} m/s, peak acceleration {res.peak_accel_m_s2:.3f} m/s^2"]
    for key in ("velocity_cone", "dynamics_cone", "no_slip_cone"):
        v = rep[key]
        lines.append(f"  {key:14s} inside={v['inside']!s:5s} inside_exact={v['inside_exact']!s:5s} "
                     f"margin={v['margin']:+.4f} margin_exact={v['margin_exact']:+.4f} "
                     f"worst at t={v['worst_t_s']:.3f} s")
    lines.append("feasible (inside every rotation-invariant cone): " + str(res.feasible))
    _emit(args, rep, "\n".join(lines))
    return 0 if res.feasible else 3


# ---------------------------------------------------------------------------- solve


# ---------------------------------------------------------------------------- bench


def _bench_lines(rep) -> list[str]:
    a = rep["aggregate"]
    lines = [f"{'problem':28s} {'cubic':>7s} {'cubic@cones':>11s} {'cones':>7s} {'full':>7s} {'speedup':>7s} "
             f"{'verified':>8s} {'solve':>6s}"]

    def f(v, fmt="7.3f"):
        return format(v, fmt) if isinstance(v, (int, float)) and not isinstance(v, bool) else "      -"

    for r in rep["rows"]:
        if r.get("skipped"):
            lines.append(f"{r['problem']:28s} skipped: {r['reason']}")
            continue
        lines.append(f"{r['problem']:28s} {f(r.get('cubic_duration_s'))} {f(r.get('cubic_cone_duration_s'), '11.3f')} "
                     f"{f(r.get('cones_duration_s'))} {f(r.get('full_duration_s'))} {f(r.get('speedup'))} "
                     f"{str(r.get('verified')):>8s} {f(r.get('full_solve_time_s'), '6.2f')}")
    lines.append(f"{a['verified']}/{a['solved']} verified (success rate {a['success_rate']:.3f}), "
                 f"{a['skipped']} skipped; "
                 f"speedup over the cubic at the cones' limits: median {a['median_speedup']:.3f}, "
                 f"min {a['min_speedup']:.3f}; full solve time median {a['median_solve_time_s']:.2f} s, "
                 f"max {a['max_solve_time_s']:.2f} s; wall {rep['wall_time_s']:.1f} s "
                 f"(mesh {a['mesh']['intervals']} x degree {a['mesh']['degree']}, 1 start; "
                 f"scheduler {rep['scheduler']}, {rep['resumed']} rows resumed)")
    return lines


def _interrupted(stream) -> int:
    where = f": the finished rows are in {stream.directory}/rows.jsonl (--resume continues)" if stream else ""
    print(f"omniplan: interrupted{where}", file=sys.stderr)
    return 130


def _cmd_bench(args):
    from pathlib import Path

    from planner.cli.files import robot_file_path
    from planner.runs.bench import bench_run_info, run_bench
    from planner.runs.streaming import stream_from_args

    # defaults: the project folder's problems/ and models/ (the current folder's, else the checkout's)
    root = Path.cwd() if (Path.cwd() / "problems").is_dir() else Path(__file__).resolve().parents[1]
    paths = args.problems or sorted((root / "problems").glob("*.yaml"))
    robot = robot_file_path(args.robot) if args.robot else (root / "models" / "ou_phase6.yaml")
    left_out = _bench_left_out(args.problems)
    if args.problems and len(left_out) == len(args.problems) and args.random <= 0:
        raise InfeasibleProblem("nothing to bench: " + "; ".join(d["reason"] for d in left_out),
                                {"left_out": left_out})
    stream = stream_from_args(args, bench_run_info(args.seed, robot))
    try:
        rep = run_bench(paths, args.random, args.seed, robot, progress=not args.no_progress,
                        scheduler=args.scheduler, stream=stream)
        if stream is not None:
            import os

            from planner.plots import write_bench_plot

            stream.write_json("bench.json", rep)
            tmp = stream.directory / ".bench.tmp.png"
            write_bench_plot(rep["rows"], tmp)
            os.replace(tmp, stream.directory / "bench.png")
    except KeyboardInterrupt:
        return _interrupted(stream)
    finally:
        if stream is not None:
            stream.close()
    lines = _bench_lines(rep)
    if left_out:
        rep["left_out"] = left_out
        lines += [f"left out {d['file']}: {d['reason']}" for d in left_out]
    if stream is not None:
        lines.append(f"wrote {args.out}")
    _emit(args, rep, "\n".join(lines))
    return 0


def _bench_left_out(paths) -> list[dict]:
    """The given problem files ``run_bench`` leaves out (tracking problems: no start and goal), each
    ``{"file", "problem", "reason"}``; a file that is not a problem file fails here (exit 2)."""
    from planner.cli.files import load_problem_file
    from planner.problem.frozen import require_boundaries

    out = []
    for path in paths or ():
        problem = load_problem_file(path, "bench")
        try:
            require_boundaries(problem, "bench a motion between")
        except InfeasibleProblem as exc:
            out.append({"file": str(path), "problem": problem.name, "reason": str(exc)})
    return out


def _cmd_sweep(args):
    from planner.cli.sweep import run_sweep_command

    return run_sweep_command(args, emit=_emit, interrupted=_interrupted)


def _scheduler_arg(text: str) -> str:
    from planner.runs.executors import SchedulerError, parse_scheduler

    try:
        return str(parse_scheduler(text))
    except SchedulerError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_run_options(p, out_help: str) -> None:
    """``--scheduler``, ``--out``, ``--force``, ``--resume``, ``--no-progress``, ``--json`` of bench and sweep."""
    p.add_argument("--scheduler", type=_scheduler_arg, default="processes", metavar="SPEC",
                   help="where the solves run: processes[:N] (default: a local process pool), dask-local[:N] "
                        "(a Dask LocalCluster on 127.0.0.1) or tcp://HOST:PORT (a running Dask scheduler)")
    p.add_argument("--out", metavar="DIR", help=out_help)
    p.add_argument("--force", action="store_true", help="replace an existing --out DIR")
    p.add_argument("--resume", action="store_true", help="continue the run in --out DIR: skip the rows it holds")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")


# ---------------------------------------------------------------------------- main


DESCRIPTION = ("Time-optimal trajectories for omni-directional robots with any number of wheels at any angles: "
               "the velocity and acceleration cones of a robot, minimum-time motions between a start and a goal "
               "through a field (waypoints, obstacles, a keep-in region, per-segment limits), closed-loop "
               "simulation with the paper's controller and re-planning, benchmarks and robot-parameter sweeps, and a "
               "plan editor in the browser.")
EPILOG = ("Robot files: models/*.yaml; problem files: problems/*.yaml. Exit status: 0 success, 1 internal "
          "error, 2 bad input (names the file, the field and the reason), 3 infeasible or not applicable "
          "(says why, and which command takes the file). 'omniplan COMMAND --help' describes each command.")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``omniplan``."""
    p = _Parser(prog="omniplan", description=DESCRIPTION, epilog=EPILOG)
    p.add_argument("--version", action="version", version=f"omniplan {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_cones_parser(sub)
    _add_check_parser(sub)
    _add_solve_parser(sub)
    _add_bench_parser(sub)
    _add_sweep_parser(sub)

    from planner.cli.simulate import register_cli

    register_cli(sub)

    from planner.cli.replan import add_parser as add_replan_bench

    add_replan_bench(sub)

    from planner.cli.serve import add_serve_parser

    add_serve_parser(sub)
    return p


def _add_cones_parser(sub) -> None:
    """Add ``omniplan cones`` to the sub-parsers ``sub``."""
    c = sub.add_parser("cones", help="the Velocity, Dynamics and No-Slip cones of a robot with any wheel layout "
                                     "(and Table II for the paper's three wheels)")
    c.add_argument("model", help="robot description (models/*.yaml), or a problem file (problems/*.yaml): "
                                 "the cones of its robot")
    c.add_argument("--json", action="store_true", help="one JSON object on stdout")
    c.add_argument("--plot", metavar="DIR", help="write the cone figures as PNG into DIR")
    c.set_defaults(func=_cmd_cones)


def _add_check_parser(sub) -> None:
    """Add ``omniplan check`` to the sub-parsers ``sub``."""
    k = sub.add_parser("check", help="check a problem's baseline motion (cubic or trapezoid, through its "
                                     "waypoints) against the three cones; exit 3 if it leaves one")
    k.add_argument("problem", help="problem file (problems/*.yaml)")
    k.add_argument("--json", action="store_true", help="one JSON object on stdout")
    k.set_defaults(func=_cmd_check)


def _add_solve_parser(sub) -> None:
    """Add ``omniplan solve`` to the sub-parsers ``sub``."""
    s = sub.add_parser("solve", help="plan a problem's time-optimal motion from start to goal (through its "
                                     "waypoints, around obstacles, inside its keep-in region) and/or its "
                                     "baseline; verified by re-simulation")
    s.add_argument("problem", help="problem file (problems/*.yaml)")
    s.add_argument("--method", choices=["optimal", "cubic", "both"], default="both")
    s.add_argument("--constraints", choices=["full", "cones", "no_slip_off"],
                   help="constraint set (overrides the problem's planner.constraints)")
    s.add_argument("--out", metavar="DIR", help="write summary.json and trajectory.csv into DIR")
    s.add_argument("--force", action="store_true", help="overwrite an existing --out DIR")
    s.add_argument("--export-rate", type=float, metavar="HZ", help="also write setpoints.csv at HZ")
    s.add_argument("--rosbag", action="store_true",
                   help="also write DIR/plan_bag (ROS 2 bag, MCAP): /plan/trajectory, /plan/path, /plan/cmd_vel and "
                        "/plan/wheels at --export-rate (default 50 Hz, setpoints.csv then written too)")
    s.add_argument("--stamp", type=float, default=0.0, metavar="S",
                   help="the bag's start time [s] (header stamp of t = 0; default 0)")
    s.add_argument("--plot", metavar="DIR", help="write path, speed/acceleration, cone and actuator figures (PNG)")
    s.add_argument("--html", metavar="FILE", help="write a self-contained HTML report (the field, playback, the "
                                                  "limits over time; opens without a server)")
    s.add_argument("--json", action="store_true", help="one JSON object on stdout")
    s.set_defaults(func=_cmd_solve)


def _add_bench_parser(sub) -> None:
    """Add ``omniplan bench`` to the sub-parsers ``sub``."""
    b = sub.add_parser("bench", help="optimal vs cubic durations over problem files and seeded random "
                                     "problems, on one fixed mesh")
    b.add_argument("problems", nargs="*", help="problem files (default: every problems/*.yaml of the current folder)")
    b.add_argument("--random", type=int, default=50, metavar="N", help="random problems to add (default 50)")
    b.add_argument("--seed", type=int, default=0, help="seed of the random problems (default 0)")
    b.add_argument("--robot", help="robot file of the random problems, or a problem file: its robot "
                                   "(default models/ou_phase6.yaml)")
    _add_run_options(b, "stream one JSON line per problem to DIR/rows.jsonl as it finishes; "
                        "bench.json and bench.png at the end")
    b.set_defaults(func=_cmd_bench)


def _add_sweep_parser(sub) -> None:
    """Add ``omniplan sweep`` to the sub-parsers ``sub``."""
    w = sub.add_parser("sweep", help="optimal durations of problems over a grid of robot parameters (gear "
                                     "ratio, voltage, friction; fixed coarse mesh)")
    w.add_argument("problems", nargs="+", help="problem files; each is solved with every robot of the grid")
    w.add_argument("--robot", help="the robot file whose parameters are varied, or a problem file: its robot "
                                   "(default: each problem's own)")
    w.add_argument("--gear-ratio", type=_floats, metavar="N,N,...", help="gear ratios to sweep")
    w.add_argument("--voltage", type=_floats, metavar="V,V,...", help="supply voltages to sweep [V]")
    w.add_argument("--friction", type=_floats, metavar="MU,MU,...", help="friction coefficients to sweep")
    w.add_argument("--current-max", type=_floats, metavar="A,A,...", help="motor driver current limits to sweep [A]")
    w.add_argument("--internal-resistance", type=_floats, metavar="OHM,OHM,...",
                   help="battery internal resistances to sweep [ohm] (the robot needs a battery:)")
    w.add_argument("--com-height", type=_floats, metavar="M,M,...", help="centre-of-mass heights to sweep [m]")
    w.add_argument("--roller-deg", type=_floats, metavar="DEG,DEG,...",
                   help="roller angles to sweep [deg] (each wheel keeps its sign; mecanum robots)")
    w.add_argument("--constraints", choices=["full", "cones", "no_slip_off"], default="full")
    w.add_argument("--intervals", type=int, default=30, help="collocation intervals of the fixed mesh (default 30)")
    _add_run_options(w, "stream one JSON line per solve to DIR/rows.jsonl as it finishes; sweep.json at the end")
    w.set_defaults(func=_cmd_sweep)


def main(argv=None) -> int:
    """Run ``omniplan``; returns the exit status."""
    argv = sys.argv[1:] if argv is None else argv
    want_json = "--json" in argv
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except SystemExit as exc:  # --help / --version
        return int(exc.code or 0)
    except _UsageError as exc:
        return _fail(want_json, 2, "usage", str(exc))
    except ProblemFileError as exc:
        return _fail(want_json, 2, "ProblemFileError", str(exc),
                     {"file": exc.path, "field": exc.field, "reason": exc.reason})
    except InfeasibleProblem as exc:
        return _fail(want_json, 3, "InfeasibleProblem", str(exc), exc.details)
    except PlannerError as exc:
        return _fail(want_json, exc.exit_code, type(exc).__name__, str(exc))
    except Exception as exc:  # a bug
        traceback.print_exc(file=sys.stderr)
        return _fail(want_json, 1, "internal", f"internal error: {type(exc).__name__}: {exc}")


def _fail(want_json, code, kind, message, details=None):
    print(f"omniplan: error: {message}", file=sys.stderr)
    if want_json:
        print(json.dumps(_jsonable({"error": {"type": kind, "message": message, **(details or {})},
                                    "exit_code": code})))
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
