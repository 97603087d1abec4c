"""The re-planner on the robots users have: a mecanum robot with a current-limited driver, a sagging
battery and load transfer. Its plans are re-computed here from their held voltages with the issue's
equations (tests/unit/robot/test_mecanum.py's independent EOM, tests/_loads.py's loads)."""

import numpy as np
import pytest

from planner.problem.frozen import load_problem
from planner.replan.replanner import Replanner
from tests._loads import loads
from tests.conftest import ROOT
from tests.unit.robot.test_mecanum import issue_eom


@pytest.mark.slow
def test_replanned_plans_keep_current_bus_and_loads():
    p = load_problem(ROOT / "problems" / "mecanum_turn_and_go.yaml")
    robot = p.robot.replace(current_max_A=4.0, com_height_m=0.15, battery_voltage_V=12.6,
                            battery_resistance_ohm=0.1)
    rp = Replanner(p.replace(robot=robot), intervals=60)
    for goal in ({"x": 2.2, "y": 0.5, "phi": 1.2}, {"x": 1.8, "y": 1.0, "phi": 1.7}):
        res = rp.update(goal=goal)
        assert res.verified, res.reason
        assert {"current", "normal_load", "bus_voltage"} <= set(res.check.limits)
        k = np.clip(np.searchsorted(res.times_s, res.t_s, side="right") - 1, 0, len(res.voltages_V) - 1)
        E = res.voltages_V[k]
        worst_I = worst_T = worst_bus = 0.0
        for x, e in zip(res.states, E, strict=True):
            v = x[3:]
            vdot, T, w, _ = issue_eom(robot, v, e)
            I = (e - robot.back_emf_V_s_rad * robot.gear_ratio * w) / robot.resistance_ohm
            a = vdot[:2] + v[2] * np.array([-v[1], v[0]])
            N = loads(robot, a)
            P = float(e @ I)
            bus = 0.5 * (12.6 + np.sqrt(12.6**2 - 4 * 0.1 * P))
            worst_I = max(worst_I, np.abs(I).max() / 4.0)
            worst_T = max(worst_T, (np.abs(T) / (robot.friction * N)).max())
            worst_bus = max(worst_bus, np.abs(e).max() / bus)
            assert N.min() > 0
        assert worst_I <= 1.005 and worst_T <= 1.005 and worst_bus <= 1.005
        assert max(worst_I, worst_bus) > 0.99           # the driver or the battery binds
