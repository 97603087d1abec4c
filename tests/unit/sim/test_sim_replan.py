"""Closed-loop re-planning (planner.sim.replan, ``omniplan simulate --replan-hz``).

The re-planned runs use a 20-interval re-planner mesh (about 15 s for table3 at 50 Hz on two
cores); every figure asserted is deterministic (no wall-clock figure is asserted).
"""

import argparse
import dataclasses
import json
import math

import numpy as np
import pytest

from planner.cli.simulate import register_cli
from planner.replan.replanner import STATE_KEYS, Replanner, ReplanResult, ReplanStatus
from planner.sim.gains import ControllerGains
from planner.sim.loop import simulate
from planner.sim.problems import simulate_problem
from planner.sim.replan import OUTCOMES, ReplanHook, replan_period, simulate_replanning
from planner.sim.result import wrap_angle
from planner.sim.settings import SimulationError, SimulationSettings
from tests._sim_helpers import _four
from tests.conftest import ROOT

INTERVALS = 20


@pytest.fixture(scope="module")
def replanned(table3):
    return simulate_replanning(table3, 50.0, intervals=INTERVALS)


@pytest.fixture(scope="module")
def one_shot(table3):
    return simulate_problem(table3, "optimal")


def _goal_moved_on(problem, t_s: float, arrival_s: float) -> np.ndarray:
    """Where the goal is at ``t_s`` if reached at ``arrival_s`` and moved on at its velocity [m]."""
    g = problem.goal
    return np.asarray(g.pose[:2]) + (t_s - arrival_s) * np.asarray(g.velocity[:2])


@pytest.mark.slow
def test_replanned_table3_reaches_the_goal(table3, replanned, one_shot):
    run, r = replanned, replanned.result
    assert run.updates > 100 and run.outcomes.count("accepted") > 50        # it did re-plan, all along
    # the planned arrival: the reference was planned to reach the goal there, and the robot did
    T = run.planned_arrival_s
    assert T <= run.first_duration_s + 0.1 and r.t_s[-1] >= T + 0.5 - 1e-9   # and the settling time was run
    k = int(round(T / r.dt_s))
    assert np.hypot(*(r.pose[k, :2] - np.asarray(table3.goal.pose[:2]))) < 5e-3
    # end of the run: on the goal (moved on at the goal's 0.3 m/s since the arrival), at its heading
    # and velocity. 1 mm is a fifth of the 5 mm arrival tolerance of benchmarks/replan_loop.py, and
    # the one-shot plan misses it by over 10 cm with these (default, feed-forward off) gains.
    end_err = np.hypot(*(r.pose[-1, :2] - _goal_moved_on(table3, r.t_s[-1], T)))
    assert end_err < 1e-3   # and the reference ends there too (the last plan's re-simulated end, ~1e-7 m off)
    assert math.isclose(end_err, r.final_position_error_m, abs_tol=1e-5)
    assert abs(wrap_angle(r.pose[-1, 2] - table3.goal.pose[2])) < 0.01
    assert np.abs(r.velocity[-1] - np.asarray(table3.goal.velocity)).max() < 0.01
    # not worse than the one-shot execution of the planner's plan (plus 1 mm)
    assert r.final_position_error_m <= one_shot.final_position_error_m + 1e-3


def test_accepted_plans_start_at_the_measured_state(replanned):
    """Each accepted plan is the reference from its instant on, starting where the robot was
    measured (ideal measurement here); no re-plan in the last two periods of the followed plan."""
    run, r = replanned, replanned.result
    ks = np.rint(np.array(run.update_times_s) / r.dt_s).astype(int)
    assert np.all(ks % 20 == 0) and ks.min() == 20                        # every 20 ms from the first period
    acc = ks[np.array(run.outcomes) == "accepted"]
    assert np.abs(r.reference_pose[acc] - r.pose[acc]).max() < 1e-9
    assert np.abs(r.reference_velocity[acc] - r.velocity[acc]).max() < 0.02   # encoders, slip aside
    assert max(run.update_times_s) <= run.planned_arrival_s - 0.04 + 1e-9
    assert run.last_accept_s == max(np.array(run.update_times_s)[np.array(run.outcomes) == "accepted"])
    counts = run.status_counts
    assert sum(counts.values()) == run.updates and set(counts) == {s.value for s in ReplanStatus}
    rep = run.summary()
    assert sum(rep["outcomes"].values()) == run.updates and set(rep["outcomes"]) == set(OUTCOMES)
    assert 0.0 < rep["p50_ms"] <= rep["p99_ms"] <= rep["max_ms"]
    assert 0.0 <= rep["verified_fraction"] <= 1.0


class _FailingReplanner:
    """A re-planner whose first update gives ``first`` and every later one fails (INFEASIBLE)."""

    def __init__(self, first):
        self.first, self.starts = first, []

    def update(self, start=None, goal=None, shift_s=None):
        if start is None:
            return self.first
        self.starts.append(start)
        return ReplanResult(status=ReplanStatus.INFEASIBLE, reason="stub")


@pytest.fixture(scope="module")
def first_plan(table3):
    return Replanner(table3, intervals=INTERVALS).update()


@pytest.mark.slow
def test_failing_updates_leave_the_plain_simulation_unchanged(table3, first_plan):
    """Every re-plan fails: the run is bit for bit the plain simulation of the first plan
    (here with feed-forward, pose delay and noise, so that each input of the loop is exercised)."""
    gains = dataclasses.replace(ControllerGains.for_problem(table3), voltage_feedforward=0.5)
    settings = SimulationSettings(pose_delay_s=0.003, pose_noise_std=(1e-3, 1e-3, 2e-3), seed=7)
    stub = _FailingReplanner(first_plan)
    run = simulate_replanning(table3, 50.0, gains=gains, settings=settings, replanner=stub)
    plain = simulate(table3.robot, first_plan, gains, settings)
    assert len(stub.starts) == run.updates > 100 and set(run.outcomes) == {"failed"}
    assert all(tuple(s) == STATE_KEYS and all(math.isfinite(v) for v in s.values()) for s in stub.starts)
    assert run.planned_arrival_s == first_plan.duration_s and run.last_accept_s == 0.0
    r = run.result
    assert r.reference_duration_s == plain.reference_duration_s and len(r.t_s) == len(plain.t_s)
    for f in dataclasses.fields(plain):
        a, b = getattr(r, f.name), getattr(plain, f.name)
        if isinstance(b, np.ndarray):
            assert np.array_equal(a, b), f.name


def test_measured_state_least_squares_and_cone(robot):
    four = _four(robot)
    hook = ReplanHook(four, None, 20, 1e-3, 1.0, speed_allowed=0.9)
    v_body = np.array([0.3, -0.2, 1.0])
    phi = 0.7
    st = hook.measured_state([0.1, 0.2, phi], four.wheel_speeds(v_body))   # N = 4: least squares
    c, s = math.cos(phi), math.sin(phi)
    expected = [0.1, 0.2, phi, c * 0.3 + s * 0.2, s * 0.3 - c * 0.2, 1.0]
    assert np.allclose([st[k] for k in STATE_KEYS], expected, atol=1e-12) and hook.projected == 0
    fast = v_body * 1.05 * four.wheel_speed_limit_rad_s / np.abs(four.wheel_speeds(v_body)).max()
    st = hook.measured_state([0.0, 0.0, 0.0], four.wheel_speeds(fast))     # outside the cone: scaled
    w = four.wheel_speeds(np.array([st["vx"], st["vy"], st["omega"]]))
    assert math.isclose(np.abs(w).max() / four.wheel_speed_limit_rad_s, 0.9) and hook.projected == 1
    assert np.allclose(np.array([st["vx"], st["vy"], st["omega"]]) / fast, 0.9 / 1.05)


@pytest.mark.parametrize("hz, words", [(0.0, "> 0"), (-50.0, "> 0"), (math.nan, "> 0"), (math.inf, "> 0"),
                                       (33.0, "whole number"), (2000.0, "whole number"), (300.0, "whole number")])
def test_bad_rate_is_refused_before_any_solve(table3, hz, words):
    class _Untouchable:
        def update(self, *a, **k):
            raise AssertionError("the re-planner must not be asked")

    with pytest.raises(SimulationError, match="re-plan rate") as exc:
        simulate_replanning(table3, hz, replanner=_Untouchable())
    assert words in str(exc.value)


def test_replan_period():
    assert replan_period(SimulationSettings(), 50) == 20
    assert replan_period(SimulationSettings(), 1000.0) == 1
    assert replan_period(SimulationSettings(rate_hz=500.0), 250) == 2
    with pytest.raises(SimulationError, match="whole number"):
        replan_period(SimulationSettings(rate_hz=500.0), 300)


def _cli(argv):
    p = argparse.ArgumentParser()
    register_cli(p.add_subparsers())
    args = p.parse_args(argv)
    return args.func(args)


def test_cli_json_and_text(capsys, monkeypatch, replanned):
    """The CLI passes its options on and reports the run (the module fixture's, not re-run)."""
    import planner.sim.replan as sim_replan

    calls = []

    def fake(problem, replan_hz, intervals, control="hold", deadline_ms=None, follow_stops=None):
        calls.append((problem.name, replan_hz, intervals, control) + (() if deadline_ms is None else (deadline_ms,))
                     + (() if follow_stops is None else (follow_stops,)))
        return replanned

    monkeypatch.setattr(sim_replan, "simulate_replanning", fake)
    path = str(ROOT / "problems" / "table3.yaml")
    assert _cli(["simulate", path, "--replan-hz", "50", "--replan-intervals", "20", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert calls == [("table3", 50.0, 20, "hold")]
    assert rep["problem"] == "table3" and rep["plan"] == "optimal"
    for key in ("tracking_error_rms_m", "tracking_error_max_m", "final_position_error_m", "max_traction_ratio"):
        assert isinstance(rep[key], float)
    rp = rep["replan"]
    for key in ("rate_hz", "intervals", "updates", "p50_ms", "p99_ms", "max_ms", "statuses",
                "verified_fraction", "planned_arrival_s", "deadline_ms", "source_counts"):
        assert key in rp
    assert rp["rate_hz"] == 50.0 and rp["intervals"] == INTERVALS and rp["updates"] == replanned.updates
    assert rp["statuses"] == replanned.status_counts and rp["planned_arrival_s"] == replanned.planned_arrival_s
    assert _cli(["simulate", path, "--replan-hz", "50"]) == 0
    out = capsys.readouterr().out
    assert "re-planned at 50 Hz" in out and "re-planning at 50 Hz" in out and "planned arrival" in out
    assert calls[-1] == ("table3", 50.0, 30, "hold")                      # the default mesh and voltages
    assert _cli(["simulate", path, "--replan-hz", "50", "--replan-control", "ramp"]) == 0
    assert calls[-1] == ("table3", 50.0, 30, "ramp")
    assert _cli(["simulate", path, "--replan-hz", "50", "--replan-deadline-ms", "20"]) == 0
    assert calls[-1] == ("table3", 50.0, 30, "hold", 20.0)
    assert _cli(["simulate", path, "--replan-hz", "50", "--replan-no-follow-stops"]) == 0
    assert calls[-1] == ("table3", 50.0, 30, "hold", False)


def test_cli_refuses_what_it_cannot_replan():
    path = str(ROOT / "problems" / "table3.yaml")
    with pytest.raises(SimulationError, match="--plan cubic"):
        _cli(["simulate", path, "--replan-hz", "50", "--plan", "cubic"])
    with pytest.raises(SimulationError, match="whole number"):
        _cli(["simulate", path, "--replan-hz", "33"])


class _Queued:
    """A re-planner returning the results it was given, in order."""

    def __init__(self, results):
        self.results = list(results)

    def update(self, **kw):
        return self.results.pop(0)


@pytest.fixture(scope="module")
def a_stop(table3):
    """A plan, the verified stop (under a deadline already past) from 40 % along it, and a plan from there."""
    rp = Replanner(table3, intervals=INTERVALS)
    first = rp.update()
    dt = 0.4 * first.duration_s
    s = first.sample(dt)
    start = dict(zip(STATE_KEYS, [*s.pose[0], *s.velocity[0]], strict=True))
    stop = rp.update(start=start, goal={"x": 0.5, "y": 3.0, "phi": 0.0}, shift_s=dt, deadline_ms=1e-6)
    assert stop.status.value == "stopping" and stop.verified and stop.duration_s > 0
    on = rp.update(start=start, shift_s=dt)
    assert on.status.value == "ok"
    return first, stop, on


@pytest.mark.parametrize("follow", [True, False])
def test_a_followed_stop_becomes_the_reference_and_re_planning_goes_on(table3, a_stop, follow):
    """Followed, a verified stop rewrites the reference from its instant on (ending at rest where the
    stop ends), re-planning goes on past the old plan's arrival, and the next plan to the goal is
    accepted even though it arrives later than the plan followed before; not followed, nothing changes."""
    first, stop, on = a_stop
    n, k, dt, period = 6000, 400, 1e-3, 20
    hook = ReplanHook(table3.robot, _Queued([stop, on]), period, dt, first.duration_s, follow_stops=follow,
                      max_delay_s=0.0)
    ref_pose, ref_vel, E_ff = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, table3.robot.wheel_count))
    wheels = np.zeros(table3.robot.wheel_count)
    hook.update(k, [0.0, 0.0, 0.0], wheels, ref_pose, ref_vel, E_ff)
    assert hook.log[-1][2] == ("stopped" if follow else "failed")
    late = period * math.ceil(first.duration_s / dt / period)      # a re-plan instant past the old arrival
    if not follow:
        assert not ref_pose.any() and not hook.due(late)
        return
    end = stop.sample(stop.duration_s)
    assert np.allclose(ref_pose[k], stop.states[0, :3], atol=1e-9)
    at_end = k + int(stop.duration_s / dt)
    assert np.allclose(ref_pose[at_end], end.pose[0], atol=1e-4)
    assert np.allclose(ref_pose[-1], end.pose[0], atol=1e-3) and np.allclose(ref_vel[-1], 0.0, atol=2e-3)  # at rest
    assert hook.stopped and hook.due(late) and hook.arrival_s == first.duration_s
    k2 = late
    hook.update(k2, [0.0, 0.0, 0.0], wheels, ref_pose, ref_vel, E_ff)
    assert k2 * dt + on.duration_s > first.duration_s          # later than the followed plan, max_delay_s 0
    assert hook.log[-1][2] == "accepted" and not hook.stopped
    assert hook.arrival_s == pytest.approx(k2 * dt + on.duration_s)


class _StopThenNothing:
    """A re-planner whose first plan is ``first``, second ``stop``, and every later one no plan."""

    def __init__(self, first, stop):
        self.results = [first, stop]

    def update(self, **kw):
        if self.results:
            return self.results.pop(0)
        return ReplanResult(status=ReplanStatus.NOT_CONVERGED, reason="solver: Infeasible_Problem_Detected")


def test_a_run_that_ends_on_a_followed_stop_comes_to_rest_where_the_stop_ends(table3):
    """The first re-plan is a verified stop from 20 ms along the first plan, and none after it finds a
    plan: the loop follows the stop, keeps re-planning to the end of the run (it never reaches the
    goal), and the plant (the closed loop, slip and saturation on) comes to rest where the stop ends."""
    rp = Replanner(table3, intervals=INTERVALS)
    first = rp.update()
    s = first.sample(0.02)
    start = dict(zip(STATE_KEYS, [*s.pose[0], *s.velocity[0]], strict=True))
    stop = rp.update(start=start, goal={"x": 0.5, "y": 3.0, "phi": 0.0}, shift_s=0.02, deadline_ms=1e-6)
    assert stop.source == "stop" and stop.verified
    run = simulate_replanning(table3, 50.0, replanner=_StopThenNothing(first, stop), follow_stops=True)
    assert run.outcomes[0] == "stopped" and set(run.outcomes[1:]) == {"failed"}
    assert run.updates > 200                                          # re-planned to the run's end
    r = run.result
    assert run.planned_arrival_s == pytest.approx(r.t_s[-1] + r.dt_s, abs=2 * r.dt_s)
    end = stop.sample(stop.duration_s).pose[0]
    assert np.hypot(*(r.pose[-1, :2] - end[:2])) < 5e-3
    assert np.abs(r.velocity[-1, :2]).max() < 1e-3                     # at rest [m/s]
    goal = np.asarray(table3.goal.pose[:2])
    assert np.hypot(*(r.pose[-1, :2] - goal)) > 1.0                    # a stop reaches no goal
