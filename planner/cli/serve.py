"""``omniplan serve``: the plan editor in the browser (:mod:`planner.serve`)."""

from __future__ import annotations

import argparse
import ipaddress
import json
import sys
from pathlib import Path

from planner.errors import ProblemFileError

__all__ = ["add_serve_parser", "is_loopback", "project_root"]


def project_root() -> Path:
    """The folder whose ``models/`` and ``problems/`` are listed: the current folder's, else the checkout's."""
    here = Path.cwd()
    return here if (here / "problems").is_dir() else Path(__file__).resolve().parents[2]


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only (``127.0.0.0/8``, ``::1``, ``localhost``)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _file(path, option: str) -> Path:
    p = Path(path)
    if not p.is_file():
        raise ProblemFileError(str(p), option, "does not exist" if not p.exists() else "is not a file")
    return p


def _cmd_serve(args) -> int:
    import uvicorn

    from planner.cli.files import load_problem_file, robot_file_path
    from planner.serve.app import MAX_BODY_BYTES, create_app
    from planner.serve.live import LivePlanner
    from planner.serve.service import PlanService

    problem = robot = None
    if args.problem:
        problem = _file(args.problem, "PROBLEM")
        if args.robot is None:
            load_problem_file(problem, "serve")   # a bad file: exit 2 before the server starts
    if args.robot:
        robot = _file(robot_file_path(args.robot), "--robot")
    host = args.host
    service = PlanService(project_root(), initial_problem=problem, initial_robot=robot)
    app = create_app(service, LivePlanner(intervals=args.live_intervals), loopback_only=is_loopback(host))
    shown = f"[{host}]" if ":" in host else host
    url = f"http://{shown}:{args.port}/"
    if args.json:   # one line a program can read before the server starts
        print(json.dumps({"url": url, "host": host, "port": args.port, "loopback_only": is_loopback(host)}),
              flush=True)
    else:
        print(f"omniplan serve: {url} (Ctrl-C stops it)", flush=True)
    if not is_loopback(host):
        print(f"omniplan serve: listening on {host}: other machines can reach it", file=sys.stderr)
    uvicorn.run(app, host=host, port=args.port, log_level="warning", ws_max_size=MAX_BODY_BYTES)
    return 0


def _port(text: str) -> int:
    """An argparse type: a TCP port, 1..65535."""
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 0 < port < 65536:
        raise argparse.ArgumentTypeError(f"expected a port 1..65535, got {text!r}")
    return port


def add_serve_parser(sub) -> None:
    """The ``serve`` sub-command of ``omniplan``."""
    s = sub.add_parser("serve", help="the plan editor in the browser: drag points and obstacles, watch the "
                                     "verified plan, its playback and its limits (loopback only by default)")
    s.add_argument("problem", nargs="?", help="the problem file to open first (default: the first shipped one)")
    s.add_argument("--robot", metavar="ROBOT.yaml", help="the robot to plan for (default: the problem's own)")
    s.add_argument("--port", type=_port, default=8765, help="the port (default 8765)")
    s.add_argument("--host", default="127.0.0.1",
                   help="the address to listen on (default 127.0.0.1, this machine only; another address, "
                        "e.g. 0.0.0.0, lets other machines reach it)")
    s.add_argument("--live-intervals", type=int, default=100, metavar="K",
                   help="the drags' re-planner mesh (default 100 intervals, ramped voltages)")
    s.add_argument("--json", action="store_true", help="print the address as one JSON object "
                                                       "({url, host, port, loopback_only})")
    s.set_defaults(func=_cmd_serve)
