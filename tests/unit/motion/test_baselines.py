"""The cubic of Section 6.1 and the trapezoid of Section 6.2."""

import dataclasses

import numpy as np
import pytest

from planner.field.problem_baseline import baseline_motion, cubic_at_limits
from planner.motion.baselines import CubicTrajectory, Limits, TrapezoidTrajectory, minimum_time_cubic
from planner.motion.membership import check_motion
from planner.problem.frozen import load_problem
from tests.conftest import ROOT


def test_table_III_cubic(table3):
    c = baseline_motion(table3)
    assert c.duration_s == pytest.approx(7.68, abs=0.005)
    # the speed limit binds, the acceleration is far below its limit
    assert c.peak_speed_m_s == pytest.approx(0.8, rel=1e-4)
    assert c.peak_accel_m_s2 < 0.5 * 1.2
    # a slightly shorter cubic breaks the speed limit
    shorter = CubicTrajectory.through(*(np.array(a) for a in (table3.start.pose, table3.start.velocity,
                                                               table3.goal.pose, table3.goal.velocity)),
                                      c.duration_s * 0.999)
    assert shorter.peak_speed_m_s > 0.8


def test_table_III_cubic_at_the_cones_limits(table3):
    c = cubic_at_limits(table3)
    assert c.duration_s == pytest.approx(5.40, abs=0.005)


def test_cubic_matches_boundary_conditions(table3):
    c = baseline_motion(table3)
    s = c.sample([0.0, c.duration_s])
    np.testing.assert_allclose(s.pose[0], table3.start.pose, atol=1e-12)
    np.testing.assert_allclose(s.pose[1], table3.goal.pose, atol=1e-12)
    np.testing.assert_allclose(s.velocity[0], table3.start.velocity, atol=1e-12)
    np.testing.assert_allclose(s.velocity[1], table3.goal.velocity, atol=1e-12)
    # acceleration is the derivative of velocity (finite differences)
    t = np.linspace(0.5, 7, 50)
    h = 1e-6
    fd = (c.sample(t + h).velocity - c.sample(t - h).velocity) / (2 * h)
    np.testing.assert_allclose(c.sample(t).acceleration, fd, atol=1e-6)


def test_rest_to_rest_straight_cubic_closed_form(robot):
    """For a rest-to-rest cubic over D, v_peak = 1.5 D/T and a_peak = 6 D/T^2."""
    D = 2.0
    lim = Limits.for_robot(robot, 0.8, 10.0)
    c = minimum_time_cubic([0, 0, 0], [0, 0, 0], [D, 0, 0], [0, 0, 0], lim)
    assert c.duration_s == pytest.approx(1.5 * D / 0.8, rel=1e-5)
    lim = Limits.for_robot(robot, 10.0, 0.5)
    c = minimum_time_cubic([0, 0, 0], [0, 0, 0], [D, 0, 0], [0, 0, 0], lim)
    assert c.duration_s == pytest.approx(np.sqrt(6 * D / min(0.5, lim.acceleration.radius)), rel=1e-5)


def test_pure_rotation_gets_a_finite_duration(robot):
    lim = Limits.for_robot(robot)
    c = minimum_time_cubic([0, 0, 0], [0, 0, 0], [0, 0, 2 * np.pi], [0, 0, 0], lim)
    # limited by the rotational apex of the no-slip cone: 6 dphi / T^2 <= P'
    assert c.duration_s == pytest.approx(np.sqrt(6 * 2 * np.pi / lim.acceleration.apex), rel=1e-4)


def test_trapezoid_profile():
    tr = TrapezoidTrajectory(np.array([0.95, 0.05, 0.5]), np.array([0.05, 0.9, 0.5]), 1.0, 1.2)
    D = np.hypot(0.9, 0.85)
    assert tr.duration_s == pytest.approx(D / 1.0 + 1.0 / 1.2)
    s = tr.samples(20001)
    # integrates to the goal: trapezoid rule on the sampled speed
    assert np.trapezoid(s.speed_m_s, s.t) == pytest.approx(D, rel=1e-6)
    assert s.speed_m_s.max() == pytest.approx(1.0)
    np.testing.assert_allclose(s.pose[-1], [0.05, 0.9, 0.5], atol=1e-12)
    short = TrapezoidTrajectory(np.zeros(3), np.array([0.1, 0, 0]), 1.0, 1.2)
    assert short.duration_s == pytest.approx(2 * np.sqrt(0.1 / 1.2))
    assert short.peak_speed_m_s < 1.0


@pytest.mark.parametrize("case, velocity, no_slip", [(1, True, True), (2, False, True), (3, True, False)])
def test_table_IV_classification(case, velocity, no_slip):
    p = load_problem(ROOT / "problems" / f"table4_case{case}.yaml")
    m = baseline_motion(p)
    res = check_motion(p.robot, m.sample(np.linspace(0, m.duration_s, 4001)))
    assert res.velocity_cone.inside is velocity
    assert res.no_slip_cone.inside is no_slip
    if case == 2:  # outside the invariant cone, inside the exact polytope at phi = pi/6
        assert res.velocity_cone.inside_exact
        assert 0.97 < 1 - res.velocity_cone.margin_exact < 0.99
    if case == 3:  # both while accelerating and braking
        c = p.robot
        s = m.sample(np.linspace(0, m.duration_s, 4001))
        from planner.cones.cones import no_slip_cone
        from planner.motion.membership import body_quantities
        _, _, a_body = body_quantities(c, s)
        outside = no_slip_cone(c).invariant.margin(a_body) < 0
        assert outside[s.t < 0.3].all() and outside[s.t > m.duration_s - 0.3].all()


def _scan_from_start(p0, v0, p1, v1, lim, rel_tol=1e-7):
    """The minimum-time cubic's duration by the plain scan from 1 ms (no lower bound), then bisection."""
    def ok(T):
        return lim.ratio(CubicTrajectory.through(p0, v0, p1, v1, T).samples(2001)) <= 1.0

    lo, T = 0.0, 1e-3
    while not ok(T):
        lo, T = T, T * 1.05
    hi = T
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


@pytest.mark.slow
def test_cubic_lower_bound_holds_and_skipping_below_it_changes_nothing(robot):
    """The velocity cone integrated over a motion bounds its duration from below: every sampled
    duration below the bound fails the limits, and the cubic found with the skipped scan is the one
    the full scan finds, on random boundary conditions."""
    rng = np.random.default_rng(4)
    lim = Limits.for_robot(robot)
    R, P = lim.velocity.radius, lim.velocity.apex
    for _ in range(6):
        p0, p1 = np.append(rng.uniform(-2, 2, 2), 0.0), np.append(rng.uniform(-2, 2, 2), rng.uniform(-3, 3))
        v0, v1 = (np.array([*rng.uniform(-0.2, 0.2, 2) * R, 0.0]) for _ in range(2))
        bound = lim.shortest_duration_s(p1 - p0)
        assert bound == pytest.approx(np.hypot(*(p1 - p0)[:2]) / R + abs(p1[2] - p0[2]) / P)
        for T in bound * np.array([0.5, 0.9, 0.99]):
            assert lim.ratio(CubicTrajectory.through(p0, v0, p1, v1, T).samples(2001)) > 1.0
        c = minimum_time_cubic(p0, v0, p1, v1, lim)
        assert c.duration_s >= bound
        assert c.duration_s == _scan_from_start(p0, v0, p1, v1, lim)
    # with a speed limit below the cone's: |d| / v_max
    assert Limits.for_robot(robot, 0.5).shortest_duration_s([3.0, 4.0, 0.0]) == pytest.approx(10.0)


def test_the_kept_cubic_is_the_one_computed_afresh(table3):
    """``cubic_at_limits`` keeps its cubic per value: the same record for equal problems, read-only,
    and equal to ``minimum_time_cubic`` called directly; another goal gets its own."""
    a, b = cubic_at_limits(table3), cubic_at_limits(table3.replace())
    assert a is b
    with pytest.raises(ValueError):
        a.coefficients[0, 0] = 1.0
    s, g = table3.start, table3.goal
    fresh = minimum_time_cubic(np.array(s.pose), np.array(s.velocity), np.array(g.pose), np.array(g.velocity),
                               Limits.for_robot(table3.robot))
    assert a.duration_s == fresh.duration_s
    np.testing.assert_array_equal(a.coefficients, fresh.coefficients)
    other = cubic_at_limits(table3.replace(goal=dataclasses.replace(g, pose=(g.pose[0] + 0.5, *g.pose[1:]))))
    assert other is not a and other.duration_s != a.duration_s
