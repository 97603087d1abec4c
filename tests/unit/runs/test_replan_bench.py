"""The re-planning benchmark's scenarios: what each feeds the re-planner, and a short run of each."""

import numpy as np
import pytest

from planner.replan.replanner import ReplanStatus
from planner.runs import replan_bench as rb


class _Plan:
    """A plan moving at constant world velocity ``v`` from ``p0`` (only what the scenarios read)."""

    status = ReplanStatus.OK

    def __init__(self, p0, v, duration_s):
        self.p0, self.v, self.duration_s = np.asarray(p0, float), np.asarray(v, float), duration_s

    def sample(self, t):
        class S:
            pass

        s = S()
        s.pose = (self.p0 + self.v * t)[None]
        s.velocity = self.v[None]
        return s


def test_goal_jumps_are_independent_draws_around_the_goal(table3):
    gen = rb._GENERATORS["goal_jumps"](table3, np.random.default_rng(1))
    home = np.array(table3.goal.pose)
    goals = np.array([[g["x"], g["y"], g["phi"]] for g in (gen.next(None)[1] for _ in range(400))])
    assert np.all(np.abs(goals - home) <= 0.3 + 1e-12)
    steps = np.abs(np.diff(goals, axis=0))
    assert steps.max() > 0.45            # jumps go across the whole +-0.3 box from one update to the next
    assert abs(np.corrcoef(goals[:-1, 0], goals[1:, 0])[0, 1]) < 0.15   # no memory


def test_moving_start_follows_the_plan_and_jumps_the_goal(table3):
    gen = rb._GENERATORS["moving_start"](table3, np.random.default_rng(2))
    plan = _Plan((0.0, 0.0, 0.1), (0.5, -0.2, 0.3), duration_s=2.0)
    goals, starts = [], []
    for _ in range(3 * rb.MOVING_GOAL_EVERY):
        start, goal, dt, reset = gen.next(plan)
        assert not reset and dt == rb.MPC_DT_S and goal is not None
        starts.append(start)
        goals.append((goal["x"], goal["y"]))
    expected = plan.p0 + plan.v * rb.MPC_DT_S
    xy = np.array([[s["x"], s["y"]] for s in starts])
    assert np.all(np.abs(xy - expected[:2]) < 5 * rb.MPC_NOISE[0])
    assert 2 <= len(set(goals)) <= 4     # a new goal every MOVING_GOAL_EVERY updates
    short = _Plan((0.0, 0.0, 0.0), (0.1, 0.0, 0.0), duration_s=0.1)
    before = gen.goal
    gen.next(short)
    assert gen.goal != before            # less than 0.3 s left: the goal jumps, the start is not reset


@pytest.mark.slow
@pytest.mark.parametrize("scenario", rb.SCENARIOS)
def test_each_scenario_runs_and_reports(table3, scenario):
    rep = rb.run_benchmark(table3, count=6, scenario=scenario, intervals=30, reference_every=0)
    assert rep["scenario"] == scenario and rep["count"] == 6
    assert sum(rep["status_counts"].values()) == 6
    assert 0.0 <= rep["verified_fraction"] <= 1.0 and rep["p50_ms"] <= rep["p99_ms"] <= rep["max_ms"]


def test_unknown_scenario_is_refused(table3):
    with pytest.raises(ValueError, match="scenario"):
        rb.run_benchmark(table3, count=1, scenario="teleport")
