"""Closed loop (issue 5): the paper's controller, saturation, wheel slip, Section 2.3 and Table IV."""

import argparse
import json
import math

import numpy as np
import pytest

import planner.problem as pp
from planner.baselines import Samples
from planner.errors import InfeasibleProblem, PlannerError, ProblemFileError
from planner.pipeline import baseline_motion
from planner.simulation import (
    CircleReference,
    ControllerGains,
    SimulationResult,
    SimulationSettings,
    SlipPlant,
    register_cli,
    simulate,
    simulate_problem,
    translational_response,
)

from .conftest import ROOT


@pytest.fixture(scope="module")
def table4():
    """Closed-loop runs of the three Table IV trapezoids with the default gains."""
    out = {}
    for case in (1, 2, 3):
        problem = pp.load_problem(ROOT / "problems" / f"table4_case{case}.yaml")
        out[case] = simulate_problem(problem)
    return out


@pytest.fixture(scope="module")
def circle():
    problem = pp.load_problem(ROOT / "problems" / "circle.yaml")
    return problem, simulate_problem(problem)


# ----------------------------------------------------------------------------- slip model


def test_slip_model_reduces_to_the_eom_when_no_wheel_slips(robot):
    plant = SlipPlant(robot)
    rng = np.random.default_rng(7)
    for _ in range(20):
        state = np.concatenate([rng.normal(size=3), rng.normal(scale=25.0, size=3)])
        E = rng.uniform(-12.0, 12.0, 3)
        state_dot, v_dot, T = plant.state_derivative(state, E)
        np.testing.assert_allclose(state_dot, robot.f(state, E), rtol=1e-10, atol=1e-9)
        # the body keeps rolling with its wheels: d/dt v_body = r B^-T d/dt w
        np.testing.assert_allclose(v_dot, robot.body_velocity(state_dot[3:]), rtol=1e-10, atol=1e-9)
        # and the stick tractions are those the model's traction formula (8)-(9) needs
        np.testing.assert_allclose(T, robot.traction(robot.body_velocity(state[3:]), v_dot), rtol=1e-10, atol=1e-9)


class _HeldVoltages:
    """A 'plan' that only carries held voltages (its kinematic samples are not used: zero gains)."""

    def __init__(self, times_s, voltages_V):
        self.times_s, self.voltages_V = np.asarray(times_s), np.asarray(voltages_V)
        self.duration_s = float(times_s[-1])

    def sample(self, t):
        t = np.atleast_1d(t)
        z = np.zeros((len(t), 3))
        return Samples(t, z, z, z)


def test_open_loop_without_slip_follows_the_model_integrator(robot):
    """Held voltages, no feedback, tractions inside mu m g/3: the simulator integrates (20)."""
    times = np.linspace(0.0, 1.0, 11)
    volts = np.column_stack([np.sin(3 * times[:-1]), 0.8 * np.cos(2 * times[:-1]), -0.5 + 0.5 * times[:-1]])
    gains = ControllerGains(0.0, 0.0, (0.0,) * 3, (0.0,) * 3, voltage_feedforward=1.0)
    x0 = np.array([0.1, -0.2, 0.3, 0.0, 0.0, 0.0])
    res = simulate(robot, _HeldVoltages(times, volts), gains, SimulationSettings(settle_s=0.0), initial_state=x0)
    assert not res.slipped and res.max_traction_ratio < 1.0
    _, ref, _ = robot.simulate(x0, times, volts, t_eval=res.t_s)
    np.testing.assert_allclose(res.pose, ref[:, :3], atol=2e-6)
    np.testing.assert_allclose(res.wheel_speeds_rad_s, ref[:, 3:], atol=2e-4)


def test_full_voltage_from_rest_slips_and_dissipates(robot):
    """+12 V on wheel 1 from rest asks for far more than mu m g/3: the wheel spins and slips."""
    times = np.array([0.0, 0.3])
    gains = ControllerGains(0.0, 0.0, (0.0,) * 3, (0.0,) * 3, voltage_feedforward=1.0)
    res = simulate(robot, _HeldVoltages(times, [[12.0, 0.0, 0.0]]), gains, SimulationSettings(settle_s=0.0),
                   initial_state=np.zeros(6))
    assert res.slip_time_s[0] > 0.25
    lim = robot.traction_limit_N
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
    assert np.abs(low.traction_N[low.slipping[:, 0], 0]).max() == pytest.approx(0.15 * robot.mass_kg * 9.81 / 3)
    assert low.wheel_speeds_rad_s[-1, 0] > res.wheel_speeds_rad_s[-1, 0]


# ------------------------------------------------------------------------------- gains


def test_default_gains_follow_the_stated_criterion(robot):
    g = ControllerGains.design(robot)
    J = robot.k1 - robot.k2
    b = robot.k_lr * robot.torque_constant_N_m_A / robot.gear_ratio / J
    a = (robot.k3 + robot.k_lr * robot.torque_constant_N_m_A * robot.back_emf_V_s_rad) / J
    # wheel loop: s^2 + (a + b Kp) s + b Ki = s^2 + 2 * 2.5 * 60 s + 60^2
    assert a + b * g.wheel_kp_V_s_rad == pytest.approx(2 * 2.5 * 60.0)
    assert b * g.wheel_ki_V_rad == pytest.approx(60.0**2)
    assert g.wheel_kp_V_s_rad == pytest.approx(8.92, abs=0.01)
    assert g.wheel_ki_V_rad == pytest.approx(109.4, abs=0.1)
    assert g.pose_kp_1_s == (12.0, 12.0, 12.0) and g.pose_ki_1_s2 == (36.0, 36.0, 36.0)
    # the criterion: the cascade's step response overshoots by less than 5 % (and zeta = 2 would not do)
    from scipy import signal

    def overshoot(gains):
        w = np.logspace(-2, 5, 4000)
        Gs = lambda s: translational_response(robot, gains, s)  # noqa: E731
        # the step response from the frequency response is awkward; use the rational form instead
        kp, ki = gains.wheel_kp_V_s_rad, gains.wheel_ki_V_rad
        Kp, Ki = gains.pose_kp_1_s[0], gains.pose_ki_1_s2[0]
        Hn, Hd = np.array([b * kp, b * ki]), np.array([1.0, a + b * kp, b * ki])
        num = np.polymul(Hn, [1.0, Kp, Ki])
        den = np.polyadd(np.polymul(Hd, [1.0, 0.0, 0.0]), np.polymul(Hn, [Kp, Ki]))
        s = 1j * w[::400]
        np.testing.assert_allclose(np.polyval(num, s) / np.polyval(den, s), Gs(s), rtol=1e-9)
        _, y = signal.step((num, den), T=np.linspace(0, 3, 30001))
        return y.max() - 1.0

    assert 0.04 < overshoot(g) < 0.05
    assert overshoot(ControllerGains.design(robot, wheel_damping=2.0)) > 0.05


def test_controller_section_of_the_robot_file(robot, tmp_path):
    g = ControllerGains.from_mapping(robot, {"wheel_kp": 5.0, "pose_kp": [1.0, 2.0, 3.0], "pose_bandwidth": 4.0})
    assert g.wheel_kp_V_s_rad == 5.0 and g.pose_kp_1_s == (1.0, 2.0, 3.0)
    assert g.pose_ki_1_s2 == (16.0, 16.0, 16.0)               # from the design at 4 rad/s
    assert g.wheel_ki_V_rad == ControllerGains.design(robot).wheel_ki_V_rad
    with pytest.raises(ProblemFileError, match="controller.wheel_gain"):
        ControllerGains.from_mapping(robot, {"wheel_gain": 1.0}, "robot.yaml")
    with pytest.raises(ProblemFileError, match="controller"):
        ControllerGains.from_mapping(robot, {"pose_ki": [1.0, 2.0]}, "robot.yaml")
    # read through a problem's robot file
    model = (ROOT / "models" / "ou_phase6.yaml").read_text() + "controller: {wheel_damping: 1.0, wheel_kp: 4.0}\n"
    (tmp_path / "robot.yaml").write_text(model)
    prob = (ROOT / "problems" / "table4_case1.yaml").read_text().replace("../models/ou_phase6.yaml", "robot.yaml")
    (tmp_path / "p.yaml").write_text(prob)
    g2 = ControllerGains.for_problem(pp.load_problem(tmp_path / "p.yaml"))
    assert g2.wheel_kp_V_s_rad == 4.0
    assert g2.wheel_ki_V_rad == pytest.approx(g.wheel_ki_V_rad)
    with pytest.raises(PlannerError):
        ControllerGains.design(robot, wheel_bandwidth_rad_s=1.0)  # slower than the open-loop pole


# ------------------------------------------------------------------------- Section 2.3


def test_circle_of_section_2_3(circle):
    """Eq. (24): the tracked circle stays within 0.05 mm of the commanded one.

    Figure 5 shows it "just inside". The paper's controller (velocity feed-forward, PI pose
    loop, PI wheel loop) gives, in steady state, a radius scaled by |G(j 1 rad/s)| of the
    cascade, and for these gains |G| > 1: the simulated circle lies just *outside*, by 3.95 um,
    as the closed form predicts. Asserted: sign and size of the radial error, and their
    agreement with the closed form.
    """
    problem, res = circle
    ref = problem.reference
    assert res.t_s[-1] == pytest.approx(2 * math.pi, abs=1e-3)
    radial = np.hypot(res.pose[:, 0] - ref.center[0], res.pose[:, 1] - ref.center[1]) - ref.radius_m
    assert np.abs(radial).max() < 5e-5
    assert radial.min() > -1e-9                      # never inside
    assert res.tracking_error_max_m < 1e-4 and not res.slipped and res.saturation_time_s == 0
    G = translational_response(problem.robot, ControllerGains.for_problem(problem), 1j * ref.rate_rad_s)
    steady = (res.t_s > 2.0)
    predicted = ref.radius_m * (abs(G) - 1.0)
    assert predicted > 0
    assert radial[steady].mean() == pytest.approx(predicted, rel=0.02)
    assert np.ptp(radial[steady]) < 0.01 * predicted
    # the phase of the tracked point against the commanded one is G's phase (a tiny lead)
    ang = np.unwrap(np.arctan2(res.pose[:, 1] - 0.5, res.pose[:, 0] - 0.5))
    ang_ref = np.unwrap(np.arctan2(res.reference_pose[:, 1] - 0.5, res.reference_pose[:, 0] - 0.5))
    assert (ang - ang_ref)[steady].mean() == pytest.approx(np.angle(G), rel=0.02)


def test_circle_reference_is_eq_24():
    c = CircleReference((0.5, 0.5), 0.3, 1.0, 2 * math.pi / 3)
    s = c.sample([0.0, math.pi / 2])
    np.testing.assert_allclose(s.pose[0], [0.8, 0.5, 2 * math.pi / 3], atol=1e-15)  # point A
    np.testing.assert_allclose(s.pose[1], [0.5, 0.8, 2 * math.pi / 3], atol=1e-15)
    np.testing.assert_allclose(s.velocity[0], [0.0, 0.3, 0.0], atol=1e-15)
    assert c.duration_s == pytest.approx(2 * math.pi)


# ---------------------------------------------------------------------------- Table IV


def test_table_IV_case_1_tracks_without_slip(table4):
    r1, r2 = table4[1], table4[2]
    assert sum(r1.slip_time_s) < 0.05
    assert r1.max_traction_ratio < 1.0
    assert r1.saturation_time_s == 0.0
    assert r1.tracking_error_max_m < 1e-3
    assert r1.tracking_error_rms_m < r2.tracking_error_rms_m / 5
    assert r1.tracking_error_max_m < r2.tracking_error_max_m / 5
    assert r1.final_position_error_m < 2e-4


def test_table_IV_case_2_saturates_at_its_cruise_speed(table4):
    r = table4[2]
    speed = np.hypot(r.reference_velocity[:, 0], r.reference_velocity[:, 1])
    sat = r.saturated.any(axis=1)
    cruise = speed > 1.1
    # wheel 1 saturates while the commanded speed is above 1.1 m/s: 1.2 m/s is out of reach there
    assert sat[cruise].sum() * r.dt_s > 0.1
    assert r.saturated[cruise, 0].sum() > 0.5 * sat[cruise].sum()
    # the actual speed falls short of 1.2 m/s while saturated
    actual = np.hypot(r.velocity[:, 0], r.velocity[:, 1])
    assert actual[cruise & sat].max() < 1.19
    # case 1 (1.0 m/s) never saturates
    assert table4[1].saturation_time_s == 0.0
    assert r.tracking_error_max_m > 2e-3


def test_table_IV_case_3_slips(table4):
    r = table4[3]
    assert max(r.slip_time_s) > 0.5
    assert r.slip_energy_J[0] > 0.5
    assert r.tracking_error_max_m > 0.03
    assert r.heading_error_max_rad > 0.1  # a slipping wheel turns the robot
    # the slip begins in the first blend (1.5 m/s^2 > the no-slip cone's 1.28 m/s^2 in that direction)
    first = r.t_s[r.slipping.any(axis=1)][0]
    assert first < 0.05


def test_feedforward_voltage_option_removes_the_lag(robot, table4):
    motion = baseline_motion(pp.load_problem(ROOT / "problems" / "table4_case1.yaml"))
    ff = simulate(robot, motion, ControllerGains.design(robot, voltage_feedforward=1.0))
    assert ff.tracking_error_max_m < table4[1].tracking_error_max_m / 5
    assert not ff.slipped


# ------------------------------------------------------------------------ optimal plan


@pytest.fixture(scope="module")
def margin_plan():
    from planner.solve import solve

    problem = pp.load_problem(ROOT / "problems" / "table3.yaml")
    problem = problem.with_planner(margins=pp.Margins(0.1, 0.1, 0.1), intervals=30, starts=1, refine=False)
    plan = solve(problem)
    assert plan.verified
    return problem, plan


def test_optimal_plan_with_margins_executes_closed_loop(margin_plan):
    problem, plan = margin_plan
    res = simulate(problem.robot, plan, ControllerGains.for_problem(problem))
    assert res.tracking_error_max_m < 1e-3
    assert not res.slipped and res.saturation_time_s == 0.0
    assert res.max_traction_ratio < 1.0


def test_optimal_plan_on_a_slippery_floor_slips(margin_plan):
    problem, plan = margin_plan
    floor = problem.robot.replace(friction=0.7 * problem.robot.friction)
    res = simulate(floor, plan, ControllerGains.for_problem(problem))
    assert sum(res.slip_time_s) > 0.5
    assert sum(res.slip_energy_J) > 0


# ---------------------------------------------------------------------- settings, CLI


def test_noise_is_seeded_and_delay_costs_accuracy(robot):
    motion = baseline_motion(pp.load_problem(ROOT / "problems" / "table4_case1.yaml"))
    base = SimulationSettings(pose_noise_std=(1e-3, 1e-3, 1e-3), seed=3)
    a = simulate(robot, motion, settings=base)
    b = simulate(robot, motion, settings=base)
    c = simulate(robot, motion, settings=SimulationSettings(pose_noise_std=(1e-3, 1e-3, 1e-3), seed=4))
    np.testing.assert_array_equal(a.pose, b.pose)
    assert not np.array_equal(a.pose, c.pose)
    clean = simulate(robot, motion)
    late = simulate(robot, motion, settings=SimulationSettings(pose_delay_s=0.03))
    assert late.tracking_error_max_m > clean.tracking_error_max_m


def test_result_is_typed(table4):
    r = table4[1]
    assert isinstance(r, SimulationResult)
    n = len(r.t_s)
    for name in ("pose", "velocity", "voltages_V", "traction_N", "wheel_speeds_rad_s", "slipping", "saturated"):
        assert getattr(r, name).shape == (n, 3)
    assert np.all(np.abs(r.voltages_V) <= 12.0 + 1e-12)


def _cli(argv):
    p = argparse.ArgumentParser()
    sub = p.add_subparsers()
    register_cli(sub)
    args = p.parse_args(argv)
    return args.func(args)


def test_cli_json(capsys, tmp_path):
    code = _cli(["simulate", str(ROOT / "problems" / "table4_case3.yaml"), "--json", "--plot", str(tmp_path)])
    assert code == 0                                    # whatever it observed
    rep = json.loads(capsys.readouterr().out)
    assert rep["plan"] == "trapezoid"
    for key in ("tracking_error_rms_m", "tracking_error_max_m", "saturation_time_s"):
        assert isinstance(rep[key], float)
    assert len(rep["slip_time_s"]) == 3 and len(rep["slip_energy_J"]) == 3
    assert max(rep["slip_time_s"]) > 0.5
    assert len(rep["plots"]) == 2
    for p in rep["plots"]:
        assert open(p, "rb").read(8) == b"\x89PNG\r\n\x1a\n"


def test_cli_text_and_plan_choice(capsys):
    assert _cli(["simulate", str(ROOT / "problems" / "circle.yaml")]) == 0
    out = capsys.readouterr().out
    assert "circle: reference" in out and "tracking error" in out and "slip" in out
    assert _cli(["simulate", str(ROOT / "problems" / "table4_case1.yaml"), "--plan", "cubic", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["plan"] == "cubic"
    with pytest.raises(InfeasibleProblem):
        _cli(["simulate", str(ROOT / "problems" / "circle.yaml"), "--plan", "cubic"])
