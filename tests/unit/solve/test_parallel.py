"""Independent solves in forked processes (:mod:`planner.solve.parallel`): the same results as one by one."""

import multiprocessing
import os
import sys

import casadi as ca
import numpy as np
import pytest

from planner.ocp.meshes import BENCH_MESH
from planner.ocp.transcription import Collocation
from planner.solve.api import solve
from planner.solve.options import SolverOptions
from planner.solve.parallel import default_workers, solve_all

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forking is used on Linux only")
forking = pytest.mark.skipif(not sys.platform.startswith("linux") or len(os.sched_getaffinity(0)) < 2,
                             reason="no forking here (one CPU or not Linux)")


@pytest.fixture
def one_thread(monkeypatch):
    """Earlier tests of the session may leave idle threads (a Dask client's): fork all the same."""
    import planner.solve.parallel

    monkeypatch.setattr(planner.solve.parallel.threading, "active_count", lambda: 1)


def _rosenbrock_calls(starts):
    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "f": (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2, "g": x[0] ** 2 + x[1] ** 2}
    solver = ca.nlpsol("s", "ipopt", nlp, {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}})
    return [(solver, {"x0": list(s), "lbg": 0.0, "ubg": 1.5}) for s in starts]


@forking
def test_parallel_calls_give_the_serial_results(one_thread):
    calls = _rosenbrock_calls([(-1.2, 1.0), (0.5, -0.5), (1.1, 0.2), (-0.3, -0.9)])
    serial = solve_all(calls, 1)
    parallel = solve_all(calls, 2)
    # the child's calls came back through the pipe, as NumPy arrays; the parent's as CasADi's DM
    assert all(isinstance(sol["x"], (np.ndarray, ca.DM)) for sol, _ in parallel)
    for (a, sa), (b, sb) in zip(serial, parallel, strict=True):
        np.testing.assert_array_equal(np.asarray(a["x"], float), np.asarray(b["x"], float))
        assert sa["iter_count"] == sb["iter_count"]
        assert sa["success"] and sb["success"]
    # the constrained optimum of Rosenbrock's function on the disc x^2 + y^2 <= 1.5
    x = np.asarray(serial[0][0]["x"], float).ravel()
    assert x[0] ** 2 + x[1] ** 2 == pytest.approx(1.5, abs=1e-6)   # active: (1, 1) is outside


class _FailsInChild:
    """A solver stand-in that raises in any process but the one that made it (leaving a mark file),
    and takes 0.3 s in that one."""

    def __init__(self, mark):
        self.pid, self.mark = os.getpid(), mark

    def __call__(self, **kw):
        if os.getpid() != self.pid:
            self.mark.write_text("called in a child")
            raise RuntimeError("child failure")
        import time

        time.sleep(0.3)   # long enough for the child to start and claim a call
        return {"x": np.array([kw["value"]])}

    def stats(self):
        return {"success": True, "pid": os.getpid()}


@forking
def test_a_failing_child_is_solved_in_the_parent(tmp_path, one_thread):
    f = _FailsInChild(tmp_path / "mark")
    out = solve_all([(f, {"value": float(i)}) for i in range(3)], 2)
    assert (tmp_path / "mark").exists()   # the child ran and failed
    assert [float(s["x"][0]) for s, _ in out] == [0.0, 1.0, 2.0]
    assert all(st["pid"] == os.getpid() for _, st in out)


class _Sleeps:
    """A solver stand-in that sleeps ``kw["seconds"]`` and reports the process it ran in."""

    def __call__(self, **kw):
        import time

        time.sleep(kw["seconds"])
        self.pid = os.getpid()
        return {"x": np.array([kw["seconds"]])}

    def stats(self):
        return {"success": True, "pid": self.pid}


@forking
def test_a_long_call_does_not_hold_back_the_others(one_thread):
    """Each process takes the next call left: the two short ones go to the process that did not take
    the long one (a fixed split, calls 0 and 2 here and 1 there, would queue call 2 behind call 0)."""
    f = _Sleeps()
    out = solve_all([(f, {"seconds": s}) for s in (1.0, 0.05, 0.05)], 2)
    pids = [st["pid"] for _, st in out]
    assert pids[1] == pids[2] != pids[0]
    assert [float(s["x"][0]) for s, _ in out] == [1.0, 0.05, 0.05]


def _report(q):
    q.put(default_workers())


@linux_only
def test_no_forking_inside_a_daemonic_worker():
    ctx = multiprocessing.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=_report, args=(q,), daemon=True)
    p.start()
    assert q.get(timeout=30) == 1
    p.join()


@forking
def test_the_multi_start_does_not_depend_on_the_processes(table3, one_thread):
    """Three starts on the bench mesh, side by side and one by one: the same plan to the last bit."""
    out = [solve(table3, options=SolverOptions(start_processes=w), method=BENCH_MESH, starts=3, refine=False)
           for w in (1, 2)]
    assert out[0].duration_s == out[1].duration_s
    assert out[0].verified and out[1].verified
    np.testing.assert_array_equal(out[0].controls.values, out[1].controls.values)


class _Clock:
    """An ``idle`` hook that records when and where it ran, and the results it was given."""

    def __init__(self):
        self.calls = []

    def __call__(self, results):
        import time

        self.calls.append((time.perf_counter(), os.getpid(), sorted(results)))
        return False


class _SleepsByProcess:
    """A solver stand-in whose sleeps depend on the process, not on which call it claimed: the parent
    sleeps ``parent_s`` per call, a child ``child_s[k]`` on its k-th call. Which process claims a call
    first is a race (a child forked under load starts late; an early one may claim call 0); with the
    sleeps tied to the process the timeline below holds either way."""

    def __init__(self, parent_s: float, child_s: tuple):
        self.parent, self.parent_s, self.child_s, self.done = os.getpid(), parent_s, child_s, 0

    def __call__(self, **kw):
        import time

        if os.getpid() == self.parent:
            seconds = self.parent_s
        else:
            seconds, self.done = self.child_s[min(self.done, len(self.child_s) - 1)], self.done + 1
        time.sleep(seconds)
        self.pid = os.getpid()
        return {"x": np.array([seconds])}

    def stats(self):
        return {"success": True, "pid": self.pid}


@forking
def test_idle_work_runs_in_the_parent_while_a_child_still_solves(one_thread):
    """The parent, out of calls, runs ``idle`` with the results so far before the child's long call
    ends, and again once that result came in; with one process (nothing to wait for) ``idle`` does
    not run. (Two calls: the parent's takes 0.3 s, the child's 1.5 s.)"""
    import time

    clock, f = _Clock(), _SleepsByProcess(0.3, (1.5,))
    t0 = time.perf_counter()
    out = solve_all([(f, {}), (f, {})], 2, idle=clock)
    mine = [i for i, (_, st) in enumerate(out) if st["pid"] == os.getpid()]
    assert all(pid == os.getpid() for _, pid, _ in clock.calls)
    assert len(mine) == 1                                               # one call each
    assert clock.calls[0][0] - t0 < 1.2 and clock.calls[0][2] == mine   # the long call still ran in the child
    assert clock.calls[-1][2] == [0, 1] and len(clock.calls) == 2       # once more with the child's result
    assert sorted(float(s["x"][0]) for s, _ in out) == [0.3, 1.5]
    serial = _Clock()
    solve_all([(_Sleeps(), {"seconds": 0.01})], 1, idle=serial)
    assert serial.calls == []


@forking
def test_results_stream_from_the_child_as_each_call_is_solved(one_thread):
    """A child sends each result when it is solved: the idle parent sees the child's short call
    while the child still runs its long one (three calls: the parent's take 0.6 s; the child's first
    0.05 s, its next 1.5 s)."""
    import time

    clock, f = _Clock(), _SleepsByProcess(0.6, (0.05, 1.5))
    t0 = time.perf_counter()
    out = solve_all([(f, {}), (f, {}), (f, {})], 2, idle=clock)
    seen = [(t - t0, got) for t, _, got in clock.calls]
    assert sorted(float(s["x"][0]) for s, _ in out) == [0.05, 0.6, 1.5]
    assert any(len(got) == 2 and t < 1.2 for t, got in seen), seen


@forking
def test_the_prepared_meshes_are_the_ones_refinement_solves(table3, one_thread):
    """``Job.prepare_meshes`` builds the race mesh and its refinement ahead; the default solve's final
    NLP is that very object, and the plan equals the one solved in a single process (no idle time,
    nothing prepared ahead) to the last bit."""
    from planner.solve.compiled import Job, Planner

    planner = Planner.for_problem(table3, SolverOptions())
    job = Job(planner, table3)
    method = job.phased(Collocation(table3.settings.intervals, table3.settings.degree, table3.settings.scheme))
    job.prepare_meshes(method)
    fine = planner.nlp(method.scaled(planner.options.race_factor).scaled(2.0), job.constraints)
    r = planner.solve(table3)
    assert r.solver_state.nlp is fine
    one = solve(table3, options=SolverOptions(start_processes=1))
    assert one.duration_s == r.duration_s
    np.testing.assert_array_equal(one.controls.values, r.controls.values)


@pytest.mark.slow
def test_starts_idle_builds_the_meshes_then_races_the_fastest_start(table3):
    """``StartsIdle`` (the idle parent's work, called here by hand): first the next meshes, then the
    race leg of the fastest start given so far, then nothing; the leg is the one the race would
    solve (the same duration to the bit), and a start that comes in faster gets its leg next."""
    from planner.solve.compiled import Job, Planner
    from planner.solve.strategy import StartsIdle, race_leg

    planner = Planner.for_problem(table3, SolverOptions())
    job = Job(planner, table3)
    method = job.phased(Collocation(table3.settings.intervals, table3.settings.degree, table3.settings.scheme))
    calls = [job.solve_call(method, T=max(m.duration_s, 0.05), amplitude=a, motion=m) for m, a in job.guesses(3)]
    results = {}
    for i, c in enumerate(calls):   # one after the other, each with its own stats
        results[i] = (c.solver(**c.arguments), dict(c.solver.stats()))
    made = {}
    idle = StartsIdle(job, method, calls, made)
    factor = planner.options.race_factor
    first = {0: results[0]}
    assert idle(first) is True and made == {}                       # the meshes
    assert idle(first) is True and factor in made[0].race_legs       # start 0's leg
    assert idle(first) is False                                     # nothing left for it
    fresh = race_leg(job, calls[0].attempt(job, *results[0], False), factor)
    assert made[0].race_legs[factor].T == fresh.T
    more = idle(results)
    fastest = min((a for a in made.values() if a.success), key=lambda a: a.T)
    assert more == (fastest is not made[0]) and factor in fastest.race_legs


@forking
def test_the_idle_parent_changes_no_plan(one_thread):
    """On the field benchmark the parent may run out of starts while the child still solves one
    (then it solves a race leg ahead, which the race reuses): the plan is the one a single process
    gives, to the last bit, whichever process took which start."""
    from planner import load_problem
    from tests.conftest import ROOT

    problem = load_problem(ROOT / "problems" / "field_benchmark.yaml")
    two = solve(problem, options=SolverOptions(start_processes=2))
    one = solve(problem, options=SolverOptions(start_processes=1))
    assert two.verified and one.duration_s == two.duration_s
    np.testing.assert_array_equal(one.controls.values, two.controls.values)
