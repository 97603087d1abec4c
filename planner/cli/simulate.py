"""``omniplan simulate``: a problem's motion executed closed loop (:mod:`planner.sim.problems`)."""

from __future__ import annotations

import json

from planner.cli.files import load_problem_file
from planner.plots.sim import write_simulation_plots
from planner.sim.problems import PLAN_KINDS, replanned, simulate_problem


def register_cli(subparsers) -> None:
    """Add ``simulate`` to an ``argparse`` subparsers object (``func=`` the handler).

    ``omniplan simulate PROBLEM.yaml [--plan optimal|cubic|trapezoid] [--replan-hz HZ [--replan-intervals N]
    [--replan-deadline-ms D] [--replan-no-follow-stops]]
    [--json] [--plot DIR]``
    """
    p = subparsers.add_parser("simulate", help="execute a problem's motion or tracking reference closed loop "
                                               "(the paper's controller, voltage saturation and wheel slip), "
                                               "optionally re-planning at --replan-hz")
    p.add_argument("problem", help="problem file (problems/*.yaml)")
    p.add_argument("--plan", choices=list(PLAN_KINDS),
                   help="motion to execute (default: the tracking reference, else the problem's baseline kind)")
    p.add_argument("--replan-hz", type=float, metavar="HZ",
                   help="re-plan the time-optimal motion from the measured state at HZ "
                        "(a divisor of the 1 kHz control rate; planner.sim.replan)")
    p.add_argument("--replan-intervals", type=int, default=30, metavar="N",
                   help="mesh intervals of the re-planner (default 30)")
    p.add_argument("--replan-control", choices=["hold", "ramp"], default="hold",
                   help="the re-planner's voltages: held per interval (default) or ramped")
    p.add_argument("--replan-deadline-ms", type=float, default=None, metavar="D",
                   help="each re-plan returns within D ms (the optimum, else the previous plan shifted, "
                        "else a stop; default: no deadline)")
    p.add_argument("--replan-no-follow-stops", action="store_true",
                   help="among moving obstacles, do not follow a verified stop (a deadline's, or an "
                        "update's that found no plan): go on with the plan followed")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--plot", metavar="DIR", help="write commanded-vs-actual PNGs into DIR")
    p.set_defaults(func=cli_simulate)


def cli_simulate(args) -> int:
    """Handler of ``omniplan simulate``: prints the figures; returns 0 whatever it observed.

    Errors (bad file, infeasible plan) are raised as :class:`~planner.errors.PlannerError`.
    """
    problem = load_problem_file(args.problem, "simulate")
    hz = getattr(args, "replan_hz", None)
    if hz is None:
        result = simulate_problem(problem, args.plan)
        rep = {"problem": problem.name, "plan": result.label.split(": ", 1)[-1], **result.summary()}
        text = result.describe()
    else:
        run = replanned(problem, args.plan, hz, getattr(args, "replan_intervals", 30),
                        getattr(args, "replan_control", "hold"), getattr(args, "replan_deadline_ms", None),
                        follow_stops=False if getattr(args, "replan_no_follow_stops", False) else None)
        result = run.result
        rep = {"problem": problem.name, "plan": "optimal", **result.summary(), "replan": run.summary()}
        text = run.describe()
    if getattr(args, "plot", None):
        stem = f"{problem.name}_{rep['plan']}" + ("" if hz is None else f"_replan{hz:g}hz")
        paths = write_simulation_plots(result, args.plot, stem=stem)
        rep["plots"] = [str(p) for p in paths]
        text += "\n  plots: " + ", ".join(str(p) for p in paths)
    if getattr(args, "json", False):
        print(json.dumps(rep))
    else:
        print(text)
    return 0
