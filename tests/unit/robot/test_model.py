"""The robot model against the paper's Table II and against independent physics."""

import numpy as np
import pytest

from planner.errors import ModelError
from planner.robot.integrate import ZOHIntegrator
from planner.robot.model import HEADING, K2_PATTERN, K4_PATTERN, S_MATRIX, TWIST, Wheel, rotation, to_body, to_world


def rel(a, b):
    return abs(a - b) / abs(b)


@pytest.mark.parametrize("key, printed", [
    ("k1", 3.03e-6), ("k2", -8.57e-7), ("k3", 5.0e-8), ("k4", 1.85e-6),
    ("k1_scaled", 1.69e-3), ("k2_scaled", -4.79e-4), ("k3_scaled", 1.45e-2), ("k4_scaled", 1.035e-3),
])
def test_table_II_within_half_percent(robot, key, printed):
    assert rel(robot.coefficients()[key], printed) < 0.005


def test_closed_forms_of_k1_k2_k4(robot):
    m, J, L, r, n = robot.mass_kg, robot.inertia_kg_m2, robot.wheel_distance_m, robot.wheel_radius_m, robot.gear_ratio
    k1 = robot.motor_inertia_kg_m2 + robot.wheel_inertia_kg_m2 / n**2 + (4 * m * L**2 + J) * r**2 / (9 * L**2 * n**2)
    k2 = (-2 * m * L**2 + J) * r**2 / (9 * L**2 * n**2)
    k4 = 2 * np.sqrt(3) * m * r**2 / (9 * n**2)
    assert robot.k1 == pytest.approx(k1, rel=1e-12)
    assert robot.k2 == pytest.approx(k2, rel=1e-12)
    assert robot.k4 == pytest.approx(k4, rel=1e-12)
    # the matrices have the sign patterns of (13)
    np.testing.assert_allclose(robot.motor_mass_matrix, k1 * np.eye(3) + k2 * K2_PATTERN, rtol=1e-12)
    np.testing.assert_allclose(robot.k4_matrix, k4 * K4_PATTERN, atol=1e-20)


def test_default_wheel_speed_limit_is_the_no_load_speed(robot):
    assert robot.wheel_speed_limit_rad_s == pytest.approx(59.00, abs=0.005)
    # at that speed and full voltage the EOM is in equilibrium: every wheel at +u is a pure rotation
    v = robot.body_velocity(np.full(3, robot.wheel_speed_limit_rad_s))
    np.testing.assert_allclose(v[:2], 0, atol=1e-12)
    state = np.concatenate([[0.0, 0.0, 0.3], v])
    np.testing.assert_allclose(robot.f(state, np.full(3, robot.voltage_max_V))[TWIST], 0, atol=1e-9)


def test_kinematics_round_trip(robot):
    rng = np.random.default_rng(0)
    w = rng.uniform(-50, 50, (20, 3))
    np.testing.assert_allclose(robot.wheel_speeds(robot.body_velocity(w)), w, atol=1e-10)
    phi = rng.uniform(-4, 4, 20)
    v = to_world(phi, robot.body_velocity(w))
    np.testing.assert_allclose(robot.wheel_speeds(to_body(phi, v)), w, atol=1e-10)
    # eq. (18): phidot = r (w1 + w2 + w3) / (3 L)
    np.testing.assert_allclose(v[:, 2], robot.wheel_radius_m * w.sum(1) / (3 * robot.wheel_distance_m))


def test_paper_layout_is_B_of_eq_1(robot):
    """J = B^T with B of eq. (1): wheel 1 pushes along +y_m, wheels 2 and 3 at -30 and 210 degrees."""
    L, h = robot.wheel_distance_m, np.sqrt(3) / 2
    np.testing.assert_allclose(robot.B, [[0, h, -h], [1, -0.5, -0.5], [L, L, L]], atol=1e-15)
    explicit = robot.replace(wheels=tuple(Wheel(a, L) for a in (0.0, 240.0, 120.0)))
    assert explicit == robot


def test_traction_satisfies_newtons_law(robot):
    """B T (eq. 2) rotated to the world equals M times the world acceleration (eq. 8)."""
    rng = np.random.default_rng(1)
    for _ in range(10):
        phi = rng.uniform(-3, 3)
        state = np.concatenate([[0.1, -0.2, phi], rng.uniform(-0.8, 0.8, 2), rng.uniform(-10, 10, 1)])
        E = rng.uniform(-12, 12, 3)
        sd = robot.f(state, E)
        T = robot.traction_from_controls(state, E)
        # world acceleration by finite differences of the world velocity along the flow
        h = 1e-6
        v_plus = to_world(phi + h * sd[HEADING], state[TWIST] + h * sd[TWIST])
        v_minus = to_world(phi - h * sd[HEADING], state[TWIST] - h * sd[TWIST])
        a_world = (v_plus - v_minus) / (2 * h)
        force_world = rotation(phi) @ (robot.B @ T)
        np.testing.assert_allclose(force_world, robot.mass_matrix @ a_world, rtol=1e-5, atol=1e-7)
        np.testing.assert_allclose(robot.traction_from_world(phi, a_world), T, rtol=1e-5, atol=1e-7)
        np.testing.assert_allclose(robot.traction(state[TWIST], sd[TWIST]), T, rtol=1e-9, atol=1e-9)


def test_motor_torque_balances_wheel_and_traction(robot):
    """Eq. (10)-(12): tau_m = J_m qdd_m + c_m qd_m + (J_L qdd_L + c_L qd_L + r T)/n with (19)."""
    rng = np.random.default_rng(2)
    state = np.concatenate([[0, 0, 0.4], rng.uniform(-0.8, 0.8, 2), [5.0]])
    E = rng.uniform(-12, 12, 3)
    w = robot.wheel_speeds(state[TWIST])
    wd = robot.wheel_speeds(robot.f(state, E)[TWIST])
    n = robot.gear_ratio
    T = robot.traction_from_controls(state, E)
    tau_L = robot.wheel_inertia_kg_m2 * wd + robot.wheel_damping_N_m_s * w + T * robot.wheel_radius_m
    tau_m = robot.motor_inertia_kg_m2 * n * wd + robot.motor_damping_N_m_s * n * w + tau_L / n
    tau_motor = (E - robot.back_emf_V_s_rad * n * w) * robot.k_lr * robot.torque_constant_N_m_A
    np.testing.assert_allclose(tau_m, tau_motor, rtol=1e-9, atol=1e-12)


def test_inverse_dynamics_inverts_forward(robot):
    rng = np.random.default_rng(3)
    states = np.column_stack([np.zeros((8, 2)), rng.uniform(-3, 3, 8), rng.uniform(-0.8, 0.8, (8, 2)),
                              rng.uniform(-10, 10, 8)])
    E = rng.uniform(-12, 12, (8, 3))
    vdot = robot.f(states, E)[:, TWIST]
    T, E_back = robot.inverse_dynamics(states[:, TWIST], vdot)
    np.testing.assert_allclose(E_back, E, atol=1e-9)
    np.testing.assert_allclose(T, robot.traction_from_controls(states, E), atol=1e-9)
    # row-by-row and vectorised evaluations of the same EOM agree
    for k in range(8):
        np.testing.assert_allclose(robot.f(states[k], E[k]), robot.f(states, E)[k], rtol=1e-14)


def test_k4_term_is_the_rotation_coupling(robot):
    """The S term of the derivation equals the k4 pattern of (13) and does no work."""
    Bi = np.linalg.inv(robot.B)
    K4 = (robot.wheel_radius_m / robot.gear_ratio) ** 2 * Bi @ robot.mass_matrix @ S_MATRIX @ Bi.T
    np.testing.assert_allclose(K4, robot.k4 * K4_PATTERN, atol=1e-20)
    w = np.array([3.0, -7.0, 11.0])
    assert w @ robot.k4_matrix @ w == pytest.approx(0, abs=1e-18)


def test_power_balance_along_a_simulated_motion(robot):
    """Motor-shaft power = damping losses + d/dt kinetic energy, along a real integration."""
    t_switch = np.linspace(0, 0.6, 7)
    rng = np.random.default_rng(4)
    U = rng.uniform(-12, 12, (6, 3))
    t_eval = np.linspace(0, 0.6, 601)
    x0 = np.array([0, 0, 0.2, 0.3, -0.2, 4.0])
    t, X, Uk = robot.simulate(x0, t_switch, U, t_eval=t_eval)
    w = robot.wheel_speeds(X[:, TWIST])
    n = robot.gear_ratio
    tau_m = (Uk - robot.back_emf_V_s_rad * n * w) * robot.k_lr * robot.torque_constant_N_m_A
    p_in = np.sum(tau_m * n * w, axis=1)
    losses = robot.motor_damping_N_m_s * n**2 * np.sum(w**2, 1) + robot.wheel_damping_N_m_s * np.sum(w**2, 1)
    KE = robot.kinetic_energy_J(X[:, TWIST])
    dKE = np.gradient(KE, t)
    inside = np.ones_like(t, bool)
    for ts in t_switch:  # the power jumps at a switch; compare away from them
        inside &= np.abs(t - ts) > 2e-3
    np.testing.assert_allclose(p_in[inside], (losses + dKE)[inside], rtol=2e-3, atol=2e-3 * np.abs(p_in).max())


@pytest.mark.slow
def test_simulation_matches_a_second_integrator(robot):
    """solve_ivp (DOP853) against a fixed-step RK4 written here, and against CVODES."""
    x0 = np.array([0.0, 0.0, 0.1, 0.2, 0.0, -3.0])
    E = np.array([6.0, -3.0, 9.0])
    _, X, _ = robot.simulate(x0, [0.0, 0.3], [E], t_eval=np.array([0.3]))
    h, x = 1e-4, x0.copy()
    for _ in range(3000):
        k1 = robot.f(x, E)
        k2 = robot.f(x + h / 2 * k1, E)
        k3 = robot.f(x + h / 2 * k2, E)
        k4 = robot.f(x + h * k3, E)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(X[-1], x, rtol=1e-8, atol=1e-8)
    times = [0.0, 0.1, 0.25, 0.3]
    U = [E, -E, 0.5 * E]
    a = ZOHIntegrator(robot.dynamics, "scipy").run(x0, times, U, points_per_interval=5)
    b = ZOHIntegrator(robot.dynamics, "cvodes").run(x0, times, U, points_per_interval=5)
    np.testing.assert_allclose(a.t_s, b.t_s)
    np.testing.assert_allclose(a.states, b.states, rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(a.controls[5:10], np.tile(-E, (5, 1)))   # each interval under its own control


def test_cvodes_sweep_equals_the_interval_loop_and_dop853(robot):
    """The one-call CVODES sweep (equally spaced check points) against the same backend interval
    by interval (``t_eval``: the loop) and against scipy's DOP853, on uneven intervals."""
    rng = np.random.default_rng(3)
    H = rng.uniform(0.01, 0.05, 30)
    times = np.concatenate([[0.0], np.cumsum(H)])
    U = rng.uniform(-12.0, 12.0, (30, robot.wheel_count))
    x0 = np.array([0.1, -0.2, 0.3, 0.2, -0.1, 1.0])
    integ = ZOHIntegrator(robot.dynamics, "cvodes")
    swept = integ.run(x0, times, U, points_per_interval=7)
    assert integ._sweeps                                       # it took the one-call path
    grid = swept.t_s.reshape(30, 7)
    loop = [integ.run(x0 if k == 0 else swept.states[7 * k - 1], times[k:k + 2], U[k:k + 1], t_eval=grid[k])
            for k in range(30)]
    np.testing.assert_allclose(swept.t_s, np.concatenate([r.t_s for r in loop]), atol=1e-15)
    np.testing.assert_allclose(swept.states, np.concatenate([r.states for r in loop]), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(swept.controls, np.repeat(U, 7, axis=0))
    dop = ZOHIntegrator(robot.dynamics, "scipy").run(x0, times, U, points_per_interval=7)
    np.testing.assert_allclose(swept.states, dop.states, rtol=1e-7, atol=1e-8)


def test_many_rows_of_the_eom_equal_row_by_row_calls(robot):
    """The chunked evaluation of many states (more than one chunk, the last one partial) gives what
    ``dynamics`` and ``traction_function`` give one state at a time."""
    from planner.robot.model import EOM_CHUNK

    rng = np.random.default_rng(5)
    n = EOM_CHUNK + 123
    X = rng.uniform(-1.0, 1.0, (n, 6))
    E = rng.uniform(-12.0, 12.0, (n, robot.wheel_count))
    xdot, T = robot.f_and_traction(X, E)
    assert xdot.shape == (n, 6) and T.shape == (n, robot.wheel_count)
    for i in (0, 1, EOM_CHUNK - 1, EOM_CHUNK, n - 1):
        one = (np.asarray(robot.dynamics(X[i], E[i])).ravel(), np.asarray(robot.traction_function(X[i], E[i])).ravel())
        np.testing.assert_allclose(xdot[i], one[0], rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(T[i], one[1], rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(robot.f(X[:7], E[:7]), xdot[:7], rtol=1e-13, atol=1e-12)   # the few-rows path


def test_table_II_only_for_the_papers_layout(robot):
    """k1..k4 describe the symmetric three-wheel robot at any size; another layout has no Table II."""
    bigger = robot.replace(wheels=tuple(Wheel(a, 0.1) for a in (30.0, 150.0, 270.0)))
    assert bigger.has_paper_coefficients and bigger.k2 < 0
    uneven = robot.replace(wheels=tuple(Wheel(a, 0.07) for a in (0.0, 150.0, 240.0)))
    four = robot.replace(wheels=tuple(Wheel(a, 0.07) for a in (45.0, 135.0, 225.0, 315.0)))
    for r in (uneven, four):
        assert not r.has_paper_coefficients
        with pytest.raises(ModelError, match="Table II"):
            r.coefficients()


@pytest.mark.parametrize("angles", [(0.0, 240.0, 120.0), (55.0, 135.0, 225.0, 305.0), (0.0, 70.0, 150.0, 200.0, 290.0)])
def test_numpy_twin_equals_the_casadi_dynamics(robot, angles):
    """The check's NumPy right-hand side is the CasADi EOM, state by state."""
    r = robot.replace(wheels=tuple(Wheel(a, 0.06 + 0.01 * k) for k, a in enumerate(angles)))
    rng = np.random.default_rng(len(angles))
    for _ in range(20):
        state = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-4, 4, 1), rng.uniform(-1, 1, 2),
                                rng.uniform(-10, 10, 1)])
        E = rng.uniform(-12, 12, r.wheel_count)
        np.testing.assert_allclose(r.state_derivative(state, E), r.f(state, E), rtol=1e-12, atol=1e-12)
