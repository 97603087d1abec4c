"""The re-planner: warm updates on one compiled NLP, its check, its statuses and its benchmark CLI.

Meshes of 40 intervals keep the file fast; nothing here asserts a wall time.
"""

import dataclasses
import json

import numpy as np
import pytest

from planner.check.resimulate import resimulate_voltages
from planner.check.verdict import verify
from planner.cli.main import main
from planner.ocp.transcription import Collocation
from planner.problem.frozen import BoundaryState
from planner.replan.check import MeshCheck
from planner.replan.replanner import Replanner, ReplanResult, ReplanStatus, held_planner, held_problem
from planner.robot.model import HEADING, POSITION, TWIST, to_world
from tests.conftest import ROOT

START = {"x": -1.2, "y": -1.5, "phi": 0.0, "vx": 0.2, "vy": 0.03, "omega": 0.0}
GOAL = {"x": 1.9, "y": 2.1, "phi": 0.1, "vx": 0.0, "vy": 0.0, "omega": 0.0}


@pytest.fixture(scope="module")
def rp(table3):
    return Replanner(table3, intervals=40)


def _problem_of(problem, start, goal):
    return problem.replace(start=BoundaryState((start["x"], start["y"], start["phi"]),
                                               (start["vx"], start["vy"], start["omega"])),
                           goal=BoundaryState((goal["x"], goal["y"], goal["phi"]),
                                              (goal["vx"], goal["vy"], goal["omega"])))


@pytest.mark.slow
def test_update_resimulated_independently_reaches_the_goal(rp, table3):
    plan = rp.update(start=START, goal=GOAL)
    assert isinstance(plan, ReplanResult)
    assert plan.status is ReplanStatus.OK and plan.verified and plan.reason == ""
    assert plan.times_s.shape == (41,) and plan.voltages_V.shape == (40, 3)
    assert abs(plan.times_s[-1] - plan.duration_s) < 1e-9
    x0 = np.array([START["x"], START["y"], START["phi"], START["vx"], START["vy"], START["omega"]])  # phi 0: body frame
    sim = resimulate_voltages(table3.robot, x0, plan.times_s, plan.voltages_V, 11, "scipy")
    end = sim.states[-1]
    assert np.hypot(*(end[POSITION] - [GOAL["x"], GOAL["y"]])) < 2e-3
    assert abs(end[HEADING] - GOAL["phi"]) < 5e-3
    assert np.abs(to_world(end[HEADING], end[TWIST])).max() < 5e-3
    assert np.abs(sim.voltages_V).max() <= table3.robot.voltage_max_V * (1 + 1e-9)
    s = plan.sample([0.0, plan.duration_s])
    np.testing.assert_allclose(s.pose[0], [START["x"], START["y"], START["phi"]], atol=1e-9)
    np.testing.assert_allclose(s.velocity[0], [START["vx"], START["vy"], START["omega"]], atol=1e-9)
    np.testing.assert_allclose(s.pose[1][:2], [GOAL["x"], GOAL["y"]], atol=2e-3)


@pytest.mark.slow
def test_moved_goals_match_cold_solves(rp, table3):
    reference = held_planner(table3)
    rng = np.random.default_rng(3)
    for _ in range(3):
        dx, dy, dphi = rng.uniform(-0.3, 0.3, 3)
        goal = {**GOAL, "x": GOAL["x"] + dx, "y": GOAL["y"] + dy, "phi": GOAL["phi"] + dphi}
        plan = rp.update(start=START, goal=goal)
        assert plan.status is ReplanStatus.OK
        q = _problem_of(held_problem(table3), START, goal)
        cold = reference.solve(q, method=Collocation(40, 3, "radau"), refine=False)
        assert abs(plan.duration_s / cold.duration_s - 1.0) < 0.02


def test_start_outside_the_velocity_cone_is_infeasible_not_an_exception(rp):
    plan = rp.update(start={**START, "vx": 3.0}, goal=GOAL)
    assert plan.status is ReplanStatus.INFEASIBLE
    assert "Velocity Cone" in plan.reason and not plan.verified
    assert np.isnan(plan.sample(0.1).pose).all()
    bad = rp.update(start=START, goal={**GOAL, "x": float("nan")})
    assert bad.status is ReplanStatus.INFEASIBLE and "non-finite" in bad.reason
    assert rp.update(start=START, goal=GOAL).status is ReplanStatus.OK   # the warm point survived


def test_unknown_key_is_a_programming_error(rp):
    with pytest.raises(ValueError, match="unknown key"):
        rp.update(start={**START, "speed": 1.0})
    with pytest.raises(ValueError):
        rp.update(goal={"x": "far"})


def test_missing_keys_take_the_problems_values(rp, table3):
    plan = rp.update(goal={"x": 1.7})
    assert plan.status is ReplanStatus.OK
    end = plan.sample(plan.duration_s)
    np.testing.assert_allclose(end.pose[0][:2], [1.7, table3.goal.pose[1]], atol=2e-3)
    np.testing.assert_allclose(end.velocity[0][:2], table3.goal.velocity[:2], atol=5e-3)


@pytest.mark.slow
def test_check_off_is_never_verified(table3):
    rp = Replanner(table3, intervals=20, check=False)
    plan = rp.update(start=START, goal=GOAL)
    assert plan.status is ReplanStatus.OK and plan.verified is False and plan.check is None
    assert plan.reason == "check off" and plan.timings_s["check"] == 0.0
    assert len(plan.t_s) == 20 * 4 + 1 and np.all(np.diff(plan.t_s) >= 0)


@pytest.mark.slow
def test_coarse_check_grid_catches_violations(rp, table3):
    plan = rp.update(start=START, goal=GOAL)
    x0 = np.array([START["x"], START["y"], START["phi"], START["vx"], START["vy"], START["omega"]])
    g = _problem_of(table3, START, GOAL).goal
    limits = ("voltage", "traction", "wheel_speed")
    for scale, ok in ((1.0, True), (1.2, False), (0.9, False)):
        sim = rp.checker.run(x0, plan.times_s, scale * plan.voltages_V)
        ref = resimulate_voltages(table3.robot, x0, plan.times_s, scale * plan.voltages_V, rp.checker.ppi, "scipy")
        assert np.abs(sim.states - ref.states).max() < 1e-5                 # rk4 on the coarse grid vs DOP853
        assert verify(table3.robot, sim, g.pose, g.velocity, False, limits).verified is ok
    fine = resimulate_voltages(table3.robot, x0, plan.times_s, plan.voltages_V, 41, "scipy")
    coarse = rp.checker.run(x0, plan.times_s, plan.voltages_V)
    r_fine = np.abs(fine.traction_N).max() / table3.robot.traction_limit_N
    r_coarse = np.abs(coarse.traction_N).max() / table3.robot.traction_limit_N
    assert r_coarse <= r_fine + 1e-9 and r_fine - r_coarse < 2e-3    # misses < 0.2 % between grid points


def test_cvodes_backend_agrees(table3, rp):
    plan = rp.update(start=START, goal=GOAL)
    x0 = np.array([START["x"], START["y"], START["phi"], START["vx"], START["vy"], START["omega"]])
    cv = MeshCheck(table3.robot, 40, 5, backend="cvodes").run(x0, plan.times_s, plan.voltages_V)
    rk = MeshCheck(table3.robot, 40, 5, backend="rk4").run(x0, plan.times_s, plan.voltages_V)
    assert np.abs(cv.states - rk.states).max() < 1e-5
    with pytest.raises(ValueError):
        MeshCheck(table3.robot, 40, 5, backend="euler")


def test_result_is_frozen(rp):
    plan = rp.update(start=START, goal=GOAL)
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.duration_s = 1.0
    assert ReplanStatus.OK == "ok" and isinstance(ReplanStatus.INFEASIBLE, str)


@pytest.mark.slow
def test_replan_bench_cli_json(capsys):
    code = main(["replan-bench", str(ROOT / "problems" / "table3.yaml"), "--count", "5", "--intervals", "20",
                 "--reference-every", "4", "--json"])
    out = capsys.readouterr().out
    assert code == 0
    rep = json.loads(out)
    for key in ("count", "p50_ms", "p90_ms", "p99_ms", "max_ms", "verified_fraction", "duration_ratio_median",
                "solver", "iterations_median", "duration_ratio_samples"):
        assert key in rep
    assert rep["count"] == 5 and rep["solver"] == "ipopt" and rep["duration_ratio_samples"]["count"] == 2
    assert 0.0 <= rep["verified_fraction"] <= 1.0 and rep["p50_ms"] <= rep["max_ms"]
    assert 0.9 < rep["duration_ratio_median"] < 1.1
    assert (rep["scheme"], rep["degree"]) == ("radau", 3)


@pytest.mark.slow
def test_replan_bench_cli_scheme(capsys):
    code = main(["replan-bench", str(ROOT / "problems" / "table3.yaml"), "--count", "2", "--intervals", "20",
                 "--reference-every", "0", "--scheme", "hermite_simpson", "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0 and (rep["scheme"], rep["degree"], rep["intervals"]) == ("hermite_simpson", 1, 20)


@pytest.mark.slow
def test_assembled_derivatives_variant_gives_the_default_plans(table3):
    """The ``ipopt-assembled`` variant (derivatives assembled from one interval's, nothing expanded)
    against the default (the NLP expanded to SX): the same first duration and, over three moved
    goals, the same verified plans to 1e-6 s (both solved to IPOPT's tolerance 1e-6: at the default
    warm tolerance, 1e-4, they agree to about 2e-6 s)."""
    default = Replanner(table3, intervals=40, tol=1e-6)
    assembled = Replanner(table3, intervals=40, solver="ipopt-assembled", tol=1e-6)
    assert abs(default.first_duration_s - assembled.first_duration_s) < 1e-6
    for dx, dphi in ((0.1, 0.05), (-0.15, 0.1), (0.05, -0.2)):
        goal = {**GOAL, "x": GOAL["x"] + dx, "phi": GOAL["phi"] + dphi}
        a, b = default.update(start=START, goal=goal), assembled.update(start=START, goal=goal)
        assert a.verified and b.verified
        assert abs(a.duration_s - b.duration_s) < 1e-6


@pytest.mark.slow
def test_default_mesh_is_hermite_simpson_from_60_intervals(rp, table3):
    """The default mesh: Hermite-Simpson (degree 1) from 60 intervals on, its updates verified and
    within 1 % of a cold multi-start solve of the same boundary conditions on the same mesh;
    degree-3 Radau on coarser meshes."""
    from planner.replan.replanner import HS_FROM_INTERVALS

    assert (rp.method.scheme, rp.method.degree) == ("radau", 3)
    fine = Replanner(table3, intervals=HS_FROM_INTERVALS)
    assert (fine.method.scheme, fine.method.degree) == ("hermite_simpson", 1)
    plan = fine.update(start=START, goal=GOAL)
    assert plan.status is ReplanStatus.OK and plan.verified
    q = _problem_of(table3, START, GOAL)
    cold = held_planner(q).solve(held_problem(q), method=fine.method, refine=False)
    assert plan.duration_s == pytest.approx(cold.duration_s, rel=0.01)


@pytest.mark.slow
def test_the_warm_tolerance_costs_little_duration_and_the_plans_still_arrive(table3):
    """Warm updates at the default tolerance (``WARM_TOL``, 1e-4) against 1e-6, on the same moved goals
    from the same first solve: both verified, each re-simulated independently (scipy's DOP853) to the
    goal within 2 mm, and the durations within 0.5 % of each other (measured: 0.08-0.11 % longer at
    1e-4 on 100 intervals). A tolerance that is not a positive number is refused."""
    from planner.replan.solvers import WARM_TOL

    loose, tight = Replanner(table3, intervals=40), Replanner(table3, intervals=40, tol=1e-6)
    assert (loose.tol, tight.tol) == (WARM_TOL, 1e-6)
    x0 = np.array([START[k] for k in ("x", "y", "phi", "vx", "vy", "omega")])  # phi 0: body frame
    for dx, dy, dphi in ((0.2, -0.1, 0.1), (-0.1, 0.25, -0.2), (0.3, 0.1, 0.0)):
        goal = {**GOAL, "x": GOAL["x"] + dx, "y": GOAL["y"] + dy, "phi": GOAL["phi"] + dphi}
        a, b = loose.update(start=START, goal=goal), tight.update(start=START, goal=goal)
        assert a.verified and b.verified
        assert abs(a.duration_s / b.duration_s - 1.0) < 5e-3
        end = resimulate_voltages(table3.robot, x0, a.times_s, a.voltages_V, 11, "scipy").states[-1]
        assert np.hypot(*(end[POSITION] - [goal["x"], goal["y"]])) < 2e-3
    for bad in (0.0, -1e-4, float("nan"), "1e-4"):
        with pytest.raises(ValueError, match="tol"):
            Replanner(table3, intervals=20, tol=bad)
