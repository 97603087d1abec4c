"""The page's view of a plan (:mod:`planner.serve.view`) against independent re-computations: the speed
limit by a linear program, the loads from scratch, the clearance by shapely, the sagging bus by the
closed form."""

import math

import numpy as np
import pytest
from scipy.optimize import linprog
from shapely.geometry import Point, Polygon

from planner.cones.cones import velocity_cone
from planner.problem.frozen import load_problem
from planner.serve.view import MAX_SAMPLES, plan_view, robot_view, speed_limits_m_s
from planner.solve.api import solve
from tests._loads import traction_caps
from tests.conftest import ROOT


def lp_speed_limit(robot, v_body_xy, omega):
    """``max s`` with ``|w_i(s d, omega)| <= u`` for every wheel, by linprog (d the unit direction)."""
    d = np.asarray(v_body_xy, float)
    d = d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-9 else np.array([1.0, 0.0])
    B, u = robot.body_to_wheel, robot.wheel_speed_limit_rad_s
    a, c = B[:, :2] @ d, B[:, 2] * omega
    res = linprog(c=[-1.0], A_ub=np.concatenate([a, -a])[:, None], b_ub=np.concatenate([u - c, u + c]),
                  bounds=[(None, None)], method="highs")
    return max(-res.fun, 0.0) if res.status == 0 else 0.0


@pytest.mark.parametrize("model", ["ou_phase6", "ssl_4wheel", "mecanum_4wheel", "uneven_3wheel"])
def test_speed_limit_is_the_velocity_cones_by_lp(model):
    from planner.problem.frozen import load_robot

    robot = load_robot(ROOT / "models" / f"{model}.yaml")
    rng = np.random.default_rng(3)
    X = np.zeros((40, 6))
    X[:, 3:5] = rng.normal(size=(40, 2))
    X[:5, 3:5] = 0.0                                   # at rest: along the body x axis
    X[:, 5] = rng.uniform(-1.3, 1.3, 40) * velocity_cone(robot).rotational_max
    got = speed_limits_m_s(robot, X)
    want = [lp_speed_limit(robot, x[3:5], x[5]) for x in X]
    assert got == pytest.approx(want, rel=1e-9, abs=1e-12)
    assert (got == 0).any() and (got > 0).any()       # some turn rates alone leave the cone


@pytest.fixture(scope="module")
def slalom():
    p = load_problem(ROOT / "problems" / "field_slalom.yaml")
    return p, solve(p)


def test_plan_view_limits_and_clearance(slalom):
    p, r = slalom
    v = plan_view(p, r)
    n = len(v["t_s"])
    assert 100 < n <= MAX_SAMPLES and v["t_s"][0] == 0.0 and v["t_s"][-1] == pytest.approx(r.duration_s, abs=1e-5)
    assert np.all(np.diff(v["t_s"]) > 0)
    # the loads from scratch (no load transfer in this robot: the static split)
    assert np.asarray(v["traction_limit_N"]) == pytest.approx(np.tile(traction_caps(p.robot), (n, 1)), abs=1e-5)
    # traction and voltage within their limits (the plan is verified), and the check's figures reproduced
    T, cap = np.asarray(v["traction_N"]), np.asarray(v["traction_limit_N"])
    assert (T / cap).max() <= r.check.max_traction_ratio + 1e-5
    assert (T / cap).max() > 0.95 * r.check.max_traction_ratio     # the samples catch the binding stretch
    assert v["binding"]["traction"] is True
    assert np.abs(v["voltages_V"]).max() <= p.robot.voltage_max_V * 1.005
    # the speed never exceeds the Velocity Cone's limit in its direction
    assert np.all(np.asarray(v["speed_m_s"]) <= np.asarray(v["speed_limit_m_s"]) * (1 + 1e-6))
    # clearance by shapely: the footprint's distance to each disc and to the lane's walls
    rf = p.robot.footprint_radius_m
    lane = Polygon(p.field_layout.keep_in.vertices)
    discs = [Point(o.center).buffer(o.radius_m, 256) for o in p.field_layout.obstacles]
    for k in range(0, n, 17):
        pt = Point(v["x_m"][k], v["y_m"][k])
        want = min([pt.distance(d) - rf for d in discs] + [lane.exterior.distance(pt) - rf])
        assert v["clearance_m"][k] == pytest.approx(want, abs=3e-5)   # the view rounds to 1e-5
    assert min(v["clearance_m"]) == pytest.approx(r.check.min_clearance_m, abs=5e-3)


def test_robot_view_wheels(slalom):
    p, _ = slalom
    rv = robot_view(p.robot)
    assert len(rv["wheels"]) == 4
    for w, spec in zip(rv["wheels"], p.robot.wheels, strict=True):   # the file's polar placement, in x, y
        a = math.radians(spec.angle_deg)
        assert (w["x_m"], w["y_m"]) == pytest.approx((spec.distance_m * math.cos(a), spec.distance_m * math.sin(a)))
        assert w["drive_deg"] == pytest.approx(spec.drive_deg)


def test_voltage_limit_sags_with_the_battery():
    """With a battery, the page's voltage limit is ``min(e, V_bus)``, ``V_bus = (V + sqrt(V^2 - 4 R_b P)) / 2``
    computed here from the currents ``I_i = (E_i - k_E n w_i) / R``."""
    p = load_problem(ROOT / "problems" / "mecanum_sideways.yaml")
    robot = p.robot.replace(battery_voltage_V=12.5, battery_resistance_ohm=0.25)
    q = p.replace(robot=robot)
    r = solve(q)
    v = plan_view(q, r)
    E, w = np.asarray(v["voltages_V"]), np.asarray(v["wheel_speeds_rad_s"])
    n_gear, k_E, R = robot.gear_ratio, robot.back_emf_V_s_rad, robot.resistance_ohm
    P = (E * (E - k_E * n_gear * w) / R).sum(axis=1)
    bus = (12.5 + np.sqrt(12.5**2 - 4 * 0.25 * P)) / 2
    assert np.asarray(v["voltage_limit_V"]) == pytest.approx(np.minimum(robot.voltage_max_V, bus), abs=1e-4)
    assert min(v["voltage_limit_V"]) < robot.voltage_max_V - 0.05       # it sags
