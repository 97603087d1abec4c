"""Re-planning under a deadline: what comes back when the optimum is not there in time.

The stop is re-simulated here by SciPy's integrator (not the re-planner's RK4 sweep) and its
traction, voltages and final speed measured against the limits; its duration is compared with the
bound that Newton's law gives (no wheel pushes harder than its traction limit). The shifted plan is
compared with the plan it comes from at the same times. IPOPT stopped by the wall-clock callback
returns ``User_Requested_Stop`` and is not solved again with MUMPS; without a stop time it gives the
plain solver's plan. No test here asserts a wall-clock time (the benchmark measures them).
"""

import gc
import math
import sys
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planner.replan.deadline import (
    STOP_INTERVALS,
    DeadlineBudget,
    fastest_stop,
    limits_kept,
    shifted_ramp_schedule,
    shifted_schedule,
    stop_sweep,
)
from planner.replan.library import WarmLibrary
from planner.replan.replanner import Replanner, ReplanStatus
from planner.robot.model import to_world
from planner.solve.preflight import duration_lower_bound_s


def _state_along(plan, t_s: float) -> dict:
    """The start dict of ``plan``'s state at ``t_s`` [s] (world frame)."""
    s = plan.sample(t_s)
    return dict(zip(("x", "y", "phi", "vx", "vy", "omega"), [*s.pose[0], *s.velocity[0]], strict=True))


@pytest.fixture(scope="module")
def rp(table3):
    return Replanner(table3, intervals=60)


@pytest.fixture(scope="module")
def plan(rp):
    rp.reset()
    return rp.update()


def test_the_fastest_stop_keeps_traction_and_voltage_on_an_independent_integrator(rp, plan, table3):
    robot = table3.robot
    sweep = stop_sweep(robot, STOP_INTERVALS)
    tested = 0
    for x0 in plan.states[5::40]:
        V0 = to_world(x0[2], x0[3:])
        if np.hypot(*V0[:2]) < 0.2:
            continue
        times, U, _ = fastest_stop(sweep, x0, robot.traction_limit_N, robot.voltage_max_V, safety=0.9)
        t, X, E = robot.simulate(x0, times, U, t_eval=np.linspace(0, times[-1], 400))
        T = robot.traction_from_controls(X, E)
        assert np.abs(T).max() <= 0.9 * robot.traction_limit_N * 1.01       # the slow-down's share, 1 % between points
        assert np.abs(U).max() <= robot.voltage_max_V
        v_end = to_world(X[-1, 2], X[-1, 3:])
        assert np.hypot(*v_end[:2]) < 2e-3 and abs(v_end[2]) < 2e-2          # at rest
        # Newton: the wheels push the body with at most N T_max, so it cannot stop sooner than this
        newton_s = np.hypot(*V0[:2]) * robot.mass_kg / (robot.wheel_count * robot.traction_limit_N)
        assert times[-1] >= newton_s
        assert times[-1] <= 3.0 * newton_s                                  # and it is not much slower
        tested += 1
    assert tested >= 3


def test_the_shifted_schedule_is_the_same_motion_from_the_later_state(plan, table3):
    robot = table3.robot
    dt = 0.37 * plan.duration_s
    times, U = shifted_schedule(plan.times_s, plan.voltages_V, dt, len(plan.voltages_V))
    assert times.shape == plan.times_s.shape and U.shape == plan.voltages_V.shape
    x_dt = robot.simulate(plan.states[0], plan.times_s, plan.voltages_V, t_eval=[dt])[1][-1]
    t_eval = np.linspace(0.0, times[-1], 7)
    _, later, _ = robot.simulate(x_dt, times, U, t_eval=t_eval)
    _, whole, _ = robot.simulate(plan.states[0], plan.times_s, plan.voltages_V, t_eval=t_eval + dt)
    assert np.abs(later - whole).max() < 1e-6
    assert shifted_schedule(plan.times_s, plan.voltages_V, plan.duration_s + 1.0, len(plan.voltages_V)) is None


def _ramped_run(robot, x0, times, nodes, t_eval):
    """States (len(t_eval), 6) of the EOM under voltages linear between ``nodes`` (DOP853)."""
    def rhs(t, x):
        return robot.state_derivative(x, np.array([np.interp(t, times, nodes[:, i]) for i in range(nodes.shape[1])]))
    steps = np.diff(times)
    sol = solve_ivp(rhs, (0.0, times[-1]), x0, method="DOP853", rtol=1e-11, atol=1e-11, t_eval=t_eval,
                    max_step=float(steps[steps > 0].min()))
    return sol.y.T


def test_the_shifted_ramps_are_the_same_motion_from_the_later_state(table3):
    """The ramped schedule from dt on, run by SciPy from the plan's state at dt, is the plan's own
    motion from dt on; its slew rates are the node voltages' differences over the intervals."""
    robot = table3.robot
    rng = np.random.default_rng(3)
    K = 8
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.1, 0.3, K))])
    nodes = rng.uniform(-0.6, 0.6, (K + 1, robot.wheel_count)) * robot.voltage_max_V
    dt = 0.37 * times[-1]
    t_new, E_new, slew = shifted_ramp_schedule(times, nodes, dt, K)
    assert t_new.shape == times.shape and E_new.shape == nodes.shape and slew.shape == (K, robot.wheel_count)
    h = np.diff(t_new)
    np.testing.assert_allclose(slew[h > 0] * h[h > 0, None], np.diff(E_new, axis=0)[h > 0], atol=1e-12)
    assert (slew[h == 0] == 0).all() and (h == 0).sum() == K + 1 - int((times > dt).sum()) - 1
    x0 = np.array([0.1, -0.2, 0.3, 0.5, -0.4, 1.0])
    x_dt = _ramped_run(robot, x0, times, nodes, [0.0, dt])[-1]
    t_eval = np.linspace(0.0, t_new[-1], 7)
    later = _ramped_run(robot, x_dt, t_new, E_new, t_eval)
    whole = _ramped_run(robot, x0, times, nodes, t_eval + dt)
    assert np.abs(later - whole).max() < 1e-7
    assert shifted_ramp_schedule(times, nodes, times[-1] + 0.1, K) is None
    assert shifted_ramp_schedule(times, nodes, 0.0, K) is None


def test_a_far_deadline_gives_the_plain_optimum(rp, table3, monkeypatch):
    monkeypatch.setattr(rp, "library", WarmLibrary(0))    # both from the first solve's point
    goal = {"x": 1.5, "y": 1.8}
    rp.reset()
    plain = rp.update(goal=goal)
    rp.reset()
    timed = rp.update(goal=goal, deadline_ms=1e7)
    assert timed.source == plain.source == "optimum"
    assert timed.status is ReplanStatus.OK and timed.verified
    assert timed.duration_s == pytest.approx(plain.duration_s, rel=1e-9)
    assert timed.iterations == plain.iterations
    assert timed.duration_lower_bound_s <= timed.duration_s
    assert timed.duration_lower_bound_s == pytest.approx(duration_lower_bound_s(
        table3.replace(goal=table3.goal.__class__(pose=(1.5, 1.8, table3.goal.pose[2]),
                                                  velocity=table3.goal.velocity)), rp.planner.cset))


@pytest.mark.parametrize("control", ["hold", "ramp"])
def test_no_time_and_the_plan_followed_gives_the_shifted_plan(rp, table3, control):
    """The previous plan from dt on: its held voltages, or a ramped plan's ramps, whose first node is
    the voltages at dt."""
    if control == "ramp":
        rp = Replanner(table3, intervals=20, control="ramp", warm_library=0)
    rp.reset()
    first = rp.update()
    dt = 0.02
    res = rp.update(start=_state_along(first, dt), shift_s=dt, deadline_ms=1e-6)
    assert res.source == "shifted" and res.status is ReplanStatus.OK and res.verified, res.reason
    assert res.duration_s == pytest.approx(first.duration_s - dt, abs=1e-9)
    assert "deadline" in res.reason
    assert limits_kept(res.check, 1.005)
    if control == "ramp":
        nodes = first.node_voltages_V
        np.testing.assert_allclose(res.node_voltages_V[0], [np.interp(dt, first.times_s, nodes[:, i])
                                                            for i in range(nodes.shape[1])], atol=1e-12)
        assert res.slew_V_s.shape == first.slew_V_s.shape


def test_no_time_and_a_new_goal_gives_a_stop_that_keeps_the_limits(rp, table3):
    rp.reset()
    first = rp.update()
    dt = 0.5 * first.duration_s
    start = _state_along(first, dt)
    res = rp.update(start=start, goal={"x": -1.0, "y": 0.5}, shift_s=dt, deadline_ms=1e-6)
    assert res.source == "stop" and res.status is ReplanStatus.STOPPING, res.reason
    assert res.verified and "reaches no goal" in res.reason
    robot = table3.robot
    x0 = res.states[0]
    _, X, E = robot.simulate(x0, res.times_s, res.voltages_V, t_eval=np.linspace(0, res.times_s[-1], 300))
    assert np.abs(robot.traction_from_controls(X, E)).max() <= 1.005 * robot.traction_limit_N
    assert np.hypot(*to_world(X[-1, 2], X[-1, 3:])[:2]) < 2e-3
    assert math.isfinite(res.duration_lower_bound_s)


def test_a_stopped_solve_is_not_made_again_with_mumps(rp):
    before = getattr(rp._warm, "fallbacks", 0)
    rp.reset()
    rp.update(goal={"x": 0.5, "y": 2.5}, deadline_ms=1e-6)
    assert getattr(rp._warm, "fallbacks", 0) == before
    assert rp._warm.stats()["return_status"] == "User_Requested_Stop"


def test_an_update_without_a_deadline_starts_from_the_last_converged_point(rp, monkeypatch):
    """A stopped iterate is resumed only under a deadline: without one, the update is the one the
    last converged point gives (same iterations, same plan), whatever was stopped in between."""
    monkeypatch.setattr(rp, "library", WarmLibrary(0))    # not the earlier optimum of new_goal
    first_goal, new_goal = {"x": 1.5, "y": 1.8}, {"x": -0.8, "y": 2.2}
    rp.reset()
    rp.update(goal=first_goal)
    plain = rp.update(goal=new_goal)
    rp.reset()
    rp.update(goal=first_goal)
    stopped = rp.update(goal={"x": 0.5, "y": 2.5}, deadline_ms=1e-6)
    assert stopped.source != "optimum" and rp._warm.stats()["return_status"] == "User_Requested_Stop"
    after = rp.update(goal=new_goal)
    assert after.source == "optimum" and after.status is ReplanStatus.OK
    assert after.iterations == plain.iterations
    assert after.duration_s == pytest.approx(plain.duration_s, rel=1e-9)


def test_the_budget_forgets_slowly():
    b = DeadlineBudget(iteration_s=0.002, check_s=0.004, stop_s=0.003)
    assert b.reserve_s() == pytest.approx(0.002 + 2 * 0.004 + 0.003 + 1e-3)
    assert b.reserve_s(shifted=False) == pytest.approx(0.002 + 0.004 + 0.003 + 1e-3)
    b.observe("check", 0.010)
    assert b.check_s == 0.010
    b.observe("check", 0.001)
    assert b.check_s == pytest.approx(0.98 * 0.010)
    # with the fallbacks prepared on the second thread: one iteration, one check, 1 ms
    assert b.reserve_s(ahead=True) == pytest.approx(0.002 + 0.98 * 0.010 + 1e-3)


@pytest.mark.parametrize("parallel", [True, False])
def test_the_fallback_is_the_same_on_the_second_thread(rp, parallel):
    """The stop prepared on the second thread while IPOPT solves is the stop the update would make
    after it (the same job, computed again here on this thread), and the update says which it did."""
    rp.reset()
    first = rp.update()
    dt = 0.5 * first.duration_s
    start = _state_along(first, dt)
    goal = {"x": -1.0, "y": 0.5}
    rp.parallel_fallback = parallel
    switch_s = sys.getswitchinterval()
    try:
        res = rp.update(start=start, goal=goal, shift_s=dt, deadline_ms=1e-6)
    finally:
        rp.parallel_fallback = True
    assert sys.getswitchinterval() == switch_s      # Python's thread switching as it was
    assert res.source == "stop" and res.verified, res.reason
    assert ("fallback_ahead" in res.timings_s) is parallel
    job = rp._job(rp._told(start, goal, None, None))
    again = rp._fallback_parts(job, job.x_start(rp.nlp.model), None, None)
    times, U, _, _ = again.stop
    assert np.array_equal(res.times_s, times) and np.array_equal(res.voltages_V, U)


@pytest.mark.parametrize("enabled", [True, False])
def test_the_garbage_collector_is_held_during_an_update_under_a_deadline(rp, monkeypatch, enabled):
    """A full collection took longer than a 20 ms deadline: an update under one runs with Python's
    collector off and leaves it as it found it; without a deadline the collector is not touched."""
    seen = []
    solve = type(rp)._solve

    def watched(self, *args, **kw):
        seen.append(gc.isenabled())
        return solve(self, *args, **kw)

    monkeypatch.setattr(type(rp), "_solve", watched)
    was = gc.isenabled()
    (gc.enable if enabled else gc.disable)()
    try:
        rp.reset()
        rp.update(goal={"x": 1.5, "y": 1.8}, deadline_ms=20.0)
        assert seen == [False] and gc.isenabled() is enabled
        rp.update(goal={"x": 1.4, "y": 1.8})
        assert seen == [False, enabled] and gc.isenabled() is enabled
    finally:
        (gc.enable if was else gc.disable)()


def test_a_late_fallback_thread_does_not_grow_the_reserve(rp, monkeypatch):
    """An update made late by the fallbacks' own thread (here 40 ms against a 20 ms deadline) is
    late whatever IPOPT is given: the overshoot estimate decays instead of growing by it."""
    rp.reset()
    first = rp.update()
    dt = 0.5 * first.duration_s
    start = _state_along(first, dt)
    stopping = type(rp)._stopping

    def slow(self, *args):
        time.sleep(0.04)
        return stopping(self, *args)

    monkeypatch.setattr(type(rp), "_stopping", slow)
    rp.budget.overshoot_s = 1e-3
    t = time.perf_counter()
    res = rp.update(start=start, goal={"x": -1.0, "y": 0.5}, shift_s=dt, deadline_ms=20.0)
    assert time.perf_counter() - t > 0.04 and res.timings_s["fallback_ahead"] > 0.04
    assert rp.budget.overshoot_s == pytest.approx(0.98e-3)


def test_a_solve_stopped_before_its_first_iteration_lets_the_iteration_estimate_decay(rp):
    """An estimate of one iteration too large to leave time for any stops IPOPT at its first call;
    the estimate must still come down (else every later update would be a fallback)."""
    rp.reset()
    rp.update()
    saved = rp.budget.iteration_s
    rp.budget.iteration_s = 1.0
    try:
        res = rp.update(goal={"x": 0.5, "y": 2.5}, deadline_ms=20.0)
        assert res.source != "optimum" and res.iterations == 0
        assert rp.budget.iteration_s == pytest.approx(0.98)
    finally:
        rp.budget.iteration_s = saved


def test_parallel_fallback_must_be_a_bool(table3):
    with pytest.raises(ValueError, match="parallel_fallback"):
        Replanner(table3, intervals=10, parallel_fallback="yes")


@pytest.mark.parametrize("bad", [0, -5, math.nan, math.inf, "10", True])
def test_a_bad_deadline_is_a_value_error(rp, bad):
    with pytest.raises(ValueError, match="deadline_ms"):
        rp.update(deadline_ms=bad)


def test_a_deadline_needs_an_ipopt_variant(table3):
    rp = Replanner(table3, intervals=20, solver="sqp-qrqp")
    with pytest.raises(ValueError, match="IPOPT"):
        rp.update(deadline_ms=20)


def test_a_stop_on_a_segment_only_slows_down(tmp_path):
    """With waypoints and segment limits (field_lane), the stop's speed and turn rate never exceed the
    start's, so the segment's own speed and turn-rate limits that held there hold along it."""
    from planner import load_problem
    from tests.conftest import ROOT

    problem = load_problem(ROOT / "problems" / "field_lane.yaml")
    rp = Replanner(problem, intervals=60)
    first = rp.update()
    dt = 0.3 * first.duration_s
    start = _state_along(first, dt)
    res = rp.update(start=start, shift_s=dt, deadline_ms=1e-6)
    assert res.source == "stop" and res.verified, res.reason
    v = to_world(res.states[:, 2], res.states[:, 3:])
    speed, omega = np.hypot(v[:, 0], v[:, 1]), np.abs(v[:, 2])
    assert speed.max() <= speed[0] + 1e-6 and omega.max() <= omega[0] + 1e-6


def test_a_stop_into_a_circle_says_so_and_is_not_verified(table3):
    """The fastest stop from mid-plan ends at a point P (no circles); with a circle of 0.1 m on P the
    same stop is returned, not verified, its reason naming the overlap, and its clearance is the one
    recomputed here from its states; with the circle 1 m aside it is verified and clear."""
    rp = Replanner(table3, intervals=60, max_obstacles=1)
    first = rp.update(obstacles=[])
    dt = 0.5 * first.duration_s
    start = _state_along(first, dt)
    goal = {"x": -1.0, "y": 0.5}                            # the shifted plan does not reach it
    free = rp.update(start=start, goal=goal, shift_s=dt, deadline_ms=1e-6)
    assert free.source == "stop" and free.verified, free.reason
    end = free.states[-1, :2]
    R = table3.robot.footprint_radius_m
    for offset, hit in ((0.0, True), (1.0, False)):
        c = end + np.array([0.0, offset])
        res = rp.update(start=start, goal=goal, shift_s=dt, deadline_ms=1e-6, obstacles=[
            {"circle": {"x": float(c[0]), "y": float(c[1]), "radius": 0.1}}])
        assert res.source == "stop" and res.status is ReplanStatus.STOPPING
        gap = np.hypot(*(res.states[:, :2] - c).T) - 0.1 - R
        assert res.check.min_clearance_m == pytest.approx(gap.min(), abs=1e-9)
        assert res.verified is not hit and ("the stop meets an obstacle" in res.reason) is hit, res.reason
        assert bool(gap.min() < -0.1) is hit


def test_a_stopped_iterate_is_returned_only_when_its_re_simulation_verifies(rp, table3):
    """An iterate a deadline stopped is the plan only if its check passes: the converged point of an
    update (an iterate that happens to be the end) comes back as ``source`` ``"iterate"``, its plan
    the update's, whose traction and arrival are re-measured here by SciPy's integrator; the point of
    another goal 1 m away (an iterate far from done) does not verify, so it is no plan."""
    import time

    from planner.replan.replanner import boundary_state

    rp.reset()
    goal = {"x": 1.5, "y": 2.0}
    done = rp.update(goal=goal)
    assert done.status is ReplanStatus.OK
    q = rp._current(rp.problem.start, boundary_state(goal, rp.problem.goal, "goal"))
    job = rp._job(q)
    sol = dict(zip(("x", "lam_x", "lam_g"), rp._point, strict=True))
    res = rp._stopped_iterate(job, sol, time.perf_counter(), {}, 7, "stopped")
    assert res is not None and res.source == "iterate" and res.verified and res.status is ReplanStatus.OK
    assert res.duration_s == pytest.approx(done.duration_s, rel=1e-12) and "iterate verifies" in res.reason
    robot = table3.robot
    _, X, E = robot.simulate(res.states[0], res.times_s, res.voltages_V, t_eval=np.linspace(0, res.times_s[-1], 400))
    assert np.abs(robot.traction_from_controls(X, E)).max() <= 1.005 * robot.traction_limit_N
    assert np.hypot(X[-1, 0] - 1.5, X[-1, 1] - 2.0) < 5e-3
    far = rp._current(rp.problem.start, boundary_state({"x": 0.5, "y": 2.0}, rp.problem.goal, "goal"))
    assert rp._stopped_iterate(rp._job(far), sol, time.perf_counter(), {}, 7, "stopped") is None


def test_a_swerving_stop_curves_to_its_side_and_comes_to_rest_within_the_limits(table3):
    """Moving along +x, a swerve of +0.6 rad ends to the right (y < 0) and -0.6 mirrors it; both come
    to rest, further on than the straight stop, with traction and voltages within the limits on
    SciPy's integrator."""
    robot = table3.robot
    sweep = stop_sweep(robot, STOP_INTERVALS)
    x0 = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    ends = {}
    for swerve in (0.0, 0.6, -0.6):
        times, U, _ = fastest_stop(sweep, x0, robot.traction_limit_N, robot.voltage_max_V, swerve_rad=swerve)
        t, X, E = robot.simulate(x0, times, U, t_eval=np.linspace(0, times[-1], 600))
        assert np.abs(robot.traction_from_controls(X, E)).max() <= 0.9 * robot.traction_limit_N * 1.01
        assert np.abs(U).max() <= robot.voltage_max_V
        v_end = to_world(X[-1, 2], X[-1, 3:])
        assert np.hypot(*v_end[:2]) < 2e-3
        speed = np.hypot(*to_world(X[:, 2], X[:, 3:])[:, :2].T)
        assert speed.max() <= speed[0] + 1e-9                   # never faster than at the start
        fast = speed > 0.02 * speed[0]
        assert np.all(np.diff(speed)[fast[1:]] <= 1e-6)         # falling (a ripple under 1 mm/s at the end)
        ends[swerve] = X[-1, :2]
    assert abs(ends[0.0][1]) < 1e-6 and ends[0.6][1] < -0.1 and ends[-0.6][1] > 0.1
    assert ends[0.6] == pytest.approx(ends[-0.6] * np.array([1.0, -1.0]), abs=1e-6)
    assert ends[0.6][0] > ends[0.0][0]
    with pytest.raises(ValueError, match="swerve_rad"):
        fastest_stop(sweep, x0, robot.traction_limit_N, robot.voltage_max_V, swerve_rad=2.0)


class _StopSpy:
    """Records the swerve of each stop the re-planner computes."""

    def __init__(self, stopping):
        self.stopping, self.swerves = stopping, []

    def __call__(self, job, x0, swerve_rad=0.0):
        self.swerves.append(swerve_rad)
        return self.stopping(job, x0, swerve_rad)


def test_a_stop_swerves_around_a_circle_beside_its_straight_way(table3):
    """A circle 0.1 m beside the straight stop's way (which it overlaps by 40 mm): with time left the
    fallback returns a swerving stop to the other side, verified; SciPy's integrator re-runs its
    voltages and finds it clear of the circle and at rest; without time left, the straight one."""
    import dataclasses
    import time

    from planner.problem.layout import CircleObstacle
    from planner.replan.replanner import boundary_state

    rp = Replanner(table3, intervals=60, max_obstacles=1)
    first = rp.update(obstacles=[])
    dt = 0.5 * first.duration_s
    start = _state_along(first, dt)
    goal = {"x": -1.0, "y": 0.5}
    straight = rp.update(start=start, goal=goal, shift_s=dt, deadline_ms=1e-6)
    assert straight.source == "stop" and straight.verified
    p0, p1 = straight.states[0, :2], straight.states[-1, :2]
    left = np.array([p0[1] - p1[1], p1[0] - p0[0]]) / np.hypot(*(p1 - p0))
    q = rp._current(boundary_state(start, rp.problem.start, "start"), boundary_state(goal, rp.problem.goal, "goal"))
    R, r = table3.robot.footprint_radius_m, 0.05
    for side, sign in (("left", 1.0), ("right", -1.0)):
        c = p0 + 0.7 * (p1 - p0) + sign * 0.1 * left
        job = rp._job(q.replace(field_layout=dataclasses.replace(
            q.field_layout, obstacles=(CircleObstacle(center=tuple(c), radius_m=r),))), None)
        assert (np.hypot(*(straight.states[:, :2] - c).T) - r - R).min() < -0.03      # the straight stop hits
        spy = _StopSpy(rp._stopping)
        rp._stopping = spy
        try:
            res = rp._deadline_fallback(job, time.perf_counter(), None, {}, 0, "test", t_end=time.perf_counter() + 5.0)
        finally:
            del rp._stopping
        assert res.source == "stop" and res.verified and "swerving" in res.reason, res.reason
        assert spy.swerves == [0.0, 0.6 if side == "left" else -0.6]    # the side away from the circle first
        swerve = float(res.reason.split("swerving ")[1].split(" rad")[0])
        assert swerve == (0.6 if side == "left" else -0.6)       # away from the circle: right of a left one
        t, X, E = table3.robot.simulate(res.states[0], res.times_s, res.voltages_V,
                                        t_eval=np.linspace(0, res.times_s[-1], 800))
        assert (np.hypot(*(X[:, :2] - c).T) - r - R).min() > 0.005
        assert np.hypot(*to_world(X[-1, 2], X[-1, 3:])[:2]) < 2e-3
        late = rp._deadline_fallback(job, time.perf_counter(), None, {}, 0, "test", t_end=time.perf_counter())
        assert not late.verified and "swerving" not in late.reason


def test_the_shifted_plan_is_tried_while_it_has_been_verifying():
    from planner.replan.deadline import SHIFT_RECORD, SHIFT_TRIAL, ShiftRecord

    r = ShiftRecord()
    for _ in range(SHIFT_TRIAL - 1):
        r.note(False)
    assert r.worth_trying                          # too few tries to judge
    r.note(False)
    assert not r.worth_trying                      # five failures in a row
    r.note(True)
    assert r.worth_trying
    for _ in range(SHIFT_RECORD - 1):
        r.note(False)
    assert r.worth_trying                          # the success is still among the last 20
    r.note(False)
    assert not r.worth_trying and len(r.outcomes) == SHIFT_RECORD
