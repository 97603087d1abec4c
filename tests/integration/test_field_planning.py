"""Planning on a field, checked independently of the optimizer: a stop waypoint splits a move into
two separate moves, obstacle clearance and keep-in re-computed with shapely on a second integrator's
re-simulation, segment limits from the returned states, and the up-front infeasibility checks."""

import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from planner.check.resimulate import resimulate_ramps, resimulate_voltages
from planner.cli.main import main
from planner.errors import InfeasibleProblem
from planner.field.baseline import SegmentedMotion
from planner.field.problem_baseline import cubic_at_limits
from planner.ocp.models import FULL, RampModel
from planner.ocp.transcription import Collocation
from planner.problem.frozen import BoundaryState, load_problem, load_robot
from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn, PointAt, Segment, Waypoint
from planner.robot.model import HEADING, POSITION, TWIST, to_world
from planner.solve.api import solve
from tests._loads import traction_caps
from tests.conftest import ROOT

REST = (0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def ssl4(table3):
    robot = load_robot(ROOT / "models" / "ssl_4wheel.yaml")
    return table3.replace(robot=robot, name="field test", baseline=table3.baseline)


def _move(base, start, goal, layout=None, v_start=REST, v_goal=REST):
    return base.replace(start=BoundaryState(pose=start, velocity=v_start),
                        goal=BoundaryState(pose=goal, velocity=v_goal), field_layout=layout or FieldLayout())


def _independent_resim(result, problem):
    """The plan's voltages (held, or ramped from its start voltages) through the CVODES integrator
    (the planner's check uses scipy); the problems here start at rest."""
    x0 = np.concatenate([problem.start.pose, np.zeros(3)])
    c = result.controls
    if c.continuous:
        integrator = RampModel(problem.robot, FULL).integrator("cvodes")
        return resimulate_ramps(problem.robot, np.concatenate([x0, c.node_voltages_V[0]]), c.times_s, c.values,
                                25, integrator)
    return resimulate_voltages(problem.robot, x0, result.times_s, result.voltages_V, 25, "cvodes")


@pytest.mark.slow
def test_stop_waypoint_splits_the_move_into_two(table3):
    """At a stop waypoint with a fixed heading the state is fixed: with held voltages (no voltage
    state carried across the waypoint) the plan is two independent moves.

    The moves are one straight move translated, so that each has one optimum: with the waypoint at
    (0.6, 0.4) m and the goal at (1.2, -0.1) m the first move has two local optima (1.5867 and
    1.6196 s on 20 intervals), and which one a single start reaches depends on the linear
    solver's rounding (measured: MUMPS and omniplan's LDL reach different ones)."""
    w = Waypoint(x_m=0.6, y_m=0.0, phi_rad=0.0, stop=True)
    table3 = table3.with_settings(control="hold")
    p = _move(table3, (0.0, 0.0, 0.0), (1.2, 0.0, 0.0), FieldLayout(waypoints=(w,)))
    r = solve(p, method=Collocation(40, 3), starts=1, refine=False)
    assert r.verified, r.describe()
    n1, n2 = r.solver.phase_intervals
    first = solve(_move(table3, (0.0, 0.0, 0.0), (0.6, 0.0, 0.0)), method=Collocation(n1, 3), starts=1, refine=False)
    second = solve(_move(table3, (0.6, 0.0, 0.0), (1.2, 0.0, 0.0)), method=Collocation(n2, 3), starts=1,
                   refine=False)
    assert r.duration_s == pytest.approx(first.duration_s + second.duration_s, rel=1e-4)
    assert r.waypoint_times_s[0] == pytest.approx(first.duration_s, rel=1e-4)
    # the re-simulated state at the waypoint's time: at rest there
    k = int(np.argmin(np.abs(r.t_s - r.waypoint_times_s[0])))
    assert np.hypot(*(r.states[k, POSITION] - [0.6, 0.0])) < 2e-3 and np.abs(r.states[k, TWIST]).max() < 5e-3
    assert [s.index for s in r.segments] == [0, 1]
    assert sum(s.duration_s for s in r.segments) == pytest.approx(r.duration_s)


@pytest.mark.slow
def test_circle_in_the_way_is_passed_with_clearance(ssl4):
    R = ssl4.robot.footprint_radius_m
    free = _move(ssl4, (-1.0, 0.0, 0.0), (1.0, 0.05, 0.0))
    blocked = free.replace(field_layout=FieldLayout(obstacles=(CircleObstacle(center=(0.0, 0.0), radius_m=0.2),)))
    r0 = solve(free, method=Collocation(40, 3), starts=1, refine=False)
    r = solve(blocked, method=Collocation(40, 3), refine=False)
    assert r.verified, r.describe()
    assert r.solver.starts_tried >= 2          # both ways around were tried
    assert r.duration_s > r0.duration_s         # the detour costs time
    sim = _independent_resim(r, blocked)
    disc = Point(0.0, 0.0).buffer(0.2, 256)
    clearance = np.array([disc.distance(Point(x, y)) - R for x, y in sim.states[:, POSITION]])
    assert clearance.min() >= -1e-3 and r.check.min_clearance_m == pytest.approx(clearance.min(), abs=2e-4)
    assert np.hypot(*(sim.states[-1, POSITION] - [1.0, 0.05])) < 2e-3


@pytest.mark.slow
def test_lane_keep_in_and_segment_speed(ssl4):
    R = ssl4.robot.footprint_radius_m
    lane = ((-1.4, -0.3), (1.4, -0.3), (1.4, 0.3), (-1.4, 0.3))
    layout = FieldLayout(waypoints=(Waypoint(x_m=0.0, y_m=0.1),), keep_in=KeepIn(vertices=lane),
                         segments=(Segment(index=1, max_speed_m_s=0.6),))
    p = _move(ssl4, (-1.2, -0.1, 0.0), (1.2, 0.1, 0.0), layout)
    r = solve(p, method=Collocation(40, 3), starts=1, refine=False)
    assert r.verified, r.describe()
    inner = Polygon(lane).buffer(-R, join_style="mitre")
    sim = _independent_resim(r, p)
    outside = [inner.exterior.distance(Point(x, y)) for x, y in sim.states[:, POSITION]
               if not inner.covers(Point(x, y))]
    assert max(outside, default=0.0) < 1e-3
    seg = r.segment_of(r.t_s)
    v = to_world(r.states[:, HEADING], r.states[:, TWIST])
    speed = np.hypot(v[:, 0], v[:, 1])
    assert speed[seg == 1].max() <= 0.6 * 1.005
    assert speed[seg == 0].max() > 0.6          # the limit is the segment's only


def test_point_at_segment(table3):
    target = (0.0, 1.0)
    layout = FieldLayout(waypoints=(Waypoint(x_m=0.0, y_m=-0.5),),
                         segments=(Segment(index=1, point_at=PointAt(x_m=0.0, y_m=1.0,
                                                                     tolerance_rad=math.radians(5))),))
    p = _move(table3, (-1.0, -0.5, 0.0), (1.0, -0.5, math.nan), layout)
    p = p.replace(goal=BoundaryState(pose=(1.0, -0.5, math.nan), velocity=REST, phi_free=True))
    r = solve(p, method=Collocation(40, 3), starts=1, refine=False)
    assert r.verified, r.describe()
    seg = r.segment_of(r.t_s)
    X = r.states[seg == 1]
    bearing = np.arctan2(target[1] - X[:, 1], target[0] - X[:, 0])
    off = np.abs((bearing - X[:, HEADING] + np.pi) % (2 * np.pi) - np.pi)
    assert np.degrees(off.max()) <= 5.0 + 0.3


def test_infeasible_field_is_rejected_before_any_solve(ssl4, tmp_path):
    ob = CircleObstacle(center=(0.0, 0.0), radius_m=0.2)
    inside = _move(ssl4, (-1.0, 0.0, 0.0), (1.0, 0.0, 0.0),
                   FieldLayout(waypoints=(Waypoint(x_m=0.05, y_m=0.25),), obstacles=(ob,)))
    with pytest.raises(InfeasibleProblem, match=r"waypoints\[0\]"):
        solve(inside)
    too_fast = _move(ssl4, (-1.0, 0.0, 0.0), (1.0, 0.0, 0.0),
                     FieldLayout(waypoints=(Waypoint(x_m=0.0, y_m=0.5, speed_m_s=9.0, heading_rad=0.0),)))
    with pytest.raises(InfeasibleProblem, match="waypoints\\[0\\] velocity lies outside the Velocity Cone"):
        solve(too_fast)
    f = tmp_path / "walled.yaml"
    f.write_text(f"name: walled\nrobot: {ROOT / 'models' / 'ssl_4wheel.yaml'}\n"
                 "start: {x: -1.0, y: 0.0}\ngoal: {x: 1.0, y: 0.0}\n"
                 "keep_in: {polygon: [[-1.5, -0.6], [1.5, -0.6], [1.5, 0.6], [-1.5, 0.6]]}\n"
                 "obstacles:\n  - {polygon: [[-0.1, -0.7], [0.1, -0.7], [0.1, 0.7], [-0.1, 0.7]]}\n")
    assert main(["solve", str(f)]) == 3


def test_cubic_baseline_stops_at_every_waypoint(table3):
    ws = (Waypoint(x_m=0.5, y_m=0.5, phi_rad=0.3), Waypoint(x_m=1.0, y_m=0.0))
    p = _move(table3, (0.0, 0.0, 0.0), (1.5, 0.5, 0.0), FieldLayout(waypoints=ws))
    c = cubic_at_limits(p)
    assert isinstance(c, SegmentedMotion) and len(c.parts) == 3
    s = c.sample(c.phase_times_s)
    assert np.allclose(s.pose[1:3, :2], [[0.5, 0.5], [1.0, 0.0]]) and np.allclose(s.velocity[1:3], 0.0)
    # each part is the eq. (33) cubic of that segment alone, computed through the no-waypoint path
    alone = [_move(table3, (0.0, 0.0, 0.0), (0.5, 0.5, 0.3)), _move(table3, (0.5, 0.5, 0.3), (1.0, 0.0, 0.3)),
             _move(table3, (1.0, 0.0, 0.3), (1.5, 0.5, 0.0))]
    assert c.duration_s == pytest.approx(sum(cubic_at_limits(a).duration_s for a in alone), rel=1e-9)


@pytest.mark.slow
def test_field_problem_files_solve_and_report(tmp_path):
    p = load_problem(ROOT / "problems" / "field_stop_and_turn.yaml")
    r = solve(p, method=Collocation(p.settings.intervals, 3), starts=1, refine=False)
    assert r.verified, r.describe()
    s = r.summary()
    assert len(s["waypoint_times_s"]) == len(p.field_layout.waypoints) and s["segments"][0]["start_s"] == 0.0
    assert np.all(np.diff(s["waypoint_times_s"]) > 0)


def test_tightened_clearance_pushes_out_the_clipped_interval_and_its_neighbours():
    """Four intervals of three check points; in interval 2 the footprint clips the disc by 1 mm: that
    interval and its neighbours get the factor ``(1 + (m - c) / rho)^2`` on the rows' lower bound,
    interval 0 none; a polygon-free layout has no polygon factors; no clip, no factors."""
    from types import SimpleNamespace

    from planner.solve.backoff import tightened_clearance

    R, m, r = 0.09, 0.003, 0.2
    disc = CircleObstacle(center=(0.0, 0.0), radius_m=r)
    far = [(-3.0, 1.0), (-2.5, 1.0), (-2.0, 1.0)]
    xy = np.array(far * 2 + [(-1.0, 1.0), (0.0, r + R - 1e-3), (1.0, 1.0)] + far, float)
    job = SimpleNamespace(layout=FieldLayout(obstacles=(disc,)), robot=SimpleNamespace(footprint_radius_m=R),
                          options=SimpleNamespace(obstacle_margin_m=m))
    att = SimpleNamespace(intervals=4, interval_scale={"obstacle_circle": np.array([1.0, 1.0, 1.0, 2.0])},
                          sim=SimpleNamespace(states=np.column_stack([xy, np.zeros((12, 4))])))
    out = tightened_clearance(job, att)
    f = (1.0 + (m + 1e-3) / (r + R + m)) ** 2
    assert set(out) == {"obstacle_circle"}
    np.testing.assert_allclose(out["obstacle_circle"], [1.0, f, f, 2.0 * f], rtol=1e-12)
    clear = att.sim.states.copy()
    clear[7, 1] += 2e-3
    assert tightened_clearance(job, SimpleNamespace(intervals=4, interval_scale=None,
                                                    sim=SimpleNamespace(states=clear))) == {}


@pytest.mark.slow
def test_a_plan_that_clipped_a_circle_between_points_is_backed_off_to_clearance(ssl4):
    """The field benchmark's circles moved (a layout not in ``problems/``): the footprint clipped a
    circle by 1.26 mm between the collocation points and the plan was returned unverified; the
    obstacle rows pushed out where it clipped give a verified plan, clear of every circle on an
    independent re-simulation (CVODES, shapely)."""
    base = load_problem(ROOT / "problems" / "field_benchmark.yaml")
    circles = ((-1.866, -0.2114, 0.2), (-0.8345, -0.1828, 0.25), (0.9395, 0.0386, 0.15),
               (2.1161, 0.1641, 0.2), (0.0753, 0.876, 0.18))
    layout = FieldLayout(obstacles=tuple(CircleObstacle(center=(x, y), radius_m=r) for x, y, r in circles),
                         waypoints=base.field_layout.waypoints, keep_in=base.field_layout.keep_in)
    p = base.replace(field_layout=layout, name="moved circles")
    r = solve(p)
    assert r.verified, r.describe()
    assert r.check.min_clearance_m > 0.0
    sim = _independent_resim(r, p)
    R = p.robot.footprint_radius_m
    gap = min(Point(x, y).buffer(rad, 256).distance(Point(px, py)) - R
              for x, y, rad in circles for px, py in sim.states[:, POSITION])
    assert gap > 0.0 and r.check.min_clearance_m == pytest.approx(gap, abs=2e-4)


@pytest.mark.slow
def test_traction_still_crossed_after_the_back_off_is_fixed_on_a_finer_mesh(ssl4):
    """A layout not in ``problems/`` (waypoints in the gaps between two circles and the keep-in edge),
    on the problem's 40 intervals without refinement. The default pipeline backs the traction off on
    40 intervals and is verified, and an independent re-simulation (CVODES) keeps every wheel's
    traction within 0.5 % of its limit (``mu N_i``, each wheel's static load, from tests/_loads.py).
    The finer-mesh step, given the first (unverified: the traction crossed between points) 40-interval
    attempt directly, re-solves on 80 intervals, backs that off in its turn and is verified."""
    base = load_problem(ROOT / "problems" / "field_benchmark.yaml")
    layout = FieldLayout(obstacles=(CircleObstacle(center=(-0.2235, 0.3287), radius_m=0.4026),
                                    CircleObstacle(center=(1.3531, 0.1785), radius_m=0.4781)),
                         waypoints=(Waypoint(x_m=-0.2235, y_m=0.8656), Waypoint(x_m=1.3531, y_m=0.8283)),
                         keep_in=KeepIn(vertices=((-3.0, -1.0), (3.0, -1.0), (3.0, 1.0), (-3.0, 1.0))))
    rest = (0.0, 0.0, 0.0)
    p = base.replace(field_layout=layout, name="squeeze",
                     start=BoundaryState(pose=(-2.6, -0.0269, 0.0), velocity=rest, phi_free=False),
                     goal=BoundaryState(pose=(2.6, -0.1413, 0.0), velocity=rest, phi_free=False))
    p = p.with_settings(refine=False, starts=1)
    r = solve(p)
    assert r.verified, r.describe()
    assert any("back-off" in n for n in r.notes)
    sim = _independent_resim(r, p)
    assert (np.abs(sim.traction_N) / traction_caps(p.robot)).max() <= 1.005
    # the finer-mesh step on its own
    from planner.solve.backoff import _finer_for_goal
    from planner.solve.compiled import Job, Planner

    job = Job(Planner.for_problem(p), p)
    method = job.phased(Collocation(p.settings.intervals, p.settings.degree, p.settings.scheme))
    first = job.attempt(method, job.first_motion().duration_s)
    assert first.success and not first.check.verified and first.check.limits["traction"].ratio > 1.005
    finer = _finer_for_goal(job, first, method)
    assert finer is not first and finer.intervals == 2 * first.intervals and finer.check.verified
    assert any(f"re-solved on {finer.intervals} intervals" in n for n in job.log.notes)
