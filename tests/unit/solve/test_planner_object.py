"""The planner's architecture: constraint objects alone, the strategy's steps alone, the Planner object,
and short verified solves for robots with 4, 5 and 6 wheels."""

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from planner.check.verification import LimitCheck
from planner.ocp.limits import (
    Boundary,
    Box,
    Constraint,
    FieldLimit,
    GoalState,
    StartState,
    TractionLimit,
    VoltageLimit,
    WheelSpeedLimit,
    Where,
)
from planner.ocp.models import FULL, constraint_set
from planner.ocp.transcription import Collocation
from planner.problem.frozen import BoundaryState, Margins
from planner.robot.model import STATE_DIM, TWIST, Wheel
from planner.solve.backoff import tightened_margins
from planner.solve.compiled import Job, Planner
from planner.solve.strategy import distinct, orientation_offsets, refine_mesh
from tests._loads import traction_caps

COARSE = Collocation(30, 3, "radau")


def n_wheel_robot(robot, angles_deg, distances_m=None, drives_deg=None):
    """The paper's robot with other wheels (same mass, motors and wheels)."""
    distances_m = distances_m or [robot.wheel_distance_m] * len(angles_deg)
    drives_deg = drives_deg or [None] * len(angles_deg)
    wheels = tuple(Wheel(a, d, dr) for a, d, dr in zip(angles_deg, distances_m, drives_deg, strict=True))
    return robot.replace(wheels=wheels, name=f"{len(wheels)}-wheel test robot")


def _eval(constraint, model, state, E):
    x = ca.SX.sym("x", STATE_DIM)
    u = ca.SX.sym("u", model.nu)
    f = ca.Function("g", [x, u], [constraint.expression(model, x, u)])
    return np.asarray(f(state, E)).ravel()


def _boundary(model, margins=None, field=None, goal=(1.0, 2.0, 0.5), v_goal=(0.1, 0.2, 0.0)):
    margins = Margins() if margins is None else margins
    return Boundary(x_start=model.boundary_state((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
                    x_goal=model.boundary_state(goal, v_goal), goal_velocity_world=np.array(v_goal),
                    margins=margins, field=field)


def _box(model, N=4, d=3):
    big = np.inf
    return Box(X_lo=np.full((STATE_DIM, N + 1), -big), X_hi=np.full((STATE_DIM, N + 1), big),
               Xc_lo=np.full((STATE_DIM, d * N), -big), Xc_hi=np.full((STATE_DIM, d * N), big),
               U_lo=np.full((model.nu, N), -big), U_hi=np.full((model.nu, N), big))


# ------------------------------------------------------------------ constraint objects alone


@pytest.mark.parametrize("angles", [(0, 240, 120), (55, 135, 225, 305), (0, 72, 144, 216, 288)])
def test_traction_and_wheel_speed_rows_are_the_physical_ratios(robot, angles):
    r = n_wheel_robot(robot, angles)
    model = FULL.model(r)
    rng = np.random.default_rng(len(angles))
    state = np.concatenate([[0.2, -0.1, 0.7], rng.uniform(-0.5, 0.5, 2), [3.0]])
    E = rng.uniform(-12, 12, r.wheel_count)
    T = r.traction_from_controls(state, E)
    np.testing.assert_allclose(_eval(TractionLimit(), model, state, E), T / traction_caps(r), rtol=1e-12)
    w = r.J @ state[3:] / r.wheel_radius_m     # r w = J v, recomputed here
    np.testing.assert_allclose(_eval(WheelSpeedLimit(), model, state, E), w / r.wheel_speed_limit_rad_s,
                               rtol=1e-12)
    lo, hi = TractionLimit().bounds(_boundary(model, Margins(friction=0.2)), r.wheel_count)
    np.testing.assert_allclose(hi, 0.8)
    np.testing.assert_allclose(lo, -0.8)


def test_voltage_limit_is_a_control_box(robot):
    model = FULL.model(robot)
    box = _box(model)
    VoltageLimit().narrow(model, box, _boundary(model, Margins(voltage=0.25)))
    np.testing.assert_allclose(box.U_hi, 0.75 * robot.voltage_max_V)
    np.testing.assert_allclose(box.U_lo, -0.75 * robot.voltage_max_V)
    assert VoltageLimit().expression(model, None, None) is None


def test_goal_with_free_heading_is_a_world_velocity_row(robot):
    model = FULL.model(robot)
    fixed, free = GoalState(False), GoalState(True)
    assert fixed.expression(model, ca.SX.sym("x", 6), None) is None
    state = np.array([1.0, 2.0, 0.9, 0.3, -0.1, 2.0])
    v_world = _eval(free, model, state, np.zeros(3))
    c, s = math.cos(0.9), math.sin(0.9)
    np.testing.assert_allclose(v_world, [c * 0.3 + s * 0.1, s * 0.3 - c * 0.1, 2.0], rtol=1e-12)
    assert free.where is Where.GOAL
    b = _boundary(model)
    box = _box(model)
    free.narrow(model, box, b)
    assert box.X_lo[0, -1] == box.X_hi[0, -1] == 1.0 and box.X_lo[1, -1] == 2.0
    assert np.isinf(box.X_hi[2, -1]) and np.isinf(box.X_hi[3, -1])      # heading and velocity left free
    box = _box(model)
    fixed.narrow(model, box, b)
    np.testing.assert_allclose(box.X_hi[:, -1], b.x_goal)


def test_start_and_field_narrow_the_box(robot):
    model = FULL.model(robot)
    b = _boundary(model, field=((-1.0, 3.0), (-0.5, 0.25)))
    box = _box(model)
    StartState().narrow(model, box, b)
    FieldLimit().narrow(model, box, b)
    np.testing.assert_allclose(box.X_lo[:, 0], b.x_start)
    assert box.X_hi[1, 3] == 0.25 and box.Xc_lo[0, 5] == -1.0 and np.isinf(box.X_hi[2, 3])


def test_constraints_are_values_and_key_the_nlp_cache(robot, table3):
    assert GoalState(True) == GoalState(True) and GoalState(True) != GoalState(False)
    assert len({GoalState(True), GoalState(True), TractionLimit()}) == 2
    planner = Planner(robot)
    job = Job(planner, table3)
    a = planner.nlp(COARSE, job.constraints)
    assert planner.nlp(COARSE, Job(planner, table3).constraints) is a        # built once
    free_goal = dataclasses.replace(table3.goal, pose=(1.8, 2.0, math.nan), phi_free=True)
    b = planner.nlp(COARSE, Job(planner, table3.replace(goal=free_goal)).constraints)
    assert b is not a and planner.owns(a) and planner.owns(b)
    assert [blk.constraint.name for blk in b.blocks][-1] == "goal"


def test_the_transcription_walks_the_list(robot, table3):
    """Rows per constraint: N wheels x constraint points x intervals; none for box constraints."""
    def rows(nlp):
        out = {}
        for blk in nlp.blocks:
            out[blk.constraint.name] = out.get(blk.constraint.name, 0) + blk.rows.stop - blk.rows.start
        return out

    planner = Planner(robot, control="hold")
    hold = table3.with_settings(control="hold")
    nlp = planner.nlp(Collocation(10, 3, "radau"), Job(planner, hold).constraints)
    assert rows(nlp) == {"wheel_speed": 3 * 3 * 10, "traction": 3 * 4 * 10}   # a state-only row skips the start
    nlp = planner.nlp(Collocation(10, 3, "legendre"), Job(planner, hold).constraints)
    assert {blk.constraint.name: blk.per_evaluation for blk in nlp.blocks} == {"wheel_speed": 3, "traction": 3}
    assert nlp.blocks[1].rows.stop - nlp.blocks[1].rows.start == 3 * 5 * 10   # Legendre adds the end point
    # ramped voltages: the traction is state-only too, and the start's free voltages add the first point
    ramp = Planner(robot, control="ramp")
    nlp = ramp.nlp(Collocation(10, 3, "radau"), Job(ramp, table3).constraints)
    assert rows(nlp) == {"wheel_speed": 3 * 3 * 10 + 3, "traction": 3 * 3 * 10 + 3}


# ------------------------------------------------------------------ strategy steps alone


def test_orientation_offsets():
    assert orientation_offsets(1) == [0.0]
    assert orientation_offsets(4) == pytest.approx([0, math.pi / 6, -math.pi / 6, math.pi / 3])


class _Fake:
    def __init__(self, T, success=True):
        self.T, self.success = T, success


def test_distinct_keeps_one_attempt_per_optimum():
    got = distinct([_Fake(4.2), _Fake(4.1), _Fake(4.1 * (1 + 1e-9)), _Fake(3.0, success=False)])
    assert [a.T for a in got] == [4.1, 4.2]


def test_refine_mesh_and_tightened_margins_from_a_solve(robot, table3):
    planner = Planner(robot)
    job = Job(planner, table3)
    att = job.attempt(COARSE, job.cubic().duration_s)
    assert att.success
    alpha = refine_mesh(att, robot)
    assert alpha.sum() == pytest.approx(1.0) and COARSE.intervals < len(alpha) <= 2 * COARSE.intervals
    # a check that found traction 2 % over the limit tightens the friction margin by that excess
    over = dataclasses.replace(att.check, verified=False, limits={**att.check.limits,
                               "traction": LimitCheck(ratio=1.02, worst_t_s=0.5),
                               "wheel_speed": LimitCheck(ratio=0.9, worst_t_s=0.5)})
    fake = type("A", (), {"check": over, "margins": Margins()})()
    new = tightened_margins(job, fake)
    assert new.friction == pytest.approx(1 - 1 / 1.02 + 0.001) and new.wheel_speed == 0.0
    fine = dataclasses.replace(over, limits={**over.limits, "traction": LimitCheck(ratio=1.0, worst_t_s=0.5)})
    assert tightened_margins(job, type("A", (), {"check": fine, "margins": Margins()})()) is None


def test_planner_refuses_another_robot(robot, table3):
    planner = Planner(robot, "cones")
    with pytest.raises(ValueError, match="differ"):
        planner.solve(table3)
    assert constraint_set(FULL) is FULL


# ------------------------------------------------------------------ any number of wheels


@pytest.mark.slow
@pytest.mark.parametrize("angles, distances", [
    ((55, 135, 225, 305), None),
    ((0, 72, 144, 216, 288), None),
    ((0, 60, 120, 180, 240, 300), None),
    ((0, 150, 240), (0.07, 0.09, 0.06)),
])
def test_short_verified_solve_for_n_wheels(robot, table3, angles, distances):
    r = n_wheel_robot(robot, angles, distances)
    p = table3.replace(robot=r, start=BoundaryState((0.0, 0.0, 0.0), (0.2, 0.0, 0.0)),
                       goal=BoundaryState((1.0, 0.6, 0.8), (0.0, 0.0, 0.0)))
    res = Planner.for_problem(p).solve(p, method=Collocation(24, 3, "radau"), starts=1, refine=False)
    assert res.verified, res.check.reasons
    assert res.voltages_V.shape == (24, r.wheel_count)
    assert res.traction_N.shape[1] == r.wheel_count and res.wheel_speeds_rad_s.shape[1] == r.wheel_count
    # the check's figures, recomputed here from the returned trajectory
    w = res.states[:, 3:] @ r.J.T / r.wheel_radius_m
    assert np.abs(w).max() / r.wheel_speed_limit_rad_s == pytest.approx(res.check.max_wheel_speed_ratio, rel=1e-9)
    assert (np.abs(res.traction_N) / traction_caps(r)).max() <= 1.005
    assert np.hypot(*(res.states[-1, :2] - [1.0, 0.6])) < 2e-3


class MaxOmega(Constraint):
    """The README's example of a user's limit: ``|omega| <= 3 rad/s`` at every point (state only)."""

    name, margin = "max_omega", ""
    uses_control = False

    def expression(self, model, x, u):
        return x[TWIST][2] / 3.0


@pytest.mark.slow
def test_a_users_constraint_is_a_small_class(robot, table3):
    p = table3.replace(start=BoundaryState((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
                       goal=BoundaryState((0.5, 0.3, 2.5), (0.0, 0.0, 0.0)))
    free = Planner(robot).solve(p, method=COARSE, starts=1, refine=False)
    assert free.verified and np.abs(free.states[:, 5]).max() > 4.0    # the turn wants more than 3 rad/s
    capped = Planner(robot, extra_limits=(MaxOmega(),)).solve(p, method=COARSE, starts=1, refine=False)
    assert capped.verified
    # held voltages between points: the cap holds at the points and nearly between them
    assert np.abs(capped.states[:, 5]).max() <= 3.0 * 1.01
    assert capped.duration_s > free.duration_s
