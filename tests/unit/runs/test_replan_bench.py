"""The re-planning benchmark's scenarios: what each feeds the re-planner, and a short run of each."""

import numpy as np
import pytest

from planner.replan.replanner import ReplanStatus
from planner.runs import replan_bench as rb


class _Plan:
    """A plan moving at constant world velocity ``v`` from ``p0`` (only what the scenarios read)."""

    status = ReplanStatus.OK

    def __init__(self, p0, v, duration_s, source="optimum"):
        self.p0, self.v, self.duration_s = np.asarray(p0, float), np.asarray(v, float), duration_s
        self.source = source
        if source == "stop":
            self.status = ReplanStatus.STOPPING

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


def test_opponents_move_straight_bounce_inside_the_field_and_are_passed_as_circles(table3):
    gen = rb._GENERATORS["opponents"](table3, np.random.default_rng(3))
    n = len(gen.xy)
    assert 3 <= n <= rb.OPPONENTS_MAX
    assert np.all(np.hypot(*gen.v.T) <= rb.OPPONENT_SPEED_M_S)
    half = np.array(rb.OPPONENT_FIELD_M) - rb.OPPONENT_RADIUS_M
    start, goal, dt, reset = gen.next(None)                       # a first crossing, from rest
    assert start["vx"] == start["vy"] == 0.0 and abs(start["x"]) == 3.5 and goal["x"] == -start["x"]
    straight = 0
    for _ in range(500):
        xy, v = gen.xy.copy(), gen.v.copy()
        gen.next(None)
        assert np.all(np.abs(gen.xy) <= half + 1e-12)
        moved = np.all(np.isclose(gen.xy, xy + v * rb.MPC_DT_S), axis=1)
        straight += int(moved.sum())
    assert straight > 0.8 * 500 * n                              # mostly straight; bounces and turns are rare
    obs = gen.obstacles()
    assert len(obs) == n and obs[0]["circle"]["radius"] == rb.OPPONENT_RADIUS_M
    assert (obs[0]["circle"]["x"], obs[0]["velocity"]["y"]) == (gen.xy[0, 0], gen.v[0, 1])
    plan = _Plan((1.0, 0.0, 0.0), (1.0, 0.0, 0.0), duration_s=2.0)
    start, goal2, dt, _ = gen.next(plan)                          # a plan under way: its state 20 ms on
    assert dt == rb.MPC_DT_S and goal2 == gen.goal and abs(start["x"] - 1.02) < 5 * rb.MPC_NOISE[0]
    for duration_s in (0.25, 0.0):                                # a deadline's stop, braking or at rest:
        stop = _Plan((1.0, 0.0, 0.0), (0.0, 0.0, 0.0), duration_s=duration_s, source="stop")
        start, goal3, dt, _ = gen.next(stop)                      # the crossing goes on to the same goal
        assert not gen.new_crossing and goal3 == goal2 and dt == rb.MPC_DT_S
        assert abs(start["x"] - 1.0) < 5 * rb.MPC_NOISE[0]
    gen.next(_Plan((3.4, 0.0, 0.0), (0.1, 0.0, 0.0), duration_s=0.25))   # a plan about to arrive ends it
    assert gen.new_crossing


@pytest.mark.slow
def test_the_opponents_scenario_keeps_clear_of_them(ssl4_cross):
    rep = rb.run_benchmark(ssl4_cross, count=15, scenario="opponents", intervals=40, reference_every=0)
    assert rep["scenario"] == "opponents" and rep["verified_fraction"] > 0.5
    assert rep["min_clearance_m"] is not None and rep["min_clearance_m"] >= -1e-3


@pytest.fixture(scope="module")
def ssl4_cross():
    from planner.problem.frozen import load_problem
    from tests.conftest import ROOT

    return load_problem(ROOT / "problems" / "ssl4_cross.yaml")


@pytest.mark.slow
@pytest.mark.parametrize("scenario", rb.SCENARIOS)
def test_each_scenario_runs_and_reports(table3, scenario):
    rep = rb.run_benchmark(table3, count=6, scenario=scenario, intervals=30, reference_every=0)
    assert rep["scenario"] == scenario and rep["count"] == 6
    assert sum(rep["status_counts"].values()) == 6
    assert 0.0 <= rep["verified_fraction"] <= 1.0 and rep["p50_ms"] <= rep["p99_ms"] <= rep["max_ms"]
    assert 0 <= rep["warm_library_used"] <= 6
    if scenario in ("mpc", "moving_start", "opponents"):      # a shifted start is the kept plan's
        assert rep["warm_library_used"] <= 2

def test_unknown_scenario_is_refused(table3):
    with pytest.raises(ValueError, match="scenario"):
        rb.run_benchmark(table3, count=1, scenario="teleport")


def test_a_deadline_run_counts_its_sources_and_keeps_the_limits(table3):
    """A deadline no solve can meet (1 ns): every update that has one is a verified iterate, a shifted
    plan or a stop, never the optimum, each keeping every limit on its check; the updates without one
    are the new tasks."""
    rep = rb.run_benchmark(table3, count=12, scenario="mpc", intervals=30, reference_every=0, deadline_ms=1e-6)
    d = rep["deadline"]
    assert d["updates"] + d["exempt"] == 12
    assert d["source_counts"]["optimum"] == 0
    c = d["source_counts"]
    assert c["iterate"] + c["shifted"] + c["stop"] + c["none"] == d["updates"]
    assert d["limits_kept_fraction"] == 1.0
    assert rb.run_benchmark(table3, count=2, scenario="mpc", intervals=30, reference_every=0)["deadline"] is None


@pytest.mark.parametrize("shift", [True, False])
def test_the_warm_point_is_shifted_by_the_advance_unless_told_not(table3, monkeypatch, shift):
    """The start advances 20 ms along the kept plan (``mpc``): the bench says so to the re-planner
    (``shift_s``, by default) or leaves it out (``shift=False``); a new task's first update has none."""
    told = []
    update = rb.Replanner.update

    def recording(self, **kw):
        told.append(kw.get("shift_s"))
        return update(self, **kw)

    monkeypatch.setattr(rb.Replanner, "update", recording)
    rep = rb.run_benchmark(table3, count=4, scenario="mpc", intervals=30, reference_every=0, shift=shift)
    assert rep["shift"] is shift
    assert told[0] is None                     # the first update: a new task
    assert told[1:] == ([rb.MPC_DT_S] * 3 if shift else [None] * 3)
