"""Closed loop (issues 5 and 9): the paper's controller and its gains, saturation, Section 2.3 and
Table IV, optimal plans, settings and the CLI, for robots with any number of wheels.

The plant itself (slip model, contact modes, open-loop runs) is tested in test_sim_plant.py."""

import argparse
import json
import math

import numpy as np
import pytest

import planner.problem.frozen as pp
from planner.cli.simulate import register_cli
from planner.errors import InfeasibleProblem, PlannerError, ProblemFileError
from planner.field.problem_baseline import baseline_motion
from planner.motion.baselines import CubicTrajectory
from planner.plots.sim import history_figure, write_simulation_plots
from planner.robot.model import STATE_DIM, TWIST, Wheel
from planner.sim import (
    CircleReference,
    ControllerGains,
    SimulationError,
    SimulationResult,
    SimulationSettings,
    simulate,
    simulate_problem,
    translational_mode,
    translational_response,
)
from planner.sim.reference import body_reference, feedforward_voltages, reference_on_grid
from tests._sim_helpers import _five, _four, _HeldVoltages
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def four(robot):
    return _four(robot)


@pytest.fixture(scope="module")
def five(robot):
    return _five(robot)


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


# ------------------------------------------------------------------------------- gains


@pytest.mark.slow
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


def test_translational_mode_is_the_paper_k1_minus_k2_and_a_kinetic_energy_ratio(robot, four, five):
    """Paper: I_t = n^2 (k1 - k2) of (20). Any N: the largest kinetic energy of a pure translation
    per unit sum of squared wheel speeds, recomputed on a grid of directions from robot.kinetic_energy_J."""
    mode = translational_mode(robot)
    assert mode.inertia_kg_m2 == pytest.approx(robot.gear_ratio**2 * (robot.k1 - robot.k2), rel=1e-12)
    g = robot.k_lr * robot.torque_constant_N_m_A
    assert mode.pole_rad_s == pytest.approx((robot.k3 + g * robot.back_emf_V_s_rad) / (robot.k1 - robot.k2))
    assert mode.pole_rad_s == pytest.approx(6.69, abs=0.01)
    g0 = ControllerGains.design(robot)
    poles = np.roots([mode.inertia_kg_m2, mode.damping_N_m_s + mode.gain_N_m_V * g0.wheel_kp_V_s_rad,
                      mode.gain_N_m_V * g0.wheel_ki_V_rad])
    np.testing.assert_allclose(np.sort(-poles.real), [12.52, 287.48], atol=0.01)  # the docstring's figures
    a = np.linspace(0.0, np.pi, 20001)
    for bot in (robot, four, five):
        v = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
        ratio = bot.kinetic_energy_J(v) / (0.5 * np.sum(bot.wheel_speeds(v) ** 2, axis=1))
        assert translational_mode(bot).inertia_kg_m2 == pytest.approx(ratio.max(), rel=1e-7)
        gains = ControllerGains.design(bot)
        m = translational_mode(bot)
        b_ = m.gain_N_m_V / m.inertia_kg_m2
        assert m.pole_rad_s + b_ * gains.wheel_kp_V_s_rad == pytest.approx(2 * 2.5 * 60.0)
        assert b_ * gains.wheel_ki_V_rad == pytest.approx(60.0**2)
        if bot is robot:  # the paper's robot is isotropic ...
            assert np.ptp(ratio) < 1e-12 * ratio.max()
        elif bot is four:  # ... the four-wheel layout is not: its heavier (design) direction is y
            assert np.ptp(ratio) > 0.05 * ratio.max() and abs(np.sin(a[np.argmax(ratio)])) > 0.99


# ------------------------------------------------------------------------- Section 2.3


@pytest.mark.slow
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


@pytest.mark.slow
def test_four_wheels_track_the_circle_as_the_closed_form_predicts(robot):
    """Four wheels 90 deg apart (isotropic, translation decoupled from rotation): the Section 2.3
    circle's radial error is r (|G(j w)| - 1) with the four-wheel gains, and its phase G's phase."""
    square = robot.replace(wheels=tuple(Wheel(a, 0.08) for a in (45, 135, 225, 315)), name="square")
    ref = CircleReference((0.5, 0.5), 0.3, 1.0, 0.3)
    res = simulate(square, ref, settings=SimulationSettings(settle_s=0.0))
    assert not res.slipped and res.saturation_time_s == 0 and res.voltages_V.shape[1] == 4
    radial = np.hypot(res.pose[:, 0] - 0.5, res.pose[:, 1] - 0.5) - 0.3
    G = translational_response(square, ControllerGains.design(square), 1j * ref.rate_rad_s)
    steady = res.t_s > 2.0
    assert radial[steady].mean() == pytest.approx(0.3 * (abs(G) - 1.0), rel=0.02)
    assert np.ptp(radial[steady]) < 0.01 * radial[steady].mean()
    ang = np.unwrap(np.arctan2(res.pose[:, 1] - 0.5, res.pose[:, 0] - 0.5))
    ang_ref = np.unwrap(np.arctan2(res.reference_pose[:, 1] - 0.5, res.reference_pose[:, 0] - 0.5))
    assert (ang - ang_ref)[steady].mean() == pytest.approx(np.angle(G), rel=0.02)
    assert res.heading_error_max_rad < 1e-6


@pytest.fixture(scope="module")
def four_cubic(four):
    """The four-wheel robot along a rotating cubic (0.6 m, 0.3 m, 1 rad in 2.5 s), closed loop."""
    motion = CubicTrajectory.through([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.6, 0.3, 1.0], [0.0, 0.0, 0.0], 2.5)
    return motion, simulate(four, motion, label="four: cubic")


@pytest.mark.slow
def test_four_wheels_track_a_cubic_without_slip(four, four_cubic):
    motion, res = four_cubic
    assert not res.slipped and res.saturation_time_s == 0.0 and res.max_traction_ratio < 0.8
    assert res.tracking_error_max_m < 3e-4 and res.heading_error_max_rad < 1e-3
    assert res.final_position_error_m < 1e-4
    # rolling all along: the recorded traction is the model's EOM at the recorded states and voltages
    np.testing.assert_allclose(res.traction_N, four.traction_from_controls(res.states, res.voltages_V),
                               rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(res.wheel_speeds_rad_s, four.wheel_speeds(res.states[:, TWIST]), atol=1e-9)
    assert np.abs(res.slip_velocity_m_s).max() < 1e-12
    # the commanded wheel speeds are the inverse kinematics of a rolling motion: inside the range of J
    resid = res.wheel_speed_commands_rad_s - four.wheel_speeds(four.body_velocity(res.wheel_speed_commands_rad_s))
    assert np.abs(resid).max() < 1e-9
    # with the inverse-dynamics feed-forward (the model's own) the lag all but disappears
    ff = simulate(four, motion, ControllerGains.design(four, voltage_feedforward=1.0))
    assert ff.tracking_error_max_m < res.tracking_error_max_m / 20
    assert not ff.slipped


def test_feedforward_is_the_inverse_dynamics_of_the_reference(four, four_cubic):
    motion, _ = four_cubic
    ref = reference_on_grid(motion, np.linspace(0.0, 3.0, 301))
    v, dv = body_reference(ref)
    # independent: differentiate v_body = R^T v_world numerically (inside the motion: at its end the
    # acceleration jumps to the constant-velocity continuation's zero)
    inside = slice(1, 249)
    np.testing.assert_allclose(dv[inside], np.gradient(v, ref.t, axis=0)[inside], atol=2e-3)
    np.testing.assert_allclose(dv[260:], 0.0, atol=1e-15)
    E = feedforward_voltages(four, motion, ref)
    assert E.shape == (301, 4)
    np.testing.assert_allclose(four.f(np.column_stack([ref.pose, v]), E)[:, TWIST], dv, atol=1e-9)
    # a plan's held voltages come first, the inverse dynamics after its end
    plan = _HeldVoltages([0.0, 1.0, 2.0], [[1.0, 2.0, 3.0, 4.0], [-1.0, 0.0, 1.0, 0.0]])
    Ep = feedforward_voltages(four, plan, ref)
    np.testing.assert_array_equal(Ep[ref.t < 1.0 - 1e-6], [[1.0, 2.0, 3.0, 4.0]] * int(np.sum(ref.t < 1.0 - 1e-6)))
    np.testing.assert_array_equal(Ep[(ref.t >= 1.0) & (ref.t < 2.0 - 1e-6)][0], [-1.0, 0.0, 1.0, 0.0])
    np.testing.assert_allclose(Ep[ref.t >= 2.0], E[ref.t >= 2.0])
    with pytest.raises(SimulationError, match="4 wheels"):
        feedforward_voltages(four, _HeldVoltages([0.0, 1.0], [[1.0, 2.0, 3.0]]), ref)


@pytest.mark.slow
def test_initial_state_is_pose_and_body_velocity(four):
    x0 = np.array([0.2, -0.1, 0.5, 0.3, -0.1, 0.8])
    res = simulate(four, CircleReference((0.0, 0.0), 0.2, 1.0), initial_state=x0,
                   settings=SimulationSettings(settle_s=0.0))
    np.testing.assert_allclose(res.states[0], x0, atol=1e-15)
    np.testing.assert_allclose(res.wheel_speeds_rad_s[0], four.wheel_speeds(x0[TWIST]), atol=1e-14)
    with pytest.raises(SimulationError, match="vx_body"):
        simulate(four, CircleReference((0.0, 0.0), 0.2, 1.0), initial_state=np.zeros(7))


@pytest.mark.slow
def test_plots_show_every_wheel(four_cubic, tmp_path):
    _, res = four_cubic
    fig = history_figure(res)
    labels = [ln.get_label() for ln in fig.axes[3].lines]
    assert [lb for lb in labels if lb.startswith("E")] == ["E1", "E2", "E3", "E4"]
    assert fig.axes[4].get_ylabel() == "T / (mu m g/4)"
    paths = write_simulation_plots(res, tmp_path, stem="four cubic")
    assert [p.name for p in paths] == ["four_cubic_path.png", "four_cubic_history.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


# ---------------------------------------------------------------------------- Table IV


@pytest.mark.slow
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
    from planner.solve.api import solve

    problem = pp.load_problem(ROOT / "problems" / "table3.yaml")
    problem = problem.with_settings(margins=pp.Margins(0.1, 0.1, 0.1), intervals=30, starts=1, refine=False)
    plan = solve(problem)
    assert plan.verified
    return problem, plan


@pytest.mark.slow
def test_optimal_plan_with_margins_executes_closed_loop(margin_plan):
    problem, plan = margin_plan
    res = simulate(problem.robot, plan, ControllerGains.for_problem(problem))
    assert res.tracking_error_max_m < 1e-3
    assert not res.slipped and res.saturation_time_s == 0.0
    assert res.max_traction_ratio < 1.0


def test_optimal_plan_own_voltages_reproduce_it_open_loop(margin_plan):
    """The plan's held voltages alone (feed-forward 1, no feedback) drive the plant along the plan:
    it starts on the plan's state and uses the plan's traction (0.9 of mu m g/N with its margins)."""
    problem, plan = margin_plan
    res = simulate(problem.robot, plan, ControllerGains(0.0, 0.0, (0.0,) * 3, (0.0,) * 3, voltage_feedforward=1.0))
    np.testing.assert_allclose(res.states[0], plan.states[0], atol=1e-12)
    assert not res.slipped
    plan_ratio = np.abs(plan.traction_N).max() / problem.robot.traction_limit_N
    assert res.max_traction_ratio == pytest.approx(plan_ratio, abs=0.005)
    assert res.tracking_error_max_m < 5e-3  # open loop, switching on the 1 ms grid instead of at times_s


@pytest.mark.slow
def test_optimal_plan_on_a_slippery_floor_slips(margin_plan):
    problem, plan = margin_plan
    floor = problem.robot.replace(friction=0.7 * problem.robot.friction)
    res = simulate(floor, plan, ControllerGains.for_problem(problem))
    assert sum(res.slip_time_s) > 0.5
    assert sum(res.slip_energy_J) > 0


# ---------------------------------------------------------------------- settings, CLI


@pytest.mark.slow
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
    for name in ("pose", "velocity", "reference_pose", "reference_velocity"):
        assert getattr(r, name).shape == (n, 3)
    for name in ("voltages_V", "traction_N", "wheel_speeds_rad_s", "wheel_speed_commands_rad_s", "slipping",
                 "saturated", "slip_velocity_m_s", "slip_power_W"):
        assert getattr(r, name).shape == (n, r.wheel_count)
    assert r.wheel_count == 3 and r.states.shape == (n, STATE_DIM)
    assert np.all(np.abs(r.voltages_V) <= 12.0 + 1e-12)


def _cli(argv):
    p = argparse.ArgumentParser()
    sub = p.add_subparsers()
    register_cli(sub)
    args = p.parse_args(argv)
    return args.func(args)


@pytest.mark.slow
def test_cli_json(capsys, tmp_path):
    code = _cli(["simulate", str(ROOT / "problems" / "table4_case3.yaml"), "--json", "--plot", str(tmp_path)])
    assert code == 0                                    # whatever it observed
    rep = json.loads(capsys.readouterr().out)
    assert rep["plan"] == "trapezoid"
    for key in ("tracking_error_rms_m", "tracking_error_max_m", "saturation_time_s"):
        assert isinstance(rep[key], float)
    assert rep["wheels"] == 3
    assert len(rep["slip_time_s"]) == 3 and len(rep["slip_energy_J"]) == 3
    assert max(rep["slip_time_s"]) > 0.5
    assert len(rep["plots"]) == 2
    for p in rep["plots"]:
        assert open(p, "rb").read(8) == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_cli_text_and_plan_choice(capsys):
    assert _cli(["simulate", str(ROOT / "problems" / "circle.yaml")]) == 0
    out = capsys.readouterr().out
    assert "circle: reference" in out and "tracking error" in out and "slip" in out
    assert _cli(["simulate", str(ROOT / "problems" / "table4_case1.yaml"), "--plan", "cubic", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["plan"] == "cubic"
    with pytest.raises(InfeasibleProblem):
        _cli(["simulate", str(ROOT / "problems" / "circle.yaml"), "--plan", "cubic"])


@pytest.mark.slow
def test_cli_four_wheel_robot_file(capsys, tmp_path):
    """A robot file with a ``wheels:`` list (four wheels) runs through ``omniplan simulate``."""
    model = (ROOT / "models" / "ou_phase6.yaml").read_text()
    model += "wheels: [{angle_deg: 55}, {angle_deg: 135}, {angle_deg: 225}, {angle_deg: 305}]\n"
    (tmp_path / "robot.yaml").write_text(model)
    prob = (ROOT / "problems" / "circle.yaml").read_text().replace("../models/ou_phase6.yaml", "robot.yaml")
    (tmp_path / "circle.yaml").write_text(prob)
    assert _cli(["simulate", str(tmp_path / "circle.yaml"), "--json", "--plot", str(tmp_path / "plots")]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["wheels"] == 4 and rep["plan"] == "reference"
    assert len(rep["slip_time_s"]) == 4 and len(rep["saturation_time_per_wheel_s"]) == 4
    assert not rep["slipped"] and rep["tracking_error_max_m"] < 1e-4
    assert len(rep["plots"]) == 2
