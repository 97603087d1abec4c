"""Shared by the problem-file and robot-file tests: a minimal good problem, the CLI runner, a file writer."""

import pytest

from planner.cli.main import main
from planner.errors import ProblemFileError
from planner.problem.frozen import load_problem
from tests.conftest import ROOT

PROBLEMS_DIR = ROOT / "problems"

GOOD = """name: t
robot: robot.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal: {x: 1.0, y: 0.0, phi: 0.0}
"""


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def write(folder, text, name="p.yaml"):
    p = folder / name
    p.write_text(text)
    return p


def load_error(path) -> ProblemFileError:
    with pytest.raises(ProblemFileError) as info:
        load_problem(path)
    return info.value


def assert_names(err, path, field, words) -> None:
    """``err`` names the file, the key path ``field`` and has every one of ``words`` in its reason."""
    assert err.path == str(path)
    assert err.field == field, str(err)
    for w in words:
        assert w in err.reason, str(err)
    assert str(err).startswith(f"{path}: {field}: ")


def assert_robot_file_error(folder, base, old, new, field, words) -> None:
    """The robot file ``base`` with ``old`` replaced by ``new`` (which must change it), written to
    ``folder``, is refused by ``load_robot``: exit 2, naming ``field``, every one of ``words`` in the reason."""
    from planner.problem import load_robot

    text = base.read_text()
    assert old in text, f"{old!r} is not in {base}"
    path = folder / "robot.yaml"
    path.write_text(text.replace(old, new))
    with pytest.raises(ProblemFileError) as info:
        load_robot(path)
    err = info.value
    assert err.field == field and err.exit_code == 2, str(err)
    for w in words:
        assert w in err.reason, str(err)
