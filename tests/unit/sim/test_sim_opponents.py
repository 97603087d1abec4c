"""Moving circles in a closed-loop run: their motion, what the re-planner is told, what the footprint met.

``CircleObstacle.later`` is checked against the closed form of the prediction at the summed time;
the random opponents against their own finite differences and the field's edges; the contact
measure against a straight pass by a circle whose overlap has a closed form; the closed loop among
a problem's moving circles against the circles' motion re-computed here from the problem file.
"""

import math

import numpy as np
import pytest

from planner import load_problem
from planner.problem.layout import CircleObstacle
from planner.sim.opponents import OpponentField, PredictedMotion, RandomOpponents, footprint_contact
from planner.sim.replan import simulate_replanning

ROOT = __import__("pathlib").Path(__file__).resolve().parents[3]


@pytest.mark.parametrize("until", [None, 0.7, 2.5])
def test_a_circle_seen_later_moves_on_as_predicted(until):
    c = CircleObstacle(center=(0.3, -1.0), radius_m=0.1, velocity_m_s=(1.2, 0.4), acceleration_m_s2=(-0.5, 0.2),
                       until_s=until)
    s = np.linspace(0.0, 3.0, 31)
    for t in (0.0, 0.4, 1.3):
        later = c.later(t)
        assert np.allclose(later.center_at(s), c.center_at(t + s), atol=1e-12)
        if until is not None:
            assert later.until_s == pytest.approx(max(until - t, 0.0))
    assert PredictedMotion([c]).centers(s)[:, 0] == pytest.approx(c.center_at(s))


def test_random_opponents_stay_on_the_field_and_move_as_their_velocities_say():
    f = OpponentField(half_size_m=(4.5, 3.0), radius_m=0.09, speed_max_m_s=2.0, turn_rate_hz=1.0, dt_s=0.005)
    opp = RandomOpponents(5, seed=3, duration_s=6.0, field=f, keep_clear=[(-3.5, 0.0), (3.5, 0.0)])
    assert np.all(np.abs(opp.xy[..., 0]) <= 4.5 - 0.09 + 1e-12) and np.all(np.abs(opp.xy[..., 1]) <= 3.0 - 0.09 + 1e-12)
    speeds = np.hypot(*opp.v[:-1].transpose(2, 0, 1))
    assert speeds.max() <= 2.0 + 1e-12 and speeds.min() >= 0.3 * 2.0 - 1e-12
    step = (opp.xy[1:] - opp.xy[:-1]) / f.dt_s
    straight = np.all(np.isclose(opp.v[1:], opp.v[:-1]), axis=2)        # no bounce nor turn in the step
    assert np.allclose(step[straight], opp.v[:-1][straight], atol=1e-9)
    assert np.hypot(*(opp.xy[0] - np.array([-3.5, 0.0])).T).min() > 0.6
    seen = opp.at(1.2345)
    i = int(math.floor(1.2345 / f.dt_s))
    assert seen[2].center == pytest.approx(tuple(opp.xy[i, 2]))
    assert seen[2].velocity_m_s == pytest.approx(tuple(opp.v[i, 2]))


def test_a_straight_pass_through_a_circle_is_one_collision_of_known_length():
    R, r, y = 0.09, 0.1, 0.05                       # the path passes 0.05 m from the centre
    truth = PredictedMotion([CircleObstacle(center=(0.0, y), radius_m=r)])
    t = np.linspace(0.0, 2.0, 20001)
    xy = np.column_stack([t - 1.0, np.zeros_like(t)])     # 1 m/s along x
    c = footprint_contact(t, xy, truth, R)
    assert c["collisions"] == 1
    assert c["min_clearance_m"] == pytest.approx(y - r - R, abs=1e-9)
    half_chord = math.sqrt((r + R) ** 2 - y ** 2)
    assert c["overlap_s"] == pytest.approx(2 * half_chord, abs=2e-4)
    c2 = footprint_contact(t, xy + [0.0, 1.0], truth, R)
    assert c2["collisions"] == 0 and c2["overlap_s"] == 0.0


def test_a_head_on_circle_is_unavoidable_below_the_closed_form_acceleration():
    """A robot at rest at the origin, a circle 1 m away closing at 2 m/s, ``rho = r + R = 0.18 m``.
    Every motion with ``|a| <= A`` is inside the circle at ``tau`` when ``|1 - 2 tau| + A tau^2 / 2 <= rho``;
    the largest ``A`` for which some ``tau`` does is at ``tau = 0.5 s`` (the centre on the start):
    ``A* = 2 rho / 0.25 = 1.44 m/s^2``. Just below it the collision is unavoidable, just above not."""
    from planner.sim.opponents import unavoidable_collision

    R, r = 0.09, 0.09
    truth = PredictedMotion([CircleObstacle(center=(1.0, 0.0), radius_m=r, velocity_m_s=(-2.0, 0.0))])
    t = np.linspace(0.0, 1.0, 1001)
    xy = np.zeros((len(t), 2))
    c = footprint_contact(t, xy, truth, R, accel_max_m_s2=1.43)
    assert c["collisions"] == 1 and c["unavoidable_collisions"] == 1
    assert footprint_contact(t, xy, truth, R, accel_max_m_s2=1.45)["unavoidable_collisions"] == 0
    onset = 0.82 / 2.0                                   # 1 - 2 t = rho
    assert unavoidable_collision(t, xy, np.zeros_like(xy), truth, 0, onset, R, 1.43)
    assert "unavoidable_collisions" not in footprint_contact(t, xy, truth, R)


def test_an_unavoidable_collision_counts_from_the_circles_last_turn():
    """Random circles and a robot standing where one passes. With a bound of 1e-3 m/s^2 every
    overlap is unavoidable (the circle covers the robot within its leg after its last turn: the
    legs are found from the turns), with 1e3 m/s^2 none; the turns are the steps whose velocity
    differs from the step before, as recomputed here."""
    f = OpponentField(turn_rate_hz=2.0)
    opp = RandomOpponents(1, seed=3, duration_s=6.0, field=f)
    t = np.arange(0.0, 6.0, 1e-3)
    centre = opp.centers(t)[:, 0]
    p = centre[np.argmin(np.hypot(*centre.T))]          # stand where the circle passes
    xy = np.tile(p, (len(t), 1))
    c = footprint_contact(t, xy, opp, 0.09, accel_max_m_s2=1e-3)
    assert c["collisions"] >= 1
    assert c["unavoidable_collisions"] == c["collisions"]      # the circle runs over a robot that cannot move
    assert footprint_contact(t, xy, opp, 0.09, accel_max_m_s2=1e3)["unavoidable_collisions"] == 0
    changes = opp.changes_s(0)
    assert len(changes) > 0 and np.all(np.diff(changes) > 0)
    k = np.flatnonzero(~np.all(opp.v[1:, 0] == opp.v[:-1, 0], axis=1))
    np.testing.assert_allclose(changes, opp.t_s[k + 1])


def test_the_acceleration_bound_is_the_largest_sum_of_the_wheels_forces():
    """Each wheel's ground force is at most ``mu N_i`` along its roller axis: the largest world
    acceleration is the largest ``|sum_i s_i mu N_i u_i| / m`` over the sign patterns ``s``, recomputed
    here by enumeration for the paper's robot, an uneven one, a mecanum one and the SSL one; with a
    load transfer, ``mu g``."""
    import itertools

    from planner import load_robot
    from planner.sim.opponents import acceleration_bound_m_s2

    for name in ("ou_phase6.yaml", "uneven_3wheel.yaml", "mecanum_4wheel.yaml", "ssl_4wheel.yaml"):
        robot = load_robot(ROOT / "models" / name)
        u = robot.J[:, :2] * robot.roller_cos[:, None]
        u = u / np.hypot(*u.T)[:, None]
        F = robot.traction_limits_N[:, None] * u
        best = max(np.hypot(*(np.array(s)[:, None] * F).sum(axis=0))
                   for s in itertools.product((-1.0, 1.0), repeat=robot.wheel_count)) / robot.mass_kg
        assert acceleration_bound_m_s2(robot) == pytest.approx(best, rel=1e-9)
        assert acceleration_bound_m_s2(robot) <= robot.friction * robot.gravity_m_s2 + 1e-12
        tall = robot.replace(com_height_m=0.1)
        assert acceleration_bound_m_s2(tall) == pytest.approx(robot.friction * robot.gravity_m_s2)


@pytest.fixture(scope="module")
def crossing():
    """``field_moving_crossing`` and its closed loop re-planned at 50 Hz (no deadline, default margin)."""
    problem = load_problem(ROOT / "problems" / "field_moving_crossing.yaml")
    return problem, simulate_replanning(problem, replan_hz=50)


@pytest.mark.slow
def test_the_closed_loop_re_plans_around_the_moving_circles(crossing):
    problem, run = crossing
    circles = [o for o in problem.field_layout.obstacles if isinstance(o, CircleObstacle)]
    R = problem.robot.footprint_radius_m
    t, xy = run.result.t_s, run.result.pose[:, :2]
    gaps = []
    for c in circles:                                   # the circles' motion re-computed from the file
        s = t if c.until_s is None else np.minimum(t, c.until_s)
        centre = np.asarray(c.center) + np.outer(s, c.velocity_m_s)
        gaps.append(np.hypot(*(xy - centre).T) - c.radius_m - R)
    gap = np.min(gaps, axis=0)
    assert run.contact["min_clearance_m"] == pytest.approx(gap.min(), abs=1e-9)
    assert run.contact["collisions"] == 0 and gap.min() > -1e-3
    assert np.hypot(*(xy[-1] - np.asarray(problem.goal.pose[:2]))) < 5e-3
    summary = run.summary()
    assert summary["collisions"] == 0 and summary["min_clearance_m"] == run.contact["min_clearance_m"]
    assert summary["updates"] > 50


def test_a_collision_that_begins_after_the_arrival_is_counted_apart():
    R, r, y = 0.09, 0.1, 0.05
    truth = PredictedMotion([CircleObstacle(center=(0.0, y), radius_m=r)])
    t = np.linspace(0.0, 2.0, 20001)
    xy = np.column_stack([t - 1.0, np.zeros_like(t)])
    begins_s = 1.0 - math.sqrt((r + R) ** 2 - y ** 2)     # the footprint's edge reaches the circle
    assert footprint_contact(t, xy, truth, R, arrival_s=begins_s - 1e-3)["collisions_after_arrival"] == 1
    before = footprint_contact(t, xy, truth, R, arrival_s=begins_s + 1e-3)
    assert before["collisions"] == 1 and before["collisions_after_arrival"] == 0


@pytest.mark.parametrize("bad", [0.0, -5.0, math.nan, math.inf, True])
def test_a_bad_re_plan_deadline_is_refused_before_anything_is_solved(bad):
    from planner.sim.settings import SimulationError

    problem = load_problem(ROOT / "problems" / "field_moving_crossing.yaml")
    with pytest.raises(SimulationError, match="deadline"):
        simulate_replanning(problem, replan_hz=50, replanner=object(), deadline_ms=bad)


@pytest.mark.slow
def test_a_far_re_plan_deadline_changes_nothing_until_a_plan_is_unverified(crossing):
    """A deadline far away gives the same run as none up to the first re-plan that is not OK: under a
    deadline an unverified optimum is never returned (a stop is, which the loop follows when verified)."""
    problem, plain = crossing
    timed = simulate_replanning(problem, replan_hz=50, deadline_ms=1e7)
    k = next((i for i, st in enumerate(plain.statuses) if st != "ok"), len(plain.statuses))
    assert timed.statuses[:k] == plain.statuses[:k] and timed.sources[:k] == ("optimum",) * k
    t_k = plain.update_times_s[k] if k < len(plain.statuses) else plain.result.t_s[-1]
    same = plain.result.t_s <= t_k
    assert np.allclose(timed.result.pose[:same.sum()], plain.result.pose[same], atol=1e-9)
    if k < len(plain.statuses):
        assert timed.sources[k] in ("shifted", "stop")              # a fallback, never the unverified optimum
        if timed.sources[k] == "stop":          # followed when verified (follow_stops, among moving circles)
            assert timed.outcomes[k] == ("stopped" if timed.verified[k] else "failed")
    s = timed.summary()
    assert s["deadline_ms"] == 1e7 and plain.summary()["deadline_ms"] is None
    assert sum(s["source_counts"].values()) == s["updates"]


@pytest.mark.slow
def test_an_obstacle_margin_keeps_the_closed_loop_that_far_from_the_moving_circles(crossing):
    """The re-planner's obstacle margin is the room the run keeps: with 5 cm the footprint stays
    further from the circles (measured against their motion re-computed here) than with the default 3 mm."""
    problem, plain = crossing
    circles = [o for o in problem.field_layout.obstacles if isinstance(o, CircleObstacle)]
    R = problem.robot.footprint_radius_m

    def clearance(run):
        t, xy = run.result.t_s, run.result.pose[:, :2]
        gaps = [np.hypot(*(xy - (np.asarray(c.center) + np.outer(
            t if c.until_s is None else np.minimum(t, c.until_s), c.velocity_m_s))).T) - c.radius_m - R
            for c in circles]
        return float(np.min(gaps))

    wide = simulate_replanning(problem, replan_hz=50, obstacle_margin_m=0.05)
    assert clearance(wide) == pytest.approx(wide.contact["min_clearance_m"], abs=1e-9)
    assert clearance(wide) > 0.04 and clearance(wide) > clearance(plain) + 0.02


def test_the_fallback_cap_reaches_the_re_planner_built_for_the_loop():
    """``simulate_replanning(..., fallback_max_s=)`` is the re-planner's own (refused there, naming it,
    before anything is compiled)."""
    problem = load_problem(ROOT / "problems" / "field_moving_crossing.yaml")
    with pytest.raises(ValueError, match="fallback_max_s"):
        simulate_replanning(problem, replan_hz=50, fallback_max_s=0.0)
