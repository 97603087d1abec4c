"""The plant under the closed loop (issues 5 and 9): the slip model's contact modes, for robots
with any number of wheels. With every wheel rolling it is the model's equations of motion; a
slipping wheel obeys Newton and Coulomb; slip starts where the demanded traction exceeds
mu m g / N; and held voltages without feedback reproduce robot.simulate, or slip and dissipate."""

import numpy as np
import pytest

from planner.robot.model import STATE_DIM, TWIST
from planner.sim import ControllerGains, SimulationSettings, SlipPlant, simulate
from tests._loads import loads, traction_caps
from tests._sim_helpers import _five, _four, _HeldVoltages


@pytest.fixture(scope="module")
def four(robot):
    return _four(robot)


@pytest.fixture(scope="module", params=[3, 4, 5])
def any_robot(request, robot):
    return {3: lambda r: r, 4: _four, 5: _five}[request.param](robot)


# ----------------------------------------------------------------------------- slip model


def _random_state(rng, robot):
    """A state (pose + body velocity) whose wheels turn at up to ~25 rad/s, and voltages in +-12 V."""
    v = rng.normal(size=3) * np.array([0.6, 0.6, 6.0])
    return np.concatenate([rng.normal(size=3), v]), rng.uniform(-12.0, 12.0, robot.wheel_count)


def test_rolling_plant_is_the_models_eom(any_robot):
    """Every wheel rolling: the slip plant reduces exactly to robot.f and its traction (N = 3, 4, 5)."""
    robot = any_robot
    plant = SlipPlant(robot)
    rng = np.random.default_rng(7)
    for _ in range(20):
        state, E = _random_state(rng, robot)
        state_dot, w_dot, T = plant.state_derivative(state, E)
        np.testing.assert_allclose(state_dot, robot.f(state, E), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(T, robot.traction_from_controls(state, E), rtol=1e-10, atol=1e-10)
        # the wheels keep rolling with the body: d/dt w = J d/dt v / r
        np.testing.assert_allclose(w_dot, robot.wheel_speeds(state_dot[TWIST]), rtol=1e-10, atol=1e-9)
        if robot.wheel_count == 3:  # the traction is unique: the model's inverse dynamics gives it too
            np.testing.assert_allclose(T, robot.traction(state[TWIST], state_dot[TWIST]), rtol=1e-10, atol=1e-9)


def test_slipping_wheels_obey_newton_and_coulomb(any_robot):
    """Some wheels slip: body and wheel equations hold, the rolling wheels' slip stays put.

    Recomputed from the equations of the module docstring, not from the plant's matrices.
    """
    robot = any_robot
    N, r, Jw = robot.wheel_count, robot.wheel_radius_m, robot.wheel_axle_inertia_kg_m2
    plant = SlipPlant(robot, kinetic_friction=0.2)
    rng = np.random.default_rng(3)
    S = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    for _ in range(20):
        state, E = _random_state(rng, robot)
        z = plant.rolling_state(state)
        z[STATE_DIM:] += rng.normal(scale=5.0, size=N)                    # wheels off their rolling speed
        slipping = rng.random(N) < 0.5
        direction = np.where(slipping, np.sign(rng.normal(size=N)), 0.0)
        z_dot, T = plant.derivative(z, E, slipping, direction)
        v, w = z[TWIST], z[STATE_DIM:]
        v_dot, w_dot = z_dot[TWIST], z_dot[STATE_DIM:]
        M = robot.mass_matrix
        np.testing.assert_allclose(M @ (v_dot + v[2] * S @ v), robot.J.T @ T, rtol=1e-9, atol=1e-9)
        torque = robot.torque_per_volt_N_m_V * (E - robot.gear_ratio * robot.back_emf_V_s_rad * w) \
            - robot.wheel_axle_damping_N_m_s * w
        np.testing.assert_allclose(Jw * w_dot, torque - r * T, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(T[slipping], 0.2 * loads(robot)[slipping] * direction[slipping], rtol=1e-10)
        s_dot = r * w_dot - robot.J @ v_dot
        np.testing.assert_allclose(s_dot[~slipping], 0.0, atol=1e-8)
        np.testing.assert_allclose(plant.contact(z, E, slipping, direction), T, rtol=1e-12, atol=1e-12)


def test_rolling_step_is_the_full_step(any_robot):
    """The all-rolling shortcut of SlipPlant.step equals the full (v, w) step with its projection."""
    robot = any_robot
    plant = SlipPlant(robot, slip=False)            # random states need any traction: no slip here
    rng = np.random.default_rng(11)
    none, zeros = np.zeros(robot.wheel_count, bool), np.zeros(robot.wheel_count)
    for _ in range(20):
        state, E = _random_state(rng, robot)
        z = plant.rolling_state(state)
        fast, full = plant.step(z, E, none, zeros, 1e-3), plant.step_in_modes(z, E, none, zeros, 1e-3)
        np.testing.assert_allclose(fast.z, full.z, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fast.traction_N, full.traction_N, rtol=1e-12, atol=1e-12)
        assert not fast.slipped.any() and not fast.slipping.any()
    # with slip: the shortcut hands over to the full step as soon as a wheel needs more than mu m g/N
    slippy = SlipPlant(robot)
    z = slippy.rolling_state(np.zeros(STATE_DIM))
    big = slippy.step(z, np.full(robot.wheel_count, 12.0), none, zeros, 1e-3)
    caps = traction_caps(robot)
    assert big.slipped.any()
    np.testing.assert_allclose(np.abs(big.traction_N[big.slipped]), caps[big.slipped], rtol=1e-10)


def test_slip_starts_where_the_demanded_traction_exceeds_mu_m_g_over_N(four):
    """At rest the rolling traction is linear in E: scale a voltage pattern to just below and
    just above mu N_i (N = 4, each wheel's static load) and the plant keeps rolling, then slips the
    wheel that needs most of its own limit."""
    robot, N = four, 4
    caps = traction_caps(robot)
    assert caps.sum() == pytest.approx(robot.friction * robot.mass_kg * robot.gravity_m_s2, rel=1e-12)
    plant = SlipPlant(robot)
    rest = np.zeros(STATE_DIM)
    z = plant.rolling_state(rest)
    pattern = np.array([1.0, -0.4, 0.7, 0.2])
    T1 = robot.traction_from_controls(rest, pattern)                     # the model's traction per unit pattern
    i = int(np.argmax(np.abs(T1) / caps))
    scale = 1.0 / (np.abs(T1) / caps).max()
    limit = caps[i]
    none, zeros = np.zeros(N, bool), np.zeros(N)
    mode, direction, T = plant.modes(z, 0.999 * scale * pattern, none, zeros)
    assert not mode.slipping.any()
    np.testing.assert_allclose(T, 0.999 * scale * T1, rtol=1e-10)
    mode, direction, T = plant.modes(z, 1.001 * scale * pattern, none, zeros)
    assert mode.slipping.tolist() == [j == i for j in range(N)]
    assert direction[i] == np.sign(T1[i]) and T[i] == pytest.approx(np.sign(T1[i]) * limit, rel=1e-12)
    assert (np.abs(T[~mode.slipping]) <= caps[~mode.slipping]).all()
    # the same through the closed loop (held voltages, no feedback): slips in the first period or not at all
    gains = ControllerGains(0.0, 0.0, (0.0,) * 3, (0.0,) * 3, voltage_feedforward=1.0)
    runs = {f: simulate(robot, _HeldVoltages([0.0, 0.01], [f * scale * pattern]), gains,
                        SimulationSettings(settle_s=0.0), initial_state=rest) for f in (0.999, 1.001)}
    assert not runs[0.999].slipping[0].any()
    assert runs[1.001].slipping[0].tolist() == [j == i for j in range(N)]
    assert runs[1.001].traction_N[0, i] == pytest.approx(np.sign(T1[i]) * limit, rel=1e-12)


# -------------------------------------------------- open loop: held voltages, no feedback


@pytest.mark.parametrize("wheels", [3, 4])
def test_open_loop_without_slip_follows_the_model_integrator(robot, wheels):
    """Held voltages, no feedback, tractions inside mu m g/N: the simulator integrates the EOM."""
    bot = robot if wheels == 3 else _four(robot)
    times = np.linspace(0.0, 1.0, 11)
    tk = times[:-1]
    volts = np.column_stack([np.sin(3 * tk), 0.8 * np.cos(2 * tk), -0.5 + 0.5 * tk, 0.3 * np.sin(tk)])[:, :wheels]
    gains = ControllerGains(0.0, 0.0, (0.0,) * 3, (0.0,) * 3, voltage_feedforward=1.0)
    x0 = np.array([0.1, -0.2, 0.3, 0.05, -0.02, 0.4])
    res = simulate(bot, _HeldVoltages(times, volts), gains, SimulationSettings(settle_s=0.0), initial_state=x0)
    assert not res.slipped and res.max_traction_ratio < 1.0
    # the plan's held voltages, each over its own interval (at t = 1 s the plan has ended)
    np.testing.assert_allclose(res.voltages_V[:-1], np.repeat(volts, 100, axis=0), atol=1e-12)
    _, ref, _ = bot.simulate(x0, times, volts, t_eval=res.t_s)
    np.testing.assert_allclose(res.pose, ref[:, :3], atol=2e-6)
    np.testing.assert_allclose(res.states[:, TWIST], ref[:, TWIST], atol=2e-5)
    np.testing.assert_allclose(res.wheel_speeds_rad_s, bot.wheel_speeds(ref[:, TWIST]), atol=2e-4)
    np.testing.assert_allclose(res.slip_velocity_m_s, 0.0, atol=1e-12)


def test_full_voltage_from_rest_slips_and_dissipates(robot):
    """+12 V on wheel 1 from rest asks for far more than mu m g/3: the wheel spins and slips."""
    times = np.array([0.0, 0.3])
    gains = ControllerGains(0.0, 0.0, (0.0,) * 3, (0.0,) * 3, voltage_feedforward=1.0)
    res = simulate(robot, _HeldVoltages(times, [[12.0, 0.0, 0.0]]), gains, SimulationSettings(settle_s=0.0),
                   initial_state=np.zeros(6))
    assert res.slip_time_s[0] > 0.25
    lim = traction_caps(robot)[0]
    slip = res.slipping[:, 0]
    np.testing.assert_allclose(np.abs(res.traction_N[slip, 0]), lim, rtol=1e-12)  # kinetic friction, mu_k = mu
    assert (res.slip_velocity_m_s[slip, 0][1:] > 0).all()                       # wheel faster than the ground
    # energy balance of the contact: integral of T s dt, recomputed from the histories
    energy = float(np.sum(res.traction_N[slip, 0] * res.slip_velocity_m_s[slip, 0]) * res.dt_s)
    assert res.slip_energy_J[0] == pytest.approx(energy, rel=0.02)
    assert res.slip_energy_J[0] > 0
    # a smaller kinetic coefficient transmits less and lets the wheel spin faster
    low = simulate(robot, _HeldVoltages(times, [[12.0, 0.0, 0.0]]), gains,
                   SimulationSettings(settle_s=0.0, kinetic_friction=0.15), initial_state=np.zeros(6))
    assert np.abs(low.traction_N[low.slipping[:, 0], 0]).max() == pytest.approx(0.15 * loads(robot)[0])
    assert low.wheel_speeds_rad_s[-1, 0] > res.wheel_speeds_rad_s[-1, 0]


def test_four_wheels_slip_at_a_quarter_of_the_weight(four):
    """Full voltage on two opposite wheels of the four-wheel robot: kinetic friction mu_k N_i (each wheel's
    static load; they sum to m g)."""
    gains = ControllerGains(0.0, 0.0, (0.0,) * 3, (0.0,) * 3, voltage_feedforward=1.0)
    res = simulate(four, _HeldVoltages([0.0, 0.2], [[12.0, 0.0, -12.0, 0.0]]), gains,
                   SimulationSettings(settle_s=0.0, kinetic_friction=0.3), initial_state=np.zeros(6))
    for i in (0, 2):
        slip = res.slipping[:, i]
        assert slip.sum() * res.dt_s > 0.15
        np.testing.assert_allclose(np.abs(res.traction_N[slip, i]), 0.3 * loads(four)[i], rtol=1e-10)
    assert min(res.slip_energy_J[0], res.slip_energy_J[2]) > 0
    assert len(res.slip_time_s) == 4 and res.summary()["wheels"] == 4
