"""Every shipped file given to every command that takes a file: a result or a clear refusal, never a crash.

Each file of ``problems/`` and ``models/`` goes to ``omniplan cones``, ``check``, ``solve``,
``simulate`` and ``bench`` (in-process, through :func:`planner.cli.main.main`). The exit status is
0 (a result), 2 (bad input: the message names the file and what is wrong -- a robot file where a
problem file is expected says so and names ``omniplan cones``) or 3 (infeasible or not applicable:
the message says why -- a tracking problem names ``omniplan simulate``); never 1 (internal error).
``cones`` accepts a problem file: it reports the cones of the problem's robot.
"""

import json
from pathlib import Path

import pytest

from planner.cli.main import main
from planner.problem.frozen import load_problem

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = sorted((ROOT / "problems").glob("*.yaml"))
MODELS = sorted((ROOT / "models").glob("*.yaml"))
FILES = PROBLEMS + MODELS
CIRCLE = ROOT / "problems" / "circle.yaml"


def _tracking(path: Path) -> bool:
    p = load_problem(path)
    return p.start is None or p.goal is None


TRACKING = [p for p in PROBLEMS if _tracking(p)]
PLANNING = [p for p in PROBLEMS if p not in TRACKING]


def _id(path: Path) -> str:
    return f"{path.parent.name}/{path.name}"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def assert_robot_file_refused(path, command, code, out, err):
    """A robot file given to a problem command: exit 2, naming the file, what it is, what was expected."""
    assert code == 2, (command, path, err)
    assert str(path) in err
    assert "robot description" in err and f"omniplan {command} expects a problem file" in err
    assert f"omniplan cones {path}" in err  # which command takes it
    assert "Traceback" not in err


def assert_tracking_refused(path, code, err):
    """A tracking problem given to a planning command: exit 3, saying it is one and what takes it."""
    assert code == 3, (path, err)
    assert "tracking problem" in err and "circle reference" in err and "Figure 5" in err
    assert "no start and goal" in err
    assert f"omniplan simulate {path}" in err
    assert "Traceback" not in err


def assert_outcome(path, command, code, out, err):
    """The acceptance rule: 0, or a 2 / 3 whose message says what is wrong; never 1."""
    assert code in (0, 2, 3), f"omniplan {command} {path}: exit {code}\n{err}"
    assert "internal error" not in err and "Traceback" not in err
    if path in MODELS and command != "cones":
        assert_robot_file_refused(path, command, code, out, err)
    elif path in TRACKING and command in ("check", "solve", "bench"):
        assert_tracking_refused(path, code, err)
    elif code == 2:  # a shipped problem file is valid: 2 would be a wrong refusal
        pytest.fail(f"omniplan {command} {path}: exit 2 on a shipped file: {err}")
    elif code == 3:  # infeasible: the report or the error says why
        if command == "check":
            assert "inside=False" in out and "feasible (inside every rotation-invariant cone): False" in out
        else:
            assert err.startswith("omniplan: error: ") and len(err.strip()) > 40 or "verified" in out, (out, err)


# ---------------------------------------------------------------------------- fast: every file


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=_id)
def test_cones(capsys, path):
    code, out, err = run(capsys, "cones", path)
    assert_outcome(path, "cones", code, out, err)
    assert code == 0, err
    assert out.startswith("robot: ") and "Velocity Cone" in out and "No-Slip Acceleration Cone" in out
    if path in PROBLEMS:  # a problem file: the cones of its robot, said so
        assert f"the robot of problem {load_problem(path).name}" in out.splitlines()[0]


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=_id)
def test_check(capsys, path):
    code, out, err = run(capsys, "check", path)
    assert_outcome(path, "check", code, out, err)


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=_id)
def test_solve_cubic(capsys, path):
    code, out, err = run(capsys, "solve", path, "--method", "cubic")
    assert_outcome(path, "solve", code, out, err)


@pytest.mark.parametrize("path", TRACKING + MODELS, ids=_id)
def test_solve_refuses_before_solving(capsys, path):
    """The default ``solve`` (optimal and cubic) on a file it cannot plan: refused up front."""
    code, out, err = run(capsys, "solve", path)
    assert_outcome(path, "solve", code, out, err)
    assert code in (2, 3)


@pytest.mark.slow
@pytest.mark.parametrize("path", TRACKING + MODELS, ids=_id)
def test_simulate_tracking_and_robot_files(capsys, path):
    code, out, err = run(capsys, "simulate", path)
    assert_outcome(path, "simulate", code, out, err)
    if path in TRACKING:
        assert code == 0 and "reference" in out


@pytest.mark.parametrize("path", TRACKING + MODELS, ids=_id)
def test_bench_tracking_and_robot_files(capsys, path):
    code, out, err = run(capsys, "bench", path, "--random", "0", "--no-progress", "--scheduler", "processes:1")
    assert_outcome(path, "bench", code, out, err)
    assert code in (2, 3)


# ---------------------------------------------------------------------------- the known crash


def test_solve_circle_is_a_tracking_problem_not_a_crash(capsys):
    code, out, err = run(capsys, "solve", CIRCLE)
    assert_tracking_refused(CIRCLE, code, err)
    assert out == ""
    for method in ("optimal", "cubic", "both"):
        code, _, err = run(capsys, "solve", CIRCLE, "--method", method)
        assert_tracking_refused(CIRCLE, code, err)


@pytest.mark.parametrize("argv", [["solve"], ["solve", "--method", "optimal"], ["check"],
                                  ["bench", "--random", "0", "--no-progress"]], ids=" ".join)
def test_circle_json_error_object(capsys, argv):
    """With ``--json`` a refusal is one error object on stdout (and the message on stderr), as for other errors."""
    code, out, err = run(capsys, argv[0], CIRCLE, *argv[1:], "--json")
    assert_tracking_refused(CIRCLE, code, err)
    d = json.loads(out)
    assert d["exit_code"] == 3
    assert d["error"]["type"] == "InfeasibleProblem"
    assert "tracking problem" in d["error"]["message"]
    if argv[0] != "bench":
        assert d["error"]["reference"] == "circle" and d["error"]["use"] == f"omniplan simulate {CIRCLE}"


def test_simulate_circle_with_a_plan_says_what_to_drop(capsys):
    code, _, err = run(capsys, "simulate", CIRCLE, "--plan", "optimal")
    assert code == 3
    assert "tracking problem" in err and "without --plan" in err


@pytest.mark.slow
def test_bench_leaves_out_a_tracking_problem_among_others(capsys):
    """A tracking problem among planning problems: left out, and said so (the run goes on)."""
    code, out, err = run(capsys, "bench", CIRCLE, "--random", "1", "--no-progress", "--scheduler", "processes:1",
                         "--json")
    assert code == 0, err
    d = json.loads(out)
    assert [r["problem"] for r in d["rows"]] == ["random_0_000"]
    assert [x["problem"] for x in d["left_out"]] == ["circle"]
    assert "tracking problem" in d["left_out"][0]["reason"]


# ---------------------------------------------------------------------------- --json of the wrong kind of file


@pytest.mark.parametrize("command", ["check", "solve", "simulate", "bench"])
def test_robot_file_json_error_object(capsys, command):
    model = MODELS[0]
    extra = ["--random", "0", "--no-progress"] if command == "bench" else []
    code, out, err = run(capsys, command, model, *extra, "--json")
    assert_robot_file_refused(model, command, code, out, err)
    d = json.loads(out)
    assert d["exit_code"] == 2
    assert d["error"]["type"] == "ProblemFileError"
    assert d["error"]["file"] == str(model) and d["error"]["field"] == ""
    assert "robot description" in d["error"]["reason"]


def test_cones_json_of_a_problem_file_names_the_problem(capsys):
    path = ROOT / "problems" / "ssl4_cross.yaml"
    code, out, _ = run(capsys, "cones", path, "--json")
    assert code == 0
    d = json.loads(out)
    problem = load_problem(path)
    assert d["wheels"] == 4 and d["robot"] == problem.robot.name
    assert d["from_problem"] == {"problem": problem.name, "file": str(path), "robot_file": problem.robot_path}


def test_bench_robot_option_takes_a_problem_files_robot(capsys):
    code, out, err = run(capsys, "bench", "--random", "0", "--robot", ROOT / "problems" / "ssl4_cross.yaml",
                         CIRCLE, "--no-progress")
    assert_tracking_refused(CIRCLE, code, err)  # nothing to bench, but --robot was accepted
    code, _, err = run(capsys, "bench", "--random", "0", "--robot", ROOT / "README.md", "--no-progress")
    assert code == 2 and "README.md" in err


# ---------------------------------------------------------------------------- slow: the planner on every problem


@pytest.mark.slow
@pytest.mark.parametrize("path", PLANNING, ids=_id)
def test_solve(capsys, path):
    code, out, err = run(capsys, "solve", path)
    assert_outcome(path, "solve", code, out, err)


@pytest.mark.slow
@pytest.mark.parametrize("path", PLANNING, ids=_id)
def test_simulate(capsys, path):
    code, out, err = run(capsys, "simulate", path)
    assert_outcome(path, "simulate", code, out, err)


@pytest.mark.slow
@pytest.mark.parametrize("path", PLANNING, ids=_id)
def test_bench(capsys, path):
    code, out, err = run(capsys, "bench", path, "--random", "0", "--no-progress", "--scheduler", "processes:1")
    assert_outcome(path, "bench", code, out, err)
