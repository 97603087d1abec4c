"""The time cap of an update's fallback (``Replanner(fallback_max_s=)``): a warm solve made to fail
(its solver replaced by one that reports IPOPT's failure) falls back to the cubic's cold solve,
which converges to the plan of an unforced update without a cap and is stopped at its first
iteration with a tiny one. No wall-clock time is asserted."""

import pytest

from planner.replan.replanner import Replanner, ReplanStatus
from tests._replan_helpers import fail_warm


@pytest.fixture(scope="module")
def goal():
    return {"x": 1.8, "y": 2.2, "phi": 0.1}


def test_a_capped_fallback_stops_and_says_so(table3, goal):
    free = Replanner(table3, intervals=20)
    expected = free.update(goal=goal)
    assert expected.status is ReplanStatus.OK
    fail_warm(free)
    fell = free.update(goal=goal)
    assert fell.fallback and fell.status is ReplanStatus.OK and fell.iterations > 5
    assert fell.duration_s == pytest.approx(expected.duration_s, rel=1e-3)
    capped = Replanner(table3, intervals=20, fallback_max_s=1e-6)
    fail_warm(capped)
    res = capped.update(goal=goal)
    assert res.status is ReplanStatus.NOT_CONVERGED and res.fallback
    assert "fallback_max_s = 1e-06 s" in res.reason, res.reason
    assert res.iterations <= 3                  # the warm's one and the cold solve's first


@pytest.mark.parametrize("bad", [0.0, -1.0, float("inf"), True, "1"])
def test_a_bad_cap_is_refused(table3, bad):
    with pytest.raises(ValueError, match="fallback_max_s"):
        Replanner(table3, intervals=10, fallback_max_s=bad)
