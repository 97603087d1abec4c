"""Normal loads and load transfer: the static split against the issue's numbers and a hand-solved
three-wheel case, the least-norm four-wheel case against a KKT solve, the transfer's equations, the EOM
expression against NumPy, plans whose re-simulated traction stays within mu N_i(a) and whose loads stay
above the tip margin, the plant's slip with the moving loads, and the file's errors."""

import dataclasses
import math

import numpy as np
import pytest

from planner.errors import ModelError
from planner.problem import load_robot
from planner.problem.frozen import load_problem
from planner.robot.model import TWIST, Wheel
from planner.sim.gains import ControllerGains
from planner.sim.loop import simulate
from planner.sim.settings import SimulationSettings
from planner.solve.api import solve
from tests._loads import loads
from tests._yaml_helpers import assert_robot_file_error
from tests.conftest import ROOT
from tests.unit.robot.test_mecanum import corner_robot, random_roller_robot

SSL = ROOT / "models" / "ssl_4wheel.yaml"


def test_ssl_robot_front_wheels_carry_more_at_rest():
    """The issue's figures: 6.77 N on each front wheel, 5.49 N on each rear one (equal share 6.13 N)."""
    robot = load_robot(SSL)
    np.testing.assert_allclose(robot.static_loads_N, [6.7705, 5.4920, 5.4920, 6.7705], atol=5e-5)
    np.testing.assert_allclose(robot.static_loads_N, loads(robot), rtol=1e-12)
    assert robot.static_loads_N.sum() == pytest.approx(2.5 * 9.81, rel=1e-12)


def test_three_wheels_hand_solved():
    """Wheels at (0.1, 0), (-0.05, 0.1), (-0.05, -0.1), m g = 30 N: by symmetry N2 = N3, and the moment
    about y gives 0.1 N1 = 0.05 (N2 + N3) = 0.1 N2, so N1 = N2 = N3 = 10 N. Shifted: wheel 1 at (0.2, 0)
    gives 0.2 N1 = 0.1 N2 and N1 + 2 N2 = 30: N1 = 6, N2 = N3 = 12."""
    base = corner_robot(0.1, 0.1).replace(mass_kg=30.0 / 9.81, gravity_m_s2=9.81)
    def at(x1):
        wheels = (Wheel(0.0, x1, 90.0), Wheel(math.degrees(math.atan2(0.1, -0.05)), math.hypot(0.05, 0.1), 0.0),
                  Wheel(math.degrees(math.atan2(-0.1, -0.05)), math.hypot(0.05, 0.1), 0.0))
        return base.replace(wheels=wheels)
    np.testing.assert_allclose(at(0.1).static_loads_N, [10.0, 10.0, 10.0], rtol=1e-12)
    np.testing.assert_allclose(at(0.2).static_loads_N, [6.0, 12.0, 12.0], rtol=1e-12)
    # accelerating forward at a_x moves m h a_x / (x1 - x2) from the front wheel to the rear pair
    tall = at(0.2).replace(com_height_m=0.1)
    m = tall.mass_kg
    dN = m * 0.1 * 2.0 / 0.25      # sum N x = -m h a: 0.2 d1 - 0.05 (d2 + d3) = -m h a with d1 = -(d2 + d3)
    np.testing.assert_allclose(tall.normal_loads_N([2.0, 0.0]), [6.0 - dN, 12.0 + dN / 2, 12.0 + dN / 2], rtol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_loads_solve_the_equations_and_are_nearest_the_equal_share(seed):
    robot = random_roller_robot(seed).replace(com_height_m=0.07)
    rng = np.random.default_rng(seed)
    P = np.array([[1.0] * robot.wheel_count, *robot.wheel_positions_m.T])
    for a in rng.normal(size=(5, 2)) * 3:
        N = robot.normal_loads_N(a)
        m, h, g = robot.mass_kg, robot.com_height_m, robot.gravity_m_s2
        np.testing.assert_allclose(P @ N, [m * g, -m * h * a[0], -m * h * a[1]], rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(N, loads(robot, a), rtol=1e-10, atol=1e-10)   # the KKT solve (N > 3)
    # the CasADi expression of the EOM's own acceleration, against NumPy
    state = np.concatenate([[0.1, 0.2, 0.3], [0.4, -0.3, 2.0]])
    E = rng.uniform(-10, 10, robot.wheel_count)
    xdot = robot.f(state, E)
    a = xdot[TWIST][:2] + state[5] * np.array([-state[4], state[3]])
    import casadi as ca
    expr = robot.normal_loads_expr(ca.DM(state), ca.DM(xdot))
    np.testing.assert_allclose(np.asarray(expr).ravel(), robot.normal_loads_N(a), rtol=1e-12)


def test_a_centre_of_mass_outside_the_wheels_is_an_error():
    wheels = (Wheel(0.0, 0.1, 90.0), Wheel(30.0, 0.1, 120.0), Wheel(60.0, 0.1, 150.0))
    with pytest.raises(ModelError, match="lift a wheel"):
        corner_robot(0.1, 0.1).replace(wheels=wheels)


def _checked_loads(r):
    """Loads (n, N) on a plan's re-simulated grid, from its accelerations (world -> body) by tests/_loads.py."""
    phi, a = r.states[:, 2], r.accelerations
    c, s = np.cos(phi), np.sin(phi)
    body = np.column_stack([c * a[:, 0] + s * a[:, 1], -s * a[:, 0] + c * a[:, 1]])
    return np.array([loads(r.robot, b) for b in body])


@pytest.mark.slow
def test_plans_with_load_transfer_keep_traction_and_loads():
    p = load_problem(ROOT / "problems" / "ssl4_turn_and_go.yaml")
    flat = solve(p, starts=1)
    tall = p.replace(robot=p.robot.replace(com_height_m=0.12, tip_margin=0.1))
    r = solve(tall, starts=1)
    assert r.verified, r.describe()
    N = _checked_loads(r)
    use = np.abs(r.traction_N) / (r.robot.friction * N)
    assert use.max() <= 1.005 and use.max() > 0.99               # the traction binds, within mu N_i(a)
    assert N.min() >= 0.1 * r.robot.normal_load_N * (1 - 1e-3)    # no wheel below the tip margin
    assert r.check.limits["traction"].ratio == pytest.approx(use.max(), rel=1e-6)
    assert "normal_load" in r.check.limits
    assert r.duration_s > flat.duration_s                         # the loads move away from where they are needed


@pytest.mark.slow
def test_a_plan_made_with_static_loads_slips_on_the_tall_robot():
    """The simulated plant moves the loads with the acceleration: run open loop (the plans' own voltages,
    no feedback), the plan made with static loads asks some wheel of the same robot with its centre of mass
    0.08 m up for more than mu N_i(a) and slips; the plan made with the transfer does not."""
    p = load_problem(ROOT / "problems" / "ssl4_turn_and_go.yaml")
    p = p.with_settings(margins=dataclasses.replace(p.settings.margins, friction=0.1))   # open loop drifts a little
    tall_robot = p.robot.replace(com_height_m=0.08)
    flat, tall = solve(p, starts=1), solve(p.replace(robot=tall_robot), starts=1)
    assert tall.verified and flat.verified
    open_loop = ControllerGains(0.0, 0.0, (0.0,) * 3, (0.0,) * 3, voltage_feedforward=1.0)
    settings = SimulationSettings(settle_s=0.0)
    on_tall, own = (simulate(tall_robot, plan, open_loop, settings) for plan in (flat, tall))
    assert on_tall.slipped and on_tall.max_traction_ratio > 1.0 - 1e-9
    assert not own.slipped and own.max_traction_ratio < 1.0
    # the plant's loads are the equations' at its own acceleration (one step behind): the sum is m g
    np.testing.assert_allclose(own.normal_loads_N.sum(axis=1), tall_robot.mass_kg * tall_robot.gravity_m_s2,
                               rtol=1e-9)
    k = len(own.t_s) // 3
    a_world = np.gradient(own.velocity[:, :2], own.dt_s, axis=0)[k]
    c, s = np.cos(own.pose[k, 2]), np.sin(own.pose[k, 2])
    np.testing.assert_allclose(own.normal_loads_N[k], loads(tall_robot, [c * a_world[0] + s * a_world[1],
                                                                          -s * a_world[0] + c * a_world[1]]),
                               rtol=2e-2)


@pytest.mark.parametrize("key, value, field, words", [
    ("com_height", "-0.01", "body.com_height", ["greater than or equal to 0"]),
    ("tip_margin", "1.0", "body.tip_margin", ["less than 1"]),
    ("com_height", ".nan", "body.com_height", ["finite"]),
])
def test_bad_body_keys_name_the_field(tmp_path, key, value, field, words):
    assert_robot_file_error(tmp_path, SSL, "radius: 0.09}", f"radius: 0.09, {key}: {value}}}", field, words)


def _transfer_gauge_lp(robot, a):
    """``min t`` with ``a`` in ``t`` times the cone: ``M a = J^T C T``, ``|T_i| <= mu (t N_static,i + K_i a_xy)``
    (the loads written in tests/_loads.py: ``N(a) = N(0) + (N(a) - N(0))``, linear), by linear programming."""
    from scipy.optimize import linprog

    N = robot.wheel_count
    static = loads(robot)
    shift = loads(robot, a[:2]) - static                 # K a_xy
    mu = robot.friction
    A_eq = np.hstack([(robot.J.T * robot.roller_cos), np.zeros((3, 1))])
    M = np.diag([robot.mass_kg, robot.mass_kg, robot.inertia_kg_m2])
    A_ub = np.block([[np.eye(N), -mu * static[:, None]], [-np.eye(N), -mu * static[:, None]]])
    b_ub = np.concatenate([mu * shift, mu * shift])
    res = linprog(np.r_[np.zeros(N), 1.0], A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=M @ a,
                  bounds=[(None, None)] * N + [(0, None)], method="highs")
    assert res.status == 0
    return float(res.x[-1])


@pytest.mark.parametrize("seed", range(4))
def test_the_no_slip_cone_with_load_transfer_against_an_lp(seed):
    from planner.cones.cones import no_slip_cone
    from planner.cones.transfer import no_slip_transfer_cone

    robot = random_roller_robot(seed + 60).replace(com_height_m=0.05)
    cone = no_slip_transfer_cone(robot)
    rng = np.random.default_rng(seed)
    for d in rng.normal(size=(12, 3)) * np.array([3.0, 3.0, 20.0]):
        assert cone.ratio(d) == pytest.approx(_transfer_gauge_lp(robot, d), rel=1e-6, abs=1e-9)
    # straight ahead and straight back differ (not centrally symmetric); without h it is the zonotope
    fwd, back = cone.forward_backward_m_s2()
    assert abs(fwd - back) > 1e-3 * fwd
    flat = no_slip_transfer_cone(robot.replace(com_height_m=0.0))
    for d in rng.normal(size=(12, 3)):
        assert flat.ratio(d) == pytest.approx(float(no_slip_cone(robot.replace(com_height_m=0.0)).ratio(d)), rel=1e-7)


def test_the_cones_report_carries_the_loads_and_the_transfer_cone():
    from planner.cli.main import cones_report
    from planner.cones.transfer import no_slip_transfer_cone

    flat = load_robot(SSL)
    rep = cones_report(flat)
    assert rep["no_slip_transfer"] is None
    np.testing.assert_allclose(rep["static_loads_N"], loads(flat), rtol=1e-12)
    tall = flat.replace(com_height_m=0.08)
    t = cones_report(tall)["no_slip_transfer"]
    cone = no_slip_transfer_cone(tall)
    assert t["a_max_m_s2"] == pytest.approx(cone.translational_max) and t["forward_m_s2"] < t["backward_m_s2"]
    # its facets hold every vertex, and the origin is inside
    A, b, V = np.asarray(t["A"]), np.asarray(t["b"]), np.asarray(t["vertices"])
    assert np.all(V @ A.T <= b * (1 + 1e-9)) and np.all(b > 0)
