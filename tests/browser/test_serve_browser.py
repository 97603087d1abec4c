"""``omniplan serve`` in a real browser: load the page on ``problems/field_benchmark.yaml``, drag a
waypoint, and check that a new verified plan is drawn, that playback moves the robot and that the saved
YAML solves to the same duration; and the HTML report opened from a file, with no network.

The drag's figures (live redraws per second, release to the verified plan on screen) are measured and
printed, not asserted (``pytest -s`` shows them; ``docs/serve.md`` gives the protocol).
"""

import json
import os
from pathlib import Path

import pytest

from planner.problem.frozen import load_problem
from planner.serve.app import create_app
from planner.serve.drive import drag_handle, status, wait_idle_server, wait_plan
from planner.serve.live import LivePlanner
from planner.serve.service import PlanService
from planner.solve.api import solve
from tests.browser.conftest import RunningServer
from tests.conftest import ROOT

pytestmark = pytest.mark.slow

PROBLEM = ROOT / "problems" / "field_benchmark.yaml"
ROBOT = ROOT / "models" / "ssl_4wheel.yaml"


@pytest.fixture(scope="module")
def server():
    s = RunningServer(create_app(PlanService(ROOT, initial_problem=PROBLEM), LivePlanner()))
    yield s
    s.stop()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1400, "height": 1000}, accept_downloads=True)
    p = context.new_page()
    p.errors = []
    p.on("pageerror", lambda exc: p.errors.append(str(exc)))
    p.on("console", lambda msg: p.errors.append(msg.text) if msg.type == "error" else None)
    yield p
    context.close()


def test_drag_a_waypoint_replans_plays_and_saves(server, page, tmp_path):
    page.goto(server.url)
    first = wait_plan(page, 0)
    assert first["verified"] == "true", first
    want = solve(load_problem(PROBLEM)).duration_s
    assert float(first["durationS"]) == pytest.approx(want, rel=1e-9)
    handle = '.handle[data-kind="waypoint"][data-index="1"]'
    before = page.evaluate("() => window.omniplan.problemData().waypoints[1]")
    wait_idle_server(page)       # the drags' re-planner follows the first verified plan
    figures = drag_handle(page, handle, 40, 25)      # 40 px right, 25 px down, in 90 moves 16 ms apart
    after = figures.after
    moved = page.evaluate("() => window.omniplan.problemData().waypoints[1]")
    assert moved["x"] > before["x"] + 0.05 and moved["y"] < before["y"] - 0.03      # y up on screen
    assert after["verified"] == "true", after
    assert float(after["durationS"]) != pytest.approx(float(first["durationS"]), rel=1e-6)
    assert figures.live_replies >= 3        # the drag was re-planned live, not only on release
    print(json.dumps({"problem": "field_benchmark", **figures.to_dict()}))

    shots = os.environ.get("OMNIPLAN_SCREENSHOTS")     # a folder: the docs' figures are taken here
    if shots:
        page.evaluate("() => window.omniplan.setTime(2.0)")
        page.screenshot(path=str(Path(shots) / "serve_field_benchmark.png"), full_page=True)
    # playback moves the robot along the plan
    start = page.eval_on_selector("#robot", "e => ({...e.dataset})")
    page.click("#play")
    page.wait_for_timeout(700)
    page.click("#pause")
    moving = page.eval_on_selector("#robot", "e => ({...e.dataset})")
    assert float(moving["tS"]) > 0.3
    assert (float(moving["xM"]), float(moving["yM"])) != pytest.approx((float(start["xM"]), float(start["yM"])),
                                                                        abs=0.05)

    # the saved YAML solves to the duration on screen
    text = page.evaluate("() => window.omniplan.problemYaml()")
    f = tmp_path / "saved.yaml"
    f.write_text(text.replace("../models/ssl_4wheel.yaml", str(ROBOT)))
    assert solve(load_problem(f)).duration_s == pytest.approx(float(after["durationS"]), rel=1e-9)
    assert page.errors == []


def test_a_bad_edit_shows_the_reason_and_the_server_lives(server, page):
    page.goto(server.url)
    wait_plan(page, 0)
    r = page.evaluate("""async () => {
        const res = await fetch('/api/plan', {method: 'POST', headers: {'content-type': 'application/json'},
                                body: JSON.stringify({robot: 'body: [', problem: 'name: x'})});
        return [res.status, await res.json()]; }""")
    assert r[0] == 400 and r[1]["exit_code"] == 2
    assert page.evaluate("async () => (await fetch('/api/health')).status") == 200


def test_the_html_report_opens_without_a_server(browser, tmp_path):
    from planner.cli.main import main

    report = tmp_path / "report.html"
    assert main(["solve", str(ROOT / "problems" / "field_slalom.yaml"), "--html", str(report)]) == 0
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = context.new_page()
    requests, errors = [], []
    page.on("request", lambda req: requests.append(req.url))
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(report.as_uri())
    page.wait_for_function("() => window.omniplan && window.omniplan.ready", timeout=20000)
    s = status(page)
    want = json.loads(report.read_text().split("window.OMNIPLAN_REPORT = ", 1)[1].split(";</script>", 1)[0])
    assert s["verified"] == "true"
    assert float(s["durationS"]) == pytest.approx(want["summary"]["optimal"]["duration_s"], rel=1e-9)
    page.click("#play")
    page.wait_for_timeout(600)
    assert float(page.eval_on_selector("#robot", "e => e.dataset.tS")) > 0.2
    assert all(u.startswith(("file:", "data:", "blob:")) for u in requests), requests
    if os.environ.get("OMNIPLAN_SCREENSHOTS"):
        page.evaluate("() => window.omniplan.setTime(1.0)")
        page.screenshot(path=str(Path(os.environ["OMNIPLAN_SCREENSHOTS"]) / "serve_report.png"), full_page=True)
    assert errors == []
    context.close()
