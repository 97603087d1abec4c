"""Ramped voltages (the voltage as a state, its slew rate held per interval): the model against the
EOM, convergence faster than first order, the held rows of ``trajectory.csv`` passing the check, the
slew-rate limit, and Richardson's error estimate."""

import casadi as ca
import numpy as np
import pytest

from planner.check.resimulate import resimulate_voltages
from planner.check.verdict import Tolerances, verify
from planner.io.rows import trajectory_columns, trajectory_keep, trajectory_rows
from planner.ocp.models import FULL, RampModel
from planner.ocp.transcription import Collocation
from planner.result import ControlPlan
from planner.robot.model import STATE_DIM, to_body
from planner.solve.api import solve
from planner.solve.compiled import Job, Planner
from planner.solve.strategy import duration_error_estimate

RNG = np.random.default_rng(3)


def test_ramp_model_is_the_eom_with_voltage_states(robot):
    m = RampModel(robot, FULL)
    n = robot.wheel_count
    assert m.nx == STATE_DIM + n and m.nu == n
    for _ in range(5):
        x = np.concatenate([RNG.normal(0, 1, STATE_DIM), RNG.uniform(-robot.voltage_max_V, robot.voltage_max_V, n)])
        s = RNG.normal(0, 100, n)
        xdot = np.asarray(m.dynamics(x, s)).ravel()
        assert np.allclose(xdot[:STATE_DIM], robot.state_derivative(x[:STATE_DIM], x[STATE_DIM:]), rtol=1e-12)
        assert np.allclose(xdot[STATE_DIM:], s)
    traction = [c for c in m.limits if c.name == "traction"][0]
    assert not traction.uses_control     # the voltages are in the state
    xs = ca.SX.sym("x", m.nx)
    g = ca.Function("g", [xs], [traction.expression(m, xs, ca.SX.sym("u", n))])
    x = np.concatenate([RNG.normal(0, 1, STATE_DIM), RNG.uniform(-5, 5, n)])
    T = robot.traction_from_controls(x[None, :STATE_DIM], x[None, STATE_DIM:])[0]
    assert np.allclose(np.asarray(g(x)).ravel(), T / robot.traction_limit_N, rtol=1e-10)


def _chain(problem, control):
    """Durations on 40, 80 and 160 uniform intervals, each mesh started from the previous one."""
    q = problem.with_settings(control=control)
    job = Job(Planner.for_problem(q), q)
    a = job.attempt(Collocation(40, 3), job.first_motion().duration_s)
    out = [a.T]
    for n in (80, 160):
        a = job.attempt(Collocation(n, 3), a.T, warm=a, alpha=np.full(n, 1.0 / n))
        assert a.success
        out.append(a.T)
    return out


@pytest.mark.slow
def test_ramped_voltages_converge_faster_than_held_ones(table3):
    """Halving the intervals divides the duration's change by ~2 for held voltages (first order)
    and by ~3 or more for ramped ones; the ramp is also the shorter plan on every mesh."""
    ramp, hold = _chain(table3, "ramp"), _chain(table3, "hold")
    r_ramp = (ramp[0] - ramp[1]) / (ramp[1] - ramp[2])
    r_hold = (hold[0] - hold[1]) / (hold[1] - hold[2])
    assert r_hold < 2.5 < 2.7 < r_ramp
    assert all(a < b for a, b in zip(ramp, hold, strict=True))
    assert ramp[-1] <= 4.072        # within 0.2 % of the mesh limit (about 4.064-4.07 s)


@pytest.fixture(scope="module")
def ramp_plan(table3):
    return solve(table3.with_settings(control="ramp"), method=Collocation(40, 3), starts=1, refine=False)


@pytest.mark.slow
def test_held_rows_of_a_ramp_pass_the_check(ramp_plan, table3):
    """``trajectory.csv``'s meaning: a row's voltages hold until the next row. Held at the >= 4 kHz
    rows of the check grid (each the ramp's average over the row's span), the voltages pass the
    check (scipy, from the start), follow the plan without lag and give its traction within 0.5 %."""
    r = ramp_plan
    assert r.verified and r.controls.kind == "voltage_ramp"
    rows = trajectory_rows(r)
    n = r.robot.wheel_count
    e1 = trajectory_columns(n).index("E1")
    t, E = rows[:, 0], rows[:, e1:e1 + n]
    assert np.diff(t).max() <= 0.25e-3 + 1e-12
    pose = np.asarray(table3.start.pose)
    x0 = np.concatenate([pose, to_body(pose[2], table3.start.velocity)])
    sim = resimulate_voltages(table3.robot, x0, t, E[:-1], 3, "scipy")
    g = table3.goal
    check = verify(table3.robot, sim, g.pose, g.velocity, g.phi_free, FULL.checked_limits, Tolerances())
    assert check.verified, check.reasons
    # no lag: at every row the held motion is the plan's (the ramp's value at each row's time, held,
    # lags by half a row: 0.13 mm, 0.4 mm/s)
    at_rows = np.vstack([sim.states[::3], sim.states[-1:]])
    plan = r.states[trajectory_keep(r)]
    assert np.abs(at_rows[:, :2] - plan[:, :2]).max() < 10e-6
    assert np.abs(at_rows[:, 3:5] - plan[:, 3:5]).max() < 0.05e-3
    ratio = np.abs(sim.traction_N).max() / table3.robot.traction_limit_N
    assert abs(ratio / r.check.max_traction_ratio - 1.0) < 0.005


def test_voltages_at_interpolates_the_ramp(ramp_plan):
    c = ramp_plan.controls
    mid = 0.5 * (c.times_s[:-1] + c.times_s[1:])
    assert np.allclose(c.voltages_at(mid), 0.5 * (c.node_voltages_V[:-1] + c.node_voltages_V[1:]))
    held = ControlPlan(times_s=c.times_s, values=c.voltages_V, kind="voltage", voltages_V=c.voltages_V)
    assert np.allclose(held.voltages_at(mid), c.voltages_V)


def test_slew_rate_limit_holds_on_the_resimulation(table3, ramp_plan):
    slew = 30.0   # V/s (the free ramp reaches about 50 V/s)
    r = solve(table3.with_settings(control="ramp", smooth_V_s=slew), method=Collocation(40, 3), starts=1,
              refine=False)
    assert r.verified, r.describe()
    t, idx = np.unique(r.t_s, return_index=True)
    rate = np.abs(np.diff(r.trajectory.voltages_V[idx], axis=0) / np.diff(t)[:, None])
    assert rate.max() <= slew * (1 + 1e-6)
    free = np.abs(np.diff(ramp_plan.controls.node_voltages_V, axis=0) / np.diff(ramp_plan.times_s)[:, None])
    assert free.max() > slew                 # the limit was active (local optima differ: no duration order)


def test_richardson_estimate_on_a_closed_form():
    T = lambda n: 2.0 + 3.0 / n**2          # noqa: E731 -- a second-order sequence with limit 2
    err, ext = duration_error_estimate([(10, T(10)), (20, T(20)), (30, T(30))], order=2)
    assert ext == pytest.approx(2.0, rel=1e-12) and err == pytest.approx(T(30) - 2.0, rel=1e-12)
    assert np.isnan(duration_error_estimate([(10, 1.0)], order=2)[0])
