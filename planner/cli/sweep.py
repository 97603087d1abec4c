"""``omniplan sweep``: optimal durations over a grid of robot parameters, on any scheduler.

The command-line face of :func:`planner.runs.sweeps.sweep_durations` (the motor-sizing study of
notebook 03): every problem is solved with every robot of the Cartesian product of the given
``--gear-ratio``, ``--voltage`` and ``--friction`` values, on one fixed coarse mesh (one start, no
refinement), on ``--scheduler`` (local processes, a local Dask cluster or a remote one). With
``--out DIR`` the rows stream to ``DIR/rows.jsonl`` (keyed ``"<problem>#<robot index>"``) and
``DIR/sweep.json`` is written at the end; ``--resume`` skips the solves already there.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from planner.errors import ProblemFileError

#: CLI option -> robot field swept.
AXES = (("gear_ratio", "gear_ratio"), ("voltage", "voltage_max_V"), ("friction", "friction"),
        ("current_max", "current_max_A"), ("internal_resistance", "battery_resistance_ohm"),
        ("com_height", "com_height_m"), ("roller_deg", "roller_deg"))


def sweep_axes(args) -> dict:
    """The swept robot fields and their values, in :data:`AXES` order (at least one)."""
    axes = {field: getattr(args, opt) for opt, field in AXES if getattr(args, opt, None)}
    if not axes:
        raise ProblemFileError("--gear-ratio", "", "give the values of at least one of --gear-ratio, --voltage, "
                               "--friction, --current-max, --internal-resistance, --com-height, --roller-deg")
    return axes


def _base_robot(args, problems):
    from planner.cli.files import load_robot_or_problem_robot

    if args.robot:  # a robot file, or a problem file: its robot
        robot, problem = load_robot_or_problem_robot(args.robot, "sweep --robot")
        return robot, str(Path(args.robot if problem is None else problem.robot_path).resolve())
    if len({p.robot for p in problems}) > 1:
        raise ProblemFileError("--robot", "", "the problems have different robots; pass --robot MODEL to sweep one")
    return problems[0].robot, problems[0].robot.name


def _lines(rep: dict) -> list[str]:
    lines = [f"{'problem':24s} {'#':>3s} {'gear':>7s} {'volt':>6s} {'mu':>6s} {'duration':>9s} status"]
    for r in rep["rows"]:
        d = r.get("duration_s")
        d = f"{d:9.3f}" if isinstance(d, float) and d == d else "        -"
        lines.append(f"{r['problem']:24s} {r['robot_index']:3d} {r['gear_ratio']:7.3g} {r['voltage_max_V']:6.3g} "
                     f"{r['friction']:6.3g} {d} {r['status']}")
    lines.append(f"{len(rep['rows'])} solves ({rep['constraints']}, {rep['intervals']} intervals, 1 start); "
                 f"scheduler {rep['scheduler']}, {rep['resumed']} rows resumed; wall {rep['wall_time_s']:.1f} s")
    return lines


def run_sweep_command(args, emit, interrupted) -> int:
    """Run ``omniplan sweep`` (arguments parsed by :func:`planner.cli.main.build_parser`).

    Parameters
    ----------
    args : argparse.Namespace
    emit : callable
        ``emit(args, payload, text)`` prints the JSON object or the text.
    interrupted : callable
        ``interrupted(stream) -> int`` reports a Ctrl-C and gives the exit status.

    Returns
    -------
    int
        0 (the sweep ran; infeasible robots are rows, not errors), 130 when interrupted.
    """
    from planner.cli.files import load_problem_file
    from planner.problem.frozen import require_boundaries
    from planner.runs.executors import parse_scheduler
    from planner.runs.streaming import stream_from_args
    from planner.runs.sweeps import grid_robots, sweep_durations, sweep_task_key

    problems = [load_problem_file(p, "sweep") for p in args.problems]
    for p in problems:
        require_boundaries(p, "plan a motion between")
    axes = sweep_axes(args)
    base, robot_id = _base_robot(args, problems)
    robots = grid_robots(base, **axes)
    run = {"command": "sweep", "robot": robot_id, "axes": axes, "constraints": args.constraints,
           "intervals": int(args.intervals)}
    stream = stream_from_args(args, run, key="task")
    t0 = time.perf_counter()
    try:
        keys = {sweep_task_key(p.name, i) for p in problems for i in range(len(robots))}
        resumed = len(keys & set(stream.done)) if stream is not None else 0
        rows = sweep_durations(problems, robots, constraints=args.constraints, intervals=args.intervals,
                               workers=os.cpu_count() or 1, progress=not args.no_progress,
                               scheduler=args.scheduler, stream=stream)
        rep = {**run, "rows": rows, "scheduler": str(parse_scheduler(args.scheduler)), "resumed": resumed,
               "wall_time_s": time.perf_counter() - t0}
        if stream is not None:
            stream.write_json("sweep.json", rep)
    except KeyboardInterrupt:
        return interrupted(stream)
    finally:
        if stream is not None:
            stream.close()
    lines = _lines(rep)
    if stream is not None:
        lines.append(f"wrote {args.out}")
    emit(args, rep, "\n".join(lines))
    return 0
