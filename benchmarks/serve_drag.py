"""The browser editor's drag, measured in headless Chromium (not asserted): live redraws per second while
dragging, the time from the mouse release to a verified plan of the released position on screen (the
last live re-plan's, or the full solve's if it comes first), and to the full solve's.

For each problem a server (``omniplan serve``'s application, in this process) opens it, the page plans it,
the drags' re-planner is built, then a handle is dragged 40 px right and 25 px down in 90 mouse moves 16 ms
apart (a mouse's pointer events at about 60 Hz; with the page's own time, about 16 moves per second) and
released at once: the first waypoint's, else the goal's. The
problems: the shipped field problems and ``--random N`` random fields nobody tuned for (a 6 m x 4 m
keep-in, two waypoints, three to five circles, one of three shipped robots), written to a temporary folder.

Run: ``python benchmarks/serve_drag.py [--random 6] [--seed 0] [--json]`` (needs Playwright and a
Chromium: docs/serve.md).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import statistics
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ("field_benchmark", "field_slalom", "field_wall_gap", "field_stop_and_turn", "field_moving_crossing",
           "field_time_windows")
ROBOTS = ("ssl_4wheel", "ou_phase6", "mecanum_4wheel")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage"]


def random_field(rng: np.random.Generator, index: int, folder: Path) -> Path:
    """A random field problem file in ``folder``: start and goal at rest on opposite sides of a 6 m x 4 m
    keep-in, two pass-through waypoints, three to five circles kept 0.35 m clear of those points."""
    points = [(-2.4, rng.uniform(-1.5, 1.5)), (rng.uniform(-1.2, -0.4), rng.uniform(-1.4, 1.4)),
              (rng.uniform(0.4, 1.2), rng.uniform(-1.4, 1.4)), (2.4, rng.uniform(-1.5, 1.5))]
    circles = []
    while len(circles) < int(rng.integers(3, 6)):
        c = (rng.uniform(-2.5, 2.5), rng.uniform(-1.7, 1.7))
        r = rng.uniform(0.1, 0.25)
        if all(math.dist(c, p) > r + 0.35 for p in points) and all(math.dist(c, q[:2]) > r + q[2] + 0.3
                                                                    for q in circles):
            circles.append((c[0], c[1], r))
    data = {"name": f"random_field_{index}",
            "robot": str(ROOT / "models" / f"{ROBOTS[index % len(ROBOTS)]}.yaml"),
            "start": {"x": points[0][0], "y": round(points[0][1], 3), "phi": 0.0},
            "goal": {"x": points[3][0], "y": round(points[3][1], 3), "phi_deg": round(rng.uniform(-90, 90), 1)},
            "waypoints": [{"x": round(x, 3), "y": round(y, 3)} for x, y in points[1:3]],
            "obstacles": [{"circle": {"x": round(x, 3), "y": round(y, 3), "radius": round(r, 3)}}
                          for x, y, r in circles],
            "keep_in": {"polygon": [[-3, -2], [3, -2], [3, 2], [-3, 2]]}}
    path = folder / f"random_field_{index}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
    return path


def measure(browser, path: Path) -> dict:
    """One problem: open, plan, drag, release; the figures (or why not)."""
    import uvicorn

    from planner.serve.app import create_app
    from planner.serve.drive import drag_handle, wait_idle_server, wait_plan
    from planner.serve.service import PlanService

    app = create_app(PlanService(ROOT, initial_problem=path))
    sock_port = _free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=sock_port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    while not server.started:
        time.sleep(0.05)
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = context.new_page()
    row = {"problem": path.stem}
    try:
        t0 = time.perf_counter()
        page.goto(f"http://127.0.0.1:{sock_port}/")
        first = wait_plan(page, 0, timeout_s=180)
        row.update(first_plan_s=time.perf_counter() - t0, first_verified=first["verified"] == "true",
                   first_duration_s=float(first["durationS"] or "nan"))
        if not row["first_verified"]:
            return {**row, "skipped": "the first plan is not verified: no live re-planner"}
        wait_idle_server(page, 180)
        data = page.evaluate("() => window.omniplan.problemData()")
        handle = ('.handle[data-kind="waypoint"][data-index="0"]' if data.get("waypoints")
                  else '.handle[data-kind="goal"]')
        row.update(handle=handle, **drag_handle(page, handle, 40, 25, timeout_s=180).to_dict())
        return row
    except Exception as exc:   # a benchmark row, not a crash
        return {**row, "error": f"{type(exc).__name__}: {exc}"}
    finally:
        context.close()
        server.should_exit = True
        thread.join(10)


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=6, help="random field problems (default 6)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--shipped", default=",".join(SHIPPED), help="shipped problems, comma-separated")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    exe = os.environ.get("OMNIPLAN_CHROMIUM") or shutil.which("chromium")
    rng = np.random.default_rng(args.seed)
    rows = []
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        paths = [ROOT / "problems" / f"{n}.yaml" for n in args.shipped.split(",") if n]
        paths += [random_field(rng, i, Path(tmp)) for i in range(args.random)]
        browser = pw.chromium.launch(executable_path=exe, headless=True, args=ARGS)
        for p in paths:
            rows.append(measure(browser, p))
            if not args.json:
                print(json.dumps(rows[-1]), flush=True)
        browser.close()
    done = [r for r in rows if "live_redraws_per_s" in r]
    summary = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
               "command": "python benchmarks/serve_drag.py " + " ".join(
                   f"--{k} {v}" for k, v in (("random", args.random), ("seed", args.seed))),
               "problems": len(rows), "measured": len(done),
               "median_live_redraws_per_s": statistics.median(r["live_redraws_per_s"] for r in done) if done else None,
               "min_live_redraws_per_s": min((r["live_redraws_per_s"] for r in done), default=None),
               "live_verified_fraction": (sum(r["live_verified"] for r in done)
                                          / max(sum(r["live_replies"] for r in done), 1)),
               "median_release_to_verified_s": (statistics.median(r["release_to_verified_s"] for r in done)
                                                if done else None),
               "max_release_to_verified_s": max((r["release_to_verified_s"] for r in done), default=None),
               "median_release_to_full_solve_s": (statistics.median(r["release_to_full_solve_s"] for r in done)
                                                  if done else None),
               "max_release_to_full_solve_s": max((r["release_to_full_solve_s"] for r in done), default=None),
               "released_verified": sum(bool(r["verified"]) for r in done)}
    print(json.dumps({"summary": summary, "rows": rows} if args.json else summary, indent=2))


if __name__ == "__main__":
    main()
