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

from planner.cones import dynamics_cone, no_slip_cone, velocity_cone
from planner.errors import InfeasibleProblem
from planner.model import Robot
from planner.pipeline import cubic_at_limits
from planner.problem import BoundaryState, Problem, load_robot
from planner.solve import relaxation_lower_bound, solve
from planner.transcription import Collocation
from planner.verify import Tolerances

from .conftest import MODEL

MODEL_SETTINGS = settings(max_examples=40, deadline=None)
MODEL_SETTINGS_LONG = settings(max_examples=1000, deadline=None)
MESH = Collocation(20, 3)

# ------------------------------------------------------------------------------ strategies


def _log_uniform(lo, hi):
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


@st.composite
def robots(draw):
    """Random but physical robots: every parameter positive (or >= 0) within a wide range."""
    m = draw(_log_uniform(0.3, 80.0))
    L = draw(_log_uniform(0.03, 0.5))
    return Robot(
        mass_kg=m, inertia_kg_m2=draw(st.floats(0.1, 1.0)) * m * L**2, wheel_distance_m=L,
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


# ------------------------------------------------------------------------- model invariants

def _kinematics_round_trip(robot, w_unit, phi):
    u = robot.wheel_speed_limit_rad_s
    w = 1.5 * u * w_unit
    vb = robot.body_velocity(w)
    np.testing.assert_allclose(robot.wheel_speeds(vb), w, rtol=1e-9, atol=1e-9 * u)
    vw = robot.world_velocity(phi, w)
    np.testing.assert_allclose(robot.wheel_speeds_from_world(phi, vw), w, rtol=1e-9, atol=1e-9 * u)
    # the rotation changes neither the speed nor the turning rate
    assert math.hypot(*vw[:2]) == pytest.approx(math.hypot(*vb[:2]), rel=1e-12, abs=1e-15)
    assert vw[2] == pytest.approx(vb[2], rel=1e-12, abs=1e-15)
    # eq. (4): each wheel's rim speed is the body velocity at the wheel along its rolling direction
    L, r = robot.wheel_distance_m, robot.wheel_radius_m
    h = math.sqrt(3) / 2
    rolling = np.array([[0.0, 1.0], [h, -0.5], [-h, -0.5]])
    np.testing.assert_allclose(r * w, rolling @ vb[:2] + L * vb[2], rtol=1e-9, atol=1e-9 * r * u)


def _newton(robot, v_unit, dv_unit, phi):
    """Traction from (9) against Newton's law on the body, with a_world by finite differences."""
    vmax = robot.wheel_radius_m * robot.wheel_speed_limit_rad_s
    scale = np.array([1.0, 1.0, 1.0 / robot.wheel_distance_m])
    v, dv = v_unit * vmax * scale, dv_unit * 10.0 * scale
    T = robot.traction(v, dv)

    def world_velocity(t):
        p = phi + v[2] * t + 0.5 * dv[2] * t * t
        c, s = math.cos(p), math.sin(p)
        vb = v + dv * t
        return np.array([c * vb[0] - s * vb[1], s * vb[0] + c * vb[1], vb[2]])

    h = 1e-5 / (1.0 + abs(v[2]) + math.sqrt(abs(dv[2])))  # truncation error ~ (h phidot)^2
    a_world = (world_velocity(h) - world_velocity(-h)) / (2 * h)
    c, s = math.cos(phi), math.sin(phi)
    F_body = robot.B @ T  # eq. (1): body force and torque from the three tractions
    F_world = np.array([c * F_body[0] - s * F_body[1], s * F_body[0] + c * F_body[1], F_body[2]])
    M = np.array([robot.mass_kg, robot.mass_kg, robot.inertia_kg_m2])
    # finite-difference round-off ~ eps |v| / h
    atol = 1e-6 * float(np.abs(M * a_world).max()) + M.max() * (1e-13 * float(np.abs(v).max()) / h + 1e-12)
    np.testing.assert_allclose(F_world, M * a_world, rtol=1e-5, atol=atol)


def _power_balance(robot, w_unit, E_unit):
    """Sum of motor-shaft power = damping losses + d/dt KE, from the EOM's own accelerations."""
    n = robot.gear_ratio
    w = 1.2 * robot.wheel_speed_limit_rad_s * w_unit
    E = robot.voltage_max_V * E_unit
    wdot = robot.wheel_accel(w, E)
    # motor-shaft torque (19) and power
    tau_m = (E - robot.back_emf_V_s_rad * n * w) * robot.torque_constant_N_m_A / robot.resistance_ohm
    p_shaft = float(np.sum(tau_m * n * w))
    losses = float(np.sum(robot.motor_damping_N_m_s * (n * w) ** 2 + robot.wheel_damping_N_m_s * w**2))
    # d/dt KE derived here: body (m |v|^2 + J phidot^2)/2 in the body frame, wheels J_L w^2/2, rotors J_m (n w)^2/2
    r, L = robot.wheel_radius_m, robot.wheel_distance_m
    h = math.sqrt(3) / 2
    Bt = np.array([[0.0, 1.0, L], [h, -0.5, L], [-h, -0.5, L]])  # r w = Bt v_body (eq. 4)
    vb = np.linalg.solve(Bt, r * w)
    dvb = np.linalg.solve(Bt, r * wdot)
    dke = (robot.mass_kg * (vb[0] * dvb[0] + vb[1] * dvb[1]) + robot.inertia_kg_m2 * vb[2] * dvb[2]
           + (robot.wheel_inertia_kg_m2 + robot.motor_inertia_kg_m2 * n**2) * float(w @ wdot))
    # the k4 term does no work but its torques can be large: round-off is relative to the gross powers
    qd, qdd = n * w, n * wdot
    gross = float(np.abs(qd) @ (np.abs(robot.motor_mass_matrix @ qdd) + abs(vb[2]) * np.abs(robot.k4_matrix @ qd)))
    gross += (robot.mass_kg * (abs(vb[0] * dvb[0]) + abs(vb[1] * dvb[1])) + robot.inertia_kg_m2 * abs(vb[2] * dvb[2])
              + float(np.abs(tau_m * qd).sum()))
    scale = max(abs(p_shaft), abs(losses), abs(dke), gross, 1e-12)
    assert p_shaft == pytest.approx(losses + dke, rel=1e-7, abs=1e-8 * scale)
    # and the model's own kinetic energy changes at that rate along the flow (KE is quadratic in w,
    # so a central difference with a large step is exact up to round-off)
    if not np.any(wdot):
        return
    eps = 0.1 * max(float(np.abs(w).max()), 1e-9) / float(np.abs(wdot).max())
    ke_plus, ke_minus = robot.kinetic_energy_J(w + eps * wdot), robot.kinetic_energy_J(w - eps * wdot)
    dke_fd = (ke_plus - ke_minus) / (2 * eps)
    assert dke_fd == pytest.approx(dke, rel=1e-7, abs=1e-9 * scale + 1e-13 * (ke_plus + ke_minus) / eps)


def _cone_is_image_of_cube(robot, x_unit, w_unit, phi):
    """A point is in a cone iff its preimage (wheel speeds, voltages, tractions) is in the cube."""
    u, r, L = robot.wheel_speed_limit_rad_s, robot.wheel_radius_m, robot.wheel_distance_m
    per_axis = np.array([1.0, 1.0, 1.0 / L])
    cases = []
    # velocity cone over v_body: the wheel speeds |w_i| <= u
    vc = velocity_cone(robot)
    x = 1.6 * r * u * per_axis * x_unit
    cases.append((vc, x, np.abs(robot.wheel_speeds(x)).max() / u, 1e-9))
    # no-slip cone over R^T a_world: the tractions |T_i| <= mu m g / 3
    nc = no_slip_cone(robot)
    a = 1.6 * robot.friction * robot.gravity_m_s2 * per_axis * x_unit
    world = np.array([math.cos(phi) * a[0] - math.sin(phi) * a[1], math.sin(phi) * a[0] + math.cos(phi) * a[1], a[2]])
    cases.append((nc, a, np.abs(robot.traction_from_world(phi, world)).max() / robot.traction_limit_N, 1e-9))
    # dynamics cone at a moving state over d/dt v_body: the voltages |E_i| <= e (inverse dynamics)
    w = 0.9 * u * w_unit
    dc = dynamics_cone(robot, w)
    scale = float(np.abs(dc.vertices - dc.offset).max())
    d = dc.offset + 1.6 * scale * x_unit
    # at speed the back-EMF voltages are large and cancel: round-off is relative to them
    tol = 1e-9 * (1.0 + float(np.abs(robot.voltages(w, np.zeros(3))).max()) / robot.voltage_max_V)
    cases.append((dc, d, np.abs(robot.voltages(w, robot.wheel_speeds(d))).max() / robot.voltage_max_V, tol))
    for cone, point, preimage_ratio, tol in cases:
        assume(abs(preimage_ratio - 1.0) > 100 * tol)
        inside = bool(preimage_ratio < 1.0)
        assert bool(cone.contains(point)) is inside, cone.name
        A, b = cone.inequalities()
        assert bool(np.all(A @ point <= b)) is inside, cone.name
        assert float(cone.ratio(point)) == pytest.approx(preimage_ratio, rel=1e-7, abs=tol)
    # the rotation-invariant cones the paper plans with lie inside their polytopes
    for cone, point, preimage_ratio, _ in cases[:2]:
        if cone.invariant.margin(point) > 1e-9:
            assert preimage_ratio <= 1.0 + 1e-9, cone.name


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
    r = _solve_or_reason(problem.with_planner(constraints=constraints))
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


@settings(_PLANNER, max_examples=4)
@given(feasible_problems(rotate=False))
def test_planner_cones_random_problems(problem):
    _cones_property(problem)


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
