"""The figures: the right artists at the right coordinates (asserted on the Figure objects)."""

import ast
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import PathCollection
from matplotlib.patches import Circle, Polygon

from planner import plotting
from planner.baselines import CubicTrajectory
from planner.check import body_quantities
from planner.cli import main
from planner.cones import CUBE_VERTICES, dynamics_cone, no_slip_cone, velocity_cone
from planner.pipeline import baseline_motion, cubic_at_limits
from planner.problem import load_problem
from planner.result import PlanResult, Status, Verification

from .conftest import MODEL, ROOT

MAKERS = {"velocity": velocity_cone, "dynamics": dynamics_cone, "no_slip": no_slip_cone}


# ------------------------------------------------------------------------------ helpers


def fake_plan(robot, motion, n=241, intervals=24, constraints="full") -> PlanResult:
    """A PlanResult built by hand from a kinematic motion (inverse kinematics and dynamics)."""
    t = np.linspace(0.0, motion.duration_s, n)
    s = motion.sample(t)
    v_body, dv_body, _ = body_quantities(robot, s)
    w = robot.wheel_speeds(v_body)
    volts = robot.voltages(w, robot.wheel_speeds(dv_body))
    traction = robot.traction_from_world(s.pose[:, 2], s.acceleration)
    step = (n - 1) // intervals
    check = Verification(True, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0, 0.0, n, "hand-made")
    return PlanResult(
        problem_name="hand", status=Status.VERIFIED, constraints=constraints, duration_s=float(motion.duration_s),
        times_s=t[::step], voltages_V=volts[:-1:step], t_s=t, states=np.column_stack([s.pose, w]),
        accelerations=s.acceleration, traction_N=traction, voltages_on_grid_V=volts, check=check,
        solve_time_s=0.0, iterations=0, intervals=intervals, degree=3, scheme="radau", starts_tried=1,
        starts_converged=1, start_durations_s=(float(motion.duration_s),), mesh_change=0.0,
        mesh_history=((intervals, float(motion.duration_s)),), solver_status="hand", robot=robot)


@pytest.fixture(scope="module")
def rotating(table3):
    """A cubic between Table III's ends that also turns by 1.5 rad in 6 s."""
    p0, v0 = np.array(table3.start.pose), np.array(table3.start.velocity)
    p1, v1 = np.array(table3.goal.pose), np.array(table3.goal.velocity)
    return CubicTrajectory.through(p0, v0, p1 + [0.0, 0.0, 1.5], v1, 6.0)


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


# ---------------------------------------------------------------------------- geometry


def test_cube_edges_and_faces():
    assert len(plotting.CUBE_EDGES) == 12
    for i, j in plotting.CUBE_EDGES:
        assert np.sum(CUBE_VERTICES[i] != CUBE_VERTICES[j]) == 1
    assert len(plotting.CUBE_FACES) == 6
    for face in plotting.CUBE_FACES:
        pts = CUBE_VERTICES[list(face)]
        assert len(set(face)) == 4
        assert np.sum(np.all(pts == pts[0], axis=0)) == 1  # one coordinate fixed: a face
        # cyclic order: consecutive corners share an edge
        for a, b in zip(pts, np.roll(pts, -1, axis=0), strict=True):
            assert np.sum(a != b) == 1


def test_cube_scale_is_the_physical_limit(robot):
    assert plotting.cube_scale(robot, velocity_cone(robot)) == pytest.approx(robot.wheel_speed_limit_rad_s)
    assert plotting.cube_scale(robot, velocity_cone(robot, 58.0)) == pytest.approx(58.0)
    assert plotting.cube_scale(robot, dynamics_cone(robot)) == pytest.approx(12.0)
    assert plotting.cube_scale(robot, dynamics_cone(robot).scaled(0.9)) == pytest.approx(10.8)
    mu, m, g = robot.friction, robot.mass_kg, robot.gravity_m_s2
    assert plotting.cube_scale(robot, no_slip_cone(robot)) == pytest.approx(mu * m * g / 3)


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


def test_wheel_positions_give_the_moment_arm_L(robot):
    p = plotting.wheel_positions(robot)
    L = robot.wheel_distance_m
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 1]), L)
    np.testing.assert_allclose(p[0], [L, 0.0], atol=1e-15)
    d = robot.B[:2].T
    np.testing.assert_allclose(p[:, 0] * d[:, 1] - p[:, 1] * d[:, 0], robot.B[2])


# ------------------------------------------------------------------------- cone figures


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
    v_body, _, a_body = body_quantities(robot, s)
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
    a_body = body_quantities(robot, s)[2]
    hit = cone.ratio(a_body) >= 0.99
    np.testing.assert_allclose(marked, a_body[hit, :2])
    # the marked accelerations are the blends' 1.5 m/s^2, beyond D' (accelerating and braking)
    (mk,) = by_gid(ns_side, f"active:{label}")
    np.testing.assert_allclose(mk.get_xdata(), 1.5)
    assert 1.5 > cone.translational_max


# ------------------------------------------------------------------------------ paths


def test_paths_draw_outlines_and_headings(robot, table3, plan):
    cubic = baseline_motion(table3)
    fig = plotting.plot_paths({"cubic": cubic, "optimal (full)": plan}, robot, outlines=5, problem=table3)
    (ax,) = fig.axes
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert len(circles) == 10
    R = robot.wheel_distance_m + robot.wheel_radius_m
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
    (path,) = by_gid(ax, "path:cubic")
    assert path.get_xydata()[0] == pytest.approx(table3.start.pose[:2])
    assert path.get_xydata()[-1] == pytest.approx(table3.goal.pose[:2])
    assert len(by_gid(ax, "boundary velocity")) == 2
    assert "7.684" in ax.get_legend().get_texts()[0].get_text()
    all_labels_have_units(fig)


def test_paths_with_the_wheel_triangle(robot, plan):
    fig = plotting.plot_paths(plan, robot, outlines=3, outline="triangle")
    (ax,) = fig.axes
    tris = [p for p in ax.patches if isinstance(p, Polygon)]
    assert len(tris) == 3
    poses = plan.sample(np.linspace(0.0, plan.duration_s, 3)).pose
    for tri, pose in zip(tris, poses, strict=True):
        corners = tri.get_xy()[:3]
        np.testing.assert_allclose(np.hypot(*(corners - pose[:2]).T), robot.wheel_distance_m)
    with pytest.raises(ValueError, match="outline"):
        plotting.plot_paths(plan, robot, outline="square")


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


def test_speed_accel_rotating_limits_only_for_what_they_bind(robot, rotating):
    full = fake_plan(robot, rotating, constraints="full")
    cones = fake_plan(robot, rotating, constraints="cones")
    fig = plotting.plot_speed_accel({"full": full, "cones": cones}, robot)
    ax_v, ax_a = fig.axes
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
        assert len([ln for ln in ax.lines if (ln.get_gid() or "").startswith("wheel")]) == 3
    assert sorted(ln.get_ydata()[0] for ln in by_gid(ax_e, "limit")) == [-12.0, 12.0]
    # voltages held as steps on the control intervals
    (e1,) = by_gid(ax_e, "wheel 1")
    assert e1.get_drawstyle() == "steps-post"
    np.testing.assert_allclose(e1.get_xdata(), plan.times_s)
    np.testing.assert_allclose(e1.get_ydata()[:-1], plan.voltages_V[:, 0])
    (t3,) = by_gid(ax_t, "wheel 3")
    np.testing.assert_allclose(t3.get_ydata(), plan.traction_N[:, 2])
    (w2,) = by_gid(ax_w, "wheel 2")
    np.testing.assert_allclose(w2.get_ydata(), plan.states[:, 4])
    assert "optimal (full)" in fig.get_suptitle()
    all_labels_have_units(fig)


def test_actuators_of_a_kinematic_motion_by_inverse_dynamics(robot, rotating, plan):
    h = plotting.actuator_histories(rotating, robot, n=241)
    assert not h["voltage_steps"]
    np.testing.assert_allclose(h["voltages_V"], plan.voltages_on_grid_V, atol=1e-9)
    np.testing.assert_allclose(h["wheel_speeds_rad_s"], plan.states[:, 3:], atol=1e-12)
    with pytest.raises(ValueError, match="robot"):
        plotting.actuator_histories(rotating)


# ------------------------------------------------------------------------ bench plot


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


def test_write_cone_plots_through_the_cli(tmp_path, capsys):
    # omniplan cones MODEL --plot DIR calls write_cone_plots(robot, DIR)
    assert main(["cones", str(MODEL), "--plot", str(tmp_path / "cones"), "--json"]) == 0
    paths = [Path(p) for p in json.loads(capsys.readouterr().out)["plots"]]
    assert [p.name for p in paths] == [f"{c}_cone_{v}.png" for c in MAKERS for v in ("3d", "views")]
    for p in paths:
        assert p.parent == tmp_path / "cones"
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_write_solution_plots_adds_the_plan_only_figures(table3, plan, tmp_path):
    motions = {"cubic": baseline_motion(table3), "cubic at the cones' limits": cubic_at_limits(table3),
               "optimal (full)": plan}
    paths = plotting.write_solution_plots(table3, motions, tmp_path)
    assert [p.name for p in paths] == ["path.png", "speed_accel.png", "cones.png", "actuators_optimal_full.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)
    only_kinematic = plotting.write_solution_plots(table3, {"cubic": motions["cubic"]}, tmp_path / "k")
    assert len(only_kinematic) == 3


def test_animation_gif(robot, table3, plan, tmp_path):
    from PIL import Image

    path = plotting.animate_motions({"cubic": baseline_motion(table3), "optimal": plan}, robot,
                                    tmp_path / "m.gif", frames=6, dpi=40)
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert im.n_frames == 6


# ---------------------------------------------------------------------- no pyplot, no GUI


def imported_modules(path):
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
    return names


def test_only_plotting_modules_import_matplotlib_and_never_pyplot():
    pkg = ROOT / "planner"
    assert "matplotlib.figure" in imported_modules(pkg / "plotting.py")
    for f in pkg.glob("*.py"):
        mods = imported_modules(f)
        assert not any("pyplot" in m for m in mods), f"{f.name} imports pyplot"
        if "plot" not in f.stem:  # the model, cones, planner and checks do not need matplotlib
            assert not any(m.split(".")[0] == "matplotlib" for m in mods), f"{f.name} imports matplotlib"
    code = ("import sys, matplotlib; matplotlib.use('Agg'); from planner import plotting, load_robot; "
            f"r = load_robot({str(MODEL)!r}); plotting.plot_cone_3d(plotting.velocity_cone(r), r); "
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
