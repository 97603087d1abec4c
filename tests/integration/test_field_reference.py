"""The planner's field durations against an independent solver (:mod:`planner.runs.field_reference`:
direct multiple shooting with RK4, limits at every RK4 step, polygons through separating lines),
on layouts built here (not in ``problems/``), and that solver's own integration against scipy."""

import numpy as np
import pytest

from planner.problem.frozen import BoundaryState, load_robot
from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn, PolygonObstacle, Waypoint
from planner.runs.field_reference import reference_extrapolated, reference_solve
from planner.runs.reference_shooting import _rk4_interval
from planner.solve.api import solve
from planner.solve.options import SolverOptions
from tests.conftest import ROOT

REST = (0.0, 0.0, 0.0)


def _field(base, robot_file, start, goal, layout):
    robot = load_robot(ROOT / "models" / robot_file)
    return base.replace(robot=robot, name="reference test", start=BoundaryState(pose=start, velocity=REST),
                        goal=BoundaryState(pose=goal, velocity=REST), field_layout=layout)


def _agrees_with_reference(p):
    """The planner's default plan of ``p`` is verified and within 0.5 % of the reference's limit
    (30 and 60 intervals per segment, the planner's obstacle margin), which clears the obstacles
    by that margin and shortens as its mesh refines (the ramp parametrization converges from above)."""
    plan = solve(p)
    assert plan.verified
    margin = SolverOptions().obstacle_margin_m
    refs, limit = reference_extrapolated(p, plan, meshes=(30, 60), obstacle_margin_m=margin)
    assert all(r.converged for r in refs)
    assert refs[1].min_clearance_m >= margin - 1e-6
    assert refs[1].duration_s < refs[0].duration_s
    assert abs(plan.duration_s / limit - 1.0) < 5e-3


@pytest.mark.slow
def test_rk4_interval_matches_scipy_on_a_voltage_ramp(robot):
    """The reference's integration of one 40 ms interval under a ramp, against scipy's DOP853 on 25 us
    holds of the same ramp: within 1e-6 with 16 RK4 steps, and fourth order (8 -> 16 steps: > 8x)."""
    import casadi as ca

    x0 = np.array([0.1, -0.2, 0.3, 0.8, -0.4, 1.5])
    e0, e1, h = np.array([10.0, -5.0, 20.0]), np.array([-8.0, 12.0, 3.0]), 0.04
    fine = np.linspace(0.0, h, 1601)
    mids = 0.5 * (fine[:-1] + fine[1:]) / h
    end = robot.simulate(x0, fine, e0[None, :] + (e1 - e0)[None, :] * mids[:, None])[1][-1]
    err = {n: np.max(np.abs(np.asarray(_rk4_interval(robot.dynamics, ca.DM(x0), ca.DM(e0), ca.DM(e1), h, n)[-1][0])
                            .ravel() - end)) for n in (8, 16)}
    assert err[16] < 1e-6
    assert err[8] / err[16] > 8.0


@pytest.mark.slow
def test_planner_agrees_with_the_reference_past_circles_through_a_waypoint(table3):
    """Paper robot, two circles near the straight legs, one waypoint: the planner's verified duration
    equals the reference's extrapolated limit (same obstacle margin) within 0.5 %, and the reference
    plan keeps its clearance."""
    layout = FieldLayout(waypoints=(Waypoint(x_m=0.0, y_m=0.6),),
                         obstacles=(CircleObstacle(center=(-0.7, 0.15), radius_m=0.2),
                                    CircleObstacle(center=(0.8, 0.1), radius_m=0.15)),
                         keep_in=KeepIn(vertices=((-2.0, -1.2), (2.0, -1.2), (2.0, 1.2), (-2.0, 1.2))))
    p = _field(table3, "ou_phase6.yaml", (-1.5, -0.3, 0.0), (1.5, -0.2, 0.5), layout)
    _agrees_with_reference(p)


@pytest.mark.slow
def test_planner_agrees_with_the_reference_past_a_polygon(table3):
    """Four-wheel robot, a triangle in the way: the reference's separating-line formulation (not the
    planner's per-edge rows) gives the planner's duration within 0.5 %, clearing the triangle."""
    tri = PolygonObstacle(vertices=((-0.3, -0.35), (0.35, 0.0), (-0.2, 0.4)))
    box = KeepIn(vertices=((-2.0, -1.5), (2.0, -1.5), (2.0, 1.5), (-2.0, 1.5)))
    layout = FieldLayout(obstacles=(tri,), keep_in=box)
    p = _field(table3, "ssl_4wheel.yaml", (-1.5, 0.1, 0.0), (1.5, 0.0, 0.0), layout)
    _agrees_with_reference(p)


@pytest.mark.slow
def test_reference_from_straight_lines_is_a_feasible_motion(table3, robot):
    """Without the planner's guess (a straight line through a circle) the reference converges, and its
    own plan re-simulated by scipy (its ramped node voltages on 1 ms holds) reaches the goal, keeps
    the voltages and the wheel speeds, clears the circle within 1 mm and bulges over the traction
    limit between its RK4 points by a few percent at most."""
    layout = FieldLayout(obstacles=(CircleObstacle(center=(0.0, 0.05), radius_m=0.25),))
    p = _field(table3, "ou_phase6.yaml", (-1.2, 0.0, 0.0), (1.2, 0.0, 0.0), layout)
    ref = reference_solve(p, None, intervals=40)
    assert ref.converged and ref.min_clearance_m >= -1e-6
    fine = np.linspace(0.0, ref.duration_s, 40 * 30 + 1)
    mids = 0.5 * (fine[:-1] + fine[1:])
    E = np.column_stack([np.interp(mids, ref.t_s, ref.voltages_V[:, i]) for i in range(robot.wheel_count)])
    S = robot.simulate(ref.states[0], fine, E)[1]
    assert np.abs(S[-1] - np.array([1.2, 0.0, 0.0, 0.0, 0.0, 0.0])).max() < 2e-3
    assert np.abs(E).max() <= robot.voltage_max_V * (1 + 1e-6)
    assert np.abs(robot.wheel_speeds(S[:, 3:])).max() <= robot.wheel_speed_limit_rad_s * 1.005
    assert (np.hypot(S[:, 0], S[:, 1] - 0.05) - 0.25 - robot.footprint_radius_m).min() > -1e-3
    assert np.abs(robot.traction_from_controls(S[:-1], E)).max() <= robot.traction_limit_N * 1.05
