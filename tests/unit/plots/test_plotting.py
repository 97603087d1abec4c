"""The figures and the CSV files: the right artists and numbers at the right coordinates.

Asserted on the Figure objects and the written files, for the paper's three-wheel robot and for
hand-made robots with four and five wheels (quantities recomputed here from the wheel angles).
"""

import ast
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PathCollection
from matplotlib.patches import Circle, Polygon

from planner import plots as plotting
from planner.check.measures import PHYSICAL
from planner.check.verification import LimitCheck, Verification
from planner.cli.main import main
from planner.cones.cones import dynamics_cone, no_slip_cone, velocity_cone
from planner.field.problem_baseline import baseline_motion, cubic_at_limits
from planner.io.output import write_solution
from planner.io.rows import setpoint_columns, trajectory_columns
from planner.motion.baselines import CubicTrajectory
from planner.problem.frozen import load_problem
from planner.result import ControlPlan, PlanResult, Provenance, SolverStats, Status, Trajectory
from planner.robot.model import S_MATRIX, Wheel
from tests.conftest import MODEL, ROOT

MAKERS = {"velocity": velocity_cone, "dynamics": dynamics_cone, "no_slip": no_slip_cone}
CUBE_VERTICES = plotting.CUBE_VERTICES
#: (angle_deg, distance_m, drive_deg) of the hand-made robots
FOUR = ((55.0, 0.08, None), (135.0, 0.08, None), (225.0, 0.08, None), (305.0, 0.08, None))
FIVE = ((0.0, 0.10, None), (72.0, 0.09, 150.0), (144.0, 0.11, None), (216.0, 0.10, 300.0), (288.0, 0.095, None))


# ------------------------------------------------------------------------------ helpers


def make_robot(robot, layout, name):
    return robot.replace(wheels=tuple(Wheel(a, d, g) for a, d, g in layout), name=name)


def layout_geometry(layout):
    """Contact points (N, 2), drive directions (N, 2) and J (N, 3), from the angles alone."""
    P = np.array([[d * math.cos(math.radians(a)), d * math.sin(math.radians(a))] for a, d, _ in layout])
    drive = [a + 90.0 if g is None else g for a, _, g in layout]
    D = np.array([[math.cos(math.radians(g)), math.sin(math.radians(g))] for g in drive])
    J = np.column_stack([D, P[:, 0] * D[:, 1] - P[:, 1] * D[:, 0]])
    return P, D, J


@pytest.fixture(scope="module")
def robot4(robot):
    return make_robot(robot, FOUR, "four")


@pytest.fixture(scope="module")
def robot5(robot):
    return make_robot(robot, FIVE, "five")


def body_of(s):
    """v_body, dv_body and a_body of sampled world motion (written out here, not the package's)."""
    phi = s.pose[:, 2]
    c, sn = np.cos(phi), np.sin(phi)
    v = np.column_stack([c * s.velocity[:, 0] + sn * s.velocity[:, 1], -sn * s.velocity[:, 0] + c * s.velocity[:, 1],
                         s.velocity[:, 2]])
    a = np.column_stack([c * s.acceleration[:, 0] + sn * s.acceleration[:, 1],
                         -sn * s.acceleration[:, 0] + c * s.acceleration[:, 1], s.acceleration[:, 2]])
    dv = a - v[:, 2:3] * (v @ S_MATRIX.T)
    return v, dv, a


def plan_result(robot, t, states, accelerations, wheel_speeds, traction, volts_grid, times, held,
                constraints="full", duration=None):
    """A PlanResult with the keyword-only nested constructor."""
    T = float(t[-1] if duration is None else duration)
    n, K = len(t), len(held)
    return PlanResult(
        status=Status.VERIFIED, duration_s=T,
        trajectory=Trajectory(t_s=t, states=states, accelerations=accelerations, wheel_speeds_rad_s=wheel_speeds,
                              traction_N=traction, voltages_V=volts_grid),
        controls=ControlPlan(times_s=times, values=held, kind="voltage", voltages_V=held),
        check=Verification(verified=True, limits={k: LimitCheck(ratio=0.5, worst_t_s=0.0) for k in PHYSICAL},
                           goal_position_error_m=0.0, goal_phi_error_rad=0.0, goal_velocity_error_m_s=0.0,
                           goal_omega_error_rad_s=0.0, grid_points=n, integrator="hand-made"),
        solver=SolverStats(solve_time_s=0.0, iterations=0, intervals=K, degree=3, scheme="radau", starts_tried=1,
                           starts_converged=1, start_durations_s=(T,), mesh_history=((K, T),), solver_status="hand"),
        provenance=Provenance(problem_name="hand", constraints=constraints, robot=robot))


def fake_plan(robot, motion, n=241, intervals=24, constraints="full") -> PlanResult:
    """A PlanResult built by hand from a kinematic motion (inverse kinematics and dynamics)."""
    t = np.linspace(0.0, motion.duration_s, n)
    s = motion.sample(t)
    v_body, dv_body, _ = body_of(s)
    traction, volts = robot.inverse_dynamics(v_body, dv_body)
    step = (n - 1) // intervals
    return plan_result(robot, t, np.column_stack([s.pose, v_body]), s.acceleration, robot.wheel_speeds(v_body),
                       traction, volts, t[::step], volts[:-1:step], constraints, float(motion.duration_s))


@pytest.fixture(scope="module")
def rotating(table3):
    """A cubic between Table III's ends that also turns by 1.5 rad in 6 s."""
    p0, v0 = np.array(table3.start.pose), np.array(table3.start.velocity)
    p1, v1 = np.array(table3.goal.pose), np.array(table3.goal.velocity)
    return CubicTrajectory.through(p0, v0, p1 + [0.0, 0.0, 1.5], v1, 6.0)


@pytest.fixture(scope="module")
def short_turn():
    """A short cubic that moves and turns (sized for the small hand-made robots)."""
    return CubicTrajectory.through([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.6, 0.3, 1.0], [0.0, 0.0, 0.0], 2.0)


@pytest.fixture(scope="module")
def plan(robot, rotating):
    return fake_plan(robot, rotating)


def by_gid(ax, gid):
    return [a for a in ax.get_children() if a.get_gid() == gid]


def annotation(ax, name):
    found = [a for a in ax.texts if a.get_text() == name and hasattr(a, "xy")]
    assert len(found) == 1, f"{name!r} annotated {len(found)} times"
    return found[0]


def limit_of(robot, name):
    return {"velocity": robot.wheel_speed_limit_rad_s, "dynamics": robot.voltage_max_V,
            "no_slip": robot.traction_limit_N}[name]


def all_labels_have_units(fig):
    for ax in fig.axes:
        labels = [ax.get_xlabel(), ax.get_ylabel()] + ([ax.get_zlabel()] if hasattr(ax, "get_zlabel") else [])
        for label in labels:
            if label:
                assert "[" in label and "]" in label, f"no unit in axis label {label!r}"
        assert ax.get_xlabel() or ax.get_ylabel(), "an axes without labels"


def wheel_lines(ax):
    return [ln for ln in ax.lines if (ln.get_gid() or "").startswith("wheel")]


# ---------------------------------------------------------------------------- geometry


def test_cube_edges_and_faces():
    assert len(plotting.CUBE_EDGES) == 12
    for i, j in plotting.CUBE_EDGES:
        assert np.sum(CUBE_VERTICES[i] != CUBE_VERTICES[j]) == 1
    assert len(plotting.CUBE_FACES) == 6
    assert plotting.polytope_edges(plotting.CUBE_FACES) == plotting.CUBE_EDGES
    for face in plotting.CUBE_FACES:
        pts = CUBE_VERTICES[list(face)]
        assert len(set(face)) == 4
        assert np.sum(np.all(pts == pts[0], axis=0)) == 1  # one coordinate fixed: a face
        # cyclic order: consecutive corners share an edge
        for a, b in zip(pts, np.roll(pts, -1, axis=0), strict=True):
            assert np.sum(a != b) == 1


def test_cube_scale_is_the_physical_limit(robot, robot4):
    assert plotting.cube_scale(robot, velocity_cone(robot)) == pytest.approx(robot.wheel_speed_limit_rad_s)
    assert plotting.cube_scale(robot, velocity_cone(robot, 58.0)) == pytest.approx(58.0)
    assert plotting.cube_scale(robot, dynamics_cone(robot)) == pytest.approx(12.0)
    assert plotting.cube_scale(robot, dynamics_cone(robot).scaled(0.9)) == pytest.approx(10.8)
    mu, m, g = robot.friction, robot.mass_kg, robot.gravity_m_s2
    assert plotting.cube_scale(robot, no_slip_cone(robot)) == pytest.approx(mu * m * g / 3)
    assert plotting.cube_scale(robot4, no_slip_cone(robot4)) == pytest.approx(mu * m * g / 4)


def test_sections_of_the_velocity_cone(robot):
    c = velocity_cone(robot)
    r, u = robot.wheel_radius_m, robot.wheel_speed_limit_rad_s
    hexagon = plotting.cone_section(c, 0.0)
    assert hexagon.shape == (6, 3)
    np.testing.assert_allclose(hexagon[:, 2], 0.0, atol=1e-12)
    # a perfect hexagon (the cube is a perfect cube): corners at 2 r u / sqrt(3)
    np.testing.assert_allclose(np.hypot(hexagon[:, 0], hexagon[:, 1]), 2 * r * u / math.sqrt(3), rtol=1e-12)
    # the dashed triangles A'F'G' of Figure 8 through the vertices at phidot = +-P'/3
    tri = plotting.cone_section(c, c.rotational_max / 3)
    assert tri.shape == (3, 3)
    np.testing.assert_allclose(np.hypot(tri[:, 0], tri[:, 1]), 4 * r * u / 3, rtol=1e-9)
    assert len(plotting.cone_section(c, 1.01 * c.rotational_max)) == 0


@pytest.mark.parametrize("layout", [FOUR, FIVE], ids=["4 wheels", "5 wheels"])
def test_velocity_section_corners_put_two_wheels_at_their_limit(robot, layout):
    # at zero rotation each corner of the section lies on two facets |w_i| = u, inside every other
    rb = make_robot(robot, layout, "n")
    _, _, J = layout_geometry(layout)
    r, u = rb.wheel_radius_m, rb.wheel_speed_limit_rad_s
    section = plotting.cone_section(velocity_cone(rb), 0.0)
    assert len(section) >= 4
    w = np.abs(section @ J.T) / r
    np.testing.assert_allclose(w.max(axis=1), u, rtol=1e-9)
    assert np.all(np.sum(np.isclose(w, u, rtol=1e-9), axis=1) >= 2)
    # convex, counter-clockwise: every turn of the closed polygon is to the left
    p = section[:, :2]
    e = np.roll(p, -1, axis=0) - p
    assert np.all(e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0] > 0)


def test_wheel_positions_give_the_moment_arm_L(robot):
    p = plotting.wheel_positions(robot)
    L = robot.wheel_distance_m
    assert p.shape == (3, 2)
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 1]), L)
    np.testing.assert_allclose(p[0], [L, 0.0], atol=1e-15)
    d = robot.J[:, :2]
    np.testing.assert_allclose(p[:, 0] * d[:, 1] - p[:, 1] * d[:, 0], robot.J[:, 2])


def test_wheel_positions_of_five_wheels(robot5):
    P, _, _ = layout_geometry(FIVE)
    np.testing.assert_allclose(plotting.wheel_positions(robot5), P, atol=1e-15)


# ------------------------------------------------------------------------- cone figures


@pytest.mark.slow
@pytest.mark.parametrize("name", list(MAKERS))
def test_cone_3d_draws_the_cube_and_its_image(robot, name):
    cone = MAKERS[name](robot)
    fig = plotting.plot_cone_3d(cone, robot)
    cube_ax, cone_ax = fig.axes
    lim = limit_of(robot, name)
    # 8 vertices each, the cube's at exactly +-limit, the polytope's its vertices
    (cube_v,) = by_gid(cube_ax, "vertices")
    np.testing.assert_allclose(np.column_stack(cube_v.get_data_3d()), CUBE_VERTICES * lim, rtol=1e-12)
    (cone_v,) = by_gid(cone_ax, "vertices")
    np.testing.assert_allclose(np.column_stack(cone_v.get_data_3d()), cone.vertices, rtol=1e-12)
    assert len(by_gid(cube_ax, "edge")) == 12 and len(by_gid(cone_ax, "edge")) == 12
    # D' and P' marked where they are, and labelled; D and P at their pre-images in the cube
    for gid, point in (("D'", cone.D_prime), ("P'", cone.P_prime)):
        (mk,) = by_gid(cone_ax, gid)
        np.testing.assert_allclose(np.column_stack(mk.get_data_3d())[0], point, atol=1e-12)
        (pre,) = by_gid(cube_ax, gid[0])
        np.testing.assert_allclose(cone.G @ (np.column_stack(pre.get_data_3d())[0] / lim), point, atol=1e-9)
    assert {"  D'", "  P'"} <= {t.get_text() for t in cone_ax.texts}
    # the inner hexagon at zero rotation, and the plane of the cube that maps onto it
    (hexagon,) = by_gid(cone_ax, "hexagon")
    hx = np.column_stack(hexagon.get_data_3d())
    assert len(hx) == 7  # six corners, closed
    np.testing.assert_allclose(hx[:, 2], 0.0, atol=1e-9)
    (plane,) = by_gid(cube_ax, "hexagon")
    c = np.column_stack(plane.get_data_3d()) / lim
    np.testing.assert_allclose((c @ cone.G.T)[:, 2], 0.0, atol=1e-9)
    assert f"{lim:.4g}" in cube_ax.get_title()
    all_labels_have_units(fig)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(MAKERS))
@pytest.mark.parametrize("layout", [FOUR, FIVE], ids=["4 wheels", "5 wheels"])
def test_cone_3d_of_n_wheels_is_the_polytope_alone(robot, layout, name):
    rb = make_robot(robot, layout, "n")
    N = len(layout)
    cone = MAKERS[name](rb)
    fig = plotting.plot_cone_3d(cone, rb)
    (ax,) = fig.axes
    (v,) = by_gid(ax, "vertices")
    V = np.column_stack(v.get_data_3d())
    np.testing.assert_allclose(V, cone.vertices, rtol=1e-12)
    # the edges drawn form a closed convex polytope: Euler's V - E + F = 2, each edge in two faces
    edges = by_gid(ax, "edge")
    assert len(V) - len(edges) + len(cone.faces) == 2
    for ln in edges:
        ends = np.column_stack(ln.get_data_3d())
        idx = [int(np.argmin(np.linalg.norm(V - e, axis=1))) for e in ends]
        assert sum(set(idx) <= {int(i) for i in f} for f in cone.faces) == 2
    (faces,) = by_gid(ax, "faces")
    FigureCanvasAgg(fig).draw()  # a 3-D collection has its 2-D paths once projected
    assert len(faces.get_paths()) == len(cone.faces)
    (dp,) = by_gid(ax, "D'")
    np.testing.assert_allclose(np.column_stack(dp.get_data_3d())[0], cone.D_prime, atol=1e-12)
    title = fig.get_suptitle()
    if name == "velocity":
        assert cone.G is None and f"the intersection of the {2 * N} half-spaces" in title
    else:
        assert cone.G.shape == (3, N) and f"the {N}-dimensional box" in title
    all_labels_have_units(fig)


@pytest.mark.parametrize("name", list(MAKERS))
def test_cone_views_mark_D_and_P(robot, name):
    cone = MAKERS[name](robot)
    fig = plotting.plot_cone_views(cone)
    top, side = fig.axes
    assert annotation(top, "D'").xy == pytest.approx((0.0, cone.translational_max), abs=1e-12)
    assert annotation(side, "D'").xy == pytest.approx((cone.translational_max, 0.0), abs=1e-12)
    assert annotation(side, "P'").xy == pytest.approx((0.0, cone.rotational_max), abs=1e-12)
    # the rotation-invariant circle of radius D' and the line P'D'
    (circle,) = by_gid(top, "invariant")
    np.testing.assert_allclose(np.hypot(*circle.get_data()), cone.translational_max)
    (rhombus,) = by_gid(side, "invariant")
    x, y = rhombus.get_data()
    assert max(x) == pytest.approx(cone.translational_max) and max(y) == pytest.approx(cone.rotational_max)
    # the top view's outline is the hexagon of the 6 side vertices (two project onto the axis)
    (outline,) = by_gid(top, "outline")
    assert len(outline.get_xdata()) == 7
    (hexagon,) = by_gid(top, "hexagon")
    hx, hy = hexagon.get_data()
    assert len(hx) == 7
    assert np.min(np.hypot(hx, hy)) > cone.translational_max  # the circle is inside the hexagon
    all_labels_have_units(fig)


@pytest.mark.parametrize("name", list(MAKERS))
def test_cone_views_of_four_wheels(robot4, name):
    cone = MAKERS[name](robot4)
    fig = plotting.plot_cone_views(cone)
    top, side = fig.axes
    assert annotation(top, "D'").xy == pytest.approx(tuple(cone.D_prime[:2]), abs=1e-12)
    # the side view looks at the plane through D' and the rotation axis (D' is off y_m for this layout)
    assert annotation(side, "D'").xy == pytest.approx((cone.translational_max, 0.0), abs=1e-12)
    assert annotation(side, "P'").xy == pytest.approx((0.0, cone.rotational_max), abs=1e-12)
    (outline,) = by_gid(side, "outline")
    u = cone.D_prime[:2] / np.linalg.norm(cone.D_prime[:2])
    assert max(outline.get_xdata()) == pytest.approx(np.max(cone.vertices[:, :2] @ u), rel=1e-12)
    # the zero-rotation section: every corner is at the limit (some actuator at 100 %), none beyond
    (section,) = by_gid(top, "hexagon")
    xy = np.column_stack(section.get_data())[:-1]
    np.testing.assert_allclose(cone.ratio(np.column_stack([xy, np.zeros(len(xy))])), 1.0, rtol=1e-9)
    assert np.min(np.hypot(*xy.T)) >= cone.translational_max * (1 - 1e-12)
    assert "4 wheels" in fig.get_suptitle()
    all_labels_have_units(fig)


def test_velocity_cone_views_at_the_papers_numbers(robot):
    fig = plotting.plot_cone_views(velocity_cone(robot))
    side = fig.axes[1]
    assert annotation(side, "D'").xy == pytest.approx((1.18, 0.0), abs=0.005)
    assert annotation(side, "P'").xy == pytest.approx((0.0, 16.86), abs=0.005)
    assert "14.29" in side.get_legend().get_texts()[-1].get_text()  # phidot + (16.86/1.18) v = 16.86


# ------------------------------------------------------------------ motions in the cones


def test_motion_in_cones_draws_the_body_frame_quantities(robot, table3):
    cubic = baseline_motion(table3)
    fig = plotting.plot_motion_in_cones(robot, {"cubic": cubic}, n=301)
    vel_top, vel_side, ns_top, ns_side = fig.axes
    s = cubic.sample(np.linspace(0.0, cubic.duration_s, 301))
    v_body, _, a_body = body_of(s)
    (line,) = by_gid(vel_top, "motion:cubic")
    np.testing.assert_allclose(np.column_stack(line.get_data()), v_body[:, :2])
    (line,) = by_gid(vel_side, "motion:cubic")
    assert max(line.get_xdata()) == pytest.approx(0.8, abs=1e-3)  # Table III's v_max binds
    (line,) = by_gid(ns_top, "motion:cubic")
    np.testing.assert_allclose(np.column_stack(line.get_data()), a_body[:, :2])
    # nothing is near a limit for Table III's cubic
    for ax in fig.axes:
        (mk,) = by_gid(ax, "active:cubic")
        assert len(mk.get_xdata()) == 0
    assert annotation(ns_side, "P'").xy == pytest.approx((0.0, no_slip_cone(robot).rotational_max))
    all_labels_have_units(fig)


def test_motion_in_cones_shows_which_limit_is_active(robot):
    case3 = baseline_motion(load_problem(ROOT / "problems" / "table4_case3.yaml"))
    fig = plotting.plot_motion_in_cones(robot, case3, n=401)
    vel_top, _, ns_top, ns_side = fig.axes
    label = case3.kind
    # Table IV case 3: 1.5 m/s^2 is beyond the No-Slip Cone; its 1.0 m/s is well inside the Velocity Cone
    assert len(by_gid(vel_top, f"active:{label}")[0].get_xdata()) == 0
    (mk,) = by_gid(ns_top, f"active:{label}")
    marked = np.column_stack(mk.get_data())
    assert len(marked) > 0
    cone = no_slip_cone(robot)
    s = case3.sample(np.linspace(0.0, case3.duration_s, 401))
    a_body = body_of(s)[2]
    hit = cone.ratio(a_body) >= 0.99
    np.testing.assert_allclose(marked, a_body[hit, :2])
    # the marked accelerations are the blends' 1.5 m/s^2, beyond D' (accelerating and braking)
    (mk,) = by_gid(ns_side, f"active:{label}")
    np.testing.assert_allclose(mk.get_xdata(), 1.5)
    assert 1.5 > cone.translational_max


def test_motion_in_cones_of_four_wheels_marks_the_wheel_speed_limit(robot4):
    # a fast straight move: the marked samples are those where some |w_i| >= 0.99 u, J from the angles
    fast = CubicTrajectory.through([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [3.0, 1.0, 0.0], [0.0, 0.0, 0.0], 2.0)
    fig = plotting.plot_motion_in_cones(robot4, {"fast": fast}, n=301)
    vel_top = fig.axes[0]
    s = fast.sample(np.linspace(0.0, fast.duration_s, 301))
    v_body = body_of(s)[0]
    _, _, J = layout_geometry(FOUR)
    hit = np.max(np.abs(v_body @ J.T), axis=1) / robot4.wheel_radius_m >= 0.99 * robot4.wheel_speed_limit_rad_s
    assert 0 < hit.sum() < len(hit)
    (mk,) = by_gid(vel_top, "active:fast")
    np.testing.assert_allclose(np.column_stack(mk.get_data()), v_body[hit, :2])
    assert "4 wheels" in fig.get_suptitle()


# ------------------------------------------------------------------------------ paths


def test_paths_draw_outlines_and_headings(robot, table3, plan):
    cubic = baseline_motion(table3)
    fig = plotting.plot_paths({"cubic": cubic, "optimal (full)": plan}, robot, outlines=5, problem=table3)
    (ax,) = fig.axes
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert len(circles) == 10
    R = robot.wheel_distance_m + robot.wheel_radius_m
    assert robot.footprint_radius_m == pytest.approx(R)
    assert all(c.get_radius() == pytest.approx(R) for c in circles)
    headings = by_gid(ax, "heading")
    assert len(headings) == 10
    # the plan's outlines at its sampled poses, its heading lines along phi
    poses = plan.sample(np.linspace(0.0, plan.duration_s, 5)).pose
    np.testing.assert_allclose([c.center for c in circles[5:]], poses[:, :2])
    for h, pose in zip(headings[5:], poses, strict=True):
        x, y = h.get_data()
        assert math.atan2(y[1] - y[0], x[1] - x[0]) == pytest.approx(math.atan2(math.sin(pose[2]), math.cos(pose[2])))
        assert math.hypot(x[1] - x[0], y[1] - y[0]) == pytest.approx(R)
    assert pose[2] == pytest.approx(1.5)
    # three wheels per drawing
    assert all(len(by_gid(ax, f"wheel {i}")) == 10 for i in (1, 2, 3)) and not by_gid(ax, "wheel 4")
    (path,) = by_gid(ax, "path:cubic")
    assert path.get_xydata()[0] == pytest.approx(table3.start.pose[:2])
    assert path.get_xydata()[-1] == pytest.approx(table3.goal.pose[:2])
    assert len(by_gid(ax, "boundary velocity")) == 2
    assert "7.684" in ax.get_legend().get_texts()[0].get_text()
    all_labels_have_units(fig)


@pytest.mark.parametrize("layout", [FOUR, FIVE], ids=["4 wheels", "5 wheels"])
def test_paths_draw_n_wheels_at_their_contact_points(robot, layout, short_turn):
    rb = make_robot(robot, layout, "n")
    N, r = len(layout), rb.wheel_radius_m
    P, D, _ = layout_geometry(layout)
    fig = plotting.plot_paths({"turn": short_turn}, rb, outlines=4)
    (ax,) = fig.axes
    assert not by_gid(ax, f"wheel {N + 1}")
    poses = short_turn.sample(np.linspace(0.0, short_turn.duration_s, 4)).pose
    for i in range(N):
        patches = by_gid(ax, f"wheel {i + 1}")
        drives = by_gid(ax, f"drive {i + 1}")
        assert len(patches) == len(drives) == 4
        for patch, drive, (x, y, phi) in zip(patches, drives, poses, strict=True):
            c, s = math.cos(phi), math.sin(phi)
            rot = np.array([[c, -s], [s, c]])
            corners = patch.get_xy()[:4]
            np.testing.assert_allclose(corners.mean(axis=0), [x, y] + rot @ P[i], atol=1e-12)
            # long side 2 r along the drive direction (turned with the robot)
            long_side = corners[0] - corners[1]
            np.testing.assert_allclose(long_side, 2 * r * rot @ D[i], atol=1e-12)
            ends = np.column_stack(drive.get_data())
            np.testing.assert_allclose(ends[1] - ends[0], 2 * r * rot @ D[i], atol=1e-12)
    (circle,) = [p for p in ax.patches if isinstance(p, Circle)][:1]
    assert circle.get_radius() == pytest.approx(max(d for _, d, _ in layout) + r)
    assert f"its {N} wheels" in ax.get_legend().get_texts()[-1].get_text()


def test_paths_with_the_wheel_polygon(robot, robot5, plan, short_turn):
    fig = plotting.plot_paths(plan, robot, outlines=3, outline="triangle")
    (ax,) = fig.axes
    tris = by_gid(ax, "outline")
    assert len(tris) == 3 and all(isinstance(p, Polygon) for p in tris)
    poses = plan.sample(np.linspace(0.0, plan.duration_s, 3)).pose
    for tri, pose in zip(tris, poses, strict=True):
        corners = tri.get_xy()[:3]
        np.testing.assert_allclose(np.hypot(*(corners - pose[:2]).T), robot.wheel_distance_m)
    # five wheels: the pentagon of the contact points, in angular order
    fig = plotting.plot_paths(short_turn, robot5, outlines=2, outline="polygon")
    P, _, _ = layout_geometry(FIVE)
    for poly, (x, y, phi) in zip(by_gid(fig.axes[0], "outline"), short_turn.sample([0.0, 2.0]).pose, strict=True):
        c, s = math.cos(phi), math.sin(phi)
        np.testing.assert_allclose(poly.get_xy()[:5], [x, y] + P @ np.array([[c, s], [-s, c]]), atol=1e-12)
    with pytest.raises(ValueError, match="outline"):
        plotting.plot_paths(plan, robot, outline="square")


def test_moving_the_drawn_robot_equals_drawing_it_there(robot5):
    from matplotlib.figure import Figure

    from planner.plots.robot import draw_robot, move_robot

    a, b = (0.1, -0.2, 0.3), (1.5, 0.7, -2.0)
    ax = Figure().add_subplot(1, 1, 1)
    moved = draw_robot(ax, robot5, a, "k", "polygon")
    move_robot(moved, robot5, b, "polygon")
    there = draw_robot(ax, robot5, b, "k", "polygon")
    np.testing.assert_allclose(moved["outline"].get_xy(), there["outline"].get_xy())
    for key in ("wheels", "drives"):
        assert len(moved[key]) == 5
    for p, q in zip(moved["wheels"], there["wheels"], strict=True):
        np.testing.assert_allclose(p.get_xy(), q.get_xy())
    for p, q in zip(moved["drives"] + [moved["heading"]], there["drives"] + [there["heading"]], strict=True):
        np.testing.assert_allclose(np.column_stack(p.get_data()), np.column_stack(q.get_data()))


# --------------------------------------------------------------------- speed and limits


def test_speed_accel_with_the_limits(robot, table3, rotating):
    cubic = baseline_motion(table3)
    fig = plotting.plot_speed_accel({"cubic": cubic, "turning": rotating}, robot, 0.8, 1.2)
    ax_v, ax_a = fig.axes
    assert [ln.get_ydata()[0] for ln in by_gid(ax_v, "limit")] == [0.8]
    assert [ln.get_ydata()[0] for ln in by_gid(ax_a, "limit")] == [1.2]
    (cone_v,) = by_gid(ax_v, "cone limit")
    assert cone_v.get_ydata()[0] == pytest.approx(velocity_cone(robot).translational_max)
    (cone_a,) = by_gid(ax_a, "cone limit")
    assert cone_a.get_ydata()[0] == pytest.approx(no_slip_cone(robot).translational_max)
    (speed,) = by_gid(ax_v, "speed:cubic")
    assert max(speed.get_ydata()) == pytest.approx(cubic.peak_speed_m_s, rel=1e-4)
    assert speed.get_xdata()[-1] == pytest.approx(cubic.duration_s)
    # the turning motion gets its rotation-dependent limit D' (1 - |phidot| / P'), below D' where it turns
    dotted = by_gid(ax_v, "rotating limit")
    assert len(dotted) == 1
    c = velocity_cone(robot)
    t = dotted[0].get_xdata()
    phidot = rotating.sample(t).velocity[:, 2]
    assert np.abs(phidot).max() > 0.1
    np.testing.assert_allclose(dotted[0].get_ydata(), c.translational_max * (1 - np.abs(phidot) / c.rotational_max))
    # the exact polytopes' extremes: hexagon vertex at the best heading, and the largest anywhere
    u, r = robot.wheel_speed_limit_rad_s, robot.wheel_radius_m
    mu, g = robot.friction, robot.gravity_m_s2
    assert sorted(ln.get_ydata()[0] for ln in by_gid(ax_v, "polytope limit")) == pytest.approx(
        [2 * r * u / math.sqrt(3), 4 * r * u / 3])
    assert sorted(ln.get_ydata()[0] for ln in by_gid(ax_a, "polytope limit")) == pytest.approx(
        [mu * g / math.sqrt(3), 2 * mu * g / 3])


def test_speed_accel_of_four_wheels(robot4, short_turn):
    # the square SSL-like layout at +-55, +-135 deg: translation limits from the wheel angles alone
    fig = plotting.plot_speed_accel(short_turn, robot4)
    ax_v, _ = fig.axes
    (cone_v,) = by_gid(ax_v, "cone limit")
    _, _, J = layout_geometry(FOUR)
    r, u = robot4.wheel_radius_m, robot4.wheel_speed_limit_rad_s
    theta = np.linspace(0.0, 2.0 * np.pi, 20001)
    reach = r * u / np.max(np.abs(np.column_stack([np.cos(theta), np.sin(theta)]) @ J[:, :2].T), axis=1)
    assert cone_v.get_ydata()[0] == pytest.approx(reach.min(), rel=1e-6)
    best = min(ln.get_ydata()[0] for ln in by_gid(ax_v, "polytope limit"))
    assert best == pytest.approx(reach.max(), rel=1e-6)


def test_speed_accel_rotating_limits_only_for_what_they_bind(robot, rotating):
    full = fake_plan(robot, rotating, constraints="full")
    cones = fake_plan(robot, rotating, constraints="cones")
    fig = plotting.plot_speed_accel({"full": full, "cones": cones}, robot)
    for ax in fig.axes:
        (line,) = by_gid(ax, "rotating limit")
        assert line.get_label().startswith("cones:")
    all_labels_have_units(fig)


def test_speed_accel_without_robot_draws_only_given_limits(table3):
    fig = plotting.plot_speed_accel(baseline_motion(table3), v_max_m_s=0.8)
    ax_v, ax_a = fig.axes
    assert len(by_gid(ax_v, "cone limit")) == 0 and len(by_gid(ax_a, "limit")) == 0
    assert len(by_gid(ax_v, "limit")) == 1


# ------------------------------------------------------------------------- actuators


def test_actuators_of_a_plan_against_their_limits(robot, plan):
    fig = plotting.plot_actuators(plan)
    ax_e, ax_t, ax_w = fig.axes
    mu, m, g = robot.friction, robot.mass_kg, robot.gravity_m_s2
    for ax, lim in ((ax_e, 12.0), (ax_t, mu * m * g / 3), (ax_w, robot.wheel_speed_limit_rad_s)):
        levels = sorted(ln.get_ydata()[0] for ln in by_gid(ax, "limit"))
        assert levels == pytest.approx([-lim, lim], rel=1e-12)
        assert len(wheel_lines(ax)) == 3
    assert sorted(ln.get_ydata()[0] for ln in by_gid(ax_e, "limit")) == [-12.0, 12.0]
    # voltages held as steps on the control intervals
    (e1,) = by_gid(ax_e, "wheel 1")
    assert e1.get_drawstyle() == "steps-post"
    np.testing.assert_allclose(e1.get_xdata(), plan.times_s)
    np.testing.assert_allclose(e1.get_ydata()[:-1], plan.voltages_V[:, 0])
    (t3,) = by_gid(ax_t, "wheel 3")
    np.testing.assert_allclose(t3.get_ydata(), plan.traction_N[:, 2])
    (w2,) = by_gid(ax_w, "wheel 2")
    np.testing.assert_allclose(w2.get_ydata(), plan.wheel_speeds_rad_s[:, 1])
    assert "optimal (full)" in fig.get_suptitle()
    all_labels_have_units(fig)


@pytest.mark.parametrize("layout", [FOUR, FIVE], ids=["4 wheels", "5 wheels"])
def test_actuators_of_n_wheels(robot, layout, short_turn):
    rb = make_robot(robot, layout, "n")
    N = len(layout)
    p = fake_plan(rb, short_turn, n=81, intervals=8)
    fig = plotting.plot_actuators(p)
    ax_e, ax_t, ax_w = fig.axes
    _, _, J = layout_geometry(layout)
    w = p.states[:, 3:] @ J.T / rb.wheel_radius_m
    for ax, data in ((ax_e, p.voltages_V), (ax_t, p.traction_N), (ax_w, w)):
        lines = wheel_lines(ax)
        assert [ln.get_gid() for ln in lines] == [f"wheel {i}" for i in range(1, N + 1)]
        assert len({ln.get_color() for ln in lines}) == N
        for i, ln in enumerate(lines):
            y = ln.get_ydata()[:-1] if ax is ax_e else ln.get_ydata()
            np.testing.assert_allclose(y, data[:, i], atol=1e-12)
    mu, m, g = rb.friction, rb.mass_kg, rb.gravity_m_s2
    assert sorted(ln.get_ydata()[0] for ln in by_gid(ax_t, "limit")) == pytest.approx([-mu * m * g / N, mu * m * g / N])
    assert f"$w_{{{N}}}$" in [t.get_text() for t in ax_w.get_legend().get_texts()]
    all_labels_have_units(fig)


def test_actuators_of_a_kinematic_motion_by_inverse_dynamics(robot, robot4, rotating, short_turn):
    h = plotting.actuator_histories(rotating, robot, n=241)
    assert not h["voltage_steps"]
    s = rotating.sample(np.linspace(0.0, rotating.duration_s, 241))
    v, _, a = body_of(s)
    np.testing.assert_allclose(h["wheel_speeds_rad_s"], v @ robot.J.T / robot.wheel_radius_m, atol=1e-12)
    # four wheels: the traction balances M a_body (eq. 8) and is the least-norm one (in the range of J)
    h = plotting.actuator_histories(short_turn, robot4, n=101)
    s = short_turn.sample(np.linspace(0.0, short_turn.duration_s, 101))
    v, _, a = body_of(s)
    _, _, J = layout_geometry(FOUR)
    T = h["traction_N"]
    assert T.shape == (101, 4) and h["voltages_V"].shape == (101, 4)
    np.testing.assert_allclose(T @ J, a @ robot4.mass_matrix.T, atol=1e-9)
    null = np.linalg.svd(J.T)[2][-1]  # J^T null = 0
    np.testing.assert_allclose(T @ null, 0.0, atol=1e-9)
    np.testing.assert_allclose(h["wheel_speeds_rad_s"], v @ J.T / robot4.wheel_radius_m, atol=1e-12)
    with pytest.raises(ValueError, match="robot"):
        plotting.actuator_histories(rotating)


# ------------------------------------------------------------------------ bench plot


@pytest.mark.slow
def test_bench_plot_points(tmp_path):
    rows = [
        {"problem": "a", "cubic_duration_s": 7.68, "cubic_cone_duration_s": 5.4, "cones_duration_s": 4.0,
         "full_duration_s": 3.5, "verified": True},
        {"problem": "b", "cubic_duration_s": 2.0, "cubic_cone_duration_s": 1.9, "cones_duration_s": 1.5,
         "full_duration_s": 1.2, "verified": False},
        {"problem": "c", "cubic_duration_s": 3.0, "cubic_cone_duration_s": None, "cones_duration_s": None,
         "full_duration_s": float("nan"), "verified": True},
    ]
    fig = plotting.plot_bench(rows)
    (ax,) = fig.axes
    (full,) = by_gid(ax, "full:verified")
    assert isinstance(full, PathCollection)
    np.testing.assert_allclose(full.get_offsets(), [[5.4, 3.5]])
    (cones,) = by_gid(ax, "cones:verified")
    np.testing.assert_allclose(cones.get_offsets(), [[5.4, 4.0]])
    (own,) = by_gid(ax, "own:verified")
    np.testing.assert_allclose(own.get_offsets(), [[7.68, 3.5]])
    (hollow,) = by_gid(ax, "full:unverified")
    np.testing.assert_allclose(hollow.get_offsets(), [[1.9, 1.2]])
    assert hollow.get_facecolor().size == 0 or np.all(hollow.get_facecolor()[:, 3] == 0)
    assert full.get_facecolor()[0, 3] > 0
    (diag,) = by_gid(ax, "diagonal")
    x, y = diag.get_data()
    np.testing.assert_allclose(x, y)
    assert max(x) >= 7.68
    assert {t.get_text() for t in ax.texts} == {"a", "b"}
    path = plotting.write_bench_plot(rows, tmp_path / "sub" / "bench.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    all_labels_have_units(fig)


# ------------------------------------------------------------------------ writers, GIF


@pytest.mark.slow
def test_write_cone_plots_through_the_cli(tmp_path, capsys):
    # omniplan cones MODEL --plot DIR calls write_cone_plots(robot, DIR)
    assert main(["cones", str(MODEL), "--plot", str(tmp_path / "cones"), "--json"]) == 0
    paths = [Path(p) for p in json.loads(capsys.readouterr().out)["plots"]]
    assert [p.name for p in paths] == [f"{c}_cone_{v}.png" for c in MAKERS for v in ("3d", "views")]
    for p in paths:
        assert p.parent == tmp_path / "cones"
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_write_solution_plots_adds_the_plan_only_figures(table3, plan, tmp_path):
    motions = {"cubic": baseline_motion(table3), "cubic at the cones' limits": cubic_at_limits(table3),
               "optimal (full)": plan}
    paths = plotting.write_solution_plots(table3, motions, tmp_path)
    assert [p.name for p in paths] == ["path.png", "speed_accel.png", "cones.png", "actuators_optimal_full.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)
    only_kinematic = plotting.write_solution_plots(table3, {"cubic": motions["cubic"]}, tmp_path / "k")
    assert len(only_kinematic) == 3


@pytest.mark.slow
def test_animation_gif(robot, table3, plan, tmp_path):
    from PIL import Image

    path = plotting.animate_motions({"cubic": baseline_motion(table3), "optimal": plan}, robot,
                                    tmp_path / "m.gif", frames=6, dpi=40)
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert im.n_frames == 6


@pytest.mark.slow
def test_animation_gif_of_four_wheels(robot4, short_turn, tmp_path):
    from PIL import Image

    path = plotting.animate_motions(short_turn, robot4, tmp_path / "four.gif", frames=4, dpi=30, outline="polygon")
    with Image.open(path) as im:
        assert im.n_frames == 4


@pytest.mark.slow
def test_write_cone_plots_of_four_wheels(robot4, tmp_path):
    paths = plotting.write_cone_plots(robot4, tmp_path / "c4")
    assert [p.name for p in paths] == [f"{c}_cone_{v}.png" for c in MAKERS for v in ("3d", "views")]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


# ------------------------------------------------------------------------ CSV files


@pytest.fixture(scope="module")
def result4(robot4, short_turn):
    """A hand-made 4-wheel result on a check grid with each interval's end repeated (K = 6, 4 steps each)."""
    K, m = 6, 4
    rng = np.random.default_rng(9)
    times = np.linspace(0.0, short_turn.duration_s, K + 1)
    t = np.concatenate([np.linspace(times[k], times[k + 1], m + 1) for k in range(K)])
    s = short_turn.sample(t)
    v = body_of(s)[0]
    held = rng.uniform(-10.0, 10.0, (K, 4))
    volts_grid = held[np.repeat(np.arange(K), m + 1)]
    traction = rng.uniform(-5.0, 5.0, (len(t), 4))  # arbitrary: passed through as they are
    return plan_result(robot4, t, np.column_stack([s.pose, v]), s.acceleration, robot4.wheel_speeds(v), traction,
                       volts_grid, times, held)


def read_csv(path):
    header = path.read_text().splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def held_voltage(result, t):
    k = np.clip(np.searchsorted(result.times_s, t, side="right") - 1, 0, len(result.voltages_V) - 1)
    return result.voltages_V[k]


def test_csv_columns_for_n_wheels():
    assert trajectory_columns(3) == ["t", "x", "y", "phi", "vx", "vy", "omega", "w1", "w2", "w3",
                                     "E1", "E2", "E3", "T1", "T2", "T3", "I1", "I2", "I3", "segment"]
    assert setpoint_columns(3) == ["t", "vx_body", "vy_body", "omega", "w1", "w2", "w3", "E1", "E2", "E3"]
    assert trajectory_columns(6)[-2] == "I6" and len(trajectory_columns(6)) == 8 + 24
    assert setpoint_columns(5)[4:] == ["w1", "w2", "w3", "w4", "w5", "E1", "E2", "E3", "E4", "E5"]


def test_trajectory_csv_of_four_wheels(result4, short_turn, tmp_path):
    out = write_solution(tmp_path / "out", {"duration_s": result4.duration_s}, result4, None)
    header, rows = read_csv(out / "trajectory.csv")
    assert header == ["t", "x", "y", "phi", "vx", "vy", "omega", "w1", "w2", "w3", "w4",
                      "E1", "E2", "E3", "E4", "T1", "T2", "T3", "T4", "I1", "I2", "I3", "I4", "segment"]
    col = {name: rows[:, k] for k, name in enumerate(header)}
    # one row per distinct time: the 5 repeated interval ends dropped, the last kept
    assert len(rows) == len(result4.t_s) - 5 and np.all(np.diff(col["t"]) > 0)
    np.testing.assert_allclose(col["t"], np.unique(result4.t_s), atol=1e-12)
    keep = np.append(np.diff(result4.t_s) > 0, True)
    s = short_turn.sample(result4.t_s[keep])
    for k, name in enumerate(("x", "y", "phi")):
        np.testing.assert_allclose(col[name], s.pose[:, k], rtol=1e-9, atol=1e-12)
    for k, name in enumerate(("vx", "vy", "omega")):  # world frame
        np.testing.assert_allclose(col[name], s.velocity[:, k], rtol=1e-9, atol=1e-12)
    # the wheel speeds are J v_body / r, v_body rotated back from the CSV's own world velocity
    c, sn = np.cos(col["phi"]), np.sin(col["phi"])
    v_body = np.column_stack([c * col["vx"] + sn * col["vy"], -sn * col["vx"] + c * col["vy"], col["omega"]])
    _, _, J = layout_geometry(FOUR)
    W = np.column_stack([col[f"w{i}"] for i in range(1, 5)])
    np.testing.assert_allclose(W, v_body @ J.T / result4.robot.wheel_radius_m, rtol=1e-8, atol=1e-9)
    assert np.abs(W).max() > 1.0
    # each row's voltages are the interval's that starts there (held until the next row); traction as given
    E = np.column_stack([col[f"E{i}"] for i in range(1, 5)])
    np.testing.assert_allclose(E, held_voltage(result4, result4.t_s[keep]), rtol=1e-9)
    np.testing.assert_allclose(np.column_stack([col[f"T{i}"] for i in range(1, 5)]), result4.traction_N[keep],
                               rtol=1e-9)
    assert json.loads((out / "summary.json").read_text()) == {"duration_s": result4.duration_s}
    assert not (out / "setpoints.csv").exists()


def test_setpoints_csv_of_four_wheels(result4, tmp_path):
    out = write_solution(tmp_path / "out", {}, result4, None, export_rate_hz=10.0)
    header, rows = read_csv(out / "setpoints.csv")
    assert header == ["t", "vx_body", "vy_body", "omega", "w1", "w2", "w3", "w4", "E1", "E2", "E3", "E4"]
    t = rows[:, 0]
    np.testing.assert_allclose(t, np.arange(21) / 10.0, atol=1e-12)  # 2 s at 10 Hz, both ends
    v_body = rows[:, 1:4]
    for k in range(3):  # the check grid's body velocity, interpolated
        np.testing.assert_allclose(v_body[:, k], np.interp(t, result4.t_s, result4.states[:, 3 + k]), atol=1e-9)
    _, _, J = layout_geometry(FOUR)
    np.testing.assert_allclose(rows[:, 4:8], v_body @ J.T / result4.robot.wheel_radius_m, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(rows[:, 8:12], held_voltage(result4, t), rtol=1e-9)


# ---------------------------------------------------------------------- no pyplot, no GUI



def imported_modules(path, top_level_only=False):
    names = set()
    tree = ast.parse(path.read_text())
    for node in (tree.body if top_level_only else ast.walk(tree)):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.ImportFrom):  # from . import x
            names |= {a.name for a in node.names}
    return names


def _core_modules():
    """Every module of the package outside ``plots/`` (the figures) and ``cli/`` (which draws them)."""
    pkg = ROOT / "planner"
    return [f for f in pkg.rglob("*.py") if f.relative_to(pkg).parts[0] not in ("plots", "cli")]


@pytest.mark.slow
def test_only_plotting_modules_import_matplotlib_and_never_pyplot():
    pkg = ROOT / "planner"
    for name in ("cones", "motion", "bench"):
        assert "matplotlib.figure" in imported_modules(pkg / "plots" / f"{name}.py")
    for f in pkg.rglob("*.py"):
        assert not any("pyplot" in m for m in imported_modules(f)), f"{f} imports pyplot"
    for f in _core_modules():  # the model, cones, planner and checks do not need matplotlib
        assert not any(m.split(".")[0] == "matplotlib" for m in imported_modules(f)), f"{f} imports matplotlib"
    code = ("import sys, matplotlib; matplotlib.use('Agg'); from planner import plots, load_robot; "
            "from planner.cones.cones import velocity_cone; "
            f"r = load_robot({str(MODEL)!r}); plots.plot_cone_3d(velocity_cone(r), r); "
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


@pytest.mark.slow
def test_no_core_module_imports_the_figures():
    # data flows one way: the figure modules use the core, only the CLI reaches them (lazy imports included)
    for f in _core_modules():
        hits = {m for m in imported_modules(f) if m.startswith("planner.plots")}
        assert not hits, f"{f} imports {sorted(hits)}"


def test_the_facade_exports_the_public_names():
    import planner.plots.bench
    import planner.plots.cones
    import planner.plots.motion

    for name in plotting.__all__:
        assert hasattr(plotting, name), name
    owners = {"plot_bench": planner.plots.bench, "plot_cone_3d": planner.plots.cones,
              "plot_paths": planner.plots.motion, "write_solution_plots": planner.plots.motion}
    for name, module in owners.items():
        assert getattr(plotting, name) is getattr(module, name)
