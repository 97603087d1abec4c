"""``omniplan solve``: plan one problem, write its files, figures and HTML report."""

from __future__ import annotations

from pathlib import Path

from planner.cli.common import _emit, _UsageError
from planner.errors import ProblemFileError

__all__ = ["_cmd_solve"]


def _cmd_solve(args):
    from planner.cli.files import load_problem_file
    from planner.problem.frozen import require_boundaries

    if args.rosbag and not args.out:
        raise _UsageError("omniplan solve: --rosbag needs --out DIR (the bag is written to DIR/plan_bag)")
    if args.rosbag and args.method == "cubic":
        raise _UsageError("omniplan solve: --rosbag needs an optimal plan (--method optimal or both)")
    problem = load_problem_file(args.problem, "solve")
    require_boundaries(problem)  # a tracking problem: before the cubic's or the preflight's vaguer error
    if args.constraints:
        problem = problem.with_settings(constraints=args.constraints)
    if args.out:
        from planner.io.output import ensure_writable

        ensure_writable(args.out, args.force)
    if args.html and not (Path(args.html).parent.is_dir() and not Path(args.html).is_dir()):
        raise ProblemFileError(args.html, "--html", "is a folder" if Path(args.html).is_dir()
                               else f"the folder {Path(args.html).parent} does not exist")
    if args.rosbag:
        from planner.io.bag import require_rosbags, stamp_ns

        require_rosbags()
        stamp_ns(args.stamp)  # a bad --stamp fails before the solve
    from planner.io.report import solve_report

    report = solve_report(problem, args.method)
    rep, lines, result, base, code = (dict(report.summary), list(report.lines), report.result, report.baseline,
                                      report.exit_code)
    if args.out and code == 0:  # a failed run (no verified plan) leaves no folder
        from planner.io.output import write_solution

        rate = getattr(args, "export_rate", None)
        if args.rosbag:
            from planner.io.bag import BAG_DIR, DEFAULT_BAG_RATE_HZ, TOPICS

            rate = DEFAULT_BAG_RATE_HZ if rate is None else rate
            rep["rosbag"] = {"path": BAG_DIR, "storage": "mcap", "stamp_s": args.stamp, "rate_hz": rate,
                             "topics": TOPICS}
        write_solution(args.out, rep, result, problem, force=args.force, export_rate_hz=rate,
                       rosbag=args.rosbag, stamp_s=args.stamp)
        lines.append(f"wrote {args.out}" + (f" (ROS 2 bag: {args.out}/plan_bag)" if args.rosbag else ""))
    elif args.out:
        lines.append(f"no verified plan: {args.out} not written")
    if args.html:
        rep["html"] = _write_html(args, problem, report)
        lines.append(f"report: {args.html}")
    if args.plot:
        from planner.plots import write_solution_plots

        motions = {}
        if base is not None:
            motions[f"{base.kind} baseline"] = base
        if result is not None and len(result.t_s) > 1:
            motions[f"optimal ({result.constraints})"] = result
        paths = write_solution_plots(problem, motions, args.plot)
        rep["plots"] = [str(p) for p in paths]
        lines.append("plots: " + ", ".join(str(p) for p in paths))
    _emit(args, rep, "\n".join(lines))
    return code


def _write_html(args, problem, report) -> str:
    """``--html FILE``: the self-contained report of the plan (:mod:`planner.serve.report`)."""
    from planner.problem.yaml_read import read_yaml
    from planner.serve.report import report_html, write_report

    html = report_html(problem, report, read_yaml(args.problem), Path(args.problem).name,
                       Path(problem.robot_path).name)
    return str(write_report(args.html, html))


