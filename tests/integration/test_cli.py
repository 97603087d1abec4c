"""The command line: outputs, --json, and exit status on bad input."""

import json
import shutil

import pytest

from planner.cli.main import main
from tests.conftest import MODEL, ROOT


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cones_json(capsys):
    code, out, _ = run(capsys, "cones", MODEL, "--json")
    assert code == 0
    d = json.loads(out)
    assert d["velocity"]["v_max_m_s"] == pytest.approx(1.18, abs=0.005)
    assert d["velocity"]["omega_max_rad_s"] == pytest.approx(16.86, abs=0.005)
    assert d["velocity"]["wheel_speed_max_rad_s"] == pytest.approx(59.0, abs=0.005)
    assert d["dynamics"]["a_max_m_s2"] == pytest.approx(7.89, abs=0.01)
    assert d["dynamics"]["alpha_max_rad_s2"] == pytest.approx(333, abs=0.5)
    assert d["no_slip"]["a_max_m_s2"] == pytest.approx(1.226, abs=0.0005)
    assert d["no_slip"]["alpha_max_rad_s2"] == pytest.approx(88.1, abs=0.05)
    assert set(d["coefficients"]) >= {"k1", "k2", "k3", "k4", "k1_scaled", "k2_scaled", "k3_scaled", "k4_scaled"}


@pytest.mark.parametrize("case, code, leaves", [(1, 0, None), (2, 3, "velocity_cone"), (3, 3, "no_slip_cone")])
def test_check_table_IV(capsys, case, code, leaves):
    rc, out, _ = run(capsys, "check", ROOT / "problems" / f"table4_case{case}.yaml", "--json")
    d = json.loads(out)
    assert rc == code
    assert d["feasible"] is (code == 0)
    for key in ("velocity_cone", "dynamics_cone", "no_slip_cone"):
        assert set(d[key]) >= {"inside", "inside_exact", "margin", "worst_t_s"}
        assert d[key]["inside"] is (key != leaves)


def test_solve_cubic_json(capsys):
    rc, out, _ = run(capsys, "solve", ROOT / "problems" / "table3.yaml", "--method", "cubic", "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["problem"] == "table3"
    assert d["baseline"]["kind"] == "cubic"
    assert d["baseline"]["duration_s"] == pytest.approx(7.68, abs=0.005)
    assert d["baseline"]["peak_speed_m_s"] == pytest.approx(0.8, rel=1e-3)


GOOD_PROBLEM = """name: t
robot: {robot}
start: {{x: 0, y: 0, phi: 0}}
goal: {{x: 1, y: 0, phi: 0}}
"""


def _write_model(tmp_path, text):
    p = tmp_path / "robot.yaml"
    p.write_text(text)
    return p


def _model_text():
    return MODEL.read_text()


@pytest.mark.parametrize("mutate, field, words", [
    (lambda t: t.replace("mass: 2.36, ", ""), "body.mass", "missing"),
    (lambda t: t.replace("mass: 2.36", "mass: -2.36"), "body.mass", "greater than 0"),
    (lambda t: t.replace("mass: 2.36", "mass: heavy"), "body.mass", "number"),
    (lambda t: t.replace("mass: 2.36", "mas: 2.36"), "body.mas", "did you mean 'mass'"),
    (lambda t: t.replace("friction: 0.25", "friction: 3.0"), "ground.friction", "less than or equal to 2"),
    (lambda t: t.replace("friction: 0.25", "friction: .nan"), "ground.friction", "finite"),
])
def test_bad_robot_file_exits_2_naming_file_and_field(capsys, tmp_path, mutate, field, words):
    model = _write_model(tmp_path, mutate(_model_text()))
    rc, out, err = run(capsys, "cones", model)
    assert rc == 2
    line = err.strip().splitlines()[-1]
    assert str(model) in line and field in line and words in line


def test_yaml_syntax_error_gives_line_and_column(capsys, tmp_path):
    model = _write_model(tmp_path, _model_text().replace("wheel_distance: 0.07}", "wheel_distance: 0.07"))
    rc, _, err = run(capsys, "cones", model, "--json")
    assert rc == 2
    assert "line" in err and "column" in err and str(model) in err


def test_missing_robot_path_exits_2(capsys, tmp_path):
    prob = tmp_path / "p.yaml"
    prob.write_text(GOOD_PROBLEM.format(robot="../nowhere/robot.yaml"))
    rc, out, err = run(capsys, "solve", prob, "--method", "cubic", "--json")
    assert rc == 2
    d = json.loads(out)
    assert d["error"]["field"] == "robot" and d["error"]["file"] == str(prob)
    assert "does not exist" in err


def test_problem_unknown_key_and_bad_value(capsys, tmp_path):
    shutil.copy(MODEL, tmp_path / "robot.yaml")
    prob = tmp_path / "p.yaml"
    prob.write_text(GOOD_PROBLEM.format(robot="robot.yaml").replace("goal:", "gaol:"))
    rc, _, err = run(capsys, "check", prob)
    assert rc == 2 and "gaol" in err and "did you mean 'goal'" in err
    prob.write_text(GOOD_PROBLEM.format(robot="robot.yaml").replace("phi: 0}\ngoal", "phi: 0, speed: fast}\ngoal"))
    rc, _, err = run(capsys, "check", prob)
    assert rc == 2 and "start.speed" in err


def test_bad_arguments_exit_2(capsys):
    rc, _, err = run(capsys, "solve", ROOT / "problems" / "table3.yaml", "--method", "fastest")
    assert rc == 2 and "invalid choice" in err


FAST_PROBLEM = """name: fast
robot: {robot}
start: {{x: 0.95, y: 0.05, phi: 0.5235987755982988}}
goal: {{x: 0.05, y: 0.9, phi: 0.5235987755982988}}
baseline: {{kind: trapezoid, v_max: 1.0, a_max: 1.2}}
planner: {{intervals: 30, starts: 1, refine: false}}
"""


@pytest.mark.slow
def test_solve_out_files_reproduce_the_plan(capsys, tmp_path):
    """trajectory.csv: re-simulating its held voltages from the start state reaches the goal."""
    import numpy as np

    from planner.problem.frozen import load_problem

    prob = tmp_path / "fast.yaml"
    prob.write_text(FAST_PROBLEM.format(robot=MODEL))
    out = tmp_path / "out"
    rc, stdout, _ = run(capsys, "solve", prob, "--out", out, "--export-rate", "200", "--json")
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary == json.loads(stdout)  # summary.json is the --json object
    opt = summary["optimal"]
    assert opt["verified"] and opt["intervals"] == 30
    assert summary["speedup"] == pytest.approx(summary["baseline"]["duration_s"] / opt["duration_s"])
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header == ["t", "x", "y", "phi", "vx", "vy", "omega", "w1", "w2", "w3", "E1", "E2", "E3", "T1", "T2", "T3",
                      "I1", "I2", "I3", "segment"]
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.all(np.diff(rows[:, 0]) > 0) and rows[-1, 0] == pytest.approx(opt["duration_s"])
    p = load_problem(prob)
    robot = p.robot
    from planner.robot.model import to_body

    x0 = np.concatenate([rows[0, 1:4], to_body(rows[0, 3], rows[0, 4:7])])   # pose + body velocity
    np.testing.assert_allclose(robot.wheel_speeds(x0[3:]), rows[0, 7:10], atol=1e-9)
    t, X, _ = robot.simulate(x0, rows[:, 0], rows[:-1, 10:13], t_eval=rows[:, 0])
    assert np.hypot(*(X[-1, :2] - np.array(p.goal.pose[:2]))) < 2e-3
    assert np.abs(robot.wheel_speeds(X[-1, 3:])).max() < 0.05  # at rest (rad/s)
    # the traction column obeys the limit the plan promises
    assert np.abs(rows[:, 13:16]).max() <= 1.005 * robot.traction_limit_N
    # setpoints at 200 Hz
    sp = np.loadtxt(out / "setpoints.csv", delimiter=",", skiprows=1)
    assert np.allclose(np.diff(sp[:, 0]), 1 / 200)
    np.testing.assert_allclose(robot.wheel_speeds(sp[:, 1:4]), sp[:, 4:7], atol=1e-9)
    # an existing folder is refused without --force (exit 2, untouched), replaced with it
    before = (out / "summary.json").read_text()
    rc, _, err = run(capsys, "solve", prob, "--out", out)
    assert rc == 2 and "--force" in err and (out / "summary.json").read_text() == before
    rc, _, _ = run(capsys, "solve", prob, "--out", out, "--force", "--method", "cubic")
    assert rc == 0 and not (out / "trajectory.csv").exists()
