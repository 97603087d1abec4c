"""The independent reference (:mod:`planner.runs.field_reference`) on robots that are not in the repository,
with issue 27's limits: mecanum rollers, a current-limited driver, a sagging battery, load transfer.

The reference writes those limits itself, at every RK4 point: the traction from each wheel's torque
balance along the roller axis, the loads from their own KKT solve, the bus through an auxiliary
variable. Checked here: those pieces against the robot's physics and tests/_loads.py, then four
hidden robots planned with ``solve`` (verified) and re-solved by the reference from the plan (a local
comparison): durations within 2 %, and each robot's new limit active in the reference's own solution
(within 1 % of its bound somewhere), so that a reference without it would not agree by construction.
"""

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from planner.problem.frozen import BoundaryState, load_problem, load_robot
from planner.runs.field_reference import reference_solve
from planner.runs.reference_robot import _load_split, _RobotLimits, _wheel_terms
from planner.solve.api import solve
from tests._loads import loads
from tests.conftest import ROOT

NO_MARGINS = load_problem(ROOT / "problems" / "mecanum_sideways.yaml").settings.margins


def _model(name):
    return load_robot(ROOT / "models" / f"{name}.yaml")


#: name -> (model, Robot.replace changes, start pose, goal pose, margins, the limits that must bind)
HIDDEN = {
    "mecanum_2p5A": ("mecanum_4wheel", {"current_max_A": 2.5},
                     (0.0, 0.0, 0.0), (1.2, 0.9, 0.8), {}, ("current",)),
    "omni4_sagging_battery": ("ssl_4wheel", {"battery_voltage_V": 14.8, "battery_resistance_ohm": 1.0},
                              (-1.5, 0.0, 0.0), (1.5, 0.5, 0.0), {}, ("bus_voltage",)),
    "tall_uneven3": ("uneven_3wheel", {"com_height_m": 0.06, "tip_margin": 0.2, "friction": 0.5},
                     (-0.6, 0.0, 0.0), (0.6, 0.3, 0.0), {}, ("normal_load", "traction")),
    "mecanum_everything": ("mecanum_4wheel", {"current_max_A": 4.0, "battery_voltage_V": 12.6,
                                              "battery_resistance_ohm": 0.3, "battery_current_max_A": 9.0,
                                              "com_height_m": 0.3, "tip_margin": 0.3},
                           (0.0, 0.0, 0.0), (2.0, -0.6, 1.2), {"current": 0.05, "friction": 0.05, "voltage": 0.02},
                           ("current", "normal_load", "bus_voltage", "battery_current", "traction")),
}


def hidden_problem(name):
    model, changes, start, goal, margins, _ = HIDDEN[name]
    base = load_problem(ROOT / "problems" / "mecanum_sideways.yaml")
    robot = _model(model).replace(name=f"hidden {name}", **changes)
    rest = (0.0, 0.0, 0.0)
    settings = dataclasses.replace(base.settings, margins=dataclasses.replace(base.settings.margins, **margins))
    return base.replace(robot=robot, name=name, start=BoundaryState(pose=start, velocity=rest),
                        goal=BoundaryState(pose=goal, velocity=rest), settings=settings)


def _terms(robot, x, e):
    out = _wheel_terms(robot, _RobotLimits.of(robot, NO_MARGINS), ca.DM(x), ca.DM(e))
    return {k: np.asarray(v, float).ravel() for k, v in out.items()}


def test_reference_loads_are_the_kkt_loads():
    """The reference's load split (its own closed form of the KKT system) against tests/_loads.py's KKT
    solve, for three wheels (exact), four omni and four mecanum wheels (least norm), at rest and
    accelerating; and the SSL robot's documented static loads (6.77 N front, 5.49 N rear)."""
    rng = np.random.default_rng(3)
    for name, h in (("uneven_3wheel", 0.06), ("ssl_4wheel", 0.08), ("mecanum_4wheel", 0.3)):
        robot = _model(name).replace(com_height_m=h)
        static, gain = _load_split(robot)
        for a in [np.zeros(2)] + [rng.uniform(-4, 4, 2) for _ in range(3)]:
            assert static + gain @ a == pytest.approx(loads(robot, a), abs=1e-10)
    static, _ = _load_split(_model("ssl_4wheel"))
    assert static == pytest.approx([6.77, 5.49, 5.49, 6.77], abs=5e-3)


def test_reference_traction_is_the_ground_force_along_the_rollers():
    """Mecanum rollers at +-45 deg and at +-30 deg: the reference's traction (each wheel's torque balance,
    its own wheel map, the lever r cos(g)) is the robot's traction function, and those forces along the
    roller axes a_i (written here from the wheels' angles) give the body M (vdot + omega S v); its
    currents are (E - k_E n w) / R."""
    rng = np.random.default_rng(7)
    for g in (45.0, 30.0):
        robot = _model("mecanum_4wheel").replace(roller_deg=g)
        M = np.diag([robot.mass_kg, robot.mass_kg, robot.inertia_kg_m2])
        a = np.array([[math.cos(math.radians(w.drive_deg + w.roller_deg)),
                       math.sin(math.radians(w.drive_deg + w.roller_deg))] for w in robot.wheels])
        p = np.array([[w.distance_m * math.cos(math.radians(w.angle_deg)),
                       w.distance_m * math.sin(math.radians(w.angle_deg))] for w in robot.wheels])
        for _ in range(4):
            x = np.r_[rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 2), rng.uniform(-2, 2)]
            e = rng.uniform(-12, 12, 4)
            t = _terms(robot, x, e)
            assert t["traction"] == pytest.approx(np.asarray(robot.traction_function(x, e)).ravel(), rel=1e-9, abs=1e-9)
            v, vdot = x[3:], np.asarray(robot.dynamics(x, e)).ravel()[3:]
            body = M @ (vdot + v[2] * np.array([-v[1], v[0], 0.0]))
            forces = np.array([t["traction"] @ a[:, 0], t["traction"] @ a[:, 1],
                               t["traction"] @ (p[:, 0] * a[:, 1] - p[:, 1] * a[:, 0])])
            assert forces == pytest.approx(body, rel=1e-9, abs=1e-9)
            assert t["current"] == pytest.approx(robot.motor_currents_A(t["w"], e), rel=1e-12, abs=1e-12)


def test_reference_wheel_speed_limit_is_the_no_load_speed_of_the_supply():
    """The reference's wheel-speed limit is the no-load speed of min(V, e): lowered by a battery below e,
    not raised by one above it (the robot's own property as the independent figure)."""
    robot = _model("ssl_4wheel")
    for V in (14.8, 30.0):
        r = robot.replace(battery_voltage_V=V, battery_resistance_ohm=0.5)
        assert _RobotLimits.of(r, NO_MARGINS).w_max == pytest.approx(r.wheel_speed_limit_rad_s, rel=1e-12)
    assert (_RobotLimits.of(robot.replace(battery_voltage_V=14.8), NO_MARGINS).w_max
            == pytest.approx(robot.wheel_speed_limit_rad_s * 14.8 / 24.0, rel=1e-12))


@pytest.mark.slow
@pytest.mark.parametrize("name", list(HIDDEN))
def test_hidden_robot_agrees_with_the_reference_and_its_new_limit_binds(name):
    """The planner's verified duration within 2 % of the reference's (40 shooting intervals, 4 RK4 steps
    each, warm from the plan with a small initial barrier so IPOPT stays in the plan's basin); every limit
    the reference imposed holds at its RK4 points, and the robot's new ones are active there."""
    p = hidden_problem(name)
    plan = solve(p)
    assert plan.verified, plan.describe()
    ref = reference_solve(p, plan, intervals=40, ipopt={"mu_init": 1e-3})
    assert ref.converged, ref.status
    diff = plan.duration_s / ref.duration_s - 1.0
    assert abs(diff) < 0.02, f"{name}: planner {plan.duration_s:.4f} s, reference {ref.duration_s:.4f} s ({diff:+.2%})"
    assert max(ref.limit_use.values()) <= 1.0 + 1e-6, ref.limit_use
    for limit in HIDDEN[name][-1]:
        assert ref.limit_use[limit] >= 0.99, (limit, ref.limit_use)
