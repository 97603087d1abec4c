"""The re-planner with ramped voltages (``control="ramp"``, the main planner's default): its plans
re-simulated here by SciPy through the EOM under the ramps' own piecewise-linear voltages, against the
main planner's cold solve of the same boundary conditions on the same mesh."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planner.ocp.transcription import Collocation
from planner.problem.frozen import BoundaryState, load_problem
from planner.replan.replanner import Replanner, ReplanStatus
from planner.robot.model import to_body
from planner.solve.api import solve
from tests.conftest import ROOT


def _resimulate(robot, x0, times, nodes, t_eval):
    """The EOM under voltages linear between ``nodes`` (K+1, N) at ``times``, by DOP853 (rtol 1e-10)."""
    def rhs(t, x):
        E = np.array([np.interp(t, times, nodes[:, i]) for i in range(nodes.shape[1])])
        return robot.state_derivative(x, E)
    sol = solve_ivp(rhs, (0.0, times[-1]), x0, method="DOP853", rtol=1e-10, atol=1e-10, t_eval=t_eval,
                    max_step=float(np.diff(times).min()))
    E = np.column_stack([np.interp(sol.t, times, nodes[:, i]) for i in range(nodes.shape[1])])
    return sol.y.T, E


@pytest.mark.slow
def test_ramped_replans_reach_the_goal_within_the_limits_and_match_a_cold_solve():
    p = load_problem(ROOT / "problems" / "table3.yaml")
    rp = Replanner(p, intervals=40, control="ramp")
    robot = p.robot
    for goal in ({"x": 1.9, "y": 2.1, "phi": 0.1},):
        res = rp.update(goal=goal)
        assert res.verified, res.reason
        assert res.node_voltages_V.shape == (41, 3) and res.controls.continuous
        x0 = np.concatenate([p.start.pose, to_body(p.start.pose[2], p.start.velocity)])
        t = np.linspace(0.0, res.duration_s, 4001)
        X, E = _resimulate(robot, x0, res.times_s, res.node_voltages_V, t)
        g = np.array([goal["x"], goal["y"]])
        assert np.hypot(*(X[-1, :2] - g)) < 2e-3 and abs(X[-1, 2] - goal["phi"]) < 5e-3
        v_goal = to_body(X[-1, 2], p.goal.velocity)                      # the problem's goal velocity
        assert np.abs(X[-1, 3:] - v_goal).max() < 0.02
        T = robot.traction_from_controls(X, E)
        assert np.abs(T).max() <= 1.006 * robot.traction_limit_N and np.abs(E).max() <= robot.voltage_max_V + 1e-9
        assert np.abs(T).max() > 0.98 * robot.traction_limit_N          # time-optimal: the traction binds
        # the voltages the simulator feeds forward are the ramp's
        np.testing.assert_allclose(res.controls.voltages_at(t), E, atol=1e-12)
        # a cold multi-start of the main planner on the same mesh, from the cubic
        q = p.replace(goal=BoundaryState(pose=(goal["x"], goal["y"], goal["phi"]), velocity=p.goal.velocity))
        cold = solve(q, method=Collocation(40, 1, "hermite_simpson"), refine=False)
        assert res.duration_s == pytest.approx(cold.duration_s, rel=0.01)


def test_bad_control_is_refused():
    p = load_problem(ROOT / "problems" / "table3.yaml")
    with pytest.raises(ValueError, match="control must be 'hold' or 'ramp'"):
        Replanner(p, intervals=10, control="linear")


@pytest.mark.slow
def test_closed_loop_replanning_with_ramps_plans_nearer_the_optimum():
    """The closed loop at 50 Hz on Table III with a 30-interval re-planner: ramped voltages' first plan
    verifies within 1.5 % of the main planner's optimum (its own default, refined; one back-off round
    left it 0.7 % above but 5 % over the traction limit), held voltages' is more than 5 % above, and
    the ramped loop still tracks within 5 mm."""
    from planner.sim.replan import simulate_replanning

    p = load_problem(ROOT / "problems" / "table3.yaml")
    optimum = solve(p).duration_s
    ramp = simulate_replanning(p, 50.0, intervals=30, control="ramp")
    assert ramp.first_duration_s == pytest.approx(optimum, rel=0.015)
    first = Replanner(p, intervals=30, control="ramp").update()      # the loop's first plan, alone
    assert first.status is ReplanStatus.OK and first.duration_s == pytest.approx(ramp.first_duration_s, rel=1e-9)
    held = Replanner(p, intervals=30)
    assert held.first_duration_s > 1.05 * optimum
    assert ramp.result.tracking_error_max_m < 5e-3
    assert sum(o == "accepted" for o in ramp.outcomes) > 0.8 * len(ramp.outcomes)
