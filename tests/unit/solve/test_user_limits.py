"""A limit of the user's own, as one class: planned, measured by the check, backed off.

The limit here is a maximum translational body acceleration ``|a| <= a_max`` (world frame, m/s^2),
which neither the robot file nor the constraint sets know. It is written once -- its rows, its
measure on a re-simulation, the power of the ratio in its rows -- and given to ``solve()``, a
``Planner`` and a ``Replanner``; nothing else in the package names it. The plans are checked
against an independent re-computation: the acceleration by finite differences of the
re-simulated world velocity.
"""

import numpy as np
import pytest

from planner import Planner, Replanner, ReplanStatus, SolverOptions, Tolerances
from planner.check.verdict import verify
from planner.ocp.limits import Constraint
from planner.ocp.transcription import Collocation
from planner.replan.replanner import replanner_options
from planner.robot.model import HEADING, TWIST, to_world
from planner.solve.api import solve

MESH = Collocation(30, 3, "radau")


class BodyAccelerationLimit(Constraint):
    """``|(a_x, a_y)| <= a_max`` [m/s^2]: rows on the squared translational acceleration."""

    name = "body_accel"
    two_sided = False
    ratio_power = 2

    def __init__(self, a_max_m_s2: float, planned: bool = True):
        self.a_max_m_s2 = float(a_max_m_s2)
        self.planned = bool(planned)

    def expression(self, model, x, u):
        if not self.planned:
            return None
        xdot = model.dynamics(x, u)
        v, dv = x[3:6], xdot[3:6]
        ax, ay = dv[0] - v[2] * v[1], dv[1] + v[2] * v[0]     # body frame: dv/dt + omega x v
        return (ax**2 + ay**2) / self.a_max_m_s2**2

    def ratios(self, robot, sim, phase_times_s=None):
        a = np.asarray(sim.accelerations, float)
        return np.hypot(a[:, 0], a[:, 1]) / self.a_max_m_s2


def _fd_peak_accel(result) -> float:
    """Peak translational acceleration by central differences of the re-simulated world velocity."""
    t, X = result.t_s, result.states
    keep = np.concatenate([np.diff(t) > 1e-12, [True]])
    t, X = t[keep], X[keep]
    v = to_world(X[:, HEADING], X[:, TWIST])[:, :2]
    a = (v[2:] - v[:-2]) / (t[2:] - t[:-2])[:, None]
    return float(np.hypot(a[:, 0], a[:, 1]).max())


@pytest.fixture(scope="module")
def free(table3):
    return solve(table3, method=MESH, starts=1, refine=False)


def test_free_plan_exceeds_the_limit_and_is_rejected(table3, free):
    """A plan made without the limit uses more acceleration than it allows: the verdict names it."""
    a_free = _fd_peak_accel(free)
    limit = BodyAccelerationLimit(0.7 * a_free)
    sim = free.trajectory
    g = table3.goal
    v = verify(free.robot, sim, g.pose, g.velocity, False, ("voltage", "traction", "wheel_speed", limit))
    assert not v.verified
    assert v.limits["body_accel"].ratio == pytest.approx(1 / 0.7, rel=0.02)
    assert any(r.startswith("body_accel ratio") for r in v.reasons)


@pytest.mark.slow
def test_a_limit_only_measured_rejects_the_plan(table3, free):
    """Given to solve() but not planned (no rows), the limit is still checked: the plan is unverified."""
    limit = BodyAccelerationLimit(0.7 * _fd_peak_accel(free), planned=False)
    r = solve(table3, method=MESH, starts=1, refine=False, extra_limits=(limit,))
    assert r.duration_s == pytest.approx(free.duration_s, rel=1e-6)
    assert not r.verified
    assert r.check.limits["body_accel"].checked
    assert r.check.limits["body_accel"].ratio > 1.3


def test_solve_plans_checks_and_reports_the_limit(table3, free):
    a_max = 0.7 * _fd_peak_accel(free)
    r = solve(table3, method=MESH, starts=1, refine=False, extra_limits=(BodyAccelerationLimit(a_max),))
    assert r.verified
    entry = r.check.limits["body_accel"]
    assert entry.checked and entry.ratio <= 1.005
    assert 0 <= entry.worst_t_s <= r.duration_s
    assert _fd_peak_accel(r) <= 1.01 * a_max             # independent of the check's own accelerations
    assert r.duration_s > free.duration_s * 1.02           # the limit costs time
    assert r.summary()["check"]["limits"]["body_accel"]["ratio"] == pytest.approx(entry.ratio)


def test_backed_off_into_the_limit(table3, free):
    """On a coarse mesh the rows hold at the collocation points and the plan crosses them between:
    the back-off tightens the limit's rows where the check found it exceeded until it holds."""
    a_max = 0.7 * _fd_peak_accel(free)
    limit = BodyAccelerationLimit(a_max)
    planner = Planner(table3.robot, "full", extra_limits=(limit,), control="hold")
    r = planner.solve(table3.with_settings(control="hold"), method=Collocation(12, 3, "radau"), starts=1,
                      refine=False)
    notes = " ".join(r.notes)
    assert "back-off" in notes and "body_accel" in notes
    assert r.verified and r.check.limits["body_accel"].ratio <= 1.005
    assert _fd_peak_accel(r) <= 1.01 * a_max


@pytest.mark.slow
def test_replanner_plans_and_checks_the_limit(table3, free):
    a_max = 0.7 * _fd_peak_accel(free)
    rp = Replanner(table3, intervals=40, extra_limits=(BodyAccelerationLimit(a_max),))
    out = rp.update(goal={"x": 1.9, "y": 0.1})
    assert out.verified
    assert out.check.limits["body_accel"].ratio <= 1.005
    plain = Replanner(table3, intervals=40).update(goal={"x": 1.9, "y": 0.1})
    assert plain.check.limits.get("body_accel") is None
    assert out.duration_s > plain.duration_s


@pytest.mark.slow
def test_replanner_backs_off_into_the_limit(table3, free):
    """With a check tolerance of 0.1 %, a 20-interval re-plan crosses the limit between points; the
    re-planner's one warm back-off round brings it inside (off: the update is UNVERIFIED)."""
    a_max = 0.7 * _fd_peak_accel(free)
    opts = replanner_options(SolverOptions(tolerances=Tolerances(ratio=1.001)))
    out = {}
    for backoff in (False, True):
        rp = Replanner(table3, intervals=20, extra_limits=(BodyAccelerationLimit(a_max),), backoff=backoff,
                       options=opts)
        out[backoff] = rp.update(goal={"x": 1.9, "y": 0.1})
    assert out[False].status is ReplanStatus.UNVERIFIED and "body_accel ratio" in out[False].reason
    assert out[True].status is ReplanStatus.OK and out[True].check.limits["body_accel"].ratio <= 1.001
    assert out[True].duration_s >= out[False].duration_s


def test_a_limit_is_one_hashable_object_with_a_label():
    a, b = BodyAccelerationLimit(1.0), BodyAccelerationLimit(1.0)
    assert a == b and hash(a) == hash(b) and a.label == "body_accel"
    assert BodyAccelerationLimit(2.0) != a
