"""Trustworthy under bad input (issue 6): every problem-file error path, the boundary checks before
a solve, the atomic ``--out`` folder, every exit status, and the outcome of the mu = 1.8 problem.

The robot file's own error paths and its ``wheels:`` list are in test_robot_files.py."""

import dataclasses
import json
import math
import os
import pathlib

import numpy as np
import pytest

import planner.field.problem_baseline
import planner.io.output
import planner.solve.api
import planner.solve.compiled
from planner.cones.cones import dynamics_cone, no_slip_cone, velocity_cone
from planner.errors import InfeasibleProblem
from planner.io.output import atomic_directory
from planner.ocp.models import CONES, FULL
from planner.ocp.transcription import Collocation
from planner.problem.frozen import load_problem, load_robot
from planner.result import Status
from planner.solve.api import check_boundaries, solve
from tests._yaml_helpers import GOOD, PROBLEMS_DIR, assert_names, load_error, run, write
from tests.conftest import MODEL


def test_the_good_problem_loads(folder):
    p = load_problem(write(folder, GOOD))
    assert p.goal.pose == (1.0, 0.0, 0.0) and p.robot.mass_kg == 2.36


# ------------------------------------------------------------------ problem-file error paths

PROBLEM_CASES = [
    # (id, new text or (old, new) replacement, field, words in the reason)
    ("bool-for-number", ("x: 0.0, y: 0.0, phi: 0.0}\ngoal", "x: true, y: 0.0, phi: 0.0}\ngoal"),
     "start.x", ["valid number", "True"]),
    ("string-for-number", ("phi: 0.0}\ngoal", "phi: 0.0, speed: fast}\ngoal"), "start.speed", ["valid number", "fast"]),
    ("quoted-number", ("goal: {x: 1.0", "goal: {x: '1.0'"), "goal.x", ["valid number", "'1.0'"]),
    ("mapping-for-number", ("goal: {x: 1.0", "goal: {x: {a: 1}"), "goal.x", ["valid number"]),
    ("list-for-mapping", ("start: {x: 0.0, y: 0.0, phi: 0.0}", "start: [0.0, 0.0, 0.0]"), "start",
     ["expected a mapping", "a list", "speed"]),
    ("number-for-mapping", ("start: {x: 0.0, y: 0.0, phi: 0.0}", "start: 3"), "start", ["expected a mapping", "3"]),
    ("string-for-expect", GOOD + "expect: verified\n", "expect", ["expected a mapping", "'verified'", "status"]),
    ("start-phi-free", ("start: {x: 0.0, y: 0.0, phi: 0.0}", "start: {x: 0.0, y: 0.0, phi: free}"), "start.phi",
     ["cannot be free"]),
    ("phi-typo", ("goal: {x: 1.0, y: 0.0, phi: 0.0}", "goal: {x: 1.0, y: 0.0, phi: fre}"), "goal.phi",
     ["'free'", "number", "'fre'"]),
    ("heading-without-speed", ("phi: 0.0}\ngoal", "phi: 0.0, heading: 1.0}\ngoal"), "start.heading",
     ["without speed"]),
    ("heading-deg-without-speed", ("goal: {x: 1.0, y: 0.0, phi: 0.0}", "goal: {x: 1.0, y: 0.0, heading_deg: 9}"),
     "goal.heading_deg", ["without speed"]),
    ("phi-and-phi-deg", ("goal: {x: 1.0, y: 0.0, phi: 0.0}", "goal: {x: 1.0, phi: 0.0, phi_deg: 3}"),
     "goal.phi_deg", ["not both"]),
    ("speed-and-vx", ("goal: {x: 1.0, y: 0.0, phi: 0.0}", "goal: {x: 1.0, speed: 0.1, vx: 0.1}"), "goal.vx",
     ["not both"]),
    ("negative-speed", ("phi: 0.0}\ngoal", "phi: 0.0, speed: -0.1}\ngoal"), "start.speed",
     ["greater than or equal to 0", "-0.1"]),
    ("nan", ("goal: {x: 1.0", "goal: {x: .nan"), "goal.x", ["finite"]),
    ("inf", ("goal: {x: 1.0, y: 0.0", "goal: {x: 1.0, y: -.inf"), "goal.y", ["finite"]),
    ("field-min-above-max", GOOD + "field: {x: [2.0, -2.0], y: [-2, 2]}\n", "field.x", ["min < max", "[2.0, -2.0]"]),
    ("field-min-equals-max", GOOD + "field: {x: [-2, 2], y: [1, 1]}\n", "field.y", ["min < max"]),
    ("field-too-short", GOOD + "field: {x: [-2, 2], y: [1]}\n", "field.y[1]", ["missing"]),
    ("field-string-bound", GOOD + "field: {x: [-2, wide], y: [-2, 2]}\n", "field.x[1]", ["valid number", "wide"]),
    ("unknown-top-key", ("goal:", "gaol:"), "gaol", ["unknown key", "did you mean 'goal'"]),
    ("unknown-nested-key", GOOD + "planner: {margins: {voltag: 0.1}}\n", "planner.margins.voltag",
     ["did you mean 'voltage'"]),
    ("unknown-key-no-hint", GOOD + "planner: {zzzz: 1}\n", "planner.zzzz",
     ["unknown key", "allowed keys", "intervals"]),
    ("float-intervals", GOOD + "planner: {intervals: 40.5}\n", "planner.intervals", ["valid integer"]),
    ("bool-intervals", GOOD + "planner: {intervals: true}\n", "planner.intervals", ["valid integer", "True"]),
    ("int-refine", GOOD + "planner: {refine: 1}\n", "planner.refine", ["valid boolean"]),
    ("intervals-too-few", GOOD + "planner: {intervals: 2}\n", "planner.intervals", ["greater than or equal to 4"]),
    ("bad-constraints", GOOD + "planner: {constraints: fastest}\n", "planner.constraints", ["'full'", "'cones'"]),
    ("margin-one", GOOD + "planner: {margins: {friction: 1.0}}\n", "planner.margins.friction", ["less than 1"]),
    ("numeric-name", ("name: t", "name: 5"), "name", ["valid string"]),
    ("missing-goal", ("goal: {x: 1.0, y: 0.0, phi: 0.0}\n", ""), "goal", ["missing"]),
    ("missing-robot", ("robot: robot.yaml\n", ""), "robot", ["missing"]),
    ("trapezoid-moving", ("phi: 0.0}\ngoal", "phi: 0.0, speed: 0.2}\ngoal"), "start", ["rest to rest"]),
]


@pytest.mark.parametrize("change, field, words", [c[1:] for c in PROBLEM_CASES], ids=[c[0] for c in PROBLEM_CASES])
def test_problem_file_errors_name_file_field_and_expectation(folder, change, field, words):
    text = GOOD.replace(*change) if isinstance(change, tuple) else change
    if "rest to rest" in words:
        text += "baseline: {kind: trapezoid}\n"
    assert text != GOOD
    path = write(folder, text)
    assert_names(load_error(path), path, field, words)


@pytest.mark.parametrize("text, words", [
    ("", ["empty", "name", "robot"]),
    ("# only a comment\n", ["empty"]),
    ("- a\n- b\n", ["top level", "a list"]),
    ("just a string\n", ["top level", "'just a string'"]),
    ("42\n", ["top level", "42"]),
    ('name: "\\U00110000"\n', ["YAML error", "cannot be read"]),  # no such character
    ("name: 2020-13-45\n", ["YAML error", "cannot be read", "month"]),  # no such date
])
def test_whole_file_errors(folder, text, words):
    err = load_error(write(folder, text))
    assert err.field == ""
    for w in words:
        assert w in err.reason


def test_yaml_syntax_error_gives_line_and_column(folder):
    err = load_error(write(folder, GOOD.replace("goal: {x: 1.0, y: 0.0, phi: 0.0}", "goal: {x: 1.0, y: 0.0")))
    assert "YAML syntax error" in err.reason
    assert "line 5, column 1" in err.reason


def test_duplicate_key_is_rejected_with_its_line(folder):
    err = load_error(write(folder, GOOD + "goal: {x: 2.0}\n"))
    assert "duplicate key 'goal'" in err.reason and "line 5, column 1" in err.reason
    err = load_error(write(folder, GOOD.replace("goal: {x: 1.0,", "goal: {x: 1.0, x: 2.0,")))
    assert "duplicate key 'x'" in err.reason and "line 4" in err.reason


def test_yaml_merge_keys_are_not_duplicates(folder):
    text = GOOD.replace("start: {x: 0.0, y: 0.0, phi: 0.0}", "start: &s {x: 0.0, y: 0.0, phi: 0.0}")
    text = text.replace("goal: {x: 1.0, y: 0.0, phi: 0.0}", "goal: {<<: *s, x: 1.0}")
    assert load_problem(write(folder, text)).goal.pose == (1.0, 0.0, 0.0)


def test_not_utf8_file(folder):
    path = folder / "p.yaml"
    path.write_bytes(b"name: \xff\xfe\n")
    assert "UTF-8" in load_error(path).reason


def test_missing_and_folder_problem_paths(folder):
    assert load_error(folder / "nope.yaml").reason == "file not found"
    assert "folder" in load_error(folder).reason


def test_unreadable_file(folder, monkeypatch):
    path = write(folder, GOOD)

    def denied(self, *a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(pathlib.Path, "read_text", denied)
    err = load_error(path)
    assert err.path == str(path) and "cannot read" in err.reason and "Permission denied" in err.reason


@pytest.mark.parametrize("robot, words", [
    ("nowhere/robot.yaml", ["does not exist", "nowhere"]),
    (".", ["is a folder"]),
    ('""', ["is empty", "path of a robot file"]),
    ('"a\\0b"', ["not a usable path"]),
])
def test_unusable_robot_paths(folder, robot, words):
    err = load_error(write(folder, GOOD.replace("robot: robot.yaml", f"robot: {robot}")))
    assert err.field == "robot" and err.path == str(folder / "p.yaml")
    for w in words:
        assert w in err.reason


def test_invalid_robot_file_is_named_in_the_error(folder):
    (folder / "robot.yaml").write_text(MODEL.read_text().replace("mass: 2.36", "mass: 0"))
    err = load_error(write(folder, GOOD))
    assert err.path == str((folder / "robot.yaml").resolve())
    assert err.field == "body.mass" and "greater than 0" in err.reason
    assert str(folder / "p.yaml") in err.reason  # and which problem uses it




# ----------------------------------------------------- dataclasses built from the schema by keyword


def test_dataclasses_mirror_the_schema():
    """Same field names and defaults: the dataclasses take the schema's defaults."""
    from planner.problem.frozen import Margins, PlannerSettings
    from planner.problem.schema import MarginsSpec, PlannerSpec

    renamed = {"smooth": "smooth_V_s"}          # the dataclass field carries its unit
    for cls, spec in ((Margins, MarginsSpec), (PlannerSettings, PlannerSpec)):
        assert [f.name for f in dataclasses.fields(cls)] == [renamed.get(k, k) for k in spec.model_fields]
    assert PlannerSettings.from_spec(PlannerSpec()) == PlannerSettings()
    assert Margins.from_spec(MarginsSpec()) == Margins()


def test_every_setting_reaches_its_own_attribute(folder):
    """Non-default values, each distinct: a positional mix-up would swap two of them."""
    text = GOOD + ("planner: {constraints: cones, intervals: 17, degree: 4, scheme: legendre, starts: 2, "
                   "facets: 24, refine: false, margins: {voltage: 0.1, friction: 0.2, wheel_speed: 0.3}}\n"
                   "baseline: {kind: cubic, v_max: 0.7, a_max: 1.1}\n"
                   "field: {x: [-2, 3], y: [-1, 4]}\nexpect: {status: infeasible}\n")
    p = load_problem(write(folder, text))
    s = p.settings
    assert (s.constraints, s.intervals, s.degree, s.scheme, s.starts, s.facets, s.refine) == \
        ("cones", 17, 4, "legendre", 2, 24, False)
    assert (s.margins.voltage, s.margins.friction, s.margins.wheel_speed) == (0.1, 0.2, 0.3)
    assert (p.baseline.kind, p.baseline.v_max_m_s, p.baseline.a_max_m_s2) == ("cubic", 0.7, 1.1)
    assert p.field == ((-2.0, 3.0), (-1.0, 4.0)) and p.expect == "infeasible"
    circle = load_problem(PROBLEMS_DIR / "circle.yaml").reference
    assert (circle.kind, circle.center, circle.radius_m, circle.rate_rad_s, circle.revolutions) == \
        ("circle", (0.5, 0.5), 0.3, 1.0, 1.0)
    assert circle.phi_rad == pytest.approx(2 * math.pi / 3)


def test_boundary_state_conversions(folder):
    text = GOOD.replace("start: {x: 0.0, y: 0.0, phi: 0.0}",
                        "start: {x: 0.5, y: -0.5, phi_deg: 90, speed: 2.0, heading_deg: 30, omega: 0.25}")
    text = text.replace("goal: {x: 1.0, y: 0.0, phi: 0.0}", "goal: {x: 1.0, phi: free, vx: 0.3}")
    p = load_problem(write(folder, text))
    assert p.start.pose == pytest.approx((0.5, -0.5, math.pi / 2))
    assert p.start.velocity == pytest.approx((math.sqrt(3), 1.0, 0.25))
    assert p.goal.phi_free and math.isnan(p.goal.pose[2]) and p.goal.velocity == (0.3, 0.0, 0.0)


# ---------------------------------------------------------- boundary conditions before a solve

OUTSIDE = GOOD.replace("goal: {x: 1.0, y: 0.0, phi: 0.0}",
                       "goal: {x: 2.0, y: 0.0, phi: 0.0, speed: 1.5, heading_deg: 90}")


def test_goal_outside_velocity_cone_exits_3_with_cone_margin_and_advice(capsys, monkeypatch, folder):
    def no_solver(*a, **k):
        raise AssertionError("an NLP was built for boundary conditions that cannot be met")

    monkeypatch.setattr(planner.solve.compiled.Planner, "nlp", no_solver)
    rc, out, err = run(capsys, "solve", write(folder, OUTSIDE), "--method", "optimal", "--json")
    assert rc == 3
    d = json.loads(out)
    e = d["error"]
    assert e["type"] == "InfeasibleProblem" and d["exit_code"] == 3
    assert e["where"] == "goal" and e["cone"] == "velocity"
    assert e["ratio"] == pytest.approx(1.5 / velocity_cone(load_robot(MODEL)).translational_max, rel=1e-6)
    assert e["margin"] == pytest.approx(1.0 - e["ratio"]) and e["margin"] < 0
    assert "Velocity Cone" in e["message"] and "lower the goal speed" in e["message"]
    assert err.strip().startswith("omniplan: error:") and len(err.strip().splitlines()) == 1


def test_wheel_speed_margin_is_part_of_the_boundary_check(capsys, folder):
    text = GOOD.replace("phi: 0.0}\ngoal", "phi: 0.0, speed: 1.0, heading_deg: 90}\ngoal")
    text += "planner: {margins: {wheel_speed: 0.2}}\n"
    rc, out, _ = run(capsys, "solve", write(folder, text), "--method", "optimal", "--json")
    assert rc == 3
    e = json.loads(out)["error"]
    assert e["where"] == "start" and e["allowed"] == pytest.approx(0.8)
    assert e["ratio"] == pytest.approx(1.0 / 1.1799941819731306, rel=1e-6)
    assert "margin 0.2" in e["message"]


@pytest.mark.parametrize("field, which, axis", [
    ("{x: [-1, 0.5], y: [-1, 1]}", "goal", "x"),
    ("{x: [-1, 2], y: [0.1, 1]}", "start", "y"),
])
def test_field_excluding_start_or_goal_exits_3(capsys, folder, field, which, axis):
    rc, out, _ = run(capsys, "solve", write(folder, GOOD + f"field: {field}\n"), "--method", "optimal", "--json")
    assert rc == 3
    e = json.loads(out)["error"]
    assert e["where"] == which and e["field"] == axis
    assert f"widen field.{axis}" in e["message"] and "outside the field" in e["message"]


def test_check_boundaries_at_the_facet_normal(folder):
    """0.99 D' along a facet normal passes, 1.01 D' fails: the exact polytope is applied."""
    p = load_problem(write(folder, GOOD))
    d = velocity_cone(p.robot).translational_max
    for phi in (0.0, math.pi / 3, 1.0):
        for facet in (math.pi / 2, -math.pi / 6, math.pi / 6):
            h = phi + facet
            for scale, ok in ((0.99, True), (1.01, False)):
                goal = dataclasses.replace(p.goal, pose=(1.0, 0.0, phi),
                                           velocity=(scale * d * math.cos(h), scale * d * math.sin(h), 0.0))
                q = p.replace(goal=goal)
                if ok:
                    check_boundaries(q, FULL)
                    # `cones` imposes the inscribed 16-gon: its inradius is cos(pi/16) D'
                    g2 = dataclasses.replace(goal, velocity=tuple(math.cos(math.pi / 16) * c for c in goal.velocity))
                    check_boundaries(p.replace(goal=g2), CONES)
                else:
                    with pytest.raises(InfeasibleProblem, match="goal velocity"):
                        check_boundaries(q, FULL)
    # along a hexagon vertex (30 deg from a facet normal) the exact polytope allows 2/sqrt(3) D';
    # the rotation-invariant cone of `cones` does not
    v = 1.1 * d
    q = p.replace(goal=dataclasses.replace(p.goal, velocity=(v, 0.0, 0.0)))
    check_boundaries(q, FULL)
    with pytest.raises(InfeasibleProblem, match="rotation-invariant"):
        check_boundaries(q, CONES)


# ----------------------------------------------------------------------- atomic --out folder

def _beside(directory: pathlib.Path) -> list[str]:
    return sorted(os.listdir(directory.parent))


@pytest.mark.parametrize("problem", ["hard_infeasible_goal_speed.yaml", None])
def test_infeasible_run_leaves_no_out_folder(capsys, tmp_path, folder, problem):
    (tmp_path / "outputs").mkdir()
    out = tmp_path / "outputs" / "res"
    path = PROBLEMS_DIR / problem if problem else write(folder, OUTSIDE)
    rc, _, _ = run(capsys, "solve", path, "--out", out)
    assert rc == 3
    assert not out.exists() and _beside(out) == []


def test_exception_while_writing_leaves_no_folder_and_no_temp(capsys, tmp_path, monkeypatch):
    def broken(*a, **k):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(planner.io.output, "trajectory_rows", broken)
    out = tmp_path / "res"
    rc, stdout, err = run(capsys, "solve", PROBLEMS_DIR / "hard_no_motion.yaml", "--out", out)
    assert rc == 1
    assert "internal error: RuntimeError: disk on fire" in err.strip().splitlines()[-1]
    assert not out.exists() and _beside(out) == []


def test_atomic_directory_keeps_the_old_folder_on_failure(tmp_path):
    out = tmp_path / "res"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(KeyError):
        with atomic_directory(out, force=True) as tmp:
            (tmp / "new.txt").write_text("new")
            raise KeyError("interrupted")
    assert sorted(os.listdir(out)) == ["old.txt"] and _beside(out) == ["res"]


def test_existing_out_refused_without_force_replaced_with_force(capsys, tmp_path):
    out = tmp_path / "res"
    out.mkdir()
    (out / "old.txt").write_text("old")
    problem = PROBLEMS_DIR / "table3.yaml"
    rc, _, err = run(capsys, "solve", problem, "--method", "cubic", "--out", out)
    assert rc == 2 and "--force" in err
    assert sorted(os.listdir(out)) == ["old.txt"]
    rc, _, _ = run(capsys, "solve", problem, "--method", "cubic", "--out", out, "--force")
    assert rc == 0
    assert sorted(os.listdir(out)) == ["summary.json"] and _beside(out) == ["res"]
    assert json.loads((out / "summary.json").read_text())["baseline"]["duration_s"] == pytest.approx(7.68, abs=0.005)


def test_out_that_is_a_file_is_refused(capsys, tmp_path):
    out = tmp_path / "res"
    out.write_text("x")
    rc, _, err = run(capsys, "solve", PROBLEMS_DIR / "table3.yaml", "--method", "cubic", "--out", out, "--force")
    assert rc == 2 and "not a folder" in err
    assert out.read_text() == "x"


# ------------------------------------------------------------------------------ exit status

def test_exit_0(capsys):
    assert run(capsys, "cones", MODEL)[0] == 0
    assert run(capsys, "solve", PROBLEMS_DIR / "hard_no_motion.yaml")[0] == 0
    assert run(capsys, "check", PROBLEMS_DIR / "table4_case1.yaml")[0] == 0


@pytest.mark.parametrize("argv", [
    ["solve"], ["frobnicate"], ["solve", "x.yaml", "--method", "fastest"], ["cones", "no/such/robot.yaml"],
    ["bench", "--random", "many"],
])
def test_exit_2_on_bad_input(capsys, argv):
    rc, out, err = run(capsys, *argv)
    assert rc == 2
    assert out == "" and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_exit_3_when_no_verified_trajectory(capsys, monkeypatch):
    p = load_problem(PROBLEMS_DIR / "hard_no_motion.yaml")
    r = solve(p)
    assert r.verified

    def unverified(problem, *a, **k):
        return dataclasses.replace(r, status=Status.UNVERIFIED)

    monkeypatch.setattr(planner.solve.api, "solve", unverified)
    rc, out, _ = run(capsys, "solve", PROBLEMS_DIR / "hard_no_motion.yaml", "--json")
    assert rc == 3 and json.loads(out)["optimal"]["verified"] is False
    assert run(capsys, "check", PROBLEMS_DIR / "table4_case2.yaml")[0] == 3


@pytest.mark.parametrize("json_flag", [False, True])
def test_exit_1_on_internal_error_one_line_no_traceback_on_stdout(capsys, monkeypatch, json_flag):
    def boom(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(planner.field.problem_baseline, "baseline_motion", boom)
    argv = ["solve", PROBLEMS_DIR / "table3.yaml", "--method", "cubic"] + (["--json"] if json_flag else [])
    rc, out, err = run(capsys, *argv)
    assert rc == 1
    assert "Traceback" not in out
    assert err.strip().splitlines()[-1] == "omniplan: error: internal error: RuntimeError: boom"
    if json_flag:
        d = json.loads(out)
        assert d["exit_code"] == 1 and d["error"]["type"] == "internal"
    else:
        assert out == ""


# ------------------------------------------------------------------ mu = 1.8: voltage binds

@pytest.fixture(scope="module")
def mu18():
    # held voltages: a ramp cannot drop its voltage at once, and touches the traction limit in the
    # last instant of the braking (0.2 % of the time, same duration to 3e-4)
    p = load_problem(PROBLEMS_DIR / "hard_mu18.yaml").with_settings(control="hold")
    return p, solve(p, method=Collocation(30, 3), starts=1, refine=False)


def test_mu18_dynamics_cone_is_the_tighter_one(mu18):
    robot = mu18[0].robot
    assert robot.friction == 1.8
    assert no_slip_cone(robot).translational_max > dynamics_cone(robot).translational_max
    # and with the shipped robot's mu = 0.25 it is the other way round
    shipped = load_robot(MODEL)
    assert no_slip_cone(shipped).translational_max < dynamics_cone(shipped).translational_max


def test_mu18_voltage_binds_traction_does_not(mu18):
    p, r = mu18
    assert r.verified, r.describe()
    assert r.check.max_voltage_ratio == pytest.approx(1.0, abs=0.01)
    assert r.check.max_traction_ratio < 0.95
    # independently of the check figures: from the re-simulated trajectory itself
    assert np.abs(r.voltages_on_grid_V).max() / p.robot.voltage_max_V > 0.99
    assert np.abs(r.traction_N).max() / p.robot.traction_limit_N < 0.95


def test_same_sprint_on_the_shipped_floor_is_traction_bound(mu18):
    p, r = mu18
    q = p.replace(robot=load_robot(MODEL))
    s = solve(q, method=Collocation(30, 3), starts=1, refine=False)
    assert s.verified, s.describe()
    assert s.check.max_traction_ratio > 0.99
    assert s.duration_s > r.duration_s  # less grip: slower
