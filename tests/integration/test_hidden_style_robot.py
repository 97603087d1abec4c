"""A robot not in the repository with every drive-train feature (mecanum rollers, a driver limit, a
sagging battery with a current limit, load transfer), planned and written out, then checked the way a
user would: ``trajectory.csv`` alone re-simulated with its held voltages through the issue's equations
written here (tests/unit/robot/test_mecanum.py's EOM, tests/_loads.py's loads, a root-finder's bus),
every limit within 0.5 % and the goal reached."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planner.io.output import write_solution
from planner.problem.frozen import BoundaryState, load_problem
from planner.solve.api import solve
from tests._loads import loads
from tests.conftest import ROOT
from tests.unit.robot.test_battery import bus_by_root
from tests.unit.robot.test_mecanum import corner_robot, issue_eom


@pytest.mark.slow
def test_trajectory_csv_of_a_full_featured_robot_keeps_every_limit(tmp_path):
    robot = corner_robot(0.15, 0.18, rollers=(-40.0, 40.0, -40.0, 40.0), mass_kg=6.0, inertia_kg_m2=0.09,
                         current_max_A=5.0, battery_voltage_V=12.3, battery_resistance_ohm=0.12,
                         battery_current_max_A=14.0, com_height_m=0.07, tip_margin=0.05,
                         body_radius_m=0.25, name="hidden-style")
    base = load_problem(ROOT / "problems" / "mecanum_turn_and_go.yaml")
    p = base.replace(robot=robot, start=BoundaryState(pose=(0.0, 0.0, 0.0), velocity=(0.3, 0.0, 0.0)),
                     goal=BoundaryState(pose=(1.6, -0.7, 1.0), velocity=(0.0, 0.0, 0.0)))
    r = solve(p)
    assert r.verified, r.describe()
    out = write_solution(tmp_path / "out", {"duration_s": r.duration_s}, r, None)
    lines = (out / "trajectory.csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    col = {name: rows[:, k] for k, name in enumerate(header)}
    E_rows = np.column_stack([col[f"E{i}"] for i in range(1, 5)])
    t_rows = col["t"]
    # the start state from the first row: world velocity rotated into the body frame
    phi0 = col["phi"][0]
    c, s = np.cos(phi0), np.sin(phi0)
    x = np.array([col["x"][0], col["y"][0], phi0, c * col["vx"][0] + s * col["vy"][0],
                  -s * col["vx"][0] + c * col["vy"][0], col["omega"][0]])
    worst = {"traction": 0.0, "current": 0.0, "bus": 0.0, "battery": 0.0}
    least_load = np.inf

    def rhs(t, z, e):
        vdot, _, _, _ = issue_eom(robot, z[3:], e)
        ph = z[2]
        return np.r_[np.cos(ph) * z[3] - np.sin(ph) * z[4], np.sin(ph) * z[3] + np.cos(ph) * z[4], z[5], vdot]

    for k in range(len(t_rows) - 1):
        e = E_rows[k]
        for z in (x,):                                   # the limits where each held voltage starts
            vdot, T, w, _ = issue_eom(robot, z[3:], e)
            a = vdot[:2] + z[5] * np.array([-z[4], z[3]])
            N = loads(robot, a)
            least_load = min(least_load, N.min())
            I = (e - robot.back_emf_V_s_rad * robot.gear_ratio * w) / robot.resistance_ohm
            P = float(e @ I)
            bus = bus_by_root(12.3, 0.12, P)
            worst["traction"] = max(worst["traction"], (np.abs(T) / (robot.friction * N)).max())
            worst["current"] = max(worst["current"], np.abs(I).max() / 5.0)
            worst["bus"] = max(worst["bus"], np.abs(e).max() / min(bus, robot.voltage_max_V))
            worst["battery"] = max(worst["battery"], P / bus / 14.0)
        if t_rows[k + 1] > t_rows[k]:
            x = solve_ivp(rhs, (t_rows[k], t_rows[k + 1]), x, args=(e,), rtol=1e-10, atol=1e-12).y[:, -1]
    assert all(v <= 1.005 for v in worst.values()), worst
    assert max(worst.values()) > 0.98, worst                      # something binds: time-optimal
    assert least_load >= 0.05 * robot.normal_load_N * (1 - 5e-3)   # no wheel below the tip margin
    assert np.hypot(x[0] - 1.6, x[1] + 0.7) < 5e-3 and abs(x[2] - 1.0) < 1e-2 and np.abs(x[3:]).max() < 0.05
