"""The time-optimal planner: figures of Table III, closed forms, and the independent check."""

import dataclasses
import math

import numpy as np
import pytest

from planner.check.resimulate import resimulate_voltages
from planner.check.verdict import verify
from planner.cones.bounds import bang_coast_bang_time, point_mass_lower_bound
from planner.cones.cones import no_slip_cone, velocity_cone
from planner.errors import InfeasibleProblem
from planner.field.problem_baseline import cubic_at_limits
from planner.ocp.models import CONES, FULL, NO_SLIP_OFF, constraint_set
from planner.ocp.transcription import Collocation
from planner.problem.frozen import BoundaryState, Margins
from planner.result import Status
from planner.robot.model import to_body
from planner.solve.api import SolverOptions, relaxation_lower_bound, solve

COARSE = Collocation(40, 3, "radau")


@pytest.fixture(scope="module")
def full40(table3):
    """Held voltages: these tests re-simulate ``voltages_V`` held per interval (ramps: test_ramp.py)."""
    return solve(table3.with_settings(control="hold"), method=COARSE, starts=1, refine=False)


def test_constraint_sets_are_named_objects():
    assert constraint_set("full") is FULL and constraint_set("cones") is CONES
    assert FULL.checked_limits == ("voltage", "traction", "wheel_speed")
    assert NO_SLIP_OFF.checked_limits == ("voltage", "wheel_speed")
    with pytest.raises(ValueError, match="unknown constraint set"):
        constraint_set("fastest")


def test_relaxation_bound_table3(table3):
    assert relaxation_lower_bound(table3) == pytest.approx(3.66, abs=0.005)


def test_bang_coast_bang_closed_forms():
    assert bang_coast_bang_time(1.0, 0, 0, 10.0, 1.0) == pytest.approx(2.0)       # triangle: 2 sqrt(D/A)
    assert bang_coast_bang_time(1.0, 0, 0, 0.5, 1.0) == pytest.approx(2.5)        # D/V + V/A
    # a brute-force check: the time of a sampled bang-coast-bang profile integrates to D
    T = bang_coast_bang_time(3.0, 0.2, 0.4, 1.0, 0.8)
    t1, t3 = (1.0 - 0.2) / 0.8, (1.0 - 0.4) / 0.8
    D = (0.2 + 1.0) / 2 * t1 + (1.0 + 0.4) / 2 * t3 + 1.0 * (T - t1 - t3)
    assert D == pytest.approx(3.0)
    assert point_mass_lower_bound([0, 0], [0, 0], [1, 0], [0, 0], 10.0, 1.0) == pytest.approx(2.0)


@pytest.mark.slow
def test_table3_cones_16_facets(table3):
    r = solve(table3.with_settings(constraints="cones"), method=COARSE, starts=1, refine=True)
    assert r.verified
    assert r.duration_s == pytest.approx(4.61, abs=0.01)
    # never above the cubic whose limits are the polygons' inradii (that cubic is feasible for `cones`)
    c = np.cos(np.pi / 16)
    cubic = cubic_at_limits(table3, c * velocity_cone(table3.robot).translational_max,
                            c * no_slip_cone(table3.robot).translational_max)
    assert r.duration_s < cubic.duration_s


@pytest.mark.slow
def test_cones_approach_457_as_facets_grow(table3):
    r = solve(table3.with_settings(constraints="cones", facets=128), method=COARSE, starts=1, refine=True)
    assert r.verified
    assert r.duration_s == pytest.approx(4.57, abs=0.01)


@pytest.mark.slow
def test_cones_straight_rest_to_rest_is_bang_coast_bang(table3):
    """Along a facet normal of the polygons (x axis), the cones optimum is the 1-D closed form."""
    robot = table3.robot
    p = table3.replace(start=BoundaryState((0.0, 0.0, 0.3), (0.0, 0.0, 0.0)),
                       goal=BoundaryState((2.0, 0.0, 0.3), (0.0, 0.0, 0.0)))
    p = p.with_settings(constraints="cones")
    r = solve(p, method=Collocation(30, 3), starts=1, refine=True)
    c = np.cos(np.pi / 16)
    V = c * velocity_cone(robot).translational_max
    A = c * no_slip_cone(robot).translational_max
    assert r.duration_s == pytest.approx(bang_coast_bang_time(2.0, 0, 0, V, A), rel=2e-3)


def test_full_table3_coarse_mesh(full40, table3):
    r = full40
    assert r.verified and r.status is Status.VERIFIED
    assert r.check.max_voltage_ratio <= 1.005
    assert r.check.max_traction_ratio <= 1.005
    assert r.check.max_wheel_speed_ratio <= 1.005
    # faster than the cubics, never below the relaxation bound
    assert relaxation_lower_bound(table3) < r.duration_s < cubic_at_limits(table3).duration_s
    # the check grid is at least 10x finer than the collocation points
    assert r.check.grid_points >= 10 * r.intervals * (r.degree + 1)


@pytest.mark.slow
def test_full_table3_default_run(table3):
    """The user's run: multi-start, race, refinement to 0.5 %; at most 4.10 s, rotating on the way."""
    r = solve(table3)
    assert r.verified
    assert r.duration_s <= 4.10
    assert r.duration_s > relaxation_lower_bound(table3)
    assert r.mesh_change < 0.005
    assert r.starts_converged >= 1 and len(r.solver.start_durations_s) >= 1
    assert np.abs(r.states[:, 2]).max() > 0.3  # it turns a fast direction of the hexagon along the path


def test_two_transcriptions_agree(table3):
    """Radau and Legendre points on the same mesh give the same duration within the mesh tolerance."""
    rr = solve(table3.with_settings(constraints="cones"), method=Collocation(40, 3, "radau"), starts=1, refine=False)
    rl = solve(table3.with_settings(constraints="cones"), method=Collocation(40, 3, "legendre"), starts=1,
               refine=False)
    assert rr.verified and rl.verified
    assert rl.duration_s == pytest.approx(rr.duration_s, rel=0.005)


def test_check_fails_on_corrupted_plan(full40, table3):
    """Voltages scaled by 1.2: the independent check must reject the plan."""
    r = full40
    robot = table3.robot
    x0 = np.concatenate([table3.start.pose, to_body(table3.start.pose[2], table3.start.velocity)])
    sim = resimulate_voltages(robot, x0, r.times_s, 1.2 * r.voltages_V, 41)
    v = verify(robot, sim, table3.goal.pose, table3.goal.velocity, False, FULL.checked_limits)
    assert not v.verified
    assert v.max_voltage_ratio == pytest.approx(1.2 * r.check.max_voltage_ratio, rel=1e-9)
    assert any("voltage" in s for s in v.reasons) and any("goal" in s for s in v.reasons)
    # and the same check passes the uncorrupted plan
    sim = resimulate_voltages(robot, x0, r.times_s, r.voltages_V, 41)
    assert verify(robot, sim, table3.goal.pose, table3.goal.velocity, False, FULL.checked_limits).verified


def test_resimulation_obeys_newtons_law(full40, table3):
    """The check's traction equals M a_world rotated back, with a_world from finite differences."""
    r, robot = full40, table3.robot
    s = r.samples()
    k = slice(0, 41)  # the first interval's grid (no duplicated times inside it)
    a_fd = np.gradient(s.velocity[k], s.t[k], axis=0)[2:-2]
    T_fd = robot.traction_from_world(s.pose[k, 2][2:-2], a_fd)
    np.testing.assert_allclose(r.traction_N[k][2:-2], T_fd, atol=2e-3 * robot.traction_limit_N)


def test_margins_keep_reserve(table3):
    m = Margins(voltage=0.1, friction=0.1, wheel_speed=0.1)
    r = solve(table3.with_settings(margins=m), method=COARSE, starts=1, refine=False)
    assert r.verified
    assert r.check.max_voltage_ratio <= 0.9 + 1e-9
    assert r.check.max_traction_ratio <= 0.905
    assert r.check.max_wheel_speed_ratio <= 0.905


def test_no_slip_off_is_faster_and_slips(full40, table3):
    r = solve(table3.with_settings(constraints="no_slip_off"), method=COARSE, starts=1, refine=False)
    assert r.verified
    assert r.duration_s < full40.duration_s
    assert r.check.max_traction_ratio > 1.05


def test_free_goal_heading(table3):
    g = dataclasses.replace(table3.goal, pose=(table3.goal.pose[0], table3.goal.pose[1], math.nan), phi_free=True)
    fixed = solve(table3.with_settings(constraints="cones"), method=COARSE, starts=1, refine=False)
    free = solve(table3.replace(goal=g).with_settings(constraints="cones"), method=COARSE, starts=1, refine=False)
    assert free.verified
    assert free.duration_s <= fixed.duration_s + 1e-6


def test_field_bounds_are_respected(table3):
    """Start and goal velocities pointing up make the free path bulge; a field wall flattens it."""
    p = table3.replace(start=BoundaryState((0.0, 0.0, 0.0), (0.0, 0.5, 0.0)),
                       goal=BoundaryState((2.0, 0.0, 0.0), (0.0, -0.5, 0.0))).with_settings(constraints="cones")
    free = solve(p, method=COARSE, starts=1, refine=False)
    assert free.states[:, 1].max() > 0.3
    walled = solve(p.replace(field=((-1.0, 3.0), (-1.0, 0.15))), method=COARSE, starts=1, refine=False)
    assert walled.verified
    assert walled.check.field_violation_m < 1e-3
    assert walled.states[:, 1].max() <= 0.15 + 1e-3
    assert walled.duration_s > free.duration_s
    # the check measures the free path against the same wall and finds it outside
    assert free.states[:, 1].max() - 0.15 > 0.1


def test_boundary_velocity_outside_the_cone_is_infeasible(table3):
    fast = BoundaryState(table3.start.pose, (1.5, 0.0, 0.0))
    with pytest.raises(InfeasibleProblem, match="start velocity lies outside") as exc:
        solve(table3.replace(start=fast), method=COARSE, starts=1, refine=False)
    assert exc.value.details["ratio"] > 1


def test_zero_motion_has_zero_duration(table3):
    still = BoundaryState((0.5, 0.5, 1.0), (0.0, 0.0, 0.0))
    r = solve(table3.replace(start=still, goal=still))
    assert r.verified and r.duration_s == 0.0


def test_solver_options_are_their_own_object():
    o = SolverOptions(max_iter=7, print_level=0)
    assert o.ipopt()["ipopt"]["max_iter"] == 7


@pytest.mark.slow
def test_warm_started_resolve_matches_a_cold_solve(full40, table3):
    """Re-planning from a previous plan (same mesh, new goal) reaches the same optimum as from the cubic."""
    g = table3.goal
    moved = table3.replace(goal=BoundaryState((g.pose[0] - 0.2, g.pose[1] + 0.1, g.pose[2]), g.velocity))
    cold = solve(moved, method=COARSE, starts=1, refine=False)
    warm = solve(moved, method=COARSE, starts=1, refine=False, warm_start=full40)
    assert cold.verified and warm.verified
    assert "warm-started from a previous plan" in warm.notes
    assert warm.duration_s == pytest.approx(cold.duration_s, rel=5e-3)
    # and it really is the moved goal that was reached
    assert np.hypot(*(warm.states[-1, :2] - np.array(moved.goal.pose[:2]))) < 2e-3


def test_the_two_check_integrators_agree(full40, table3):
    """scipy's DOP853 and CasADi's CVODES re-simulate the same plan to the same states."""
    robot = table3.robot
    x0 = full40.states[0]
    a = resimulate_voltages(robot, x0, full40.times_s, full40.voltages_V, 41, "scipy")
    b = resimulate_voltages(robot, x0, full40.times_s, full40.voltages_V, 41, "cvodes")
    np.testing.assert_allclose(a.states, b.states, atol=1e-6)
    np.testing.assert_allclose(a.traction_N, b.traction_N, atol=1e-6)
    with pytest.raises(ValueError, match="integrator"):
        resimulate_voltages(robot, x0, full40.times_s, full40.voltages_V, 41, "euler")


@pytest.mark.slow
def test_hermite_simpson_agrees_with_radau(full40, table3):
    """The extra Hermite-Simpson transcription reaches the Radau duration within the mesh tolerance."""
    table3 = table3.with_settings(control="hold")      # as full40
    hs = solve(table3, method=Collocation(40, 1, "hermite_simpson"), starts=1, refine=False)
    assert hs.verified
    assert hs.duration_s == pytest.approx(full40.duration_s, rel=0.005)
    legendre = solve(table3, method=Collocation(40, 3, "legendre"), starts=1, refine=False)
    assert legendre.verified
    assert legendre.duration_s == pytest.approx(full40.duration_s, rel=0.005)
    with pytest.raises(ValueError, match="degree must be 1"):
        Collocation(40, 3, "hermite_simpson")
