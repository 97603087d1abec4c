"""A current-limited motor driver (``motor.current_max``): the Dynamics Acceleration Cone against an LP
over the voltages, planned plans' currents re-computed from their grid, the limit inactive above the
stall current, the simulated driver, and the robot file's errors."""

import numpy as np
import pytest
from scipy.optimize import linprog

from planner.cones.cones import dynamics_cone, velocity_cone
from planner.problem.frozen import load_problem
from planner.robot.model import STATE_DIM, TWIST
from planner.sim.loop import simulate
from planner.solve.api import solve
from tests._yaml_helpers import assert_robot_file_error
from tests.conftest import ROOT
from tests.unit.robot.test_mecanum import random_roller_robot

MECANUM = ROOT / "models" / "mecanum_4wheel.yaml"


def lp_gauge(robot, v_body, vdot) -> float:
    """The least ``s`` with ``vdot = f(v, E)``, ``|E_i| <= e``, ``|E_i - k_E n w_i| <= R I`` scaled about the
    box's centre by ``s`` (the cone's gauge), by linear programming over ``(E, s)``: the box is written
    here from the robot's constants, the map ``E -> vdot`` by finite differences of ``Robot.f``."""
    N, e = robot.wheel_count, robot.voltage_max_V
    state = np.zeros(STATE_DIM)
    state[TWIST] = v_body
    f0 = robot.f(state, np.zeros(N))[TWIST]
    B = np.column_stack([robot.f(state, np.eye(N)[i])[TWIST] - f0 for i in range(N)])
    w = robot.body_to_wheel @ v_body
    emf = robot.back_emf_V_s_rad * robot.gear_ratio * w
    room = robot.resistance_ohm * robot.current_max_A
    lo, hi = np.maximum(-e, emf - room), np.minimum(e, emf + room)
    c, h = (lo + hi) / 2, (hi - lo) / 2
    # E = c + h * y, |y_i| <= s
    A_eq = np.hstack([B * h, np.zeros((3, 1))])
    b_eq = vdot - f0 - B @ c
    A_ub = np.block([[np.eye(N), -np.ones((N, 1))], [-np.eye(N), -np.ones((N, 1))]])
    res = linprog(np.r_[np.zeros(N), 1.0], A_ub=A_ub, b_ub=np.zeros(2 * N), A_eq=A_eq, b_eq=b_eq,
                  bounds=[(None, None)] * N + [(0, None)], method="highs")
    assert res.status == 0
    return float(res.x[-1])


@pytest.mark.parametrize("seed", range(4))
def test_dynamics_cone_with_a_current_limit_against_an_lp(seed):
    base = random_roller_robot(seed + 40)
    robot = base.replace(current_max_A=0.4 * base.voltage_max_V / base.resistance_ohm)
    rng = np.random.default_rng(seed)
    for scale in (0.0, 0.3, 0.6):
        v = scale * velocity_cone(robot).ray(rng.normal(size=3))
        cone = dynamics_cone(robot, v)
        for d in rng.normal(size=(8, 3)):
            target = cone.offset + d * np.abs(cone.G).sum(axis=1) * rng.uniform(0.2, 1.5)
            assert cone.ratio(target) == pytest.approx(lp_gauge(robot, v, target), rel=1e-6, abs=1e-9)
    # at rest the current limit is the voltage box |E| <= R I: the cone scales by R I / e
    plain = dynamics_cone(base)
    np.testing.assert_allclose(dynamics_cone(robot).G, plain.G * 0.4, rtol=1e-12)


@pytest.mark.slow
def test_planned_currents_stay_within_the_limit_and_bind():
    p = load_problem(ROOT / "problems" / "mecanum_turn_and_go.yaml")
    free = solve(p, starts=1)
    stall_A = p.robot.voltage_max_V / p.robot.resistance_ohm
    limited = p.replace(robot=p.robot.replace(current_max_A=0.3 * stall_A))
    r = solve(limited, starts=1)
    assert r.verified, r.describe()
    # the currents re-computed from the re-simulated grid, with the robot's constants written out
    rb = r.robot
    I = (r.voltages_on_grid_V - rb.back_emf_V_s_rad * rb.gear_ratio * r.wheel_speeds_rad_s) / rb.resistance_ohm
    use = np.abs(I).max() / rb.current_max_A
    assert 0.99 < use <= 1.005
    assert r.check.limits["current"].ratio == pytest.approx(use, rel=1e-9)
    assert r.duration_s > free.duration_s * 1.005      # the limit costs time
    assert "current" not in free.check.limits
    # a limit above the stall current never binds: the same plan
    loose = solve(p.replace(robot=p.robot.replace(current_max_A=1.01 * stall_A)), starts=1)
    assert loose.duration_s == pytest.approx(free.duration_s, rel=1e-5)
    assert loose.check.limits["current"].ratio < 1.0


@pytest.mark.slow
def test_the_simulated_driver_limits_the_current():
    """A plan made without the limit, run on the current-limited robot: the driver clamps (saturation) and
    the currents stay within the limit; the same plan on the unlimited robot draws more."""
    p = load_problem(ROOT / "problems" / "mecanum_sideways.yaml")
    plan = solve(p, starts=1, refine=False)   # the first mesh: a plan to run is all this needs
    free_run = simulate(p.robot, plan)
    limit_A = 0.5 * free_run.max_current_A
    limited = p.robot.replace(current_max_A=limit_A)
    run = simulate(limited, plan)
    assert run.max_current_A <= limit_A * (1 + 1e-9)
    assert run.saturation_time_s > free_run.saturation_time_s
    assert run.summary()["current_max_A"] == limit_A
    # the reported currents are (E - k_E n w) / R of the histories
    r = limited
    I = (run.voltages_V - r.back_emf_V_s_rad * r.gear_ratio * run.wheel_speeds_rad_s) / r.resistance_ohm
    np.testing.assert_allclose(run.motor_currents_A, I, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("value, words", [("0", ["greater than 0"]), ("-2", ["greater than 0"]),
                                          (".inf", ["finite"]), ("'4 A'", ["valid number"])])
def test_bad_current_max_names_the_key(tmp_path, value, words):
    assert_robot_file_error(tmp_path, MECANUM, "voltage_max: 12.0}", f"voltage_max: 12.0, current_max: {value}}}",
                            "motor.current_max", words)
