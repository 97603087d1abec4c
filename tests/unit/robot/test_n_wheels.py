"""Robots with N = 3..6 wheels at any angles: the cones against independent computations, the physics
of planner.robot.model against the paper's EOM (20) and against Newton's law, the torque balance of each
wheel and the power balance, written here from scratch."""

import json
import math

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection

from planner.cli.main import cones_report
from planner.cones.cones import LinearCone, dynamics_cone, no_slip_cone, velocity_cone
from planner.errors import ModelError
from planner.io.jsonable import jsonable
from planner.motion.baselines import Samples
from planner.motion.membership import body_quantities, check_motion
from planner.robot.model import STATE_DIM, TWIST, Robot, Wheel
from tests._loads import traction_caps

S = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
CASES = [(n, seed) for n in (3, 4, 5, 6) for seed in range(3)]


def random_robot(n: int, seed: int) -> Robot:
    """A robot with ``n`` wheels at random angles, distances and drive directions, and random physics.

    ``seed < 0``: the wheels evenly spaced and tangential instead (degenerate polytope vertices).
    A random draw is kept when the robot stands (every static load > 0) and its layout is generic (no
    two planes of wheel-map rows within 1e-4 rad of parallel: nearly coincident facets are a precision
    test of their own, not of the cones).
    """
    rng = np.random.default_rng(1000 * n + seed)
    while True:
        angles = np.sort(rng.uniform(0.0, 360.0, n)) if seed >= 0 else 360.0 * np.arange(n) / n + 10.0
        wheels = tuple(Wheel(float(a), float(rng.uniform(0.04, 0.15)) if seed >= 0 else 0.08,
                             float(a + 90.0 + (rng.uniform(-60.0, 60.0) if seed >= 0 else 0.0)))
                       for a in angles)
        if seed >= 0 and not _generic(wheels):
            continue
        try:
            mass = float(rng.uniform(1.0, 5.0))
            return Robot(mass_kg=mass, inertia_kg_m2=mass * float(rng.uniform(0.3, 0.6)) * 0.1**2,
                         wheel_radius_m=float(rng.uniform(0.02, 0.04)),
                         wheel_inertia_kg_m2=float(rng.uniform(1e-5, 1e-4)),
                         wheel_damping_N_m_s=float(rng.uniform(0.0, 1e-5)),
                         motor_inertia_kg_m2=float(rng.uniform(1e-7, 1e-6)),
                         motor_damping_N_m_s=float(rng.uniform(0.0, 1e-7)),
                         gear_ratio=float(rng.uniform(5.0, 20.0)), resistance_ohm=float(rng.uniform(1.0, 10.0)),
                         torque_constant_N_m_A=float(rng.uniform(0.01, 0.03)),
                         back_emf_V_s_rad=float(rng.uniform(0.01, 0.03)),
                         voltage_max_V=float(rng.choice([12.0, 24.0])), friction=float(rng.uniform(0.2, 1.0)),
                         wheels=wheels, name=f"random {n}-wheel #{seed}")
        except ModelError:
            continue


def _generic(wheels) -> bool:
    """No two planes spanned by pairs of wheel-map rows (the cones' facet normals) nearly parallel."""
    import itertools

    from planner.robot.geometry import wheel_jacobian

    J = wheel_jacobian(wheels)
    J = J / np.abs(J).max(axis=0)
    normals = [np.cross(J[i], J[j]) for i, j in itertools.combinations(range(len(J)), 2)]
    normals = [m / np.linalg.norm(m) for m in normals if np.linalg.norm(m) > 1e-9]
    return all(np.linalg.norm(np.cross(a, b)) > 1e-4 for a, b in itertools.combinations(normals, 2))


def jacobian(robot: Robot) -> np.ndarray:
    """``J`` (N, 3) from the wheel angles: ``(cos delta, sin delta, rho sin(delta - alpha))``."""
    rows = []
    for w in robot.wheels:
        a, d = math.radians(w.angle_deg), math.radians(w.drive_deg)
        rows.append([math.cos(d), math.sin(d), w.distance_m * math.sin(d - a)])
    return np.array(rows)


def physics(robot: Robot) -> dict:
    """The constants of the issue's equations, from the robot's fields."""
    n = robot.gear_ratio
    return {"J": jacobian(robot), "r": robot.wheel_radius_m, "n": n,
            "M": np.diag([robot.mass_kg, robot.mass_kg, robot.inertia_kg_m2]),
            "Jw": robot.wheel_inertia_kg_m2 + n**2 * robot.motor_inertia_kg_m2,
            "cw": robot.wheel_damping_N_m_s + n**2 * robot.motor_damping_N_m_s,
            "k": n * robot.torque_constant_N_m_A / robot.resistance_ohm, "kE": robot.back_emf_V_s_rad,
            "lim": robot.friction * robot.mass_kg * robot.gravity_m_s2 / robot.wheel_count}


def independent_eom(robot: Robot, v, E):
    """``(vdot, T)`` solving, as one linear system, each wheel's torque balance
    ``J_w wdot_i + c_w w_i = n kM/R (E_i - kE n w_i) - r T_i`` and the body's ``M (vdot + omega S v) = J^T T``."""
    p = physics(robot)
    J, r, N = p["J"], p["r"], robot.wheel_count
    v, E = np.asarray(v, float), np.asarray(E, float)
    w = J @ v / r
    K = np.block([[p["Jw"] / r * J, r * np.eye(N)], [p["M"], -J.T]])
    rhs = np.concatenate([p["k"] * (E - p["kE"] * p["n"] * w) - p["cw"] * w, -v[2] * p["M"] @ S @ v])
    z = np.linalg.solve(K, rhs)
    return z[:3], z[3:]


def scales(robot: Robot, cone: str) -> np.ndarray:
    """A natural size per axis of a cone (translation, translation, rotation)."""
    L = max(w.distance_m for w in robot.wheels)
    if cone == "velocity":
        t = robot.wheel_radius_m * robot.wheel_speed_limit_rad_s
    else:
        t = robot.friction * robot.gravity_m_s2
    return np.array([t, t, t / L])


def random_points(rng, robot, cone, boundary_distance, k=200, near=1e-6):
    """Random directions, at random radii and within ``near`` (relative) either side of the boundary."""
    d = rng.normal(size=(k, 3)) * scales(robot, cone)
    t = np.array([boundary_distance(x) for x in d])
    f = np.concatenate([rng.uniform(0.0, 2.0, k), np.full(k, 1 - near), np.full(k, 1 + near)])
    return np.tile(d * t[:, None], (3, 1)) * f[:, None]


def state_of(v):
    s = np.zeros(STATE_DIM)
    s[TWIST] = v
    return s


# ---------------------------------------------------------------------------- the cones


@pytest.mark.parametrize("n,seed", CASES)
def test_velocity_polytope_iff_every_wheel_speed_within_u(n, seed):
    robot = random_robot(n, seed)
    J, r, u = jacobian(robot), robot.wheel_radius_m, robot.wheel_speed_limit_rad_s
    cone = velocity_cone(robot)
    assert cone.A.shape == (2 * n, 3)
    rng = np.random.default_rng(seed)
    pts = random_points(rng, robot, "velocity", lambda d: u / np.abs(J @ d / r).max())
    speed_ratio = np.abs(pts @ J.T / r).max(axis=1) / u
    np.testing.assert_array_equal(cone.contains(pts), speed_ratio <= 1.0)
    A, b = cone.inequalities()
    np.testing.assert_array_equal(np.all(pts @ A.T <= b, axis=1), speed_ratio <= 1.0)
    np.testing.assert_allclose(cone.ratio(pts), speed_ratio, rtol=1e-12)
    np.testing.assert_allclose(cone.cube_coordinates(pts), pts @ J.T / (r * u), rtol=1e-10, atol=1e-14)


def min_max_traction(robot, a):
    """``min t`` s.t. ``J^T T = M a``, ``|T_i| <= t mu N_i`` (LP; ``N_i`` each wheel's static load from
    tests/_loads.py), and whether ``|T_i| <= mu N_i`` is feasible."""
    p = physics(robot)
    N = robot.wheel_count
    cap = traction_caps(robot)
    A_eq = np.hstack([p["J"].T, np.zeros((3, 1))])
    A_ub = np.block([[np.eye(N), -cap[:, None]], [-np.eye(N), -cap[:, None]]])
    c = np.zeros(N + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(2 * N), A_eq=A_eq, b_eq=p["M"] @ a,
                  bounds=[(None, None)] * N + [(0, None)], method="highs")
    feas = linprog(np.zeros(N), A_eq=p["J"].T, b_eq=p["M"] @ a, bounds=[(-c_, c_) for c_ in cap], method="highs")
    assert res.status == 0
    return res.x[-1], feas.status == 0


@pytest.mark.slow
@pytest.mark.parametrize("n,seed", CASES)
def test_no_slip_zonotope_iff_linprog_finds_traction(n, seed):
    robot = random_robot(n, seed)
    cone = no_slip_cone(robot)
    assert cone.G.shape == (3, n)
    rng = np.random.default_rng(seed + 7)
    pts = random_points(rng, robot, "no_slip", lambda d: 1.0 / min_max_traction(robot, d)[0], k=25,
                        near=1e-5)   # well above HiGHS' feasibility tolerance
    lp = [min_max_traction(robot, a) for a in pts]
    t = np.array([x[0] for x in lp])
    feasible = np.array([x[1] for x in lp])
    np.testing.assert_allclose(cone.ratio(pts), t, rtol=1e-7, atol=1e-12)
    np.testing.assert_array_equal(cone.contains(pts), feasible)
    np.testing.assert_array_equal(feasible, t <= 1.0)
    # the zonotope's facets: one pair per pair of generators (random directions: no two coplanar)
    assert len(cone.rows) == n * (n - 1) // 2


@pytest.mark.slow
@pytest.mark.parametrize("n,seed", CASES[::2])
def test_dynamics_cone_at_speed_is_the_voltage_box_image(n, seed):
    robot = random_robot(n, seed)
    rng = np.random.default_rng(seed + 11)
    v = 0.5 * velocity_cone(robot).ray(rng.normal(size=3) * scales(robot, "velocity"))
    cone = dynamics_cone(robot, v)
    free = independent_eom(robot, v, np.zeros(n))[0]
    Ku = np.column_stack([independent_eom(robot, v, e)[0] - free for e in np.eye(n)])   # per volt
    np.testing.assert_allclose(cone.offset, free, rtol=1e-9, atol=1e-12 * np.abs(free).max())
    e = robot.voltage_max_V
    for x in free + rng.normal(size=(15, 3)) * np.abs(Ku).sum(axis=1) * e:
        res = linprog(np.r_[np.zeros(n), 1.0], A_ub=np.block([[np.eye(n), -e * np.ones((n, 1))],
                                                             [-np.eye(n), -e * np.ones((n, 1))]]),
                      b_ub=np.zeros(2 * n), A_eq=np.hstack([Ku, np.zeros((3, 1))]), b_eq=x - free,
                      bounds=[(None, None)] * n + [(0, None)], method="highs")
        assert cone.ratio(x) == pytest.approx(res.x[-1], rel=1e-7)


def _tight(cone, x):
    A, b = cone.inequalities()
    return np.abs(A @ x - b) <= 1e-9 * (1 + np.abs(b).max())


@pytest.mark.slow
@pytest.mark.parametrize("n,seed", CASES + [(4, -1), (5, -1), (6, -1)])
@pytest.mark.parametrize("make", [velocity_cone, dynamics_cone, no_slip_cone])
def test_vertices_and_faces(n, seed, make):
    robot = random_robot(n, seed)
    cone = make(robot)
    A, b = cone.inequalities()
    V = cone.vertices
    size = np.abs(V).max(axis=0)
    for x in V:
        assert np.all(A @ x <= b + 1e-9 * (1 + np.abs(b).max()))
        tight = _tight(cone, x)
        assert tight.sum() >= 3 and np.linalg.matrix_rank(A[tight]) == 3
    # every facet touches the vertex set in a 2-D face
    assert len(cone.faces) == len(A)
    for k, face in enumerate(cone.faces):
        assert len(face) >= 3
        assert all(_tight(cone, V[i])[k] for i in face)
    # independent vertex sets: the hull of the 2^N box corners' images, or scipy's halfspace intersection
    if cone.G is not None:
        corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * cone.G.shape[1])).reshape(cone.G.shape[1], -1).T
        P = corners @ cone.G.T + cone.offset
        ref = P[ConvexHull(P / size).vertices]
    else:
        hs = HalfspaceIntersection(np.column_stack([A * size, -b]), cone.offset / size)
        ref = hs.intersections * size
    assert len(np.unique(np.round(ref / size, 7), axis=0)) == len(V)
    dist = np.abs((V / size)[:, None, :] - (ref / size)[None, :, :]).max(axis=2)
    assert dist.min(axis=1).max() < 1e-9 and dist.min(axis=0).max() < 1e-9
    # the faces, counter-clockwise seen from outside, tile the boundary: pyramid volumes sum to the hull's
    volume = 0.0
    for k, face in enumerate(cone.faces):
        F = V[face] / size
        c = F.mean(axis=0)
        nrm = A[k] * size
        for i in range(len(F)):
            tri = np.cross(F[i] - c, F[(i + 1) % len(F)] - c)
            assert tri @ nrm > 0
            volume += tri @ (c - cone.offset / size) / 6.0
    assert volume == pytest.approx(ConvexHull(V / size).volume, rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("n,seed", CASES + [(4, -1), (6, -1)])
@pytest.mark.parametrize("make", [velocity_cone, no_slip_cone, dynamics_cone])
def test_D_prime_P_prime_and_best_translation_against_sampled_rays(n, seed, make):
    robot = random_robot(n, seed)
    cone = make(robot)
    th = np.linspace(0.0, 2 * np.pi, 200001)
    dirs = np.column_stack([np.cos(th), np.sin(th), np.zeros_like(th)])
    reach = 1.0 / cone.ratio(dirs)                       # ratio is the gauge (tested above against LPs)
    assert cone.translational_max == pytest.approx(reach.min(), rel=1e-8)
    assert np.linalg.norm(cone.D_prime) == pytest.approx(cone.translational_max, rel=1e-12)
    assert cone.D_prime[2] == 0.0 and cone.ratio(cone.D_prime) == pytest.approx(1.0, rel=1e-12)
    assert cone.best_translation == pytest.approx(reach.max(), rel=3e-4)   # sampling a sharp vertex: 1/(2e5) rad
    assert cone.best_translation >= reach.max() * (1 - 1e-12)
    assert cone.ratio(cone.best_translation_point) == pytest.approx(1.0, rel=1e-12)
    assert cone.P_prime[:2].tolist() == [0.0, 0.0] and cone.ratio(cone.P_prime) == pytest.approx(1.0, rel=1e-12)
    if make is velocity_cone:
        J = jacobian(robot)
        assert cone.rotational_max == pytest.approx(robot.wheel_radius_m * robot.wheel_speed_limit_rad_s
                                                    / np.abs(J[:, 2]).max(), rel=1e-12)
    if make is no_slip_cone:   # P' by an LP: the largest pure angular acceleration tractions can give
        p = physics(robot)
        res = linprog(np.r_[np.zeros(n), -1.0], A_eq=np.hstack([p["J"].T, -p["M"] @ [[0.0], [0.0], [1.0]]]),
                      b_eq=np.zeros(3), bounds=[(-c, c) for c in traction_caps(robot)] + [(0, None)], method="highs")
        assert cone.rotational_max == pytest.approx(res.x[-1], rel=1e-8)
    # the rotation-invariant cone lies inside the polytope (points on its surface)
    inv = cone.invariant
    rng = np.random.default_rng(abs(seed))
    z = rng.uniform(-1, 1, 300) * inv.apex
    a = rng.uniform(0, 2 * np.pi, 300)
    pts = np.column_stack([inv.limit(z) * np.cos(a), inv.limit(z) * np.sin(a), z])
    assert np.all(cone.ratio(pts) <= 1 + 1e-9)


@pytest.mark.parametrize("n", [4, 6])
def test_scaled_cone_and_two_sided_form(n):
    cone = no_slip_cone(random_robot(n, 0))
    half = cone.scaled(0.5)
    x = np.random.default_rng(0).normal(size=(50, 3)) * cone.vertices.std(axis=0)
    np.testing.assert_allclose(half.ratio(x), 2 * cone.ratio(x), rtol=1e-12)
    np.testing.assert_allclose(half.vertices, 0.5 * cone.vertices, rtol=1e-12, atol=1e-12)
    assert half.actuator_limit == pytest.approx(0.5 * cone.actuator_limit)
    M, lo, hi = cone.two_sided()
    A, b = cone.inequalities()
    np.testing.assert_array_equal(np.all(x @ A.T <= b, axis=1), np.all((x @ M.T >= lo) & (x @ M.T <= hi), axis=1))
    h = len(A) // 2
    np.testing.assert_allclose(A[h:], -A[:h])


# ----------------------------------------------------------------------------- physics


def test_paper_robot_matches_the_corrected_eom_20_in_motor_coordinates(robot):
    """(20) of READING-NOTES: tau_m = M_m qdd_m + k3 qd_m + phidot K4 qd_m, tau_m = klr kM (E - kE qd_m)."""
    m, Jz, r, L, n = robot.mass_kg, robot.inertia_kg_m2, robot.wheel_radius_m, robot.wheel_distance_m, robot.gear_ratio
    Jm, JL = robot.motor_inertia_kg_m2, robot.wheel_inertia_kg_m2
    cm, cL = robot.motor_damping_N_m_s, robot.wheel_damping_N_m_s
    g = robot.torque_constant_N_m_A / robot.resistance_ohm
    h = math.sqrt(3) / 2
    B = np.array([[0.0, h, -h], [1.0, -0.5, -0.5], [L, L, L]])          # eq. (1)
    k1 = Jm + JL / n**2 + (4 * m * L**2 + Jz) * r**2 / (9 * L**2 * n**2)    # (14)-(17)
    k2 = (-2 * m * L**2 + Jz) * r**2 / (9 * L**2 * n**2)
    k3 = cm + cL / n**2
    k4 = 2 * math.sqrt(3) * m * r**2 / (9 * n**2)
    M_m = k1 * np.eye(3) + k2 * (np.ones((3, 3)) - np.eye(3))
    K4 = k4 * np.array([[0.0, 1.0, -1.0], [-1.0, 0.0, 1.0], [1.0, -1.0, 0.0]])
    rng = np.random.default_rng(3)
    for _ in range(20):
        v = rng.uniform(-1, 1, 3) * [1.0, 1.0, 15.0]
        E = rng.uniform(-1, 1, 3) * robot.voltage_max_V
        qd = n * (B.T @ v) / r                                              # qd_m = n w, w = B^T v / r
        tau = g * (E - robot.back_emf_V_s_rad * qd)                            # (19)
        qdd = np.linalg.solve(M_m, tau - k3 * qd - v[2] * K4 @ qd)
        vdot = r / n * np.linalg.solve(B.T, qdd)
        # the traction of (10)-(12): tau_L = J_L qdd_L + c_L qd_L + r T, tau_m = J_m qdd_m + c_m qd_m + tau_L / n
        tau_L = n * (tau - Jm * qdd - cm * qd)
        T = (tau_L - JL * qdd / n - cL * qd / n) / r
        state = np.concatenate([rng.uniform(-1, 1, 3), v])
        got = robot.f(state, E)
        np.testing.assert_allclose(got[TWIST], vdot, rtol=0, atol=1e-12 * np.abs(vdot).max())
        np.testing.assert_allclose(robot.traction_from_controls(state, E), T, rtol=0, atol=1e-12 * np.abs(T).max())
        # and (9): T = B^-1 M R^T a_world, with R^T a_world = vdot + phidot S v
        np.testing.assert_allclose(T, np.linalg.solve(B, robot.mass_matrix @ (vdot + v[2] * S @ v)),
                                   rtol=0, atol=1e-10 * np.abs(T).max())


@pytest.mark.parametrize("n,seed", CASES)
def test_newton_torque_balance_and_power_balance(n, seed):
    robot = random_robot(n, seed)
    p = physics(robot)
    J, r = p["J"], p["r"]
    np.testing.assert_allclose(robot.J, J, atol=1e-14)
    rng = np.random.default_rng(seed + 5)
    for _ in range(10):
        v = 0.8 * velocity_cone(robot).ray(rng.normal(size=3) * scales(robot, "velocity"))
        E = rng.uniform(-1, 1, n) * robot.voltage_max_V
        state = np.concatenate([rng.uniform(-3, 3, 3), v])
        xdot = robot.f(state, E)
        vdot, T = xdot[TWIST], robot.traction_from_controls(state, E)
        scale_F = np.abs(J.T).sum(axis=1) * np.abs(T).max()
        # Newton in the body frame
        np.testing.assert_allclose(p["M"] @ (vdot + v[2] * S @ v), J.T @ T, rtol=0, atol=1e-10 * scale_F.max())
        # each wheel's torque balance at its axle
        w, wdot = J @ v / r, J @ vdot / r
        lhs = p["Jw"] * wdot + p["cw"] * w
        rhs = p["k"] * (E - p["kE"] * p["n"] * w) - r * T
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-10 * p["k"] * robot.voltage_max_V)
        # the pose moves with the world velocity R(phi) v_body
        c, s = math.cos(state[2]), math.sin(state[2])
        np.testing.assert_allclose(xdot[:3], [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]], atol=1e-14)
        # power: d/dt kinetic energy = motor power at the axles - damping (traction does no work)
        h = 1e-4
        dKE = (robot.kinetic_energy_J(v + h * vdot) - robot.kinetic_energy_J(v - h * vdot)) / (2 * h)
        power = np.sum(p["k"] * (E - p["kE"] * p["n"] * w) * w) - p["cw"] * np.sum(w**2)
        assert dKE == pytest.approx(power, rel=1e-8, abs=1e-12 * np.sum(np.abs(p["k"] * E * w)))
        KE = 0.5 * v @ p["M"] @ v + 0.5 * p["Jw"] * np.sum(w**2)
        assert robot.kinetic_energy_J(v) == pytest.approx(KE, rel=1e-12)
        # the whole EOM, solved independently as one linear system
        vdot_ref, T_ref = independent_eom(robot, v, E)
        np.testing.assert_allclose(vdot, vdot_ref, rtol=0, atol=1e-9 * np.abs(vdot_ref).max())
        np.testing.assert_allclose(T, T_ref, rtol=0, atol=1e-9 * np.abs(T_ref).max())


@pytest.mark.parametrize("n,seed", CASES)
def test_inverse_dynamics_inverts_f(n, seed):
    robot = random_robot(n, seed)
    rng = np.random.default_rng(seed + 9)
    v = 0.7 * velocity_cone(robot).ray(rng.normal(size=3) * scales(robot, "velocity"))
    E = rng.uniform(-1, 1, n) * robot.voltage_max_V
    state = np.concatenate([np.zeros(3), v])
    vdot = robot.f(state, E)[TWIST]
    T_id, E_id = robot.inverse_dynamics(v, vdot)
    np.testing.assert_allclose(robot.f(state, E_id)[TWIST], vdot, rtol=0, atol=1e-9 * np.abs(vdot).max())
    np.testing.assert_allclose(robot.traction_from_controls(state, E_id), T_id, rtol=0, atol=1e-9 * np.abs(T_id).max())
    if n == 3:
        np.testing.assert_allclose(E_id, E, rtol=0, atol=1e-9 * robot.voltage_max_V)
    else:   # least-norm traction: orthogonal to the null space of J^T (forces that cancel)
        null = np.linalg.svd(jacobian(robot).T)[2][3:]
        np.testing.assert_allclose(null @ T_id, 0.0, atol=1e-9 * np.abs(T_id).max())
        # any traction giving the same motion is no shorter
        T_other = robot.traction_from_controls(state, E)
        assert np.linalg.norm(T_id) <= np.linalg.norm(T_other) * (1 + 1e-12)


@pytest.mark.parametrize("n", [5, 6])
def test_five_and_six_wheel_robots_report_their_cones(n):
    robot = random_robot(n, 1)
    rep = json.loads(json.dumps(jsonable(cones_report(robot))))
    assert rep["wheels"] == n and rep["coefficients"] is None
    assert rep["traction_limit_N"] == pytest.approx(robot.friction * robot.mass_kg * robot.gravity_m_s2 / n)
    assert len(rep["velocity"]["A"]) == 2 * n and len(rep["no_slip"]["A"]) == n * (n - 1)
    for key, best, trans in (("velocity", "v_best_m_s", "v_max_m_s"), ("no_slip", "a_best_m_s2", "a_max_m_s2"),
                             ("dynamics", "a_best_m_s2", "a_max_m_s2")):
        assert rep[key][best] >= rep[key][trans] > 0
    with pytest.raises(ModelError):
        robot.coefficients()


@pytest.mark.parametrize("n,seed", [(3, 0), (4, 1), (6, 2)])
def test_check_motion_on_a_spinning_translation(n, seed):
    """Constant world velocity while spinning: v_body turns, and every exact test is an independent one."""
    robot = random_robot(n, seed)
    J, r, u = jacobian(robot), robot.wheel_radius_m, robot.wheel_speed_limit_rad_s
    t = np.linspace(0.0, 1.0, 801)
    vw, om = np.array([0.3, -0.2]) * robot.wheel_radius_m * u, 0.2 * u * r / max(w.distance_m for w in robot.wheels)
    pose = np.column_stack([vw[0] * t, vw[1] * t, 0.3 + om * t])
    vel = np.column_stack([np.full_like(t, vw[0]), np.full_like(t, vw[1]), np.full_like(t, om)])
    s = Samples(t, pose, vel, np.zeros_like(vel))
    v_body, dv_body, a_body = body_quantities(robot, s)
    c, sn = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    np.testing.assert_allclose(v_body[:, 0], c * vw[0] + sn * vw[1], atol=1e-14)
    # d/dt (R^T v_world) at constant v_world
    np.testing.assert_allclose(dv_body[:, 0], om * (-sn * vw[0] + c * vw[1]), atol=1e-12)
    np.testing.assert_allclose(dv_body[:, 1], om * (-c * vw[0] - sn * vw[1]), atol=1e-12)
    np.testing.assert_allclose(dv_body[:, :2], np.gradient(v_body[:, :2], t, axis=0, edge_order=2),
                               rtol=1e-3, atol=1e-3 * np.abs(dv_body).max())
    np.testing.assert_allclose(a_body, 0.0, atol=1e-14)
    res = check_motion(robot, s)
    assert res.velocity_cone.margin_exact == pytest.approx(1 - np.abs(v_body @ J.T / r).max() / u, abs=1e-12)
    assert res.no_slip_cone.margin_exact == pytest.approx(1.0)        # no acceleration, no traction
    E = robot.voltages(v_body, dv_body)
    np.testing.assert_allclose(E[7], robot.voltages(v_body[7], dv_body[7]), rtol=1e-12)
    assert res.dynamics_cone.margin_exact == pytest.approx(1 - np.abs(E).max() / robot.voltage_max_V, abs=1e-12)
    if n == 3:   # the voltages are unique: those of the independent EOM
        k = 400
        vdot_ref = independent_eom(robot, v_body[k], E[k])[0]
        np.testing.assert_allclose(vdot_ref, dv_body[k], atol=1e-9 * np.abs(dv_body[k]).max() + 1e-12)


# ----------------------------------------------------------------------------- validation


def _wheels(*spec):
    return tuple(Wheel(*w) for w in spec)


@pytest.mark.parametrize("wheels,words", [
    (_wheels((0.0, 0.07), (120.0, 0.07)), "at least 3"),
    (_wheels((0.0, 0.07), (120.0, 0.07), (0.0, 0.07, 45.0)), "same position"),
    (_wheels((0.0, 0.07, 0.0), (120.0, 0.07, 120.0), (240.0, 0.07, 240.0)), "rank"),   # all radial (round-off)
    (_wheels((0.0, 0.07, 0.0), (90.0, 0.07, 90.0), (180.0, 0.07, 180.0), (270.0, 0.07, 270.0)), "rank"),
    (_wheels((0.0, 0.07, 90.0), (120.0, 0.07, 90.0), (240.0, 0.07, 90.0), (60.0, 0.05, 90.0)), "rank"),  # parallel
])
def test_wheel_layouts_no_robot_can_drive_are_rejected(robot, wheels, words):
    with pytest.raises(ModelError, match=words):
        robot.replace(wheels=wheels)


def test_a_cone_needs_generators_of_rank_3():
    with pytest.raises(ValueError):
        LinearCone.from_generators("no_slip", np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [0.0, 0.0, 0.0]]))
