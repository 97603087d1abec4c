"""The field's constraint objects, each alone, against independent geometry (shapely, closed forms),
and the multi-phase transcription's structure."""

import math

import casadi as ca
import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from planner.ocp.field_limits import (
    SEGMENT_LIMIT_SHARE,
    CircleClearance,
    KeepInLimit,
    PointAtLimit,
    PolygonClearance,
    SpeedLimit,
    TurnRateLimit,
    WaypointLimit,
)
from planner.ocp.limits import Box, GoalState, StartState, Where
from planner.ocp.models import constraint_set
from planner.ocp.transcription import Collocation
from planner.problem.layout import Waypoint
from planner.robot.model import HEADING, POSITION, STATE_DIM, TWIST, to_world

RNG = np.random.default_rng(7)


@pytest.fixture(scope="module")
def model(robot):
    return constraint_set("full").model(robot, 16)


def _eval(constraint, model, states):
    x = ca.SX.sym("x", STATE_DIM)
    u = ca.SX.sym("u", model.nu)
    f = ca.Function("g", [x, u], [constraint.expression(model, x, u)])
    return np.array([np.asarray(f(s, np.zeros(model.nu))).ravel() for s in states])


def _states(n, lo=-2.0, hi=2.0):
    X = np.zeros((n, STATE_DIM))
    X[:, POSITION] = RNG.uniform(lo, hi, (n, 2))
    X[:, HEADING] = RNG.uniform(-math.pi, math.pi, n)
    X[:, TWIST] = RNG.normal(0, 1, (n, 3))
    return X


def _box(nu, N, d, phases=None):
    return Box(X_lo=np.full((STATE_DIM, N + 1), -np.inf), X_hi=np.full((STATE_DIM, N + 1), np.inf),
               Xc_lo=np.full((STATE_DIM, d * N), -np.inf), Xc_hi=np.full((STATE_DIM, d * N), np.inf),
               U_lo=np.full((nu, N), -np.inf), U_hi=np.full((nu, N), np.inf),
               phase_starts=None if phases is None else np.concatenate([[0], np.cumsum(phases)]))


def test_circle_clearance_is_the_inflated_distance(model):
    c = CircleClearance((0.3, -0.2), 0.25, 0.1)
    X = _states(200)
    g = _eval(c, model, X)[:, 0]
    lo, hi = c.bounds(None, 1)
    inside = np.hypot(X[:, 0] - 0.3, X[:, 1] + 0.2) < 0.35
    assert np.array_equal(g < lo[0], inside) and np.isinf(hi[0])


@pytest.mark.parametrize("vertices", [[(0, 0), (1, 0), (1.2, 0.8), (0.1, 1)], [(0, 0), (0, 1), (1, 0)]])
def test_polygon_rows_smallest_is_shapely_distance_outside(model, vertices):
    R = 0.15
    c = PolygonClearance(vertices, R)
    poly = Polygon(vertices)
    X = _states(300, -1.0, 2.0)
    g = _eval(c, model, X)
    assert g.shape[1] == len(vertices)
    for x, row in zip(X, g, strict=True):
        p = Point(x[0], x[1])
        if not poly.contains(p):
            assert math.isclose(math.sqrt(row.min()) * R, poly.distance(p), rel_tol=1e-9, abs_tol=1e-12)
        else:   # inside: the rows measure the distance to the boundary
            assert math.isclose(math.sqrt(row.min()) * R, poly.exterior.distance(p), rel_tol=1e-9, abs_tol=1e-12)


def test_polygon_rows_are_differentiable_across_the_vertex_region(model):
    c = PolygonClearance([(0, 0), (1, 0), (0.5, 1)], 0.1)
    x = ca.SX.sym("x", STATE_DIM)
    g = c.expression(model, x, ca.SX.sym("u", model.nu))
    J = ca.Function("J", [x], [ca.jacobian(g, x)])
    # the gradient is continuous where the projection onto an edge clips at a vertex (t* crosses 0
    # or 1 under the vertex): compare both sides, and make sure the two sides do clip differently
    edge = (np.array([0.0, 0.0]), np.array([1.0, 0.0]))
    for vert in edge:
        a = np.zeros(STATE_DIM)
        b = np.zeros(STATE_DIM)
        a[:2] = vert + np.array([1e-7, -0.2])
        b[:2] = vert + np.array([-1e-7, -0.2])
        ja, jb = np.asarray(J(a)), np.asarray(J(b))
        assert np.allclose(ja, jb, atol=1e-4)          # O(1e-7 / R^2): no jump
        assert np.abs(ja[0, :2]).max() > 0.1          # row 0 (this edge) does depend on the position there


def test_keep_in_rows_match_shapely_inner_buffer(model):
    verts = [(-3, -2), (3, -2), (2, 2.5), (-3, 2)][::-1]       # clockwise on purpose; not a rectangle
    R = 0.2
    c = KeepInLimit(verts, R)
    assert c.rectangle is None
    inner = Polygon(verts).buffer(-R, join_style="mitre")
    X = _states(300, -3.5, 3.5)
    g = _eval(c, model, X)
    lo, hi = c.bounds(None, g.shape[1])
    ok = np.all(g <= hi, axis=1) & np.all(g >= lo, axis=1)
    truth = np.array([inner.covers(Point(x[0], x[1])) for x in X])
    assert np.array_equal(ok, truth)


def test_keep_in_rectangle_is_position_bounds_matching_shapely(model):
    verts = [(-3, -2), (3, -2), (3, 2), (-3, 2)][::-1]       # axis-aligned, clockwise on purpose
    R = 0.2
    c = KeepInLimit(verts, R)
    assert c.rectangle == ((-3.0, 3.0), (-2.0, 2.0))
    assert c.expression(model, ca.SX.sym("x", STATE_DIM), ca.SX.sym("u", model.nu)) is None   # no rows
    N, d = 6, 3
    box = _box(model.nu, N, d)
    c.narrow(model, box, None)
    inner = Polygon(verts).buffer(-R, join_style="mitre")
    X = _states(300, -3.5, 3.5)
    for lo, hi in ((box.X_lo, box.X_hi), (box.Xc_lo, box.Xc_hi)):     # every mesh and collocation point
        ok = np.all((X[:, POSITION] >= lo[POSITION, 0]) & (X[:, POSITION] <= hi[POSITION, 0]), axis=1)
        assert np.array_equal(ok, [inner.covers(Point(x[0], x[1])) for x in X])
        assert np.all(lo[POSITION] == lo[POSITION, :1]) and np.all(hi[POSITION] == hi[POSITION, :1])
        assert np.all(np.isinf(lo[HEADING:])) and np.all(np.isinf(hi[HEADING:]))   # only the positions


def test_speed_limit_rows_are_world_speed(model):
    c = SpeedLimit(1, 0.5)
    X = _states(50)
    g = _eval(c, model, X)[:, 0]
    v = to_world(X[:, HEADING], X[:, TWIST])
    assert np.allclose(g, (v[:, 0] ** 2 + v[:, 1] ** 2) / (SEGMENT_LIMIT_SHARE * 0.5) ** 2)
    assert c.phase == 1 and not c.uses_control


def test_point_at_rows_say_the_angle_is_within_tolerance(model):
    tol = math.radians(10)
    c = PointAtLimit(0, (1.0, 0.5), tol)
    X = _states(500)
    g = _eval(c, model, X)
    ok = np.all(g <= 0, axis=1)
    d = np.array([1.0, 0.5]) - X[:, POSITION]
    ang = np.abs((np.arctan2(d[:, 1], d[:, 0]) - X[:, HEADING] + np.pi) % (2 * np.pi) - np.pi)
    assert np.array_equal(ok, ang <= tol)
    assert ok.any() and (~ok).any()


def test_turn_rate_limit_narrows_its_phase_only(model):
    phases = (3, 2)
    box = _box(model.nu, 5, 3, phases)
    TurnRateLimit(1, 2.0).narrow(model, box, None)
    w = TWIST.stop - 1
    share = SEGMENT_LIMIT_SHARE * 2.0
    assert np.all(np.isinf(box.X_hi[w, :3])) and np.all(box.X_hi[w, 3:] == share)
    assert np.all(np.isinf(box.Xc_hi[w, :9])) and np.all(box.Xc_lo[w, 9:] == -share)


def test_waypoint_limit_fixes_its_node(model):
    box = _box(model.nu, 6, 3, (2, 4))
    w = Waypoint(x_m=1.0, y_m=2.0, phi_rad=0.5, stop=True)
    c = WaypointLimit(1, w)
    c.narrow(model, box, None)
    assert c.where is Where.WAYPOINT
    assert np.allclose(box.X_lo[:, 2], [1.0, 2.0, 0.5, 0, 0, 0]) and np.allclose(box.X_hi[:, 2], box.X_lo[:, 2])
    assert np.all(np.isinf(box.X_lo[:, [0, 1, 3, 4, 5, 6]]))
    assert c.expression(model, ca.SX.sym("x", STATE_DIM), ca.SX.sym("u", model.nu)) is None


def test_waypoint_velocity_with_free_heading_is_rows(model):
    w = Waypoint(x_m=1.0, y_m=2.0, speed_m_s=0.8, heading_rad=math.pi / 2, tolerance_m=0.05)
    c = WaypointLimit(1, w)
    X = _states(20)
    g = _eval(c, model, X)
    lo, hi = c.bounds(None, 3)
    assert g.shape[1] == 3 and np.isinf(lo[0]) and math.isclose(hi[0], 0.05**2)
    assert np.allclose(lo[1:], [0.0, 0.8], atol=1e-12) and np.allclose(hi[1:], lo[1:])
    assert np.allclose(g[:, 0], np.sum((X[:, POSITION] - [1, 2]) ** 2, axis=1))
    assert np.allclose(g[:, 1:], to_world(X[:, HEADING], X[:, TWIST])[:, :2])


def test_multiphase_nlp_structure(model):
    m1 = Collocation(12, 3, "radau")
    m2 = m1.with_phases((5, 7))
    assert m2.intervals == 12 and list(m2.phase_starts) == [0, 5, 12]
    assert list(m2.phase_of_interval) == [0] * 5 + [1] * 7
    assert m2.scaled(2).phase_counts == (10, 14)
    with pytest.raises(ValueError):
        Collocation(12, 3, "radau", (5, 6))
    cons = model.limits + (StartState(), GoalState(), WaypointLimit(1, Waypoint(x_m=0.5, y_m=0.5)),
                           SpeedLimit(1, 0.7))
    n1, n2 = m1.transcribe(model, cons[:-2] + (SpeedLimit(0, 0.7),)), m2.transcribe(model, cons)
    # one duration link fewer (the phases' durations are free); the speed rows on phase 1 only, at its
    # collocation points and at its first point (the waypoint)
    def speed_rows(nlp):
        return sum(b.rows.stop - b.rows.start for b in nlp.blocks if b.constraint.name == "segment_speed")

    assert speed_rows(n2) == 7 * 3 + 1 and speed_rows(n1) == 12 * 3
    assert n2.ng - speed_rows(n2) == n1.ng - speed_rows(n1) - 1
    with pytest.raises(ValueError):
        m1.transcribe(model, cons)      # a waypoint needs a phase boundary
