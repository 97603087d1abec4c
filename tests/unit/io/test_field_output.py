"""A real field in the output: the ``segment`` column of trajectory.csv and the field on the path figure.

The plans are made by hand (a cubic sampled on a check grid whose intervals end at the waypoint
times, with its segments), so nothing here runs the planner; the figures are asserted on their
artists' geometry.
"""

import ast
import math

import numpy as np
import pytest
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon

from planner import plots as plotting
from planner.check.measures import PHYSICAL
from planner.check.verification import LimitCheck, Verification
from planner.io.output import write_solution
from planner.io.rows import trajectory_columns, trajectory_rows
from planner.motion.baselines import CubicTrajectory
from planner.plots.field import inflate_convex, shrink_convex
from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn, PolygonObstacle, Waypoint
from planner.result import ControlPlan, PlanResult, Provenance, SegmentSummary, SolverStats, Status, Trajectory
from tests.conftest import ROOT

BODY_R = 0.12  # footprint radius of the test robot [m]
T = 3.0
PASSES = (1.0, 2.25)  # waypoint times [s]: three segments
TRIANGLE = ((0.9, -0.3), (1.3, -0.3), (1.1, 0.05))
SQUARE = ((-0.5, -0.8), (2.0, -0.8), (2.0, 1.4), (-0.5, 1.4))


# ------------------------------------------------------------------------------ helpers


def hand_plan(robot, passes=PASSES, intervals=12, points=4) -> PlanResult:
    """A PlanResult of a cubic on a check grid (each interval sampled at both ends), segments at ``passes``."""
    motion = CubicTrajectory.through([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.5, 0.8, 0.6], [0.0, 0.0, 0.0], T)
    edges = np.unique(np.concatenate([np.linspace(0.0, T, intervals + 1), passes]))
    t = np.concatenate([np.linspace(a, b, points) for a, b in zip(edges[:-1], edges[1:], strict=True)])
    s = motion.sample(t)
    v_body, _, _ = s.in_body_frame()
    held = np.arange(3 * (len(edges) - 1), dtype=float).reshape(-1, 3) / 10.0
    volts = held[np.repeat(np.arange(len(edges) - 1), points)]
    starts = (0.0, *passes)
    ends = (*passes, T)
    segments = tuple(SegmentSummary(index=k, start_s=a, duration_s=b - a, peak_speed_m_s=1.0)
                     for k, (a, b) in enumerate(zip(starts, ends, strict=True))) if passes else ()
    n, K = len(t), len(held)
    return PlanResult(
        status=Status.VERIFIED, duration_s=T,
        trajectory=Trajectory(t_s=t, states=np.column_stack([s.pose, v_body]), accelerations=s.acceleration,
                              wheel_speeds_rad_s=robot.wheel_speeds(v_body), traction_N=np.zeros((n, 3)),
                              voltages_V=volts),
        controls=ControlPlan(times_s=edges, values=held, kind="voltage", voltages_V=held),
        check=Verification(verified=True, limits={k: LimitCheck(ratio=0.5, worst_t_s=0.0) for k in PHYSICAL},
                           goal_position_error_m=0.0, goal_phi_error_rad=0.0, goal_velocity_error_m_s=0.0,
                           goal_omega_error_rad_s=0.0, grid_points=n, integrator="hand-made", min_clearance_m=0.05,
                           waypoint_errors_m=(0.0,) * len(passes)),
        solver=SolverStats(solve_time_s=0.0, iterations=0, intervals=K, degree=3, scheme="radau"),
        provenance=Provenance(problem_name="hand", constraints="full", robot=robot),
        segments=segments)


@pytest.fixture(scope="module")
def small_robot(robot):
    return robot.replace(body_radius_m=BODY_R)


@pytest.fixture(scope="module")
def plan3(small_robot):
    return hand_plan(small_robot)


@pytest.fixture(scope="module")
def layout(plan3):
    w1, w2 = plan3.sample(list(PASSES)).pose[:, :2]
    return FieldLayout(
        waypoints=(Waypoint(x_m=float(w1[0]), y_m=float(w1[1]), phi_rad=0.7, tolerance_m=0.05),
                   Waypoint(x_m=float(w2[0]), y_m=float(w2[1]), stop=True),
                   Waypoint(x_m=1.8, y_m=1.0, speed_m_s=0.5, heading_rad=math.pi / 2)),
        obstacles=(CircleObstacle(center=(0.3, 0.6), radius_m=0.15), PolygonObstacle(vertices=TRIANGLE),
                   CircleObstacle(center=(1.6, 0.2), radius_m=0.1)),
        keep_in=KeepIn(vertices=SQUARE))


@pytest.fixture(scope="module")
def field_problem(table3, small_robot, layout):
    return table3.replace(robot=small_robot, field_layout=layout)


def read_csv(path):
    lines = path.read_text().splitlines()
    return lines[0].split(","), np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2), lines[1:]


def by_gid(ax, gid):
    return [a for a in ax.get_children() if a.get_gid() == gid]


def point_polygon_distance(p, vertices):
    """Distance of a point from a convex polygon's boundary (written out here, not the package's)."""
    V = np.asarray(vertices, float)
    best = np.inf
    for a, b in zip(V, np.roll(V, -1, axis=0), strict=True):
        u = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        best = min(best, np.hypot(*(p - (a + u * (b - a)))))
    return best


# -------------------------------------------------------------------------------- CSV


def test_segment_column_follows_the_waypoint_times(plan3, tmp_path):
    out = write_solution(tmp_path / "out", {"duration_s": T}, plan3, None)
    header, rows, lines = read_csv(out / "trajectory.csv")
    assert header == trajectory_columns(3) and header[-1] == "segment"
    assert header[:-1] == ["t", "x", "y", "phi", "vx", "vy", "omega", "w1", "w2", "w3", "E1", "E2", "E3",
                           "T1", "T2", "T3", "I1", "I2", "I3"]
    t, seg = rows[:, 0], rows[:, -1]
    assert all(line.rsplit(",", 1)[1] in {"0", "1", "2"} for line in lines)  # written as integers
    np.testing.assert_array_equal(seg, plan3.segment_of(t))
    assert np.all(np.diff(seg) >= 0) and set(seg) == {0, 1, 2}
    changes = np.flatnonzero(np.diff(seg) > 0) + 1
    np.testing.assert_allclose(t[changes], PASSES, atol=1e-12)  # the waypoint's own row starts the next segment
    assert list(plan3.waypoint_times_s) == list(PASSES)
    # the other columns as before: pose on the kept grid, the held voltages of the interval starting there
    keep = np.append(np.diff(plan3.t_s) > 0, True)
    np.testing.assert_allclose(rows[:, 1:4], plan3.states[keep, :3], atol=1e-12)
    np.testing.assert_allclose(rows[:, 10:13], plan3.voltages_on_grid_V[keep], atol=1e-12)
    assert trajectory_rows(plan3).shape == (keep.sum(), 8 + 4 * 3)
    # the currents, from the robot's constants written out here: I = (E - k_E n w) / R
    r = plan3.robot
    I_ref = (rows[:, 10:13] - r.back_emf_V_s_rad * r.gear_ratio * rows[:, 7:10]) / r.resistance_ohm
    np.testing.assert_allclose(rows[:, 16:19], I_ref, rtol=1e-9, atol=1e-9)


def test_segment_column_is_zero_without_waypoints(small_robot, tmp_path):
    plan = hand_plan(small_robot, passes=())
    assert plan.segments == ()
    out = write_solution(tmp_path / "out", {}, plan, None)
    header, rows, _ = read_csv(out / "trajectory.csv")
    assert header[-1] == "segment" and np.all(rows[:, -1] == 0)
    assert trajectory_columns(4)[-2:] == ["I4", "segment"] and len(trajectory_columns(4)) == 8 + 16


# -------------------------------------------------------------------------- geometry


def test_inflated_polygon_is_the_footprint_away():
    grown = inflate_convex(TRIANGLE, BODY_R, arc_points=6)
    assert grown.shape == (3 * 7, 2)
    d = [point_polygon_distance(p, TRIANGLE) for p in grown]
    np.testing.assert_allclose(d, BODY_R, rtol=1e-9)
    shrunk = shrink_convex(SQUARE, BODY_R)
    expected = {(-0.5 + BODY_R, -0.8 + BODY_R), (2.0 - BODY_R, -0.8 + BODY_R), (2.0 - BODY_R, 1.4 - BODY_R),
                (-0.5 + BODY_R, 1.4 - BODY_R)}
    assert len(shrunk) == 4
    for p in shrunk:
        assert min(math.dist(p, q) for q in expected) < 1e-12
    assert len(shrink_convex(TRIANGLE, 1.0)) == 0  # nothing is 1 m deep in the triangle


# ---------------------------------------------------------------------------- figures


def test_path_figure_draws_the_obstacles_and_keep_in(field_problem, plan3, layout):
    fig = plotting.plot_paths({"optimal": plan3}, problem=field_problem, outlines=4)
    (ax,) = fig.axes
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    # 2 circular obstacles + their 2 grown outlines + 1 tolerance ring + 4 footprint outlines
    assert len(circles) == 2 + 2 + 1 + 4
    outlines = by_gid(ax, "outline")
    assert len(outlines) == 4 and all(c.get_radius() == pytest.approx(BODY_R) for c in outlines)
    np.testing.assert_allclose([c.center for c in outlines], plan3.sample(np.linspace(0, T, 4)).pose[:, :2])
    bodies, grown = by_gid(ax, "obstacle"), by_gid(ax, "obstacle inflated")
    assert len(bodies) == len(grown) == 3
    for ob, body, ring in zip(layout.obstacles, bodies, grown, strict=True):
        if isinstance(ob, CircleObstacle):
            assert isinstance(body, Circle) and isinstance(ring, Circle)
            assert body.center == pytest.approx(ob.center) and ring.center == pytest.approx(ob.center)
            assert body.get_radius() == pytest.approx(ob.radius_m)
            assert ring.get_radius() == pytest.approx(ob.radius_m + BODY_R)
            assert body.get_fill() and not ring.get_fill() and ring.get_linestyle() == "--"
        else:
            assert isinstance(body, Polygon) and isinstance(ring, Polygon)
            np.testing.assert_allclose(body.get_xy()[:3], TRIANGLE)  # closed: the first vertex repeated
            assert len(body.get_xy()) == 4 and body.get_fill()
            xy = ring.get_xy()
            assert not ring.get_fill() and len(xy) > 3
            np.testing.assert_allclose([point_polygon_distance(p, TRIANGLE) for p in xy], BODY_R, rtol=1e-9)
    (keep,) = by_gid(ax, "keep-in")
    assert isinstance(keep, Polygon) and not keep.get_fill()
    np.testing.assert_allclose(keep.get_xy()[:4], SQUARE)
    (inner,) = by_gid(ax, "keep-in shrunk")
    lo, hi = inner.get_xy().min(axis=0), inner.get_xy().max(axis=0)
    np.testing.assert_allclose(lo, [-0.5 + BODY_R, -0.8 + BODY_R], atol=1e-12)
    np.testing.assert_allclose(hi, [2.0 - BODY_R, 1.4 - BODY_R], atol=1e-12)


def test_path_figure_draws_the_waypoints(field_problem, plan3, layout):
    fig = plotting.plot_paths({"optimal": plan3}, problem=field_problem, outlines=0)
    (ax,) = fig.axes
    for i, wp in enumerate(layout.waypoints, start=1):
        (marker,) = by_gid(ax, f"waypoint {i}")
        np.testing.assert_allclose(np.column_stack(marker.get_data()), [[wp.x_m, wp.y_m]])
        assert (marker.get_markerfacecolor() == "white") != wp.stop  # filled when it stops
        (number,) = [a for a in ax.texts if a.get_text() == str(i)]
        assert number.xy == pytest.approx((wp.x_m, wp.y_m))
    assert not by_gid(ax, "waypoint 4")
    (arrow,) = by_gid(ax, "waypoint heading")  # only the first has a heading
    wp = layout.waypoints[0]
    assert arrow.xyann == pytest.approx((wp.x_m, wp.y_m))
    assert arrow.xy == pytest.approx((wp.x_m + BODY_R * math.cos(0.7), wp.y_m + BODY_R * math.sin(0.7)))
    (ring,) = by_gid(ax, "waypoint tolerance")
    assert ring.center == pytest.approx((wp.x_m, wp.y_m)) and ring.get_radius() == pytest.approx(0.05)
    (q,) = by_gid(ax, "waypoint velocity")  # 1 s of travel at 0.5 m/s along +y
    assert q.U[0] == pytest.approx(0.0, abs=1e-12) and q.V[0] == pytest.approx(0.5)
    np.testing.assert_allclose(q.XY, [[1.8, 1.0]])


def test_path_figure_colours_a_plan_by_segment(field_problem, plan3):
    fig = plotting.plot_paths({"optimal": plan3}, problem=field_problem, outlines=2)
    (ax,) = fig.axes
    assert len(by_gid(ax, "path:optimal")) == 1  # the whole path, as without waypoints
    lines = [by_gid(ax, f"segment {j}:optimal") for j in range(3)]
    assert all(len(ln) == 1 for ln in lines) and not by_gid(ax, "segment 3:optimal")
    starts, ends = (0.0, *PASSES), (*PASSES, T)
    colours = set()
    for (ln,), a, b in zip(lines, starts, ends, strict=True):
        xy = ln.get_xydata()
        ends_pose = plan3.sample([a, b]).pose[:, :2]
        np.testing.assert_allclose(xy[[0, -1]], ends_pose, atol=1e-12)  # from one waypoint to the next
        colours.add(ln.get_color())
    assert len(colours) == 3
    (passes,) = by_gid(ax, "waypoint pass:optimal")
    np.testing.assert_allclose(passes.get_xydata(), plan3.sample(list(PASSES)).pose[:, :2], atol=1e-12)
    assert {a.get_text() for a in ax.texts} >= {"t = 1.00 s", "t = 2.25 s"}


def test_no_field_no_segments_nothing_extra(table3, small_robot, plan3):
    one = hand_plan(small_robot, passes=())
    fig = plotting.plot_paths({"one": one, "three": plan3}, small_robot, outlines=3, problem=table3)
    (ax,) = fig.axes
    gids = {a.get_gid() for a in ax.get_children()}
    assert not {"obstacle", "obstacle inflated", "keep-in", "waypoint 1"} & gids
    assert "segment 0:one" not in gids and "segment 0:three" in gids  # segments come with the plan
    assert len([p for p in ax.patches if isinstance(p, Circle)]) == 6  # the outlines only
    assert all(isinstance(ln, Line2D) for ln in by_gid(ax, "path:one"))


@pytest.mark.slow
def test_write_solution_plots_with_a_field(field_problem, plan3, tmp_path):
    paths = plotting.write_solution_plots(field_problem, {"optimal (full)": plan3}, tmp_path)
    assert [p.name for p in paths] == ["path.png", "speed_accel.png", "cones.png", "actuators_optimal_full.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


@pytest.mark.slow
def test_field_plots_stays_out_of_the_core():
    pkg = ROOT / "planner"
    for f in pkg.rglob("*.py"):
        if f.relative_to(pkg).parts[0] in ("plots", "cli"):
            continue
        tree = ast.parse(f.read_text())
        mods = {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        mods |= {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
        mods |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        assert not any(m.startswith("planner.plots") for m in mods), f"{f} imports planner.plots"
