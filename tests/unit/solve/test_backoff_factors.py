"""The local back-off's per-interval factors: the excess's own ratio where finite, never below 0.1 nor
negative (an infinite ratio: a wheel whose load the acceleration took away), and the NLP's bounds stay
well-posed with them."""

from types import SimpleNamespace

import numpy as np

from planner.solve.backoff import tightened_scales


def _fake(ratio):
    block = SimpleNamespace(constraint=SimpleNamespace(name="traction"), intervals=(0, len(ratio)))
    nlp = SimpleNamespace(blocks=[block], constraints=())
    att = SimpleNamespace(intervals=len(ratio), interval_scale=None, nlp=nlp)
    job = SimpleNamespace(options=SimpleNamespace(tolerances=SimpleNamespace(ratio=1.005)))
    return job, att


def test_factors_follow_the_ratio_and_stay_positive():
    r = np.array([0.5, 0.9, 1.2, np.inf, 0.8, 0.7, 20.0, 0.6])
    job, att = _fake(r)
    f = tightened_scales(job, att, {"traction": (r, 1.0, 1)})["traction"]
    assert np.all(f >= 0.1) and np.all(f <= 1.0)
    # interval 2 (ratio 1.2) gives its neighbour 1 the factor 1/1.2 - 0.001; itself takes interval 3's
    assert np.isclose(f[1], 1 / 1.2 - 0.001)
    assert np.isclose(f[2], 0.1) and np.isclose(f[3], 0.1) and np.isclose(f[4], 0.1)   # the inf's neighbours
    assert np.isclose(f[6], 0.1) and np.isclose(f[5], 0.1) and np.isclose(f[7], 0.1)   # 1/20 - 0.001 < 0.1
    assert f[0] == 1.0
    # a one-sided row's bounds (-inf, keep] scaled by them stay well-posed
    lo, hi = np.full(len(f), -np.inf) * f, np.full(len(f), 0.9) * f
    assert np.all(lo <= hi) and np.all(lo == -np.inf) and np.all(hi > 0)
