"""Property-based tests (hypothesis): model invariants over random physical robots and states,
and planner properties over random feasible problems.

CI runs a few examples of each (``deadline=None``, fixed seeds for the planner); the ``long``
marker (``pytest -m long``) runs many more.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from planner.check.verdict import Tolerances
from planner.cones.cones import dynamics_cone, no_slip_cone, velocity_cone
from planner.errors import InfeasibleProblem, ModelError
from planner.field.problem_baseline import cubic_at_limits
from planner.ocp.transcription import Collocation
from planner.problem.frozen import BoundaryState, Problem, load_robot
from planner.robot.model import Robot, Wheel, check_wheel_layout, to_body, to_world, wheel_jacobian
from planner.solve.api import relaxation_lower_bound, solve
from tests._loads import traction_caps
from tests.conftest import MODEL

MODEL_SETTINGS = settings(max_examples=40, deadline=None)
MODEL_SETTINGS_LONG = settings(max_examples=1000, deadline=None)
MESH = Collocation(20, 3)

# ------------------------------------------------------------------------------ strategies


def _log_uniform(lo, hi):
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


@st.composite
def wheel_layouts(draw, L):
    """3 to 6 wheels at random angles and distances (around ``L``), drive directions tilted from tangential."""
    n = draw(st.integers(3, 6))
    angles = sorted(draw(st.lists(st.floats(0, 360), min_size=n, max_size=n, unique=True)))
    assume(min(np.diff(angles + [angles[0] + 360])) > 20)     # wheels apart from each other
    wheels = tuple(Wheel(a, L * draw(st.floats(0.6, 1.4)), a + 90 + draw(st.floats(-40, 40))) for a in angles)
    try:
        check_wheel_layout(wheels)
    except ModelError:
        assume(False)
    J = wheel_jacobian(wheels)
    s = np.linalg.svd(J / np.linalg.norm(J, axis=0), compute_uv=False)
    assume(s[-1] > 0.05 * s[0])                               # not nearly singular
    return wheels


@st.composite
def robots(draw):
    """Random but physical robots: every parameter positive (or >= 0) within a wide range, 3 to 6 wheels,
    standing on their wheels (every static load > 0: the centre of mass inside the contact points)."""
    m = draw(_log_uniform(0.3, 80.0))
    L = draw(_log_uniform(0.03, 0.5))
    paper = draw(st.booleans())
    try:
        return _robot(draw, m, L, paper)
    except ModelError:
        assume(False)


def _robot(draw, m, L, paper):
    return Robot(
        mass_kg=m, inertia_kg_m2=draw(st.floats(0.1, 1.0)) * m * L**2, wheel_distance_m=L,
        wheels=() if paper else draw(wheel_layouts(L)),
        wheel_radius_m=draw(_log_uniform(0.005, 0.15)),
        wheel_inertia_kg_m2=draw(st.one_of(st.just(0.0), _log_uniform(1e-7, 1e-2))),
        wheel_damping_N_m_s=draw(st.one_of(st.just(0.0), _log_uniform(1e-8, 1e-2))),
        motor_inertia_kg_m2=draw(st.one_of(st.just(0.0), _log_uniform(1e-9, 1e-4))),
        motor_damping_N_m_s=draw(st.one_of(st.just(0.0), _log_uniform(1e-9, 1e-4))),
        gear_ratio=draw(_log_uniform(1.0, 100.0)), resistance_ohm=draw(_log_uniform(0.1, 50.0)),
        torque_constant_N_m_A=draw(_log_uniform(1e-3, 0.5)), back_emf_V_s_rad=draw(_log_uniform(1e-3, 0.5)),
        voltage_max_V=draw(_log_uniform(3.0, 60.0)), friction=draw(st.floats(0.02, 2.0)),
        gravity_m_s2=draw(st.sampled_from([9.81, 1.62, 3.71])),
        wheel_speed_max_rad_s=draw(st.one_of(st.none(), _log_uniform(5.0, 500.0))),
    )


def vec3(scale=1.0):
    return st.lists(st.floats(-scale, scale), min_size=3, max_size=3).map(np.array)


def _speeds(robot):
    """A body velocity scale: translation [m/s] and rotation [rad/s] at which a wheel reaches ``u``."""
    ru = robot.wheel_radius_m * robot.wheel_speed_limit_rad_s
    return np.array([ru, ru, ru / max(w.distance_m for w in robot.wheels)])


# ------------------------------------------------------------------------- model invariants

def _kinematics_round_trip(robot, v_unit, phi):
    vb = 1.5 * _speeds(robot) * v_unit
    w = robot.wheel_speeds(vb)
    np.testing.assert_allclose(robot.body_velocity(w), vb, rtol=1e-9, atol=1e-9 * float(np.abs(vb).max() + 1e-12))
    vw = to_world(phi, vb)
    np.testing.assert_allclose(to_body(phi, vw), vb, rtol=1e-9, atol=1e-12)
    # the rotation changes neither the speed nor the turning rate
    assert math.hypot(*vw[:2]) == pytest.approx(math.hypot(*vb[:2]), rel=1e-12, abs=1e-15)
    assert vw[2] == pytest.approx(vb[2], rel=1e-12, abs=1e-15)
    # rolling: each wheel's rim speed is the contact point's velocity (v + omega x p) along its drive direction
    r = robot.wheel_radius_m
    for i, wheel in enumerate(robot.wheels):
        p, d = wheel.position_m, wheel.direction
        contact = vb[:2] + vb[2] * np.array([-p[1], p[0]])
        assert r * w[i] == pytest.approx(float(contact @ d), rel=1e-9, abs=1e-9 * r * robot.wheel_speed_limit_rad_s)


def _newton(robot, v_unit, E_unit, phi):
    """Traction of the EOM against Newton's law on the body, with a_world by finite differences."""
    v = v_unit * _speeds(robot)
    E = robot.voltage_max_V * np.resize(E_unit, robot.wheel_count)
    state = np.concatenate([[0.0, 0.0, phi], v])
    dv = robot.f(state, E)[3:]
    T = robot.traction_from_controls(state, E)

    def world_velocity(t):
        p = phi + v[2] * t + 0.5 * dv[2] * t * t
        c, s = math.cos(p), math.sin(p)
        vb = v + dv * t
        return np.array([c * vb[0] - s * vb[1], s * vb[0] + c * vb[1], vb[2]])

    h = 1e-5 / (1.0 + abs(v[2]) + math.sqrt(abs(dv[2])))  # truncation error ~ (h phidot)^2
    a_world = (world_velocity(h) - world_velocity(-h)) / (2 * h)
    c, s = math.cos(phi), math.sin(phi)
    F_body = robot.J.T @ T  # eq. (1): body force and torque from the N tractions
    F_world = np.array([c * F_body[0] - s * F_body[1], s * F_body[0] + c * F_body[1], F_body[2]])
    M = np.array([robot.mass_kg, robot.mass_kg, robot.inertia_kg_m2])
    atol = 1e-6 * float(np.abs(M * a_world).max()) + M.max() * (1e-13 * float(np.abs(v).max()) / h + 1e-12)
    np.testing.assert_allclose(F_world, M * a_world, rtol=1e-5, atol=atol)
    # each wheel: J_w wdot + c_w w = n kM/R (E - kE n w) - r T (the torque balance at its axle)
    n, r = robot.gear_ratio, robot.wheel_radius_m
    w, wdot = robot.J @ v / r, robot.J @ dv / r
    Jw = robot.wheel_inertia_kg_m2 + n**2 * robot.motor_inertia_kg_m2
    cw = robot.wheel_damping_N_m_s + n**2 * robot.motor_damping_N_m_s
    drive = n * robot.torque_constant_N_m_A / robot.resistance_ohm * (E - robot.back_emf_V_s_rad * n * w)
    gross = np.abs(drive) + np.abs(Jw * wdot) + np.abs(cw * w) + np.abs(r * T)
    np.testing.assert_allclose(Jw * wdot + cw * w, drive - r * T, rtol=0, atol=1e-9 * gross.max() + 1e-15)


def _power_balance(robot, v_unit, E_unit):
    """Sum of motor-shaft power = damping losses + d/dt KE, from the EOM's own accelerations."""
    n = robot.gear_ratio
    v = 1.2 * _speeds(robot) * v_unit
    E = robot.voltage_max_V * np.resize(E_unit, robot.wheel_count)
    state = np.concatenate([[0.0, 0.0, 0.0], v])
    dv = robot.f(state, E)[3:]
    r = robot.wheel_radius_m
    w, wdot = robot.J @ v / r, robot.J @ dv / r
    tau_m = (E - robot.back_emf_V_s_rad * n * w) * robot.torque_constant_N_m_A / robot.resistance_ohm
    p_shaft = float(np.sum(tau_m * n * w))
    losses = float(np.sum(robot.motor_damping_N_m_s * (n * w) ** 2 + robot.wheel_damping_N_m_s * w**2))
    # d/dt KE derived here: body (m |v|^2 + J phidot^2)/2 in the body frame, wheels J_L w^2/2, rotors J_m (n w)^2/2
    dke = (robot.mass_kg * (v[0] * dv[0] + v[1] * dv[1]) + robot.inertia_kg_m2 * v[2] * dv[2]
           + (robot.wheel_inertia_kg_m2 + robot.motor_inertia_kg_m2 * n**2) * float(w @ wdot))
    gross = (robot.mass_kg * (abs(v[0] * dv[0]) + abs(v[1] * dv[1])) + robot.inertia_kg_m2 * abs(v[2] * dv[2])
             + robot.mass_kg * abs(v[2]) * float(np.hypot(v[0], v[1])) * float(np.abs(v).max())
             + float(np.abs(tau_m * n * w).sum()) + abs(losses)
             + (robot.wheel_inertia_kg_m2 + robot.motor_inertia_kg_m2 * n**2) * float(np.abs(w) @ np.abs(wdot)))
    assert p_shaft == pytest.approx(losses + dke, rel=1e-7, abs=1e-8 * max(gross, 1e-12))
    # and the model's own kinetic energy changes at that rate along the flow (KE is quadratic in v,
    # so a central difference with a large step is exact up to round-off)
    if not np.any(dv):
        return
    eps = 0.1 * max(float(np.abs(v).max()), 1e-9) / float(np.abs(dv).max())
    ke_plus, ke_minus = robot.kinetic_energy_J(v + eps * dv), robot.kinetic_energy_J(v - eps * dv)
    dke_fd = (ke_plus - ke_minus) / (2 * eps)
    assert dke_fd == pytest.approx(dke, rel=1e-7, abs=1e-9 * gross + 1e-13 * (ke_plus + ke_minus) / eps)


def _cone_is_image_of_cube(robot, x_unit, v_unit, phi):
    """A point is in a cone iff its actuators (wheel speeds, voltages, tractions) can stay within limits."""
    u = robot.wheel_speed_limit_rad_s
    scale = _speeds(robot)
    cases = []
    # velocity cone over v_body: the wheel speeds |w_i| <= u
    vc = velocity_cone(robot)
    x = 1.6 * scale * x_unit
    cases.append((vc, x, np.abs(robot.wheel_speeds(x)).max() / u, 1e-9))
    # no-slip cone over R^T a_world: the least max |T_i| / limit with J^T T = M a (an LP)
    nc = no_slip_cone(robot)
    a = 1.6 * robot.friction * robot.gravity_m_s2 * x_unit * np.array([1.0, 1.0, 1.0 / robot.wheels[0].distance_m])
    cases.append((nc, a, _least_max_traction(robot, a) / robot.traction_limit_N, 1e-6))   # HiGHS: ~1e-7 absolute
    if robot.wheel_count == 3:
        # dynamics cone at a moving state over d/dt v_body: the voltages |E_i| <= e (inverse dynamics, unique)
        v = 0.9 * scale * v_unit
        dc = dynamics_cone(robot, v)
        span = float(np.abs(dc.vertices - dc.offset).max())
        d = dc.offset + 1.6 * span * x_unit
        # at speed the back-EMF voltages are large and cancel: round-off is relative to them
        tol = 1e-9 * (1.0 + float(np.abs(robot.voltages(v, np.zeros(3))).max()) / robot.voltage_max_V)
        cases.append((dc, d, np.abs(robot.voltages(v, d)).max() / robot.voltage_max_V, tol))
    for cone, point, preimage_ratio, tol in cases:
        assume(abs(preimage_ratio - 1.0) > 100 * tol)
        inside = bool(preimage_ratio < 1.0)
        assert bool(cone.contains(point)) is inside, cone.name
        A, b = cone.inequalities()
        assert bool(np.all(A @ point <= b)) is inside, cone.name
        assert float(cone.ratio(point)) == pytest.approx(preimage_ratio, rel=1e-6, abs=tol)
    # the rotation-invariant cones the paper plans with lie inside their polytopes
    for cone, point, preimage_ratio, _ in cases[:2]:
        if cone.invariant.margin(point) > 1e-9:
            assert preimage_ratio <= 1.0 + 1e-9, cone.name


def _least_max_traction(robot, a_body):
    """min t s.t. J^T T = M a, |T_i| <= t mu N_i / (mu m g / N) (each wheel's static load, written in
    tests/_loads.py): scipy's LP, independent of the cone's own algebra."""
    N = robot.wheel_count
    c = np.zeros(N + 1)
    c[-1] = 1.0
    A_eq = np.hstack([robot.J.T, np.zeros((3, 1))])
    share = (traction_caps(robot) / robot.traction_limit_N)[:, None]
    A_ub = np.vstack([np.hstack([np.eye(N), -share]), np.hstack([-np.eye(N), -share])])
    # in units of the traction limit, so that the LP's absolute tolerances are relative to the ratio
    limit = robot.traction_limit_N
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(2 * N), A_eq=A_eq, b_eq=robot.mass_matrix @ a_body / limit,
                  bounds=[(None, None)] * N + [(0, None)], method="highs")
    assert res.status == 0
    return float(res.x[-1]) * limit


_MODEL_PROPERTIES = {
    "kinematics_round_trip": (_kinematics_round_trip, (robots(), vec3(), st.floats(-10, 10))),
    "traction_is_newtons_law": (_newton, (robots(), vec3(), vec3(), st.floats(-10, 10))),
    "power_balance": (_power_balance, (robots(), vec3(), vec3())),
    "cone_is_image_of_cube": (_cone_is_image_of_cube, (robots(), vec3(), vec3(), st.floats(-4, 4))),
}


def _make(fn, strategies, conf):
    return conf(given(*strategies)(fn))


for _name, (_fn, _strategies) in _MODEL_PROPERTIES.items():
    globals()[f"test_{_name}"] = _make(_fn, _strategies, MODEL_SETTINGS)
    globals()[f"test_{_name}_long"] = pytest.mark.long(_make(_fn, _strategies, MODEL_SETTINGS_LONG))


def test_robots_strategy_builds_robots_that_can_be_false():
    """The strategies themselves: a non-physical value is refused by Robot (the properties above
    only ever see physical robots)."""
    base = load_robot(MODEL)
    for field, bad in (("mass_kg", 0.0), ("friction", 2.5), ("gear_ratio", -1.0), ("resistance_ohm", math.inf)):
        with pytest.raises(Exception, match=field.split("_")[0]):
            base.replace(**{field: bad})


# -------------------------------------------------------------------------- planner properties

ROBOT = load_robot(MODEL)
D_V = velocity_cone(ROBOT).translational_max
D_A = no_slip_cone(ROBOT).translational_max
TOL = Tolerances()


@st.composite
def feasible_problems(draw, rotate: bool):
    """Start and goal in a 3 m square, at least 0.3 m apart, speeds up to half the Velocity
    Cone's D' in any direction (inside every cone at any heading); with ``rotate`` the goal
    heading may differ from the start's by up to 1.5 rad."""
    xy = st.floats(-1.5, 1.5)
    p0 = (draw(xy), draw(xy))
    p1 = (draw(xy), draw(xy))
    assume(math.hypot(p1[0] - p0[0], p1[1] - p0[1]) >= 0.3)
    phi0 = draw(st.floats(-math.pi, math.pi))
    phi1 = phi0 + (draw(st.floats(-1.5, 1.5)) if rotate else 0.0)

    def velocity():
        s, h = draw(st.floats(0.0, 0.5 * D_V)), draw(st.floats(-math.pi, math.pi))
        return (s * math.cos(h), s * math.sin(h), 0.0)

    return Problem(name="hypothesis", robot=ROBOT, start=BoundaryState((*p0, phi0), velocity()),
                   goal=BoundaryState((*p1, phi1), velocity()))


def _solve_or_reason(problem):
    try:
        return solve(problem, method=MESH, starts=1, refine=False)
    except InfeasibleProblem as exc:
        assert str(exc).strip(), "an InfeasibleProblem without a message"
        return None


def _assert_verified_figures(r):
    c = r.check
    assert c.verified and not c.reasons
    for name in c.checked_limits:
        assert getattr(c, f"max_{name}_ratio") <= TOL.ratio, name
    assert c.goal_position_error_m <= TOL.position_m
    assert c.goal_phi_error_rad <= TOL.phi_rad
    assert c.goal_velocity_error_m_s <= TOL.velocity_m_s
    assert c.goal_omega_error_rad_s <= TOL.omega_rad_s
    assert c.grid_points >= 10 * (MESH.degree + 1) * r.intervals


def _assert_failure_has_reason(r):
    assert not r.verified
    assert r.check.reasons or r.notes, r.describe()


def _verified_or_reason(problem, constraints):
    """The verified plan (its check figures asserted), or ``None`` once a failure's reason is asserted."""
    r = _solve_or_reason(problem.with_settings(constraints=constraints))
    if r is None:
        return None
    if not r.verified:
        _assert_failure_has_reason(r)
        return None
    _assert_verified_figures(r)
    return r


def _cones_property(problem):
    """``cones``: verified plans pass the check and are never slower than the cubic at the
    polygons' inradii (a motion that is itself feasible for ``cones`` when the heading is kept)."""
    r = _verified_or_reason(problem, "cones")
    if r is None:
        return
    c = math.cos(math.pi / 16)
    cubic = cubic_at_limits(problem, c * D_V, c * D_A)
    assert r.duration_s <= cubic.duration_s * (1 + 1e-9), (r.duration_s, cubic.duration_s)


def _full_property(problem):
    """``full``: verified plans pass the check and are never below the point-mass relaxation."""
    r = _verified_or_reason(problem, "full")
    if r is None:
        return
    assert r.duration_s >= relaxation_lower_bound(problem) * (1 - 1e-9)


_PLANNER = settings(deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@pytest.mark.slow
@settings(_PLANNER, max_examples=4)
@given(feasible_problems(rotate=False))
def test_planner_cones_random_problems(problem):
    _cones_property(problem)


@pytest.mark.slow
@settings(_PLANNER, max_examples=3)
@given(feasible_problems(rotate=True))
def test_planner_full_random_problems(problem):
    _full_property(problem)


@pytest.mark.long
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(feasible_problems(rotate=False))
def test_planner_cones_random_problems_long(problem):
    _cones_property(problem)


@pytest.mark.long
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(feasible_problems(rotate=True))
def test_planner_full_random_problems_long(problem):
    _full_property(problem)
