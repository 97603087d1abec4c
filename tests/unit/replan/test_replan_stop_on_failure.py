"""An update without a deadline that finds no plan (``Replanner(stop_on_failure=True)``): the warm
solve is made to fail (its solver replaced by one that reports IPOPT's failure) and the fallback is
off. On the followed plan the shifted plan still verifies; towards a new goal it cannot, and the
update returns the fastest stop, which SciPy's integrator re-runs to rest within the limits."""

import numpy as np
import pytest

from planner.replan.replanner import STATE_KEYS, Replanner, ReplanStatus
from planner.robot.model import to_world
from tests._replan_helpers import fail_warm


def _on_plan(plan, t_s: float) -> dict:
    s = plan.sample(t_s)
    return dict(zip(STATE_KEYS, [*s.pose[0], *s.velocity[0]], strict=True))


@pytest.fixture(scope="module")
def moving(table3):
    """A re-planner stopping on failure, its first plan, and a start 40 % along it."""
    rp = Replanner(table3, intervals=20, fallback=False, stop_on_failure=True)
    first = rp.update()
    assert first.status is ReplanStatus.OK
    dt = 0.4 * first.duration_s
    return fail_warm(rp), first, dt, _on_plan(first, dt)


def test_on_the_followed_plan_the_shifted_plan_is_returned(table3, moving):
    rp, first, dt, start = moving
    res = rp.update(start=start, shift_s=dt)
    assert res.status is ReplanStatus.OK and res.source == "shifted" and res.verified
    assert "Infeasible_Problem_Detected" in res.reason
    assert res.duration_s == pytest.approx(first.duration_s - dt, abs=1e-9)
    x0 = np.array(res.states[0])
    t, X, _ = table3.robot.simulate(x0, res.times_s, res.voltages_V, t_eval=[res.times_s[-1]])
    assert np.hypot(*(X[-1, :2] - np.asarray(table3.goal.pose[:2]))) < 0.01      # it still reaches the goal


def test_towards_a_new_goal_the_fastest_stop_is_returned(table3, moving):
    rp, first, dt, start = moving
    res = rp.update(start=start, goal={"x": 0.5, "y": 3.0, "phi": 0.0}, shift_s=dt)
    assert res.status is ReplanStatus.STOPPING and res.source == "stop" and res.verified
    assert "Infeasible_Problem_Detected" in res.reason and "reaches no goal" in res.reason
    robot = table3.robot
    x0 = np.array([start[k] for k in ("x", "y", "phi")] + [0.0, 0.0, 0.0])
    x0[3:] = to_world(-x0[2], np.array([start["vx"], start["vy"], start["omega"]]))   # world -> body
    assert np.allclose(res.states[0], x0, atol=1e-9)
    t, X, E = robot.simulate(x0, res.times_s, res.voltages_V, t_eval=np.linspace(0, res.times_s[-1], 600))
    assert np.abs(robot.traction_from_controls(X, E)).max() <= robot.traction_limit_N * 1.005
    assert np.abs(res.voltages_V).max() <= robot.voltage_max_V + 1e-9
    assert np.hypot(*to_world(X[-1, 2], X[-1, 3:])[:2]) < 2e-3                    # at rest
    speed0 = np.hypot(start["vx"], start["vy"])
    assert speed0 > 0.2 and res.duration_s < 2 * speed0 / 1.0    # braking, not a plan to the goal


def test_without_it_no_plan_is_returned(table3):
    rp = Replanner(table3, intervals=20, fallback=False)
    first = rp.update()
    fail_warm(rp)
    dt = 0.4 * first.duration_s
    res = rp.update(start=_on_plan(first, dt), shift_s=dt)
    assert res.status is ReplanStatus.NOT_CONVERGED and not np.isfinite(res.duration_s) and res.source == ""


@pytest.mark.parametrize("bad", [1, "yes", None])
def test_a_bad_flag_is_refused(table3, bad):
    with pytest.raises(ValueError, match="stop_on_failure"):
        Replanner(table3, intervals=10, stop_on_failure=bad)
