"""The robustness report's random robots: physical, reproducible, every feature drawn, and a short report
over them with no crash and every verified plan within its limits."""

import numpy as np
import pytest

from planner.cones.cones import no_slip_cone, velocity_cone
from planner.runs.random_robots import FEATURES, features_of, random_robots
from planner.runs.robustness import random_problems, run_report
from tests._loads import loads


def test_random_robots_are_physical_and_reproducible():
    robots = random_robots(60, 3)
    again = random_robots(30, 3)
    assert [r for r, _ in robots[:30]] == [r for r, _ in again]          # robot i depends on (seed, i) only
    for robot, has in robots:
        f = features_of(robot)
        assert {k: f[k] for k in FEATURES} == has
        assert loads(robot).min() > robot.tip_margin * robot.normal_load_N        # every wheel on the floor
        assert 0.5 <= robot.wheel_radius_m * robot.wheel_speed_limit_rad_s <= 6.0
        assert velocity_cone(robot).translational_max > 0 and no_slip_cone(robot).translational_max > 0
        if has["mecanum"]:
            assert robot.wheel_count == 4 and np.allclose(np.abs([w.roller_deg for w in robot.wheels]),
                                                          abs(robot.wheels[0].roller_deg))
    seen = {k: sum(h[k] for _, h in robots) for k in FEATURES}
    assert all(n >= 5 for n in seen.values()), seen
    assert {r.wheel_count for r, _ in robots} == {3, 4, 5, 6}


@pytest.mark.slow
def test_a_report_over_random_robots_has_no_crash():
    rep = run_report(15, 1, None, scheduler="processes:2", progress=False)
    s = rep["summary"]
    assert s["crashed"] == 0 and s["tried"] == 15
    assert s["verified"] >= 8
    for row in rep["rows"]:
        if row["outcome"] == "verified":
            assert max(row["limits"].values()) <= 1.005
        else:
            assert row["reason"]
    assert {p.name for p in random_problems(15, 1)} == {r["problem"] for r in rep["rows"]}
