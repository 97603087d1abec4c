"""Design sweeps: cone limits over robot parameters, their crossings, and the parallel solve sweep."""

import math

import numpy as np
import pytest

from planner.cones.cones import dynamics_cone, no_slip_cone, velocity_cone
from planner.runs.sweeps import (
    CONE_LIMIT_KEYS,
    SWEEP_SIZE_ENV,
    cone_limits,
    cone_limits_grid,
    dynamics_peak_gear_ratio,
    equal_cone_point,
    equal_cone_points,
    grid_robots,
    solve_row,
    sweep_durations,
    sweep_size,
)


@pytest.fixture(scope="module")
def crossings(robot):
    return equal_cone_points(robot)


# ------------------------------------------------------------------------- the crossings


def test_friction_of_equal_translation_limits_is_1_61(robot, crossings):
    # READING-NOTES: the no-slip D' stays below the dynamics D' (7.89 m/s^2) up to mu ~ 1.61
    mu = crossings["translation"]["friction"]
    assert mu == pytest.approx(1.61, abs=0.005)
    # closed form: mu g / 2 = dynamics D' (the dynamics cone does not depend on mu)
    assert mu == pytest.approx(2 * dynamics_cone(robot).translational_max / robot.gravity_m_s2, rel=1e-8)
    at = robot.replace(friction=mu)
    assert no_slip_cone(at).translational_max == pytest.approx(dynamics_cone(at).translational_max, rel=1e-8)


def test_friction_of_equal_rotation_limits_is_0_95(robot, crossings):
    mu = crossings["rotation"]["friction"]
    assert mu == pytest.approx(0.95, abs=0.01)
    # closed form: mu g m L / J = dynamics P'
    J, m, L = robot.inertia_kg_m2, robot.mass_kg, robot.wheel_distance_m
    assert mu == pytest.approx(dynamics_cone(robot).rotational_max * J / (robot.gravity_m_s2 * m * L), rel=1e-8)
    # below the crossing rotation is traction-limited, above it voltage-limited
    assert no_slip_cone(robot.replace(friction=0.9)).rotational_max < dynamics_cone(robot).rotational_max
    assert no_slip_cone(robot.replace(friction=1.0)).rotational_max > dynamics_cone(robot).rotational_max


def test_the_shipped_motors_are_oversized_for_the_friction(crossings):
    # Section 5.5: the dynamics cone is several times the no-slip cone at mu = 0.25
    assert crossings["translation"]["ratio"] == pytest.approx(6.44, abs=0.01)
    assert crossings["rotation"]["ratio"] == pytest.approx(3.78, abs=0.01)
    # so the same acceleration limit would be reached with a fraction of the 12 V supply
    e = crossings["translation"]["voltage_max_V"]
    assert e == pytest.approx(12.0 / crossings["translation"]["ratio"], rel=1e-8)
    assert e == pytest.approx(1.864, abs=0.001)
    assert crossings["rotation"]["voltage_max_V"] == pytest.approx(3.173, abs=0.001)


def test_dynamics_limits_peak_at_the_inertia_matching_gear_ratio(robot):
    r, Jm, JL = robot.wheel_radius_m, robot.motor_inertia_kg_m2, robot.wheel_inertia_kg_m2
    m, J, L = robot.mass_kg, robot.inertia_kg_m2, robot.wheel_distance_m
    trans = math.sqrt((JL + r**2 * 2 * m / 3) / Jm)
    rot = math.sqrt((JL + r**2 * J / (3 * L**2)) / Jm)
    assert trans == pytest.approx(51.26, abs=0.01)
    assert dynamics_peak_gear_ratio(robot, "translation") == pytest.approx(trans, rel=1e-5)
    assert dynamics_peak_gear_ratio(robot, "rotation") == pytest.approx(rot, rel=1e-5)


def test_a_larger_gear_ratio_gives_a_larger_dynamics_D_below_the_peak_and_smaller_above(robot):
    def D(n):
        return dynamics_cone(robot.replace(gear_ratio=n)).translational_max

    # the shipped n = 14 is below the peak (~51): more reduction, more acceleration at zero speed
    assert D(7) < D(14) < D(28) < D(51)
    assert D(51) > D(100) > D(200)
    # ... while the Velocity Cone shrinks as 1/n at every gear ratio
    v14 = velocity_cone(robot).translational_max
    assert velocity_cone(robot.replace(gear_ratio=28)).translational_max == pytest.approx(v14 / 2, rel=1e-9)
    assert velocity_cone(robot.replace(gear_ratio=7)).translational_max == pytest.approx(2 * v14, rel=1e-9)


def test_gear_ratio_crossings_straddle_the_peak(robot, crossings):
    for q in ("translation", "rotation"):
        c = crossings[q]
        lo, hi, peak = c["gear_ratio_low"], c["gear_ratio_high"], c["gear_ratio_peak"]
        assert lo < robot.gear_ratio < peak < hi
        # D'(n) = A / (n J_m + K / n): the two roots of A/(n J_m + K/n) = no-slip have product K / J_m = peak^2
        assert lo * hi == pytest.approx(peak**2, rel=1e-6)
        key = "D" if q == "translation" else "P"
        for n in (lo, hi):
            lim = cone_limits(robot.replace(gear_ratio=n))
            assert lim[f"dynamics_{key}"] == pytest.approx(lim[f"no_slip_{key}"], rel=1e-7)
    assert crossings["translation"]["gear_ratio_low"] == pytest.approx(2.03, abs=0.01)


def test_no_crossing_gives_nan(robot):
    # 1 V: the dynamics D' is 0.66 m/s^2 at n = 14 but 1.30 m/s^2 at the peak (n ~ 51), above the no-slip 1.226
    one_volt = robot.replace(voltage_max_V=1.0)
    assert equal_cone_point(one_volt, "gear_ratio", "translation") == pytest.approx(36.8, abs=0.1)
    # 0.5 V: at most 0.65 m/s^2, below the no-slip D' at every gear ratio
    weak = robot.replace(voltage_max_V=0.5)
    assert math.isnan(equal_cone_point(weak, "gear_ratio", "translation"))
    # and friction has no crossing when the dynamics limit is beyond mu = 2
    strong = robot.replace(voltage_max_V=24.0)
    assert math.isnan(equal_cone_point(strong, "friction", "translation"))
    with pytest.raises(ValueError):
        equal_cone_point(robot, "friction", "sideways")


def test_cone_limits_grid_matches_the_cones(robot):
    n = [7.0, 14.0, 28.0]
    e = [6.0, 12.0]
    g = cone_limits_grid(robot, gear_ratio=n, voltage_max_V=e)
    for k in CONE_LIMIT_KEYS:
        assert g[k].shape == (3, 2)
    assert np.array_equal(g["gear_ratio"], n)
    assert g["dynamics_D"][1, 1] == pytest.approx(dynamics_cone(robot).translational_max, rel=1e-12)
    assert g["velocity_P"][1, 1] == pytest.approx(velocity_cone(robot).rotational_max, rel=1e-12)
    # the dynamics cone is linear in the voltage, the no-slip cone independent of the motors
    assert np.allclose(g["dynamics_D"][:, 0] * 2, g["dynamics_D"][:, 1], rtol=1e-12)
    assert np.allclose(g["no_slip_D"], no_slip_cone(robot).translational_max, rtol=1e-12)
    with pytest.raises(ValueError):
        cone_limits_grid(robot)


def test_grid_robots_order(robot):
    robots = grid_robots(robot, gear_ratio=[7, 14, 28], voltage_max_V=[12, 24])
    assert len(robots) == 6
    assert [(r.gear_ratio, r.voltage_max_V) for r in robots[:3]] == [(7, 12), (7, 24), (14, 12)]
    assert all(r.friction == robot.friction for r in robots)


def test_sweep_size_from_the_environment():
    assert sweep_size({}) == "full"
    assert sweep_size({"CI": "true"}) == "ci"
    assert sweep_size({"OMNIPLAN_CI": "1"}) == "ci"
    assert sweep_size({"CI": "0"}) == "full"
    assert sweep_size({"CI": "true", SWEEP_SIZE_ENV: "full"}) == "full"
    assert sweep_size({SWEEP_SIZE_ENV: "CI"}) == "ci"
    with pytest.raises(ValueError):
        sweep_size({SWEEP_SIZE_ENV: "huge"})


# ------------------------------------------------------------------------ the solve sweep


@pytest.mark.slow
def test_parallel_sweep_equals_serial_solves(table3):
    robots = [table3.robot, table3.robot.replace(friction=0.5), table3.robot.replace(gear_ratio=40, voltage_max_V=6)]
    rows = sweep_durations(table3, robots, intervals=20, workers=2, progress=False)
    assert [r["robot_index"] for r in rows] == [0, 1, 2]
    assert [r["friction"] for r in rows] == [0.25, 0.5, 0.25]
    serial = [solve_row(table3.replace(robot=r), intervals=20) for r in robots[:2]]
    for par, ser in zip(rows[:2], serial, strict=True):
        assert par["status"] == "verified" and par["verified"]
        assert par["duration_s"] == pytest.approx(ser["duration_s"], rel=1e-9)
    # twice the friction: the traction-limited motion is clearly faster (7 % on this 20-interval mesh)
    assert rows[1]["duration_s"] < 0.95 * rows[0]["duration_s"]
    # 6 V through a 40:1 gear: u = 10.3 rad/s, 0.21 m/s < the goal's 0.3 m/s: found before any solve
    assert rows[2]["status"] == "infeasible" and math.isnan(rows[2]["duration_s"])
    assert "Velocity Cone" in rows[2]["reason"]
