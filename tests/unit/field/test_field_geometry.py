"""Field geometry (clearances, feasibility, candidate paths) and the initial guess along a path."""

import math

import numpy as np
import pytest
import shapely

from planner.errors import InfeasibleProblem
from planner.field.geometry import (
    check_field,
    clearance_m,
    keep_in_clearance_m,
    obstacle_clearance_m,
)
from planner.field.guess import PathMotion, SpeedProfile
from planner.field.visibility import Polyline, candidate_paths
from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn, PolygonObstacle, Waypoint

R = 0.25
SQUARE = PolygonObstacle(vertices=((1.0, -0.5), (2.0, -0.5), (2.0, 0.5), (1.0, 0.5)))
TRIANGLE = PolygonObstacle(vertices=((3.0, 1.0), (4.0, 2.5), (2.5, 2.0)))  # clockwise
DISC = CircleObstacle(center=(-1.0, 1.0), radius_m=0.6)
BOX = KeepIn(vertices=((-3.0, -2.0), (6.0, -2.0), (6.0, 4.0), (-3.0, 4.0)))


def _shape(ob):
    """Exact obstacle as a shapely geometry (a disc as the point with a radius, see _distance)."""
    return shapely.Point(ob.center) if isinstance(ob, CircleObstacle) else shapely.Polygon(ob.vertices)


def _signed_distance(p, ob):
    """Independent signed distance from shapely: negative inside (minus the distance to the boundary)."""
    if isinstance(ob, CircleObstacle):
        return math.dist(p, ob.center) - ob.radius_m
    poly, pt = shapely.Polygon(ob.vertices), shapely.Point(p)
    return -poly.exterior.distance(pt) if poly.contains(pt) else poly.distance(pt)


def _assert_collision_free(poly: Polyline, layout: FieldLayout, r_m: float):
    """Every segment keeps at least r_m from every exact obstacle and stays in the shrunk keep-in."""
    line = shapely.LineString(poly.points)
    for ob in layout.obstacles:
        extra = ob.radius_m if isinstance(ob, CircleObstacle) else 0.0
        assert line.distance(_shape(ob)) - extra >= r_m - 1e-9
    if layout.keep_in is not None:  # convex keep-in: the vertices suffice
        assert keep_in_clearance_m(poly.points, layout.keep_in, r_m).min() >= -1e-9


# ----------------------------------------------------------------------------- clearances

def test_obstacle_clearance_matches_shapely():
    rng = np.random.default_rng(1)
    pts = rng.uniform([-2.5, -1.5], [4.5, 3.5], size=(400, 2))
    obstacles = (SQUARE, TRIANGLE, DISC)
    got = obstacle_clearance_m(pts, obstacles, R)
    want = np.array([min(_signed_distance(p, ob) for ob in obstacles) - R for p in pts])
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert (got < -R).any() and (got > 0).any()  # both inside and outside points were tested
    assert np.all(np.isinf(obstacle_clearance_m(pts, (), R)))


def test_keep_in_clearance_against_sampled_boundary():
    keep = KeepIn(vertices=((0.0, 0.0), (4.0, 0.5), (3.0, 3.0), (0.5, 2.0)))
    rng = np.random.default_rng(2)
    pts = rng.uniform(-1.0, 5.0, size=(300, 2))
    v = np.asarray(keep.vertices + keep.vertices[:1])
    s = np.linspace(0.0, 1.0, 4001)[:, None]
    boundary = np.vstack([a + s * (b - a) for a, b in zip(v[:-1], v[1:], strict=True)])
    d = np.linalg.norm(pts[:, None] - boundary[None], axis=2).min(axis=1)
    inside = shapely.contains_xy(shapely.Polygon(keep.vertices), pts[:, 0], pts[:, 1])
    want = np.where(inside, d - R, -d - R)
    np.testing.assert_allclose(keep_in_clearance_m(pts, keep, R), want, atol=2e-3)
    assert inside.any() and (~inside).any()
    assert np.all(np.isinf(keep_in_clearance_m(pts, None, R)))
    layout = FieldLayout(obstacles=(DISC,), keep_in=keep)
    np.testing.assert_array_equal(clearance_m(pts, layout, R),
                                  np.minimum(keep_in_clearance_m(pts, keep, R), obstacle_clearance_m(pts, (DISC,), R)))


# ----------------------------------------------------------------------------- check_field

def test_point_inside_inflated_obstacle_is_reported():
    layout = FieldLayout(obstacles=(DISC, SQUARE))
    with pytest.raises(InfeasibleProblem) as e:
        check_field((0.8, 0.0), (5.0, 0.0), layout, R, name="p")  # 0.2 m left of the square
    msg = str(e.value)
    assert "start" in msg and "obstacles[1]" in msg and "-0.050" in msg
    assert e.value.details["where"] == "start" and e.value.details["obstacle"] == "obstacles[1]"
    assert e.value.details["clearance_m"] == pytest.approx(-0.05)
    check_field((0.74, 0.0), (5.0, 0.0), layout, R)  # 0.26 m away: fine


def test_waypoint_outside_keep_in_is_reported():
    layout = FieldLayout(keep_in=BOX, waypoints=(Waypoint(x_m=0.0, y_m=0.0), Waypoint(x_m=5.9, y_m=0.0)))
    with pytest.raises(InfeasibleProblem) as e:
        check_field((-2.0, 0.0), (0.0, 3.0), layout, R)
    assert "waypoints[1]" in str(e.value) and e.value.details["obstacle"] == "keep_in"
    assert e.value.details["clearance_m"] == pytest.approx(0.1 - R)


def _corridor(radius_m):
    """Two discs on the walls of a 2 m wide corridor, 2 - 2 * radius_m apart."""
    keep = KeepIn(vertices=((0.0, 0.0), (6.0, 0.0), (6.0, 2.0), (0.0, 2.0)))
    return FieldLayout(keep_in=keep, obstacles=(CircleObstacle(center=(3.0, 0.0), radius_m=radius_m),
                                                CircleObstacle(center=(3.0, 2.0), radius_m=radius_m)))


def test_obstacles_closing_a_corridor_are_reported():
    layout = _corridor(0.8)  # gap 0.4 m < 2 R = 0.5 m
    with pytest.raises(InfeasibleProblem) as e:
        check_field((1.0, 1.0), (5.0, 1.0), layout, R)
    msg = str(e.value)
    assert "no gap for the footprint" in msg and "obstacles[0]" in msg and "obstacles[1]" in msg
    assert e.value.details["obstacle"] == ["obstacles[0]", "obstacles[1]"]
    with pytest.raises(InfeasibleProblem):
        candidate_paths([(1.0, 1.0), (5.0, 1.0)], layout, R)
    # a smaller footprint fits through the gap: the path goes through it, collision-free
    check_field((1.0, 1.0), (5.0, 1.0), layout, 0.15)
    (path, *_) = candidate_paths([(1.0, 1.0), (5.0, 1.0)], layout, 0.15)
    _assert_collision_free(path, layout, 0.15)
    assert path.length_m == pytest.approx(4.0, abs=1e-9)


# ----------------------------------------------------------------------------- candidate paths

def test_no_obstacles_gives_the_straight_line():
    (path,) = candidate_paths([(0.0, 0.0), (1.0, 1.0), (3.0, 1.0)], FieldLayout(keep_in=BOX), R)
    np.testing.assert_array_equal(path.points, [(0.0, 0.0), (1.0, 1.0), (3.0, 1.0)])
    assert path.point_indices == (0, 1, 2) and path.length_m == pytest.approx(math.sqrt(2) + 2)


def test_shortest_path_around_a_circle_against_closed_form():
    r_obs, d = 0.5, 2.0
    layout = FieldLayout(obstacles=(CircleObstacle(center=(d, 0.0), radius_m=r_obs),))
    paths = candidate_paths([(0.0, 0.0), (2 * d, 0.0)], layout, R, clearance_m=0.0)
    rho = r_obs + R  # two tangents and the arc between them
    closed = 2 * math.sqrt(d * d - rho * rho) + rho * (math.pi - 2 * math.acos(rho / d))
    assert len(paths) == 2
    for p in paths:
        _assert_collision_free(p, layout, R)
        assert closed - 1e-9 <= p.length_m <= 1.03 * closed
        assert p.length_m == pytest.approx(np.linalg.norm(np.diff(p.points, axis=0), axis=1).sum())
    # the two ways round: one below (obstacle on the left), one above, mirror images
    assert {p.sides for p in paths} == {((1,),), ((-1,),)}
    below = next(p for p in paths if p.sides == ((1,),))
    assert below.points[:, 1].min() <= -rho + 1e-9 and below.points[:, 1].max() <= 1e-12
    assert paths[0].length_m == pytest.approx(paths[1].length_m, rel=1e-9)


def test_alternatives_are_distinct_and_sorted():
    layout = FieldLayout(keep_in=BOX, obstacles=(
        CircleObstacle(center=(1.5, 0.15), radius_m=0.5), CircleObstacle(center=(4.0, -0.1), radius_m=0.4)))
    given = [(0.0, 0.0), (5.5, 0.0)]
    paths = candidate_paths(given, layout, R, max_paths=4)
    assert len(paths) == 4
    assert len({p.sides for p in paths}) == 4
    lengths = [p.length_m for p in paths]
    assert lengths == sorted(lengths) and lengths[0] < lengths[-1]
    # the shortest goes below both (it is already low after the first); all four ways appear
    assert paths[0].sides == ((1, 1),)
    assert {p.sides for p in paths} == {((a, b),) for a in (1, -1) for b in (1, -1)}
    for p in paths:
        # sides recomputed: below a centre (path going +x) means the obstacle is on the left
        for j, ob in enumerate(layout.obstacles):
            y_at = np.interp(ob.center[0], p.points[:, 0], p.points[:, 1])
            assert p.sides[0][j] == (1 if y_at < ob.center[1] else -1)
        _assert_collision_free(p, layout, R + 0.02 - 1e-9)
        np.testing.assert_array_equal(p.points[list(p.point_indices)], given)
    assert len(candidate_paths(given, layout, R, max_paths=1)) == 1


def test_paths_through_waypoints_around_polygons():
    layout = FieldLayout(keep_in=BOX, obstacles=(SQUARE, TRIANGLE, DISC))
    given = np.array([(0.0, 0.0), (3.0, 0.0), (3.2, 3.2), (-2.0, 2.0)])
    paths = candidate_paths(given, layout, R, max_paths=3)
    assert 1 <= len(paths) <= 3 and len({p.sides for p in paths}) == len(paths)
    for p in paths:
        assert len(p.sides) == 3 and all(len(s) == 3 for s in p.sides)
        np.testing.assert_array_equal(p.points[list(p.point_indices)], given)
        _assert_collision_free(p, layout, R)
        straight = np.linalg.norm(np.diff(given, axis=0), axis=1).sum()
        assert p.length_m > straight  # the square and the triangle are in the way


def test_point_closer_than_the_safety_clearance_still_gets_a_path():
    layout = FieldLayout(obstacles=(CircleObstacle(center=(1.0, 0.0), radius_m=0.5),))
    start = (1.0 - 0.5 - R - 0.005, 0.0)  # 5 mm of clearance, below the 20 mm safety clearance
    paths = candidate_paths([start, (3.0, 0.0)], layout, R)
    for p in paths:
        _assert_collision_free(p, layout, R)


# ----------------------------------------------------------------------------- the initial guess

def test_speed_profile_reaches_its_ends():
    for length, v0, v1 in [(5.0, 0.0, 0.0), (0.2, 0.0, 0.0), (3.0, 1.5, 0.3), (0.05, 1.0, 0.0), (2.0, 0.8, 1.2)]:
        prof = SpeedProfile.fit(length, v0, v1, cruise=1.0, accel=2.0)
        tau = np.linspace(0.0, prof.duration_s, 20001)
        u, du, ddu = prof.evaluate(tau)
        assert prof.duration_s > 0
        assert u[-1] == pytest.approx(length, rel=1e-9) and du[0] == pytest.approx(v0) and du[-1] == pytest.approx(v1)
        assert float(np.sum(0.5 * (du[1:] + du[:-1]) * np.diff(tau))) == pytest.approx(length, rel=1e-6)
        if (abs(v0 ** 2 - v1 ** 2) * 1.5 / (2 * 2.0)) <= length:  # reachable at the acceleration
            assert np.abs(ddu).max() <= 2.0 + 1e-9
            assert du.max() <= max(1.0, v0, v1) + 1e-9
    assert SpeedProfile.fit(5.0, 0.0, 0.0, 1.0, 2.0).vp == 1.0  # long enough to cruise


def _motion(waypoints=(), **kw):
    layout = FieldLayout(keep_in=BOX, waypoints=waypoints, obstacles=(SQUARE, DISC))
    given = [(0.0, 0.0), *(w.position for w in waypoints), (3.0, 0.2)]
    (path, *_) = candidate_paths(given, layout, R)
    args = dict(v_start=(0.0, 0.0), v_goal=(0.0, 0.0), phi_start=0.5, phi_goal=-2.8,
                cruise_speed_m_s=1.0, accel_m_s2=1.5)
    args.update(kw)
    return path, PathMotion.build(path, waypoints=waypoints, **args)


WPS = (Waypoint(x_m=1.5, y_m=1.3, phi_rad=3.0), Waypoint(x_m=-1.0, y_m=2.2, stop=True),
       Waypoint(x_m=0.5, y_m=3.0, speed_m_s=0.4, heading_rad=0.0))


def test_path_motion_derivatives_by_finite_differences():
    _, m = _motion(WPS, v_goal=(0.3, 0.0))
    t = np.linspace(1e-3, m.duration_s - 1e-3, 997)
    h = 1e-5
    s, sp, sm = m.sample(t), m.sample(t + h), m.sample(t - h)
    np.testing.assert_allclose((sp.pose - sm.pose) / (2 * h), s.velocity, atol=1e-6)
    np.testing.assert_allclose((sp.velocity - sm.velocity) / (2 * h), s.acceleration, atol=1e-4)
    assert np.abs(s.acceleration).max() > 0.1  # not a trivially flat motion


def test_path_motion_passes_the_points_at_the_phase_times():
    path, m = _motion(WPS, v_goal=(0.3, 0.0))
    assert len(m.phase_durations_s) == 4 and all(d > 0 for d in m.phase_durations_s)
    assert m.phase_times_s[0] == 0.0 and m.phase_times_s[-1] == pytest.approx(m.duration_s)
    np.testing.assert_allclose(np.diff(m.phase_times_s), m.phase_durations_s)
    s = m.sample(np.array(m.phase_times_s))
    np.testing.assert_allclose(s.pose[:, :2], path.points[list(path.point_indices)], atol=1e-9)
    speed = s.speed_m_s
    assert speed[0] == pytest.approx(0.0, abs=1e-12) and speed[2] == pytest.approx(0.0, abs=1e-12)  # stop
    assert speed[1] == pytest.approx(1.0, rel=1e-9) and speed[3] == pytest.approx(0.4, rel=1e-9)
    assert speed[4] == pytest.approx(0.3, rel=1e-9)
    # headings: known ones at their times, the short way (3.0 -> -2.8 turns by 2 pi - 5.8 rad)
    assert s.pose[0, 2] == pytest.approx(0.5) and s.pose[1, 2] == pytest.approx(3.0)
    assert s.pose[-1, 2] == pytest.approx(-2.8 + 2 * math.pi)
    np.testing.assert_allclose(s.velocity[[0, 1, 2, 4], 2], 0.0, atol=1e-12)  # known headings, stop
    assert abs(s.velocity[3, 2]) > 1e-3  # a free heading is passed turning
    t1, t2, t4 = (m.phase_times_s[i] for i in (1, 2, 4))  # the stop's heading is on the line between
    assert s.pose[2, 2] == pytest.approx(3.0 + (t2 - t1) / (t4 - t1) * (s.pose[-1, 2] - 3.0))
    # clipped outside [0, duration]
    np.testing.assert_allclose(m.sample([-1.0, m.duration_s + 5]).pose, s.pose[[0, -1]], atol=1e-12)


def test_path_motion_respects_the_limits_and_takes_time():
    path, m = _motion()
    s = m.sample(np.linspace(0.0, m.duration_s, 4001))
    assert s.speed_m_s.max() <= 1.0 * 1.01
    assert m.duration_s >= path.length_m / 1.0
    assert s.speed_m_s.max() >= 0.95  # it does cruise on this 3+ m path
    # a free goal heading keeps the start's
    _, free = _motion(phi_goal=None)
    assert free.sample(free.duration_s).pose[0, 2] == pytest.approx(0.5)
    np.testing.assert_allclose(free.sample(np.linspace(0, free.duration_s, 50)).pose[:, 2], 0.5)


def test_path_motion_matches_moving_ends_and_a_stop_in_place():
    _, m = _motion(v_start=(0.3, -0.2), v_goal=(0.0, 0.5))
    s = m.sample([0.0, m.duration_s])
    np.testing.assert_allclose(s.velocity[:, :2], [(0.3, -0.2), (0.0, 0.5)], atol=1e-12)
    # a waypoint on the start: a stop of positive duration, turning in place to its heading
    (path,) = candidate_paths([(0.0, 0.0), (0.0, 0.0), (1.0, 0.0)], FieldLayout(), R)
    m = PathMotion.build(path, v_start=(0, 0), v_goal=(0, 0), phi_start=0.0, phi_goal=None,
                         waypoints=(Waypoint(x_m=0.0, y_m=0.0, phi_rad=1.0),), cruise_speed_m_s=1.0, accel_m_s2=1.0)
    assert all(d > 0 for d in m.phase_durations_s)
    s = m.sample(np.linspace(0.0, m.phase_times_s[1], 20))
    np.testing.assert_allclose(s.pose[:, :2], 0.0, atol=1e-12)
    assert s.pose[-1, 2] == pytest.approx(1.0) and m.sample(m.duration_s).pose[0, 2] == pytest.approx(1.0)
