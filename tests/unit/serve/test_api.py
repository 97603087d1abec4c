"""The JSON API of ``omniplan serve`` (Starlette's TestClient, no browser): the same objects and errors
as the command line, the request limits, the shipped files, the exports and the YAML round trip."""

import csv
import io
import json
import zipfile

import pytest

pytest.importorskip("starlette")
pytest.importorskip("httpx")

from starlette.testclient import TestClient  # noqa: E402

from planner.cli.main import main  # noqa: E402
from planner.io.rows import trajectory_columns  # noqa: E402
from planner.problem.frozen import load_problem  # noqa: E402
from planner.serve.app import create_app  # noqa: E402
from planner.serve.live import LivePlanner  # noqa: E402
from planner.serve.service import PlanService  # noqa: E402
from tests.conftest import ROOT  # noqa: E402

PROBLEM = ROOT / "problems" / "field_slalom.yaml"
ROBOT = ROOT / "models" / "ssl_4wheel.yaml"


class _NoLive(LivePlanner):
    """No re-planner builds: these tests are about the HTTP side."""

    def prepare(self, request, problem, result) -> bool:
        return False


@pytest.fixture(scope="module")
def client():
    app = create_app(PlanService(ROOT, initial_problem=PROBLEM), _NoLive())
    with TestClient(app, base_url="http://127.0.0.1") as c:
        yield c


def body(problem_text=None, robot_text=None, **names):
    return {"robot": ROBOT.read_text() if robot_text is None else robot_text,
            "problem": PROBLEM.read_text() if problem_text is None else problem_text,
            "robot_name": "ssl_4wheel.yaml", "problem_name": "field_slalom.yaml", **names}


def cli_json(capsys, *argv):
    code = main([str(a) for a in argv] + ["--json"])
    return code, json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def planned(client):
    r = client.post("/api/plan?view=true", json=body())
    assert r.status_code == 200, r.text
    return r.json()


def test_plan_is_the_object_of_solve_json(client, planned, capsys):
    code, cli = cli_json(capsys, "solve", PROBLEM)
    r = client.post("/api/plan", json=body())
    api = r.json()
    assert code == 0 and r.headers["X-Omniplan-Exit-Code"] == "0"
    assert set(api) == set(cli)
    assert api["optimal"]["duration_s"] == pytest.approx(cli["optimal"]["duration_s"], rel=1e-9)
    assert api["baseline"]["duration_s"] == pytest.approx(cli["baseline"]["duration_s"], rel=1e-12)
    assert api["optimal"]["check"]["verified"] and api["speedup"] == pytest.approx(cli["speedup"], rel=1e-9)
    # ?view=true: the same object, and what the page draws
    assert {k: v for k, v in planned.items() if k not in ("view", "request_s")}.keys() == api.keys()
    assert planned["optimal"]["duration_s"] == pytest.approx(api["optimal"]["duration_s"], rel=1e-12)
    plan = planned["view"]["plan"]
    assert plan["verified"] and plan["t_s"][-1] == pytest.approx(api["optimal"]["duration_s"], abs=1e-5)


def test_a_bad_problem_is_a_400_with_the_cli_message(client, capsys, tmp_path):
    bad = PROBLEM.read_text().replace("radius: 0.4}}   # touches the lower wall: pass above\n  - {circle: {x: 0.0",
                                      "radius: -0.4}}\n  - {circle: {x: 0.0")
    assert bad != PROBLEM.read_text()
    f = tmp_path / "field_slalom.yaml"
    f.write_text(bad.replace("../models/ssl_4wheel.yaml", str(ROBOT)))
    code, cli = cli_json(capsys, "solve", f)
    r = client.post("/api/plan", json=body(bad, problem_name=str(f)))
    assert code == 2 and r.status_code == 400
    assert r.json() == cli
    assert r.json()["error"]["field"] == "obstacles[0].circle.radius"
    assert client.get("/api/health").status_code == 200          # the server lives on


@pytest.mark.parametrize("payload, words", [
    ({"robot": 1, "problem": ""}, "robot: expected the file's text"),
    ([1, 2], "expected a JSON object"),
    ({"robot": "body: [", "problem": PROBLEM.read_text()}, "robot.yaml: YAML syntax error"),
])
def test_bad_bodies_are_400s(client, payload, words):
    r = client.post("/api/plan", json=payload)
    assert r.status_code == 400 and words in r.json()["error"]["message"]
    assert r.json()["exit_code"] == 2


def test_not_json_and_too_large(client):
    r = client.post("/api/plan", content=b"{not json", headers={"content-type": "application/json"})
    assert r.status_code == 400 and "not JSON" in r.json()["error"]["message"]
    r = client.post("/api/plan", content=b"x" * ((1 << 20) + 1))
    assert r.status_code == 413 and "over 1048576 bytes" in r.json()["error"]["message"]
    assert client.get("/api/health").json()["version"]


def test_streamed_bodies_are_limited_too():
    app = create_app(PlanService(ROOT), _NoLive(), max_body_bytes=100)

    def chunks():
        for _ in range(10):
            yield b"y" * 50

    with TestClient(app, base_url="http://127.0.0.1") as c:
        r = c.post("/api/parse", content=chunks())
        assert r.status_code == 413


def test_other_hosts_are_refused_unless_asked_for():
    service = PlanService(ROOT)
    with TestClient(create_app(service, _NoLive()), base_url="http://evil.example") as c:
        assert c.get("/api/health").status_code == 400
    with TestClient(create_app(service, _NoLive(), loopback_only=False), base_url="http://evil.example") as c:
        assert c.get("/api/health").status_code == 200


def test_files_lists_the_shipped_ones_and_reads_no_other(client):
    files = client.get("/api/files").json()
    names = {e["name"] for e in files["problems"]}
    assert names == {p.name for p in (ROOT / "problems").glob("*.yaml")}
    assert files["initial"]["problem"] == "problems/field_slalom.yaml"
    got = client.get("/api/file", params={"path": "problems/field_slalom.yaml"}).json()
    assert got["kind"] == "problem" and got["text"] == PROBLEM.read_text()
    assert got["robot_path"] == "models/ssl_4wheel.yaml" and got["robot_text"] == ROBOT.read_text()
    robot = client.get("/api/file", params={"path": "models/ssl_4wheel.yaml"}).json()
    assert robot["kind"] == "robot"
    for path in ("../pyproject.toml", "/etc/passwd", "problems/../pyproject.toml"):
        r = client.get("/api/file", params={"path": path})
        assert r.status_code == 400 and "not one of the files" in r.json()["error"]["message"]


def test_parse_gives_the_file_as_data_and_the_robot(client):
    r = client.post("/api/parse", json=body()).json()
    assert r["problem_data"]["obstacles"][1] == {"circle": {"x": 0.0, "y": 0.4, "radius": 0.4}}
    robot = load_problem(PROBLEM).robot
    assert r["robot"]["footprint_radius_m"] == pytest.approx(robot.footprint_radius_m)
    assert len(r["robot"]["wheels"]) == robot.wheel_count


def test_yaml_round_trip_reads_back_the_same_problem(client, tmp_path):
    data = client.post("/api/parse", json=body()).json()["problem_data"]
    data["obstacles"][0]["circle"]["x"] = -0.85
    data["waypoints"] = [{"x": 0.45, "y": 0.0, "tolerance": 0.05}]
    text = client.post("/api/yaml", json={"problem_data": data}).json()["yaml"]
    f = tmp_path / "edited.yaml"
    f.write_text(text.replace("../models/ssl_4wheel.yaml", str(ROBOT)))
    q = load_problem(f)
    assert q.field_layout.obstacles[0].center == (-0.85, -0.4)
    assert q.field_layout.waypoints[0].tolerance_m == 0.05
    # and the API reads the JSON the page sends as it reads the file
    direct = client.post("/api/parse", json=body(json.dumps(data))).json()["problem_data"]
    assert direct == data
    r = client.post("/api/yaml", json={"problem_data": {**data, "start": {"x": "left"}}})
    assert r.status_code == 400 and r.json()["error"]["field"] == "start.x"


def test_exports(client, planned):
    r = client.post("/api/export?format=csv", json=body())
    assert r.status_code == 200 and 'filename="trajectory.csv"' in r.headers["content-disposition"]
    rows = list(csv.reader(io.StringIO(r.text)))
    assert rows[0] == trajectory_columns(4)
    assert float(rows[-1][0]) == pytest.approx(planned["optimal"]["duration_s"], rel=1e-9)
    j = client.post("/api/export?format=json", json=body()).json()
    assert j["optimal"]["duration_s"] == pytest.approx(planned["optimal"]["duration_s"], rel=1e-12)
    pytest.importorskip("rosbags")
    z = zipfile.ZipFile(io.BytesIO(client.post("/api/export?format=bag", json=body()).content))
    assert any(n.endswith("metadata.yaml") for n in z.namelist())
    r = client.post("/api/export?format=pdf", json=body())
    assert r.status_code == 400 and "format" in r.json()["error"]["message"]


def test_an_infeasible_preflight_is_a_422_with_exit_3(client, capsys, tmp_path):
    text = PROBLEM.read_text().replace("goal:  {x: 1.8, y: 0.0, phi: 0.0}", "goal:  {x: 1.8, y: 0.0, speed: 40.0}")
    r = client.post("/api/plan", json=body(text))
    assert r.status_code == 422 and r.json()["exit_code"] == 3
    assert r.json()["error"]["type"] == "InfeasibleProblem"
