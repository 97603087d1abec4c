"""Mecanum wheels (rollers at any angle): the kinematics against the textbook form, the EOM against the
issue's equations solved here as one linear system, Newton's law and the power balance with rollers,
the equivalence with an omni robot of wheel radius ``r cos(roller)``, the no-slip cone against an LP,
and the robot file's errors."""

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from planner.cones.cones import no_slip_cone, velocity_cone
from planner.errors import ModelError
from planner.problem import load_robot
from planner.robot.model import TWIST, Robot, Wheel
from tests._loads import traction_caps
from tests._yaml_helpers import assert_robot_file_error
from tests.conftest import ROOT

S = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
MECANUM = ROOT / "models" / "mecanum_4wheel.yaml"


def corner_robot(lx: float, ly: float, rollers=(-45.0, 45.0, -45.0, 45.0), **kw) -> Robot:
    """Wheels at the corners FL (lx, ly), RL (-lx, ly), RR (-lx, -ly), FR (lx, -ly), driving along x."""
    corners = [(lx, ly), (-lx, ly), (-lx, -ly), (lx, -ly)]
    wheels = tuple(Wheel(math.degrees(math.atan2(y, x)), math.hypot(x, y), 0.0, g)
                   for (x, y), g in zip(corners, rollers, strict=True))
    fields = dict(mass_kg=8.0, inertia_kg_m2=0.2, wheel_radius_m=0.05, wheel_inertia_kg_m2=2e-4,
                  wheel_damping_N_m_s=1e-4, motor_inertia_kg_m2=4e-6, motor_damping_N_m_s=3e-6, gear_ratio=19.2,
                  resistance_ohm=1.3, torque_constant_N_m_A=0.0135, back_emf_V_s_rad=0.0186, voltage_max_V=12.0,
                  friction=0.7, wheels=wheels, name="corners")
    fields.update(kw)
    return Robot(**fields)


def random_roller_robot(seed: int) -> Robot:
    """N = 3..6 wheels at random places, drive directions and roller angles in (-60, 60) deg."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 7))
    while True:
        angles = np.sort(rng.uniform(0, 360, n))
        wheels = tuple(Wheel(float(a), float(rng.uniform(0.08, 0.3)), float(rng.uniform(0, 360)),
                             float(rng.uniform(-60, 60))) for a in angles)
        try:
            return corner_robot(1, 1).replace(wheels=wheels, mass_kg=float(rng.uniform(2, 15)),
                                              wheel_damping_N_m_s=float(rng.uniform(0, 1e-3)))
        except ModelError:
            continue


def roller_geometry(robot: Robot):
    """``(a (N, 2), gamma (N,), p (N, 2))`` from the wheels' angles, written here from scratch."""
    a, g, p = [], [], []
    for w in robot.wheels:
        t = math.radians(w.drive_deg + w.roller_deg)
        a.append([math.cos(t), math.sin(t)])
        g.append(math.radians(w.roller_deg))
        q = math.radians(w.angle_deg)
        p.append([w.distance_m * math.cos(q), w.distance_m * math.sin(q)])
    return np.array(a), np.array(g), np.array(p)


def issue_eom(robot: Robot, v, E):
    """``(vdot, T)`` from the issue's equations, solved as one linear system in ``(vdot, T)``:
    ``r cos g_i w_i = a_i . (v + omega x p_i)``; ``J_w wdot_i + c_w w_i = n kM/R (E_i - kE n w_i) - r cos g_i T_i``;
    ``M (vdot + omega S v) = sum_i T_i (a_i, p_i x a_i)``."""
    a, g, p = roller_geometry(robot)
    N, r, n = robot.wheel_count, robot.wheel_radius_m, robot.gear_ratio
    Jw = robot.wheel_inertia_kg_m2 + n**2 * robot.motor_inertia_kg_m2
    cw = robot.wheel_damping_N_m_s + n**2 * robot.motor_damping_N_m_s
    k = n * robot.torque_constant_N_m_A / robot.resistance_ohm
    # a_i . (v + omega x p_i) = (a_x, a_y, p_x a_y - p_y a_x) . v
    A = np.column_stack([a[:, 0], a[:, 1], p[:, 0] * a[:, 1] - p[:, 1] * a[:, 0]])
    W = A / (r * np.cos(g))[:, None]          # w = W v
    M = np.diag([robot.mass_kg, robot.mass_kg, robot.inertia_kg_m2])
    w = W @ v
    K = np.block([[Jw * W, (r * np.cos(g))[:, None] * np.eye(N)], [M, -A.T]])
    rhs = np.concatenate([k * (E - robot.back_emf_V_s_rad * n * w) - cw * w, -v[2] * M @ S @ v])
    z = np.linalg.solve(K, rhs)
    return z[:3], z[3:], w, A


def test_kinematics_is_the_textbook_mecanum_form():
    lx, ly, r = 0.17, 0.21, 0.05
    robot = corner_robot(lx, ly, wheel_radius_m=r)
    rng = np.random.default_rng(0)
    for v in rng.normal(size=(20, 3)):
        vx, vy, om = v
        textbook = np.array([vx - vy - (lx + ly) * om, vx + vy - (lx + ly) * om,   # FL, RL
                             vx - vy + (lx + ly) * om, vx + vy + (lx + ly) * om]) / r  # RR, FR
        np.testing.assert_allclose(robot.wheel_speeds(v), textbook, rtol=1e-12, atol=1e-12)
    # the shipped robot file is written the same way
    shipped = load_robot(MECANUM)
    L = 0.168 + 0.200      # the file's lx + ly [m]
    np.testing.assert_allclose(shipped.J, [[1, -1, -L], [1, 1, -L], [1, -1, L], [1, 1, L]], atol=2e-4)


@pytest.mark.parametrize("seed", range(6))
def test_eom_newton_and_power_balance_with_rollers(seed):
    robot = random_roller_robot(seed)
    rng = np.random.default_rng(seed + 100)
    n, k = robot.gear_ratio, robot.gear_ratio * robot.torque_constant_N_m_A / robot.resistance_ohm
    for _ in range(8):
        v = 0.7 * velocity_cone(robot).ray(rng.normal(size=3))
        E = rng.uniform(-1, 1, robot.wheel_count) * robot.voltage_max_V
        state = np.concatenate([rng.uniform(-2, 2, 3), v])
        vdot, T = robot.f(state, E)[TWIST], robot.traction_from_controls(state, E)
        vdot_ref, T_ref, w, A = issue_eom(robot, v, E)
        np.testing.assert_allclose(vdot, vdot_ref, rtol=0, atol=1e-9 * np.abs(vdot_ref).max())
        np.testing.assert_allclose(T, T_ref, rtol=0, atol=1e-9 * np.abs(T_ref).max())
        np.testing.assert_allclose(robot.wheel_speeds(v), w, rtol=1e-12, atol=1e-12)
        # Newton: the ground's forces along the roller axes, summed with their moments
        M = np.diag([robot.mass_kg, robot.mass_kg, robot.inertia_kg_m2])
        np.testing.assert_allclose(M @ (vdot + v[2] * S @ v), A.T @ T, rtol=0, atol=1e-9 * np.abs(A.T @ T).max())
        # power: d/dt KE = motor power at the axles - damping; the traction does no work on a rolling wheel
        h = 1e-5
        dKE = (robot.kinetic_energy_J(v + h * vdot) - robot.kinetic_energy_J(v - h * vdot)) / (2 * h)
        cw = robot.wheel_damping_N_m_s + n**2 * robot.motor_damping_N_m_s
        power = np.sum(k * (E - robot.back_emf_V_s_rad * n * w) * w) - cw * np.sum(w**2)
        assert dKE == pytest.approx(power, rel=1e-7, abs=1e-10 * np.sum(np.abs(k * E * w)))
        # the contact point's velocity along the roller axis is the wheel's rim speed times cos(roller)
        a, g, p = roller_geometry(robot)
        contact = np.column_stack([v[0] - v[2] * p[:, 1], v[1] + v[2] * p[:, 0]])
        np.testing.assert_allclose(np.sum(a * contact, axis=1), robot.wheel_radius_m * np.cos(g) * w,
                                   rtol=0, atol=1e-12)


def test_a_mecanum_robot_is_an_omni_robot_of_radius_r_cos_roller():
    """Rollers at +-g on every wheel: the same EOM as omni wheels driving along the roller axes with a
    wheel radius r cos g (the torque balance's r cos g T and the kinematics' r cos g w are the same)."""
    robot = corner_robot(0.17, 0.21, rollers=(-30.0, 30.0, -30.0, 30.0))
    along_rollers = tuple(Wheel(w.angle_deg, w.distance_m, w.drive_deg + w.roller_deg) for w in robot.wheels)
    omni = robot.replace(wheel_radius_m=robot.wheel_radius_m * math.cos(math.radians(30)), wheels=along_rollers,
                         body_radius_m=robot.footprint_radius_m)
    rng = np.random.default_rng(3)
    for _ in range(10):
        state = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3)])
        E = rng.uniform(-12, 12, 4)
        np.testing.assert_allclose(robot.f(state, E), omni.f(state, E), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(robot.traction_from_controls(state, E), omni.traction_from_controls(state, E),
                                   rtol=1e-12, atol=1e-10)
    assert robot.wheel_speed_limit_rad_s == pytest.approx(omni.wheel_speed_limit_rad_s)


def max_traction_use(robot: Robot, a_body) -> float:
    """``min over T with sum_i T_i (a_i, p_i x a_i) = M a`` of ``max_i |T_i| / (mu N_i)`` (an LP; the
    static loads ``N_i`` from tests/_loads.py)."""
    a, g, p = roller_geometry(robot)
    A = np.column_stack([a[:, 0], a[:, 1], p[:, 0] * a[:, 1] - p[:, 1] * a[:, 0]])
    N, cap = robot.wheel_count, traction_caps(robot)[:, None]
    F = np.diag([robot.mass_kg, robot.mass_kg, robot.inertia_kg_m2]) @ a_body
    c = np.r_[np.zeros(N), 1.0]                             # variables (T, s): minimise s
    A_ub = np.block([[np.eye(N), -cap], [-np.eye(N), -cap]])
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(2 * N), A_eq=np.hstack([A.T, np.zeros((3, 1))]), b_eq=F,
                  bounds=[(None, None)] * N + [(0, None)], method="highs")
    assert res.status == 0
    return float(res.x[-1])


@pytest.mark.parametrize("seed", range(4))
def test_no_slip_cone_with_rollers_against_an_lp(seed):
    robot = random_roller_robot(seed + 20)
    cone = no_slip_cone(robot)
    rng = np.random.default_rng(seed)
    for d in rng.normal(size=(15, 3)) * np.array([3.0, 3.0, 20.0]):
        assert cone.ratio(d) == pytest.approx(max_traction_use(robot, d), rel=1e-6, abs=1e-9)


def test_sideways_is_slower_than_forward_on_mecanum_and_the_same_on_omni_by_symmetry():
    """The Velocity Cone of the textbook mecanum layout: forward and sideways both reach r u (|vx +- vy| <= r u);
    a 45 deg diagonal only r u / sqrt 2; the cone's rows are J / (r u)."""
    robot = corner_robot(0.17, 0.21)
    ru = robot.wheel_radius_m * robot.wheel_speed_limit_rad_s
    cone = velocity_cone(robot)
    for direction, speed in (((1, 0, 0), ru), ((0, 1, 0), ru), ((1, 1, 0), ru / math.sqrt(2))):
        np.testing.assert_allclose(np.linalg.norm(cone.ray(np.array(direction, float))), speed, rtol=1e-9)


@pytest.mark.parametrize("rollers, words", [
    ((-45.0, -45.0, -45.0, -45.0), ["rank 2 < 3"]),     # every roller the same way: no strafing direction
    ((45.0, 45.0, 45.0, 45.0), ["rank 2 < 3"]),
])
def test_layouts_with_rollers_that_cannot_drive_are_rejected(rollers, words):
    with pytest.raises(ModelError) as info:
        corner_robot(0.17, 0.21, rollers=rollers)
    for w in words:
        assert w in str(info.value)


@pytest.mark.parametrize("roller", [90.0, -90.0, 120.0, float("nan")])
def test_roller_angle_out_of_range_is_a_model_error(roller):
    with pytest.raises(ModelError, match="roller_deg"):
        Wheel(0.0, 0.1, 90.0, roller)


@pytest.mark.parametrize("roller, words", [("90", ["less than 90"]), ("-90", ["greater than -90"]),
                                           ("-135", ["greater than -90"]), (".nan", ["finite"])])
def test_robot_file_roller_errors_name_the_key(tmp_path, roller, words):
    assert_robot_file_error(tmp_path, MECANUM, "drive_deg: 0, roller_deg: 45}    # rear left",
                            f"drive_deg: 0, roller_deg: {roller}}}    # rear left", "wheels[1].roller_deg", words)


def test_a_zero_roller_angle_is_the_omni_wheel():
    """roller_deg 0 (the default): the force acts along the drive direction and J is the omni robot's
    ``(cos d, sin d, rho sin(d - alpha))`` row, from the angles."""
    rng = np.random.default_rng(5)
    wheels = tuple(Wheel(float(a), float(rng.uniform(0.05, 0.2)), float(rng.uniform(0, 360)))
                   for a in (10.0, 130.0, 250.0))
    assert wheels[0] == Wheel(wheels[0].angle_deg, wheels[0].distance_m, wheels[0].drive_deg, 0.0)
    robot = corner_robot(1, 1).replace(wheels=wheels)
    rows = [[math.cos(math.radians(w.drive_deg)), math.sin(math.radians(w.drive_deg)),
             w.distance_m * math.sin(math.radians(w.drive_deg - w.angle_deg))] for w in wheels]
    np.testing.assert_allclose(robot.J, rows, atol=1e-14)
    np.testing.assert_array_equal(robot.roller_cos, np.ones(3))
    state = np.concatenate([np.zeros(3), [0.3, -0.2, 1.0]])
    _, T_ref, _, _ = issue_eom(robot, state[TWIST], np.array([3.0, -5.0, 7.0]))
    np.testing.assert_allclose(robot.traction_from_controls(state, [3.0, -5.0, 7.0]), T_ref, rtol=1e-10)
