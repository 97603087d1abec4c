"""Moving obstacles and time windows in problem files and in the frozen layout.

A moving circle's centre is the closed form ``c + v s + a s^2 / 2``, ``s = min(t, until_s)``; a file
with them and with windows loads into the expected layout; every bad entry (a moving polygon, an
acceleration or ``until_s`` without a velocity, a negative time, a non-finite number, an empty
window, a window on the start) is a :class:`~planner.errors.ProblemFileError` naming the key path
(exit 2 from the CLI). Nothing here solves a problem."""

import math

import numpy as np
import pytest

from planner.problem.frozen import load_problem
from planner.problem.layout import CircleObstacle, FieldLayout, TimeWindow, Waypoint
from tests._yaml_helpers import GOOD, assert_names, load_error, run, write


def test_a_moving_circle_follows_its_closed_form_and_stands_still_after_until_s():
    ob = CircleObstacle(center=(1.0, -2.0), radius_m=0.1, velocity_m_s=(0.5, 2.0), acceleration_m_s2=(-1.0, 0.5),
                        until_s=1.5)
    t = np.array([0.0, 0.3, 1.0, 1.5, 2.0, 7.0])
    s = np.minimum(t, 1.5)
    expected = np.column_stack([1.0 + 0.5 * s - 0.5 * s**2, -2.0 + 2.0 * s + 0.25 * s**2])
    np.testing.assert_allclose(ob.center_at(t), expected, rtol=0, atol=1e-12)
    assert ob.moving and ob.at(2.0).center == pytest.approx(tuple(expected[3]))
    assert not ob.at(2.0).moving
    assert not CircleObstacle(center=(0, 0), radius_m=0.1).moving
    assert not CircleObstacle(center=(0, 0), radius_m=0.1, velocity_m_s=(1, 0), until_s=0.0).moving


def test_the_layout_separates_static_and_moving_obstacles():
    moving = CircleObstacle(center=(0.0, 1.0), radius_m=0.2, velocity_m_s=(1.0, 0.0))
    still = CircleObstacle(center=(2.0, 0.0), radius_m=0.3)
    lay = FieldLayout(obstacles=(still, moving), waypoints=(Waypoint(x_m=1, y_m=1, window=TimeWindow(not_after_s=3)),))
    assert lay.moving_obstacles == (moving,) and lay.timed
    assert lay.without_moving().obstacles == (still,)
    assert lay.static_at(2.0).obstacles[1].center == pytest.approx((2.0, 1.0))
    assert not lay.without_moving().timed
    assert FieldLayout(goal_window=TimeWindow(not_before_s=1.0)).timed


def test_a_time_window_contains_its_ends_only():
    w = TimeWindow(not_before_s=1.0, not_after_s=2.0)
    assert w.contains(1.0) and w.contains(2.0) and not w.contains(0.999) and not w.contains(2.001)
    assert w.contains(2.001, tol_s=0.01) and TimeWindow().contains(1e9) and not TimeWindow().bounded
    with pytest.raises(ValueError, match="not_before_s"):
        TimeWindow(not_before_s=2.0, not_after_s=1.0)
    with pytest.raises(ValueError, match="finite"):
        TimeWindow(not_after_s=math.inf)


MOVING = GOOD.replace("goal: {x: 1.0, y: 0.0, phi: 0.0}", "goal: {x: 1.0, y: 0.0, phi: 0.0, not_after_s: 4}") + """\
waypoints:
  - {x: 0.5, y: 1.0, not_before_s: 1.5, not_after_s: 2.5}
obstacles:
  - {circle: {x: 0.0, y: 0.5, radius: 0.3}}
  - {circle: {x: 3.0, y: 0.5, radius: 0.09}, velocity: {x: -2.0, y: 0.0}, acceleration: {x: 0.5, y: 0.1}, until_s: 1.2}
  - {circle: {x: 1.0, y: 3.0, radius: 0.09}, velocity: {x: 0, y: -1}}
"""


def test_moving_obstacles_and_windows_reach_the_layout(folder):
    lay = load_problem(write(folder, MOVING)).field_layout
    assert lay.obstacles == (
        CircleObstacle(center=(0.0, 0.5), radius_m=0.3),
        CircleObstacle(center=(3.0, 0.5), radius_m=0.09, velocity_m_s=(-2.0, 0.0), acceleration_m_s2=(0.5, 0.1),
                       until_s=1.2),
        CircleObstacle(center=(1.0, 3.0), radius_m=0.09, velocity_m_s=(0.0, -1.0)),
    )
    assert lay.waypoints[0].window == TimeWindow(not_before_s=1.5, not_after_s=2.5)
    assert lay.goal_window == TimeWindow(not_after_s=4.0)
    assert all(type(c) is float for c in lay.obstacles[1].velocity_m_s)


CASES = [
    ("polygon-moves", "obstacles: [{polygon: [[0, 0], [1, 0], [0, 1]], velocity: {x: 1, y: 0}}]",
     "obstacles[0].velocity", ["only a circle may move"]),
    ("acceleration-alone", "obstacles: [{circle: {x: 0, y: 1, radius: 0.1}, acceleration: {x: 1, y: 0}}]",
     "obstacles[0].acceleration", ["without velocity"]),
    ("until-alone", "obstacles: [{circle: {x: 0, y: 1, radius: 0.1}, until_s: 1}]",
     "obstacles[0].until_s", ["without velocity"]),
    ("until-negative", "obstacles: [{circle: {x: 0, y: 1, radius: 0.1}, velocity: {x: 1, y: 0}, until_s: -1}]",
     "obstacles[0].until_s", ["greater than or equal to 0"]),
    ("velocity-missing-y", "obstacles: [{circle: {x: 0, y: 1, radius: 0.1}, velocity: {x: 1}}]",
     "obstacles[0].velocity.y", ["missing"]),
    ("velocity-not-finite", "obstacles: [{circle: {x: 0, y: 1, radius: 0.1}, velocity: {x: .inf, y: 0}}]",
     "obstacles[0].velocity.x", ["finite"]),
    ("window-empty", "waypoints: [{x: 0.5, y: 0, not_before_s: 3, not_after_s: 2}]",
     "waypoints[0].not_before_s", ["after not_after_s"]),
    ("window-negative", "waypoints: [{x: 0.5, y: 0, not_after_s: -1}]",
     "waypoints[0].not_after_s", ["greater than or equal to 0"]),
]


@pytest.mark.parametrize("extra, field, words", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_moving_obstacles_and_windows_name_the_key_path(folder, extra, field, words):
    path = write(folder, GOOD + extra + "\n")
    assert_names(load_error(path), path, field, words)


def test_a_window_on_the_start_or_an_empty_goal_window_is_an_error(folder, capsys):
    start = write(folder, GOOD.replace("phi: 0.0}\ngoal", "phi: 0.0, not_after_s: 1}\ngoal", 1), "s.yaml")
    assert_names(load_error(start), start, "start.not_after_s", ["t = 0 by definition"])
    goal = write(folder, GOOD.replace("goal: {x: 1.0, y: 0.0, phi: 0.0}",
                                      "goal: {x: 1.0, y: 0.0, phi: 0.0, not_before_s: 2, not_after_s: 1}"), "g.yaml")
    assert_names(load_error(goal), goal, "goal.not_before_s", ["after not_after_s"])
    code, _, err = run(capsys, "solve", goal)
    assert code == 2 and "goal.not_before_s" in err
