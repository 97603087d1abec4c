"""The main job's mesh strategy alone: the observed convergence order and Richardson's estimate
(closed forms), per-interval limit factors in the NLP bounds (recomputed from the solution's
points), the local back-off's factors, and the default transcription of a problem file."""

import dataclasses
import math

import numpy as np
import pytest

from planner import Planner, load_problem
from planner.ocp.transcription import Collocation
from planner.solve.backoff import tightened_scales
from planner.solve.compiled import Job
from planner.solve.strategy import duration_error_estimate, observed_order, rescaled
from tests._yaml_helpers import GOOD, assert_names, load_error, write
from tests.conftest import ROOT

MESH = Collocation(30, 1, "hermite_simpson")


def _history(T_star, C, p, meshes):
    return [(n, T_star + C * n ** -p) for n in meshes]


@pytest.mark.parametrize("p", [1.0, 1.3, 1.5, 2.0])
def test_observed_order_and_richardson_recover_a_closed_form(p):
    hist = _history(4.0, 3.0, p, (40, 100, 200))
    assert observed_order(hist, 2) == pytest.approx(p, abs=1e-9)
    err, T_star = duration_error_estimate(hist, 2)
    assert T_star == pytest.approx(4.0, abs=1e-12)
    assert err == pytest.approx(3.0 * 200 ** -p, rel=1e-9)


def test_error_estimate_is_cautious_outside_the_nominal_order():
    # converging faster than the nominal order: clipped to it (a larger error than the truth)
    hist = _history(4.0, 3.0, 3.0, (40, 100, 200))
    assert observed_order(hist, 2) == 2.0
    assert duration_error_estimate(hist, 2)[0] > 3.0 * 200 ** -3.0
    # the change changes sign (not converging yet): order 1, the most cautious
    assert observed_order([(40, 4.1), (100, 4.05), (200, 4.06)], 2) == 1.0
    # two meshes: the nominal order; one mesh: no estimate
    (m, tm), (n, tn) = _history(4.0, 3.0, 2.0, (100, 200))
    assert duration_error_estimate([(m, tm), (n, tn)], 2)[0] == pytest.approx((tm - tn) / 3)
    assert math.isnan(duration_error_estimate([(100, 4.1)], 2)[0])


@pytest.fixture(scope="module")
def solved(table3):
    planner = Planner.for_problem(table3)
    job = Job(planner, table3)
    att = job.attempt(MESH, job.cubic().duration_s)
    assert att.success
    return job, att


def _traction_at_points(job, att):
    """Traction ratio at every constraint point of every interval, shape (N, points), recomputed with
    the robot's own EOM from the solution's states (the NLP's rows not used)."""
    robot, v = job.robot, att.values
    X, Xc, N = v["X"], v["Xc"], att.intervals
    pts = np.stack([X[1:N + 1], Xc], axis=1)               # end and midpoint of each interval
    nE = robot.wheel_count
    T = robot.traction_from_controls(pts[..., :-nE].reshape(-1, 6), pts[..., -nE:].reshape(-1, nE))
    return (np.abs(T).max(axis=1) / robot.traction_limit_N).reshape(N, 2)


def test_interval_scale_tightens_only_its_intervals(solved):
    job, att = solved
    N = att.intervals
    scale = np.ones(N)
    scale[24:28] = 0.9                                   # the braking, where traction rides the limit
    assert _traction_at_points(job, att)[24:28].max(axis=1).min() > 0.99
    tight = job.attempt(MESH, att.T, warm=att, alpha=att.alpha_used, interval_scale={"traction": scale})
    assert tight.success
    r = _traction_at_points(job, tight)
    assert r[24:28].max() <= 0.9 + 1e-6                  # the factor holds at those points
    assert r[:5].max() > 0.99 and r[29:].max() > 0.99    # the rest still rides the limit
    assert tight.T > att.T                                # a tighter limit costs time
    # the bounds themselves: only the traction rows of those intervals changed
    nlp = att.nlp
    b0 = nlp.bounds(job.boundary(att.margins))
    b1 = nlp.bounds(job.boundary(att.margins, {"traction": scale}))
    changed = np.flatnonzero(b0["ubg"] != b1["ubg"])
    block = next(b for b in nlp.blocks if b.constraint.name == "traction" and b.intervals == (0, N))
    per = (block.rows.stop - block.rows.start) // N
    assert set(changed) == set(range(block.rows.start + 24 * per, block.rows.start + 28 * per))
    assert np.allclose(b1["ubg"][changed], 0.9 * b0["ubg"][changed])


def test_tightened_scales_follow_the_intervals_that_bulge(solved):
    job, att = solved
    N, ppi = att.intervals, att.ppi
    traction = np.array(att.sim.traction_N) * 0.0 + 0.5 * job.robot.traction_limit_N
    traction[7 * ppi + ppi // 2] = 1.02 * job.robot.traction_limit_N      # one bulge in interval 7
    slow = np.zeros_like(att.sim.wheel_speeds_rad_s)
    fake = dataclasses.replace(att.sim, traction_N=traction, wheel_speeds_rad_s=slow)
    a = type("A", (), {"sim": fake, "intervals": N, "nlp": att.nlp, "interval_scale": None, "phase_times_s": None})()
    s = tightened_scales(job, a)["traction"]
    want = 1 / 1.02 - 0.001
    assert s[6:9] == pytest.approx([want] * 3)                         # it and its neighbours
    assert np.all(np.delete(s, [6, 7, 8]) == 1.0)
    traction[7 * ppi + ppi // 2] = 1.004 * job.robot.traction_limit_N  # within the tolerance: none
    a.sim = dataclasses.replace(att.sim, traction_N=traction, wheel_speeds_rad_s=slow)
    assert tightened_scales(job, a) is None


def test_rescaled_mesh_keeps_each_phase_duration(solved):
    _, att = solved
    meth, alpha = rescaled(att, 2.5)
    assert meth.intervals == 75 and alpha.sum() == pytest.approx(1.0)
    assert np.allclose(alpha, 1 / 75)


def test_problem_file_default_transcription_and_degree(folder):
    from planner.problem.frozen import load_problem

    p = load_problem(write(folder, GOOD))
    assert (p.settings.scheme, p.settings.degree) == ("hermite_simpson", 1)
    p = load_problem(write(folder, GOOD + "planner: {scheme: radau}\n"))
    assert (p.settings.scheme, p.settings.degree) == ("radau", 3)
    path = write(folder, GOOD + "planner: {degree: 3}\n")
    assert_names(load_error(path), path, "planner.degree", ["hermite_simpson", "degree must be 1"])


class _StubJob:
    """What :func:`planner.solve.strategy.race` asks of a job: options, a log and ``attempt`` (recorded)."""

    def __init__(self, legs):
        from planner import SolverOptions
        from planner.solve.strategy import SolveLog

        self.options, self.log, self.legs, self.calls = SolverOptions(), SolveLog(), legs, []

    def attempt(self, method, T, **kw):
        self.calls.append((method.intervals, T, kw["dense"]))
        return self.legs[T]


class _Leg:
    def __init__(self, T, intervals, success=True, verified=False):
        self.T, self.intervals, self.success, self.verified = T, intervals, success, verified
        self.nlp = type("N", (), {"method": Collocation(intervals, 1, "hermite_simpson")})()
        self.phase_times_s = np.array([0.0, T])
        self.race_legs = {}


def test_race_solves_close_starts_finer_and_keeps_the_shortest():
    from planner.solve.strategy import race

    starts = [_Leg(4.10, 40), _Leg(4.10 * (1 + 1e-6), 40), _Leg(4.15, 40), _Leg(4.30, 40)]
    legs = {4.10: _Leg(4.08, 100), 4.15: _Leg(4.07, 100)}
    job = _StubJob(legs)
    best, history = race(job, starts, 2.5)
    # 4.10 and 4.100004 are one optimum; 4.15 is within 2 %; 4.30 is not raced
    assert [c[:2] for c in job.calls] == [(100, 4.10), (100, 4.15)]
    assert all(dense is False for *_, dense in job.calls)          # the race is checked cheaply
    assert best is legs[4.15] and history == [(40, 4.15), (100, 4.07)]
    assert any("not raced" in n for n in job.log.notes)


def test_race_reuses_a_leg_solved_ahead():
    """A start whose race leg the idle parent already solved (``race_legs``) is not solved again; the
    others are, and the pick is the same as without the leg solved ahead."""
    from planner.solve.strategy import race

    starts = [_Leg(4.10, 40), _Leg(4.15, 40)]
    ahead = _Leg(4.08, 100)
    starts[0].race_legs[2.5] = ahead
    job = _StubJob({4.15: _Leg(4.09, 100)})
    best, history = race(job, starts, 2.5)
    assert [c[:2] for c in job.calls] == [(100, 4.15)]
    assert best is ahead and history == [(40, 4.10), (100, 4.08)]


def test_rechecked_is_dense_and_agrees_with_the_coarse_check(solved):
    job, att = solved
    coarse = job.attempt(MESH, att.T, warm=att, alpha=att.alpha_used, dense=False)
    dense = coarse.rechecked(job)
    assert not coarse.dense and dense.dense and dense.rechecked(job) is dense
    h = np.diff(coarse.times).max()
    assert dense.ppi >= h * job.options.ramp_rows_hz and coarse.ppi == job.options.check_factor * 2 + 1
    assert len(dense.sim.t_s) == dense.intervals * dense.ppi
    # the same controls: the ratios agree to the grid's resolution, the end state exactly
    assert dense.check.max_traction_ratio == pytest.approx(coarse.check.max_traction_ratio, abs=2e-3)
    assert np.allclose(dense.sim.states[-1], coarse.sim.states[-1], atol=1e-8)


@pytest.mark.slow
def test_starts_not_raced_are_never_resimulated(monkeypatch):
    """The check of an attempt runs when its verdict or re-simulation is first asked for: on the
    field benchmark two of three starts are more than 2 % slower and not raced, so the solve
    re-simulates the raced start's race leg and refinements, never those two."""
    import planner.solve.attempt as attempt_module

    calls = []
    real = attempt_module.resimulate
    monkeypatch.setattr(attempt_module, "resimulate",
                        lambda job, nlp, *a: calls.append(nlp.layout.N) or real(job, nlp, *a))
    problem = load_problem(ROOT / "problems" / "field_benchmark.yaml")
    result = Planner.for_problem(problem).solve(problem)
    assert result.verified and 40 not in calls          # no start on the first (40-interval) mesh checked
    assert calls and min(calls) > 40


def test_turn_rate_bound_takes_the_interval_factors():
    from planner.ocp.field_limits import SEGMENT_LIMIT_SHARE, TurnRateLimit
    from planner.ocp.limits import Box
    from planner.robot.model import TWIST

    N, d, nx = 6, 1, 9
    box = Box(X_lo=np.full((nx, N + 1), -9.0), X_hi=np.full((nx, N + 1), 9.0), Xc_lo=np.full((nx, d * N), -9.0),
              Xc_hi=np.full((nx, d * N), 9.0), U_lo=np.zeros((3, N)), U_hi=np.zeros((3, N)),
              phase_starts=np.array([0, 2, 6]))
    f = np.array([1.0, 1.0, 1.0, 0.8, 1.0, 1.0])
    b = type("B", (), {"interval_scale": {"segment_omega": f}})()
    TurnRateLimit(1, 2.0).narrow(None, box, b)
    w = SEGMENT_LIMIT_SHARE * 2.0
    om = TWIST.stop - 1
    assert np.allclose(box.Xc_hi[om], [9, 9, w, 0.8 * w, w, w])            # phase 1 = intervals 2..5
    assert np.allclose(box.X_hi[om], [9, 9, w, 0.8 * w, 0.8 * w, w, w])    # a mesh point: the smaller neighbour
    assert np.allclose(box.X_lo[om], -box.X_hi[om])


def test_segment_speed_bulge_is_tightened_squared(solved):
    from planner.ocp.field_limits import SpeedLimit

    job, att = solved
    N, ppi = att.intervals, att.ppi
    v_max = 1.0
    states = np.array(att.sim.states)
    states[:, 3:] = 0.0
    states[5 * ppi + 3, 3] = 1.02 * v_max                               # a bulge to 1.02 v_max in interval 5
    fake_sim = dataclasses.replace(att.sim, states=states, traction_N=np.zeros_like(att.sim.traction_N),
                                   wheel_speeds_rad_s=np.zeros_like(att.sim.wheel_speeds_rad_s))
    limit = SpeedLimit(0, v_max)
    nlp = job.planner.nlp(MESH, job.constraints + (limit,))          # with the segment's rows
    a = type("A", (), {"sim": fake_sim, "intervals": N, "nlp": nlp, "interval_scale": None,
                       "phase_times_s": None})()
    fake_job = type("J", (), {"constraints": (limit,), "robot": job.robot, "options": job.options,
                              "problem": job.problem, "cset": job.cset})()
    s = tightened_scales(fake_job, a)["segment_speed"]
    assert s[4:7] == pytest.approx([(1 / 1.02) ** 2 - 0.001] * 3) and np.all(np.delete(s, [4, 5, 6]) == 1.0)
