"""The back-off factors a re-planner carries from one update to the next
(:func:`planner.replan.verdicts.carried_scale`): their closed form, and on Table III that an update
the check rejected without them verifies at once with them, its traction re-measured here by SciPy."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planner.problem.frozen import load_problem
from planner.replan.replanner import Replanner
from planner.replan.verdicts import CARRY_HOLD, CARRY_POWER, carried_scale
from planner.robot.model import to_body
from tests.conftest import ROOT


def test_carried_factors_relax_towards_one_and_leave_empty_places_out():
    f = np.array([1.0, 0.9, 0.5, 1.0])
    g = np.array([1.0, 1.2, 1.0, 1.0])
    out = carried_scale({"traction": f, "obstacle_slot[0]": g, "obstacle_slot[2]": g,
                         "wheel_speed": np.full(4, 1.0 - 1e-4)}, filled_slots=2)
    assert set(out) == {"traction", "obstacle_slot[0]"}      # slot 2 is empty now; 1 - 1e-4 is dropped
    np.testing.assert_allclose(out["traction"], f ** CARRY_POWER, rtol=1e-15)
    np.testing.assert_allclose(out["obstacle_slot[0]"], g ** CARRY_POWER, rtol=1e-15)
    assert (out["traction"][1:3] > f[1:3]).all() and (out["obstacle_slot[0]"][1] < g[1])
    assert carried_scale(None, 0) is None and carried_scale({"traction": np.ones(4)}, 0) is None
    # repeated, a factor fades out: 0.9 ** (0.9 ** n) is within 1e-3 of 1 after n = 47
    s, n = {"traction": np.array([0.9])}, 0
    while s is not None:
        s, n = carried_scale(s, 0), n + 1
    assert n == int(np.ceil(np.log(np.log1p(-1e-3) / np.log(0.9)) / np.log(CARRY_POWER)))


def _peak_traction_N(robot, x0, times, nodes):
    """The largest wheel traction [N] of the EOM under voltages linear between ``nodes`` (DOP853)."""
    def rhs(t, x):
        return robot.state_derivative(x, np.array([np.interp(t, times, nodes[:, i]) for i in range(nodes.shape[1])]))
    t = np.linspace(0.0, times[-1], 6001)
    sol = solve_ivp(rhs, (0.0, times[-1]), x0, method="DOP853", rtol=1e-10, atol=1e-10, t_eval=t,
                    max_step=float(np.diff(times).min()))
    E = np.column_stack([np.interp(sol.t, times, nodes[:, i]) for i in range(nodes.shape[1])])
    return float(np.abs(robot.traction_from_controls(sol.y.T, E)).max())


@pytest.mark.slow
def test_an_update_verifies_without_a_backoff_under_the_carried_factors(monkeypatch):
    p = load_problem(ROOT / "problems" / "table3.yaml")
    rp = Replanner(p, intervals=30, scheme="radau", control="ramp")
    rounds = []
    original = type(rp)._backed_off

    def counted(self, *args, **kw):
        rounds.append(1)
        return original(self, *args, **kw)

    monkeypatch.setattr(type(rp), "_backed_off", counted)
    goal = {"x": 1.9, "y": 2.2, "phi": 0.2}
    first = rp.update(goal=goal)
    assert first.verified and rounds and rp._scale is not None      # the ramp bulged between the points
    carried = rp._scale
    rounds.clear()
    again = rp.update(goal=goal)                    # the same boundary conditions, the carried factors
    assert again.verified and not rounds, again.reason
    x0 = np.concatenate([p.start.pose, to_body(p.start.pose[2], p.start.velocity)])
    limit = p.robot.traction_limit_N
    assert _peak_traction_N(p.robot, x0, again.times_s, again.node_voltages_V) <= 1.005 * limit
    # the carried factors cost little: within 0.5 % of the backed-off plan
    assert again.duration_s == pytest.approx(first.duration_s, rel=5e-3)
    # without them the same update is rejected first and backed off again
    rp._scale = None
    rounds.clear()
    rp.update(goal=goal)
    assert rounds, "without the carried factors the check should reject the plan first"
    assert min(float(np.min(f)) for f in carried.values() if np.min(f) < 1) < 1.0


@pytest.mark.slow
def test_a_rejected_plan_without_a_backoff_round_leaves_its_factors_to_the_next_update(monkeypatch):
    """Under a deadline there may be no room for a back-off round: the factors the check asks for
    are then the next update's first bounds, and that update verifies without a round."""
    p = load_problem(ROOT / "problems" / "table3.yaml")
    rp = Replanner(p, intervals=30, scheme="radau", control="ramp", warm_library=0)
    monkeypatch.setattr(type(rp), "_backed_off", lambda self, *a, **k: None)   # as if no room
    goal = {"x": 1.9, "y": 2.2, "phi": 0.2}
    rp.reset()
    first = rp.update(goal=goal)
    assert not first.verified and "traction" in first.reason and rp._scale is not None
    assert min(float(np.min(f)) for f in rp._scale.values()) < 1.0
    again = rp.update(goal=goal)
    assert again.verified, again.reason
    x0 = np.concatenate([p.start.pose, to_body(p.start.pose[2], p.start.velocity)])
    assert _peak_traction_N(p.robot, x0, again.times_s, again.node_voltages_V) <= 1.005 * p.robot.traction_limit_N
    assert _peak_traction_N(p.robot, x0, first.times_s, first.node_voltages_V) > 1.005 * p.robot.traction_limit_N


@pytest.mark.slow
def test_factors_a_rejected_plan_needed_are_held_then_relaxed(monkeypatch):
    """After an update whose plan the check rejected first, the factors of its backed-off plan are
    carried unrelaxed for CARRY_HOLD updates (relaxed at once, the same bulge is rejected again), and
    relaxed by CARRY_POWER once the hold has run out."""
    p = load_problem(ROOT / "problems" / "table3.yaml")
    rp = Replanner(p, intervals=30, scheme="radau", control="ramp", warm_library=0)
    ended = []
    original = type(rp)._backed_off

    def recorded(self, *args, **kw):
        out = original(self, *args, **kw)
        ended.append(out)
        return out

    monkeypatch.setattr(type(rp), "_backed_off", recorded)
    goal = {"x": 1.9, "y": 2.2, "phi": 0.2}
    rp.reset()
    first = rp.update(goal=goal)
    assert first.verified and len(ended) == 1 and ended[0] is not None   # rejected first, then backed off
    backed = ended[0][-1]                       # the factors the verified plan was solved under
    assert rp._scale_hold == CARRY_HOLD
    for key, f in rp._scale.items():            # carried as they are (clipped), not relaxed
        np.testing.assert_array_equal(f, np.clip(backed[key], 0.5, 2.0))
    held = {k: v.copy() for k, v in rp._scale.items()}
    ended.clear()
    again = rp.update(goal=goal)                # verifies under them: the hold counts down, no relaxing
    assert again.verified and not ended, again.reason
    assert rp._scale_hold == CARRY_HOLD - 1
    assert all(np.array_equal(rp._scale[k], held[k]) for k in held)
    rp._scale_hold = 1                          # the last update of the hold
    rp.update(goal=goal)
    assert not ended and rp._scale_hold == 0
    for key, f in held.items():
        np.testing.assert_allclose(rp._scale[key], f ** CARRY_POWER, rtol=1e-15)
    rp.reset()
    assert rp._scale is None and rp._scale_hold == 0


def test_carried_factors_are_clipped():
    out = carried_scale({"traction": np.array([0.01, 1.0]), "obstacle_slot[0]": np.array([9.0, 1.0])}, 1)
    np.testing.assert_allclose(out["traction"], [0.5, 1.0])
    np.testing.assert_allclose(out["obstacle_slot[0]"], [2.0, 1.0])
