"""The re-planner's latency options (``planner.runs.replan_bench.PRESETS``) and the interleaved
same-run comparison (``run_interleaved``): a faster set-up is only an option if its plans verify and
are no longer than the default's."""

import numpy as np
import pytest

from planner.problem.frozen import load_problem
from planner.replan.replanner import Replanner, boundary_state, held_planner
from planner.runs.replan_bench import PRESETS, SCENARIOS, run_interleaved
from tests.conftest import ROOT


def _goals(problem, count, seed=0):
    """Independent goals as ``goal_jumps`` draws them (within 0.3 m / 0.3 rad of the problem's)."""
    rng = np.random.default_rng(seed)
    home = np.array(problem.goal.pose, float)
    return [dict(zip(("x", "y", "phi"), map(float, home + rng.uniform(-0.3, 0.3, 3)), strict=True))
            for _ in range(count)]


@pytest.mark.slow
def test_ramp40_preset_verifies_and_is_not_longer_than_the_default():
    p = load_problem(ROOT / "problems" / "table3.yaml")
    default, fast = Replanner(p), Replanner(p, **PRESETS["ramp40"])
    assert fast.control == "ramp" and fast.method.intervals == 40
    ratios = []
    for goal in _goals(p, 5):
        a, b = default.update(goal=goal), fast.update(goal=goal)
        assert a.verified, a.reason
        assert b.verified, b.reason
        ratios.append(b.duration_s / a.duration_s)
    # ramped voltages on 40 intervals: about 1 % shorter than held ones on 100 (measured 0.985-0.99)
    assert max(ratios) <= 1.01, ratios
    # and within 2 % of a cold ramped multi-start on its own mesh without the extra traction margin
    goal = _goals(p, 1, seed=1)[0]
    plan = fast.update(goal=goal)
    assert plan.verified, plan.reason
    q = fast.problem.replace(goal=boundary_state(goal, p.goal, "goal"))
    cold = held_planner(fast.problem, control="ramp").solve(q, method=fast.method, refine=False)
    assert plan.duration_s <= 1.02 * cold.duration_s
    assert plan.duration_s >= 0.999 * cold.duration_s   # a margin costs; it does not gain


def test_run_interleaved_steps_every_setup_on_the_same_draws():
    p = load_problem(ROOT / "problems" / "table3.yaml")
    setups = {"a": {"intervals": 20}, "b": {"intervals": 20, "tol": 1e-6}}
    out = run_interleaved(p, setups, count=3, scenario="goal_jumps", reference_every=0, baseline_intervals=None)
    assert set(out) == {"a", "b"}
    for name, rep in out.items():
        assert rep["count"] == 3 and rep["scenario"] == "goal_jumps" and rep["setup"] == setups[name]
        assert rep["verified_fraction"] == 1.0, rep["status_counts"]
        assert rep["p50_ms"] > 0 and rep["duration_ratio_median"] is None
    assert out["b"]["tol"] == 1e-6 and out["a"]["tol"] != 1e-6
    with pytest.raises(ValueError, match="scenario"):
        run_interleaved(p, setups, count=1, scenario="nope")
    assert "goal_jumps" in SCENARIOS


def test_a_warm_update_is_capped_and_the_cold_solves_are_not():
    """The warm solver stops at WARM_MAX_ITER (its LDLᵀ cap too, so MUMPS's retry keeps it); the cold
    solver keeps the options' limits."""
    from planner.linsolve.kkt import LDL_MAX_ITER_KEY
    from planner.replan.solvers import WARM_MAX_ITER, ipopt_options
    from planner.solve.options import SolverOptions

    opts = SolverOptions()
    warm, cold = ipopt_options(opts, warm=True), ipopt_options(opts, warm=False)
    assert warm["ipopt"]["max_iter"] == WARM_MAX_ITER < opts.max_iter == cold["ipopt"]["max_iter"]
    assert warm.get(LDL_MAX_ITER_KEY, WARM_MAX_ITER) <= WARM_MAX_ITER
    assert cold.get(LDL_MAX_ITER_KEY) == opts.ldl_max_iter
    few = SolverOptions(max_iter=50)
    assert ipopt_options(few, warm=True)["ipopt"]["max_iter"] == 50       # a lower limit of the caller's stays
