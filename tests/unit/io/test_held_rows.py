"""The voltage columns of ``trajectory.csv`` and ``setpoints.csv`` are held values that reproduce
the plan: held row by row through the robot's EOM, on a robot that is not one of ``models/``, the
rows give the plan's motion without lag, its traction and its goal; held and ``cones`` plans keep
their held voltages; the span averages are exact on a hand-made ramp."""

import numpy as np
import pytest

from planner.io.output import write_solution
from planner.io.rows import (
    setpoint_columns,
    setpoint_rows,
    trajectory_columns,
    trajectory_keep,
    trajectory_rows,
)
from planner.ocp.transcription import Collocation
from planner.problem.frozen import load_problem
from planner.result import ControlPlan
from planner.robot.model import to_body
from planner.solve.api import solve

# models/ou_phase6.yaml with a 4 kg body (its inertia scaled with the mass) and 24 V motors.
ROBOT_4KG_24V = """\
name: test robot, 4 kg, 24 V, three wheels
body:   {mass: 4.0, inertia: 7.8e-3, wheel_distance: 0.07}
wheel:  {radius: 0.02, inertia: 8.0e-5, damping: 0.0}
motor:  {inertia: 2.7e-7, damping: 5.0e-8, gear_ratio: 14,
         resistance: 8.71, torque_constant: 0.0156,
         back_emf_constant: 0.0145, voltage_max: 24.0}
ground: {friction: 0.25, gravity: 9.81}
"""

# From rest to 1 m/s about 1 m away: it rides the traction limit while the voltage ramps up.
PROBLEM_1M_S = """\
name: held_rows_4kg_24v
robot: robot.yaml
start: {x: 0.0, y: 0.0, phi: 0.0, speed: 0.0, heading: 0.0, omega: 0.0}
goal:  {x: 1.0, y: 0.2, phi: 0.0, speed: 1.0, heading: 0.0, omega: 0.0}
"""


@pytest.fixture(scope="module")
def plan_4kg(tmp_path_factory):
    d = tmp_path_factory.mktemp("held_rows")
    (d / "robot.yaml").write_text(ROBOT_4KG_24V)
    (d / "problem.yaml").write_text(PROBLEM_1M_S)
    problem = load_problem(d / "problem.yaml")
    result = solve(problem, method=Collocation(40, 3), starts=1, refine=False)
    assert result.verified and result.controls.kind == "voltage_ramp", result.describe()
    return problem, result, d


def hold_rows(robot, x0, t, E):
    """Each row's voltages held until the next row's ``t``, through the EOM (scipy, both ends of
    every span): ``(states at the rows' times, max |traction| / limit over the spans)``."""
    run = robot.integrator("scipy").run(x0, t, E[:-1], points_per_interval=2)
    _, T = robot.f_and_traction(run.states, run.controls)
    at_rows = np.vstack([run.states[::2], run.states[-1:]])      # each span's start, then the end
    return at_rows, np.abs(T).max() / robot.traction_limit_N


@pytest.mark.slow
def test_held_rows_reproduce_the_ramp_on_a_4kg_24v_robot(plan_4kg):
    """Read back from ``trajectory.csv`` and held row by row, the voltages give the plan's traction
    (within 0.5 %), its states at every row (no lag: the ramp's value at each row's time, held,
    lags by half a row, 0.36 mm at the goal here) and its goal."""
    problem, result, d = plan_4kg
    out = write_solution(d / "out", {}, result, problem)
    lines = (out / "trajectory.csv").read_text().splitlines()
    robot = problem.robot
    n = robot.wheel_count
    assert lines[0].split(",") == trajectory_columns(n)
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    e1 = trajectory_columns(n).index("E1")
    t, E = rows[:, 0], rows[:, e1:e1 + n]
    assert np.diff(t).max() <= 0.25e-3 + 1e-9
    pose = np.asarray(problem.start.pose)
    x0 = np.concatenate([pose, to_body(pose[2], problem.start.velocity)])
    X, held_ratio = hold_rows(robot, x0, t, E)

    plan_ratio = result.check.max_traction_ratio
    assert plan_ratio > 0.99                        # the plan rides the traction limit
    assert abs(held_ratio / plan_ratio - 1.0) < 0.005, (held_ratio, plan_ratio)
    # no lag: the held motion is the plan's at every row (the old rows: 0.36 mm, 0.9 mm/s behind)
    plan = result.states[trajectory_keep(result)]
    assert np.abs(X[:, :2] - plan[:, :2]).max() < 20e-6
    assert np.abs(X[:, 3:5] - plan[:, 3:5]).max() < 0.1e-3
    goal = problem.goal
    assert np.hypot(*(X[-1, :2] - np.asarray(goal.pose[:2]))) < 3e-3
    assert abs(np.hypot(*X[-1, 3:5]) - np.hypot(*np.asarray(goal.velocity)[:2])) < 5e-3


def test_rows_of_a_ramp_carry_its_span_averages(plan_4kg):
    _, result, _ = plan_4kg
    rows = trajectory_rows(result)
    n = result.robot.wheel_count
    e1 = trajectory_columns(n).index("E1")
    t, E = rows[:, 0], rows[:, e1:e1 + n]
    c = result.controls
    np.testing.assert_allclose(E[:-1], c.voltages_at(0.5 * (t[:-1] + t[1:])), atol=1e-9)
    np.testing.assert_allclose(E[-1], c.node_voltages_V[-1], atol=1e-12)      # the final voltage
    keep = trajectory_keep(result)
    np.testing.assert_array_equal(rows[:, e1 + n:e1 + 2 * n], result.traction_N[keep])  # the plan's, at t


def test_setpoints_of_a_ramp_carry_the_period_averages(plan_4kg):
    _, result, _ = plan_4kg
    rate = 50.0
    sp = setpoint_rows(result, rate)
    n = result.robot.wheel_count
    e1 = setpoint_columns(n).index("E1")
    t, E = sp[:, 0], sp[:, e1:]
    ends = np.minimum(t + 1 / rate, result.duration_s)
    fine = [np.linspace(a, b, 2001) for a, b in zip(t, ends, strict=True)]
    expected = np.array([np.trapezoid(result.controls.voltages_at(s), s, axis=0) / (s[-1] - s[0])
                         if s[-1] > s[0] else result.controls.voltages_at(s[:1])[0] for s in fine])
    np.testing.assert_allclose(E, expected, atol=1e-6)
    assert np.abs(E[1:-1] - result.controls.voltages_at(t[1:-1])).max() > 0.05   # not the sampled ramp


@pytest.mark.parametrize("settings", [{"control": "hold"}, {"constraints": "cones"}])
def test_held_and_cones_rows_keep_their_voltages(table3, settings):
    """Held voltages and the ``cones`` set: each row carries the voltage in force at its time on the
    check grid, a row at an interval's start that interval's held voltage; the setpoints too."""
    r = solve(table3.with_settings(**settings), method=Collocation(12, 3), starts=1, refine=False)
    assert not r.controls.continuous
    rows = trajectory_rows(r)
    n = r.robot.wheel_count
    e1 = trajectory_columns(n).index("E1")
    keep = trajectory_keep(r)
    np.testing.assert_array_equal(rows[:, e1:e1 + n], r.voltages_on_grid_V[keep])
    starts = np.isin(rows[:, 0], r.times_s[:-1])
    assert starts.sum() == len(r.times_s) - 1
    np.testing.assert_array_equal(rows[starts, e1:e1 + n], r.voltages_V)
    sp = setpoint_rows(r, 20.0)
    np.testing.assert_array_equal(sp[:, 4 + n:], r.controls.voltages_at(sp[:, 0]))


def test_span_averages_are_exact_on_a_hand_made_ramp():
    times = np.array([0.0, 1.0, 3.0])
    nodes = np.array([[0.0, 2.0], [4.0, 2.0], [0.0, -2.0]])
    ramp = ControlPlan(times_s=times, values=np.diff(nodes, axis=0) / np.diff(times)[:, None],
                       kind="voltage_ramp", voltages_V=nodes[:-1], node_voltages_V=nodes)
    a, b = np.array([0.0, 0.5, 0.5, 2.0, 3.0]), np.array([1.0, 1.0, 2.0, 2.0, 3.5])
    # [0, 1]: mean of 0..4 = 2; [0.5, 1]: 3; [0.5, 2]: (0.5*3 + 1*3) / 1.5 = 3; [2, 2]: the value, 2;
    # [3, 3.5]: past the end, the final voltage
    np.testing.assert_allclose(ramp.span_average_V(a, b)[:, 0], [2.0, 3.0, 3.0, 2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(ramp.span_average_V(a, b)[:, 1], [2.0, 2.0, 4 / 3, 0.0, -2.0],
                               atol=1e-12)
    held = ControlPlan(times_s=times, values=nodes[:-1], kind="voltage", voltages_V=nodes[:-1])
    np.testing.assert_allclose(held.span_average_V([0.5, 1.0, 1.0], [1.5, 3.0, 1.0])[:, 0],
                               [2.0, 4.0, 4.0], atol=1e-12)
