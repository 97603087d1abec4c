"""A battery that sags: the bus voltage against a root-finder, planned plans whose re-simulated voltages
stay under the bus and whose battery current stays within its limit (both re-computed here from the
CSV's own columns), the simulated driver, and the file's errors."""

import numpy as np
import pytest
from scipy.optimize import brentq

from planner.cli.main import main
from planner.problem import load_robot
from planner.problem.frozen import load_problem
from planner.sim.loop import simulate
from planner.solve.api import solve
from tests._yaml_helpers import assert_robot_file_error
from tests.conftest import ROOT

MECANUM = ROOT / "models" / "mecanum_4wheel.yaml"


def bus_by_root(V, Rb, P):
    """The bus voltage as the upper root of ``V_bus (V - V_bus) = R_b P`` (the battery current
    ``(V - V_bus) / R_b`` times the bus is the power), by bisection on ``[V/2, V + |P| R_b / V + 1]``."""
    return brentq(lambda u: u * (V - u) - Rb * P, 0.5 * V, V + abs(P) * Rb / V + 1.0, xtol=1e-14)


def test_bus_voltage_against_a_root_finder():
    robot = load_robot(MECANUM).replace(battery_voltage_V=12.6, battery_resistance_ohm=0.2)
    V, Rb = 12.6, 0.2
    for P in np.r_[np.linspace(-150, 0.999 * V**2 / (4 * Rb), 15)]:
        assert float(robot.bus_voltage_V(P)) == pytest.approx(bus_by_root(V, Rb, P), rel=1e-12)
    assert np.isnan(robot.bus_voltage_V(1.01 * V**2 / (4 * Rb)))      # beyond the bus's largest power
    # the power is sum E_i I_i with I = (E - k_E n w) / R
    rng = np.random.default_rng(0)
    w, E = rng.uniform(-30, 30, 4), rng.uniform(-12, 12, 4)
    I = (E - robot.back_emf_V_s_rad * robot.gear_ratio * w) / robot.resistance_ohm
    assert float(robot.electrical_power_W(w, E)) == pytest.approx(float(E @ I), rel=1e-12)


def _csv_columns(out):
    text = (out / "trajectory.csv").read_text().splitlines()
    header = text[0].split(",")
    rows = np.array([[float(x) for x in line.split(",")] for line in text[1:]])
    return {name: rows[:, k] for k, name in enumerate(header)}


@pytest.mark.slow
def test_plans_keep_under_the_sagging_bus_and_the_battery_current(tmp_path):
    p = load_problem(ROOT / "problems" / "mecanum_turn_and_go.yaml")
    ideal = solve(p, starts=1)
    V, Rb, Ib = 12.6, 0.15, 10.0
    robot = p.robot.replace(battery_voltage_V=V, battery_resistance_ohm=Rb, battery_current_max_A=Ib)
    r = solve(p.replace(robot=robot), starts=1)
    assert r.verified, r.describe()
    assert r.duration_s > ideal.duration_s * 1.002
    assert {"bus_voltage", "battery_current"} <= set(r.check.limits)
    from planner.io.output import write_solution
    out = write_solution(tmp_path / "out", {"duration_s": r.duration_s}, r, None)
    col = _csv_columns(out)
    E = np.column_stack([col[f"E{i}"] for i in range(1, 5)])
    I = np.column_stack([col[f"I{i}"] for i in range(1, 5)])
    w = np.column_stack([col[f"w{i}"] for i in range(1, 5)])
    # the CSV's currents are the motor law's; its E are the held averages of the ramp, so re-compute the
    # power from the currents and the back-EMF: E_t = R I + k_E n w is the voltage at the row's time
    E_t = robot.resistance_ohm * I + robot.back_emf_V_s_rad * robot.gear_ratio * w
    np.testing.assert_allclose(E_t, E, atol=0.05 * robot.voltage_max_V)     # close to the held average
    P = np.sum(E_t * I, axis=1)
    bus = np.array([bus_by_root(V, Rb, x) for x in P])
    np.testing.assert_allclose(col["V_bus"], bus, rtol=1e-9)
    assert (np.abs(E_t).max(axis=1) / bus).max() <= 1.005
    assert (np.abs(E_t).max(axis=1) / bus).max() > 0.99                      # the bus binds
    assert (P / bus).max() <= Ib * 1.005 and (P / bus).max() > 0.99 * Ib     # so does the battery's current


@pytest.mark.slow
def test_the_simulated_driver_stays_under_the_bus():
    p = load_problem(ROOT / "problems" / "mecanum_sideways.yaml")
    plan = solve(p, starts=1, refine=False)       # planned for an ideal source (the first mesh is enough here)
    robot = p.robot.replace(battery_voltage_V=12.6, battery_resistance_ohm=0.3)
    run = simulate(robot, plan)
    P = np.sum(run.voltages_V * run.motor_currents_A, axis=1)
    bus = np.array([bus_by_root(12.6, 0.3, x) for x in P])
    assert (np.abs(run.voltages_V).max(axis=1) <= bus * (1 + 2e-2)).all()   # the driver's clamp (its power lags)
    assert run.saturation_time_s > simulate(p.robot, plan).saturation_time_s
    assert run.summary()["min_bus_voltage_V"] == pytest.approx(float(np.nanmin(run.bus_voltage_V)))


@pytest.mark.parametrize("battery, field, words", [
    ("{voltage: 12.6, internal_resistance: 0}", "battery.internal_resistance", ["greater than 0"]),
    ("{voltage: 12.6, internal_resistance: -0.1}", "battery.internal_resistance", ["greater than 0"]),
    ("{internal_resistance: 0.1}", "battery.voltage", ["required field is missing"]),
    ("{voltage: 12.6, internal_resistance: 0.1, current_max: 0}", "battery.current_max", ["greater than 0"]),
    ("{voltage: .inf, internal_resistance: 0.1}", "battery.voltage", ["finite"]),
])
def test_bad_battery_names_the_key(tmp_path, battery, field, words):
    assert_robot_file_error(tmp_path, MECANUM, "ground: {", f"battery: {battery}\nground: {{", field, words)


def test_a_start_faster_than_the_battery_can_drive_is_infeasible(tmp_path, capsys):
    """A 9 V battery under 12 V motors: the no-load speed falls by 9/12, and a start at 1.4 m/s forward
    (the 12 V top speed is 1.57 m/s) cannot be held: exit 3 naming the start."""
    text = MECANUM.read_text().replace("ground: {", "battery: {voltage: 9.0, internal_resistance: 0.1}\nground: {")
    (tmp_path / "robot.yaml").write_text(text)
    (tmp_path / "p.yaml").write_text("name: fast\nrobot: robot.yaml\nstart: {x: 0, y: 0, phi: 0, speed: 1.4, "
                                     "heading: 0}\ngoal: {x: 3, y: 0, phi: 0}\n")
    code = main(["solve", str(tmp_path / "p.yaml"), "--json"])
    out = capsys.readouterr().out
    assert code == 3, out
    assert "start" in out
    robot = load_robot(tmp_path / "robot.yaml")
    assert robot.wheel_speed_limit_rad_s == pytest.approx(load_robot(MECANUM).wheel_speed_limit_rad_s * 9 / 12)
