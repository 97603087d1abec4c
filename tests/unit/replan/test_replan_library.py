"""The warm-start library (:mod:`planner.replan.library`): its key and distance in closed form, the
choice of the nearest optimum, and on Table III that a goal near an earlier one is solved from that
one's optimum in fewer iterations to the same plan."""

import math

import numpy as np
import pytest

from planner.problem.frozen import BoundaryState, load_problem
from planner.problem.layout import CircleObstacle
from planner.replan.library import WarmEntry, WarmLibrary, boundary_key, key_distance
from planner.replan.replanner import Replanner
from tests.conftest import ROOT


def _problem():
    return load_problem(ROOT / "problems" / "table3.yaml")


def test_the_key_holds_the_boundary_conditions_and_each_place():
    p = _problem()
    c = CircleObstacle(center=(1.0, 2.0), radius_m=0.1, velocity_m_s=(0.5, -0.5), until_s=3.0)
    q = p.replace(field_layout=p.field_layout.__class__(obstacles=(c,)))
    k = boundary_key(q, slots=2)
    assert k.shape == (12 + 16,)
    np.testing.assert_array_equal(k[:3], p.start.pose)
    np.testing.assert_array_equal(k[6:9], p.goal.pose)
    np.testing.assert_array_equal(k[12:20], [1.0, 2.0, 0.5, -0.5, 0.0, 0.0, 0.1, 3.0])
    assert np.isnan(k[20:]).all()                           # the empty place


def test_the_distance_is_l1_and_infinite_across_empty_places():
    a = np.array([0.0, 1.0, math.nan])
    assert key_distance(a, np.array([0.5, -1.0, math.nan])) == pytest.approx(2.5)
    assert key_distance(a, np.array([0.0, 1.0, 2.0])) == math.inf     # an empty place against a circle
    assert key_distance(a, np.zeros(2)) == math.inf


def test_the_library_offers_the_nearest_optimum_if_it_is_near_enough_and_forgets_the_oldest():
    lib = WarmLibrary(size=3, gain=0.5)
    for x in (0.0, 1.0, 2.0, 3.0):
        lib.add(WarmEntry(key=np.array([x]), point=(np.array([x]),) * 3))
    assert [float(e.key[0]) for e in lib.entries] == [1.0, 2.0, 3.0]      # 0 was forgotten
    assert lib.nearer(np.array([1.1]), kept_key=np.array([3.0])).key[0] == 1.0   # 0.1 < 0.5 * 1.9
    assert lib.nearer(np.array([2.5]), kept_key=np.array([1.5])) is None        # 0.5 = 0.5 * 1.0: a tie
    assert lib.nearer(np.array([1.6]), kept_key=np.array([2.3])) is None        # 0.4 > 0.5 * 0.7
    assert lib.nearer(np.array([0.2]), kept_key=None).key[0] == 1.0
    assert lib.used == 2
    assert WarmLibrary(size=0).nearer(np.array([0.0]), None) is None
    with pytest.raises(ValueError, match="size >= 0"):
        WarmLibrary(size=-1)


def _goal(p, dx, dy):
    g = p.goal
    return BoundaryState(pose=(g.pose[0] + dx, g.pose[1] + dy, g.pose[2]), velocity=g.velocity)


@pytest.mark.slow
def test_a_goal_near_an_earlier_one_starts_from_its_optimum():
    p = _problem()
    goals = [_goal(p, 0.3, -0.3), _goal(p, -0.3, 0.3), _goal(p, 0.29, -0.28)]
    runs = {}
    for size in (0, 16):
        rp = Replanner(p, intervals=40, warm_library=size)
        runs[size] = [rp.update(goal=g) for g in goals]
        runs[size].append(rp.library.used)
    assert all(r.verified for r in runs[0][:3] + runs[16][:3])
    # the third goal is 0.02 m from the first: from its optimum, not from the second's (0.8 m away)
    assert runs[16][3] >= 1 and runs[0][3] == 0
    assert runs[16][2].iterations < runs[0][2].iterations
    # the same plan from either start (IPOPT's tolerance 1e-4: within 0.1 %)
    assert runs[16][2].duration_s == pytest.approx(runs[0][2].duration_s, rel=1e-3)


def test_the_library_skips_an_entry_whose_places_differ():
    lib = WarmLibrary(size=4)
    lib.add(WarmEntry(key=np.array([0.0, math.nan]), point=("near, empty place",) * 3))
    lib.add(WarmEntry(key=np.array([5.0, 1.0]), point=("far, a circle",) * 3))
    got = lib.nearer(np.array([0.1, 2.0]), kept_key=None)     # a circle in the place now
    assert got.point[0] == "far, a circle"
    assert lib.nearer(np.array([0.1, 2.0]), kept_key=np.array([0.1, 2.5])) is None   # 4.9 + 1.0 > 0.5
    assert lib.nearer(np.array([0.1, 2.0, 3.0]), kept_key=None) is None                # another length
