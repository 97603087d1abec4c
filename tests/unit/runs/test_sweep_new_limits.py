"""Sweeps over the new robot parameters (current limit, roller angle, centre-of-mass height): each row
names the value it ran with, and the durations move the way the physics says they must."""

import math

import pytest

from planner.problem.frozen import load_problem
from planner.runs.sweeps import grid_robots, sweep_durations
from tests.conftest import ROOT


def test_a_current_limit_sweep_is_monotone_and_names_its_values():
    p = load_problem(ROOT / "problems" / "mecanum_sideways.yaml")
    robots = grid_robots(p.robot, current_max_A=[2.0, 4.0, 8.0, 20.0])
    rows = sweep_durations(p, robots, intervals=30, workers=1, progress=False)
    assert [r["current_max_A"] for r in rows] == [2.0, 4.0, 8.0, 20.0]
    d = [r["duration_s"] for r in rows]
    assert all(r["verified"] for r in rows)
    # a looser driver can only help (a plan for a tighter one is feasible for a looser one): non-increasing
    assert all(b <= a * (1 + 1e-3) for a, b in zip(d, d[1:], strict=False))
    assert d[0] > 1.1 * d[-1]                    # and 2 A costs real time against 20 A (above stall: 9.2 A)
    assert rows[0]["limits"]["current"] > 0.99   # the tight limit binds


def test_roller_and_height_sweeps():
    p = load_problem(ROOT / "problems" / "mecanum_sideways.yaml")
    robots = grid_robots(p.robot, roller_deg=[30.0, 45.0])
    assert [sorted({w.roller_deg for w in r.wheels}) for r in robots] == [[-30.0, 30.0], [-45.0, 45.0]]
    rows = sweep_durations(p, robots, intervals=30, workers=1, progress=False)
    assert [r["roller_deg"] for r in rows] == [30.0, 45.0]
    assert all(r["verified"] for r in rows)
    # the 45 deg row is the shipped robot itself (its file's rollers), solved the same way
    same = sweep_durations(p, [p.robot], intervals=30, workers=1, progress=False)[0]
    assert rows[1]["duration_s"] == pytest.approx(same["duration_s"], rel=1e-9)
    assert rows[0]["duration_s"] != pytest.approx(rows[1]["duration_s"], rel=1e-3)   # the angle matters
    tall = sweep_durations(p, grid_robots(p.robot, com_height_m=[0.0, 0.2]), intervals=30, workers=1,
                           progress=False)
    assert [r["com_height_m"] for r in tall] == [0.0, 0.2]
    assert tall[1]["duration_s"] >= tall[0]["duration_s"] * (1 - 1e-3)   # moving loads cannot help
    assert "normal_load" in tall[1]["limits"] and "normal_load" not in tall[0]["limits"]
    assert math.isfinite(tall[1]["duration_s"])
