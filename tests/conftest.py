"""Shared fixtures: the shipped robot and problems, loaded through the project's own loader."""

import os
from pathlib import Path

import matplotlib
import pytest
from hypothesis import settings

matplotlib.use("Agg")

# CI explores the same examples every run (no flaky red builds); locally hypothesis varies them
settings.register_profile("ci", derandomize=True, database=None)
if os.environ.get("CI") or os.environ.get("OMNIPLAN_CI"):
    settings.load_profile("ci")

from planner.problem.frozen import load_problem, load_robot, problem_paths  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def pytest_collection_modifyitems(config, items):
    """The ``long`` property runs only when ``-m`` names them, whatever else ``-m`` says."""
    if "long" in (config.getoption("-m") or ""):
        return
    long = [i for i in items if i.get_closest_marker("long")]
    if long:
        config.hook.pytest_deselected(items=long)
        items[:] = [i for i in items if not i.get_closest_marker("long")]
MODEL = ROOT / "models" / "ou_phase6.yaml"
PROBLEMS = problem_paths(ROOT / "problems")


@pytest.fixture(scope="session")
def robot():
    return load_robot(MODEL)


@pytest.fixture(scope="session")
def table3():
    return load_problem(ROOT / "problems" / "table3.yaml")


@pytest.fixture
def folder(tmp_path):
    """A folder holding a copy of the shipped robot as ``robot.yaml``."""
    (tmp_path / "robot.yaml").write_text(MODEL.read_text())
    return tmp_path
