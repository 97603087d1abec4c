"""A start already inside an inflated circle (the opponent moved onto the robot) is planned out of it.

Every clearance here is computed by hand from the plan's re-simulated states against the circle's
true (closed-form) motion; the bounds on when the plan is out are computed here from the robot's
No-Slip cone and its EOM, not read from the planner. The escape's own check rule is tested on made-up
motions (deeper, re-entering, too slow)."""

import dataclasses
import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest

from planner.check.verification import Verification
from planner.cones.cones import no_slip_cone
from planner.problem.frozen import BoundaryState
from planner.problem.layout import CircleObstacle, PolygonObstacle
from planner.replan.escape import check_escape, overlapped_circles, plan_escape
from planner.replan.replanner import Replanner, ReplanStatus
from tests.conftest import ROOT

RADIUS = 0.09      # an SSL robot's


@pytest.fixture(scope="module")
def ssl4():
    from planner.problem.frozen import load_problem

    return load_problem(ROOT / "problems" / "ssl4_cross.yaml")


@pytest.fixture(scope="module")
def rp(ssl4):
    return Replanner(ssl4, intervals=60, max_obstacles=3)


def _circle(center, velocity=(0.0, 0.0)) -> dict:
    return {"circle": {"x": float(center[0]), "y": float(center[1]), "radius": RADIUS},
            "velocity": {"x": float(velocity[0]), "y": float(velocity[1])}}


def _clearance(plan, center, velocity=(0.0, 0.0), R=0.09):
    """The footprint's clearance from the circle where it is at each re-simulated time [m]."""
    c = np.asarray(center, float) + np.outer(plan.t_s, velocity)
    return np.hypot(*(plan.states[:, :2] - c).T) - RADIUS - R


def _inside_at(start_xy, angle: float, depth: float) -> np.ndarray:
    """The centre of a circle at ``angle`` from the start whose inflated disc holds the start ``depth`` deep."""
    return np.asarray(start_xy, float) + (RADIUS + 0.09 - depth) * np.array([math.cos(angle), math.sin(angle)])


def _held_share(robot, interval_s: float) -> float:
    """The share of an acceleration held voltages keep on average over one interval: the fastest
    decay rate ``lam`` of the translational velocity under held voltages (the EOM linearised at
    rest), ``(1 - exp(-lam h)) / (lam h)``."""
    J = np.zeros((2, 2))
    for j in range(2):
        dx = np.zeros(6)
        dx[3 + j] = 1e-6
        E = np.zeros(robot.wheel_count)
        J[:, j] = (np.asarray(robot.f(dx, E)).ravel()[3:5] - np.asarray(robot.f(-dx, E)).ravel()[3:5]) / 2e-6
    lh = float(np.max(np.abs(np.linalg.eigvals(J)))) * interval_s
    return (1.0 - math.exp(-lh)) / lh


def _largest_acceleration(robot) -> float:
    """The largest translational acceleration any traction within the limits gives [m/s^2]: the
    No-Slip zonotope's vertices."""
    G = no_slip_cone(robot).G
    return max(float(np.hypot(*(G @ np.array(c))[:2])) for c in itertools.product((-1, 1), repeat=G.shape[1]))


def test_a_start_5_cm_inside_a_static_circle_gets_out_as_fast_as_the_limits_allow(rp, ssl4):
    """From rest, the circle beside the way to the goal: OK and verified, the re-simulated clearance
    grows at every grid point until it is positive, is never below its start value and stays
    positive (within the check's 1 mm) after; the goal is reached. Out no sooner than any motion
    within the No-Slip cone can be (its largest acceleration, straight out) and no later than a
    point mass pushed straight out at 0.9 x 0.995 of the cone's inscribed acceleration times what
    held voltages keep of it over one interval (:func:`_held_share`: the back EMF takes the rest),
    across the overlap plus the NLP's 3 mm safety distance, plus two check-grid spacings (where the
    exit is sampled, and the overlap between the collocation points)."""
    robot = ssl4.robot
    x, y = ssl4.start.pose[:2]
    center = _inside_at((x, y), math.radians(120), 0.05)
    rp.reset()
    plan = rp.update(start={"vx": 0.0, "vy": 0.0}, obstacles=[_circle(center)])
    assert plan.status is ReplanStatus.OK and plan.verified, plan.reason
    assert len(plan.escape) == 1 and plan.escape[0].obstacle == "obstacles[0]"
    assert plan.escape[0].depth_m == pytest.approx(0.05, abs=1e-9)
    assert plan.reason.startswith("escaping obstacles[0]: the start is 0.050 m inside, out at t = ")
    c = _clearance(plan, center)
    assert c[0] == pytest.approx(-0.05, abs=1e-9)
    k = int(np.argmax(c > 0))
    assert k > 0 and c[k] > 0
    _, first = np.unique(plan.t_s[:k + 1], return_index=True)   # each interval's ends are both sampled
    assert np.all(np.diff(c[:k + 1][first]) > 0)                 # out steadily
    assert c.min() >= c[0] - 1e-12                               # never deeper than at the start
    assert c[k:].min() >= -1e-3                                  # and no way back in
    assert plan.check.min_clearance_m == pytest.approx(c.min(), abs=1e-9)
    assert plan.check.goal_position_error_m <= rp.options.tolerances.position_m
    left = plan.t_s[k]
    assert plan.escape[0].left_s == pytest.approx(left)
    lower = math.sqrt(2 * 0.05 / _largest_acceleration(robot))
    h = plan.duration_s / rp.method.intervals
    a = 0.9 * 0.995 * no_slip_cone(robot).translational_max * _held_share(robot, h)
    upper = math.sqrt(2 * (0.05 + rp.options.obstacle_margin_m) / a) + 2 * h / 4
    assert lower < left <= upper
    first_step = plan.states[np.searchsorted(plan.t_s, 0.05), :2] - ssl4.start.pose[:2]
    assert first_step @ (np.array([x, y]) - center) > 0          # the first move is away from the centre


def test_a_circle_moving_onto_the_robot_is_got_out_of(rp, ssl4):
    """A circle coming at 0.3 m/s onto a robot at rest, 3 cm inside: every motion goes deeper first
    (the velocity is continuous), and the plan no deeper than braking that approach straight out at
    0.81 x 0.995 of the cone's inscribed acceleration times the held share (the check's reference);
    then out for good against the circle's true motion, the goal reached."""
    robot = ssl4.robot
    x, y = ssl4.start.pose[:2]
    center = np.array([x - (RADIUS + 0.09 - 0.03), y])
    v = (0.3, 0.0)
    rp.reset()
    plan = rp.update(start={"vx": 0.0, "vy": 0.0}, obstacles=[_circle(center, v)])
    assert plan.status is ReplanStatus.OK and plan.verified, plan.reason
    c = _clearance(plan, center, v)
    assert c.min() < c[0]                                        # it did get deeper
    a = 0.81 * 0.995 * no_slip_cone(robot).translational_max * _held_share(robot, plan.duration_s / 60)
    assert -c.min() <= 0.03 + v[0] ** 2 / (2 * a) + 1e-3
    k = int(np.argmax(c > 0))
    assert k > 0 and c[k:].min() >= -1e-3
    assert plan.escape[0].peak_depth_m == pytest.approx(-c.min())
    assert plan.check.goal_position_error_m <= rp.options.tolerances.position_m


def test_two_overlapping_circles_at_once(rp, ssl4):
    """Inside two circles (3 and 5 cm) on two sides: one reference out of both; the plan never deeper
    than at the start in either, out of both, and stays out."""
    x, y = ssl4.start.pose[:2]
    a = _inside_at((x, y), math.radians(200), 0.03)
    b = _inside_at((x, y), math.radians(290), 0.05)
    rp.reset()
    plan = rp.update(start={"vx": 0.0, "vy": 0.0}, obstacles=[_circle(a), _circle(b)])
    assert plan.status is ReplanStatus.OK and plan.verified, plan.reason
    assert [n.obstacle for n in plan.escape] == ["obstacles[0]", "obstacles[1]"]
    for center, depth in ((a, 0.03), (b, 0.05)):
        c = _clearance(plan, center)
        assert c[0] == pytest.approx(-depth, abs=1e-9)
        assert c.min() >= c[0] - 1e-12
        k = int(np.argmax(c > 0))
        assert k > 0 and c[k:].min() >= -1e-3
    assert "escaping obstacles[0]" in plan.reason and "escaping obstacles[1]" in plan.reason


def test_a_goal_inside_a_circle_is_infeasible_naming_it(rp, ssl4):
    x, y = ssl4.start.pose[:2]
    gx, gy = ssl4.goal.pose[:2]
    start_circle = _circle(_inside_at((x, y), math.radians(200), 0.03))
    rp.reset()
    r = rp.update(obstacles=[start_circle, _circle((gx + 0.05, gy))])
    assert r.status is ReplanStatus.INFEASIBLE
    assert "goal" in r.reason and "obstacles[1]" in r.reason and "obstacles[0]" not in r.reason
    r = rp.update(obstacles=[start_circle], goal={"x": x - 0.1, "y": y - 0.04})   # the same circle
    assert r.status is ReplanStatus.INFEASIBLE and "goal" in r.reason and "obstacles[0]" in r.reason
    assert "cannot end in it" in r.reason
    r = rp.update(obstacles=[_circle((x, y))])                                    # on its centre
    assert r.status is ReplanStatus.INFEASIBLE and "no way out" in r.reason
    assert rp.update(obstacles=[]).verified


def test_the_check_flags_deeper_re_entering_and_slow_escapes(ssl4):
    """The rule on made-up motions from rest 5 cm inside a static circle: leaving faster than the
    reference passes; staying put, going 2 mm deeper, leaving and coming back 2 mm in, or still being
    inside after the reference is out, each fails with its reason."""
    x, y = ssl4.start.pose[:2]
    center = _inside_at((x, y), math.radians(200), 0.05)
    start = BoundaryState(pose=(x, y, 0.0), velocity=(0.0, 0.0, 0.0))
    problem = ssl4.replace(start=start, field_layout=dataclasses.replace(
        ssl4.field_layout, obstacles=(CircleObstacle(center=tuple(center), radius_m=RADIUS),)))
    circles = overlapped_circles(problem.field_layout, (x, y), 0.09)
    escape = plan_escape(problem, circles, 2.0, 3.0, 0.003)
    t = np.linspace(0.0, 1.0, 1001)
    tol = SimpleNamespace(clearance_m=1e-3)
    passed = Verification(verified=True, limits={}, goal_position_error_m=0.0, goal_phi_error_rad=0.0,
                          goal_velocity_error_m_s=0.0, goal_omega_error_rad_s=0.0, grid_points=len(t),
                          integrator="made up")
    u = (np.array([x, y]) - center) / np.hypot(*(np.array([x, y]) - center))

    def verdict(out_m):
        states = np.zeros((len(t), 6))
        states[:, :2] = np.array([x, y]) + np.outer(out_m, u)
        return check_escape(passed, SimpleNamespace(t_s=t, states=states), escape, tol)

    fast = np.minimum(0.5 * 2.5 * t * t, 0.2)
    assert verdict(fast).verified
    assert verdict(fast).min_clearance_m == pytest.approx(-0.05, abs=1e-9)
    still = verdict(np.zeros(len(t)))
    assert not still.verified and "deeper than the escape allows" in still.reasons[0]
    deeper = verdict(np.where(t < 0.05, -0.04 * t, fast - 0.002))
    assert not deeper.verified and "deeper than the escape allows" in deeper.reasons[0]
    back = verdict(np.where(t < 0.4, fast, np.maximum(0.05 - 0.002, fast - 0.5 * (t - 0.4))))
    assert not back.verified and "re-enters obstacles[0]" in back.reasons[0]
    slow = verdict(np.minimum(0.5 * 1.0 * t * t, 0.2))
    assert not slow.verified and ("after the reference escape left it" in slow.reasons[0]
                                  or "deeper than the escape allows" in slow.reasons[0])


@pytest.mark.slow
def test_escape_off_is_infeasible_and_a_clear_start_plans_as_before(rp, ssl4):
    """``escape=False``: the start inside is INFEASIBLE naming the circle, and there is no escape NLP.
    With the escape on, an update whose start is clear of the circles is solved on the same plain NLP
    as without: the same durations (within 1e-9), no note."""
    plain = Replanner(ssl4, intervals=60, max_obstacles=3, escape=False)
    x, y = ssl4.start.pose[:2]
    r = plain.update(obstacles=[_circle(_inside_at((x, y), math.radians(200), 0.03))])
    assert r.status is ReplanStatus.INFEASIBLE and "obstacles[0]" in r.reason and "start" in r.reason
    assert plain.escape_nlp is None and plain.nlp.parameter_count == rp.nlp.parameter_count == 3 * 9
    assert rp.escape_nlp.parameter_count == 3 * 17 and rp.escape_nlp.shapes["g"] == rp.nlp.shapes["g"]
    assert rp.first_duration_s == pytest.approx(plain.first_duration_s, abs=1e-9)
    circles = [_circle((0.0, 0.2), (0.0, -1.0)), _circle((-0.3, -0.3))]
    for goal in ({"x": 1.1, "y": 0.5}, {"x": 0.8, "y": 0.7}):
        plain.reset()
        rp.reset()
        a = plain.update(goal=goal, obstacles=circles)
        b = rp.update(goal=goal, obstacles=circles)
        assert a.verified and b.verified and b.escape == () and b.reason == ""
        assert b.duration_s == pytest.approx(a.duration_s, abs=1e-9)


@pytest.mark.slow
def test_a_ramped_escape_is_out_when_a_point_mass_at_the_inscribed_acceleration_is(ssl4):
    """Ramped voltages keep the cone's acceleration along an interval: from rest, out no later than a
    point mass pushed straight out at 0.9 x 0.995 of the No-Slip cone's inscribed acceleration across
    the overlap and the 3 mm safety distance, plus two check-grid spacings; no sooner than at its
    largest acceleration."""
    robot = ssl4.robot
    rp = Replanner(ssl4, intervals=60, max_obstacles=3, control="ramp")
    x, y = ssl4.start.pose[:2]
    for angle in (120, 300):
        center = _inside_at((x, y), math.radians(angle), 0.05)
        rp.reset()
        plan = rp.update(start={"vx": 0.0, "vy": 0.0}, obstacles=[_circle(center)])
        assert plan.status is ReplanStatus.OK and plan.verified, plan.reason
        c = _clearance(plan, center)
        assert c.min() >= c[0] - 1e-12
        left = plan.t_s[int(np.argmax(c > 0))]
        a = 0.9 * 0.995 * no_slip_cone(robot).translational_max
        h = plan.duration_s / 60
        assert math.sqrt(2 * 0.05 / _largest_acceleration(robot)) < left
        assert left <= math.sqrt(2 * (0.05 + 0.003) / a) + 2 * h / 4


@pytest.mark.slow
def test_the_problems_own_circle_and_a_polygon(ssl4):
    """The problem's own circle (in a place) is got out of, named as in the problem's obstacle list
    (after its polygon); a start inside the polygon stays INFEASIBLE naming it."""
    square = PolygonObstacle(vertices=((0.0, -0.6), (0.3, -0.6), (0.3, -0.3), (0.0, -0.3)))
    own = CircleObstacle(center=(-0.6, 0.3), radius_m=RADIUS)
    problem = ssl4.replace(field_layout=dataclasses.replace(ssl4.field_layout, obstacles=(square, own)))
    rp = Replanner(problem, intervals=60, max_obstacles=2)
    start = _inside_at((-0.6, 0.3), math.radians(250), 0.04)      # 0.04 m inside it, below its centre
    plan = rp.update(start={"x": float(start[0]), "y": float(start[1]), "vx": 0.0, "vy": 0.0})
    assert plan.status is ReplanStatus.OK and plan.verified, plan.reason
    assert plan.escape[0].obstacle == "obstacles[1]" and plan.escape[0].depth_m == pytest.approx(0.04, abs=1e-9)
    c = _clearance(plan, (-0.6, 0.3))
    assert c.min() >= c[0] - 1e-12 and c[int(np.argmax(c > 0)):].min() >= -1e-3
    r = rp.update(start={"x": 0.15, "y": -0.45})
    assert r.status is ReplanStatus.INFEASIBLE and "obstacles[0]" in r.reason and r.escape == ()


@pytest.mark.long
def test_random_escapes_measured(ssl4, capsys):
    """The measurement of docs/replanning.md (``-m long -s`` prints its table): 20 starts 1-8 cm inside
    a static circle of radius 0.09 m in a random direction, at a random velocity (up to 1 m/s, any
    direction), each from the first plan's point (``reset``); the same start without the circle for
    comparison. Verified count, solve times, when the re-simulated footprint is out, and that time over
    a lower bound (no motion within the No-Slip cone's largest acceleration is out sooner)."""
    import time

    robot = ssl4.robot
    a_max = _largest_acceleration(robot)
    t0 = time.perf_counter()
    rp = Replanner(ssl4, intervals=60, max_obstacles=3)
    build = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    x, y, phi = ssl4.start.pose
    rows, lines = [], []
    for k in range(20):
        depth, angle = rng.uniform(0.01, 0.08), rng.uniform(0, 2 * np.pi)
        speed, heading = rng.uniform(0.0, 1.0), rng.uniform(0, 2 * np.pi)
        v0 = speed * np.array([np.cos(heading), np.sin(heading)])
        center = _inside_at((x, y), angle, depth)
        start = {"x": x, "y": y, "phi": phi, "vx": float(v0[0]), "vy": float(v0[1]), "omega": 0.0}
        rp.reset()
        clear = rp.update(start=start, obstacles=[])
        rp.reset()
        plan = rp.update(start=start, obstacles=[_circle(center)])
        u = (np.array([x, y]) - center) / np.hypot(*(np.array([x, y]) - center))
        t = np.linspace(0.0, 2.0, 200001)   # no motion within |a| <= a_max is out before this
        reach = np.hypot(*(np.array([x, y]) + np.outer(t, v0) - center).T) + 0.5 * a_max * t * t
        lower = float(t[np.argmax(reach >= RADIUS + 0.09)])
        left = math.nan
        if len(plan.t_s):
            c = _clearance(plan, center)
            out = np.flatnonzero(c > 0)
            left = float(plan.t_s[out[0]]) if len(out) else math.nan
            if plan.verified:
                assert c.min() >= c[0] - 1e-12 or v0 @ u < 0     # deeper only when it moved in
                assert len(out) and c[out[0]:].min() >= -1e-3
        rows.append((plan.verified, plan.solve_time_s, left, left / lower, clear.solve_time_s))
        lines.append(f"| {k} | {100 * depth:.1f} | {speed:.2f} | {v0 @ u:+.2f} | {plan.status.value} | "
                     f"{'yes' if plan.verified else 'no'} | {1000 * plan.solve_time_s:.0f} ({plan.iterations}"
                     f"{', fallback' if plan.fallback else ''}) | {1000 * clear.solve_time_s:.0f} | "
                     f"{1000 * plan.escape[0].peak_depth_m:.1f} | {left:.3f} | {lower:.3f} | {left / lower:.2f} |")
    verified = sum(r[0] for r in rows)
    times = np.array([r[1] for r in rows])
    lefts = np.array([r[2] for r in rows])
    with capsys.disabled():
        print(f"\nbuild {build:.2f} s")
        print("| # | depth [cm] | speed [m/s] | away [m/s] | status | verified | solve [ms] (iterations) | "
              "clear start [ms] | deepest [mm] | out at [s] | lower bound [s] | ratio |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        print("\n".join(lines))
        print(f"verified {verified}/20; solve p50 {1000 * np.median(times):.0f} ms, max {1000 * times.max():.0f} ms "
              f"(clear starts p50 {1000 * np.median([r[4] for r in rows]):.0f} ms); out at p50 "
              f"{np.nanmedian(lefts):.3f} s, max {np.nanmax(lefts):.3f} s; out / lower bound median "
              f"{np.nanmedian([r[3] for r in rows]):.2f}, max {np.nanmax([r[3] for r in rows]):.2f}")
    assert verified >= 18
