"""omniplan's sparse LDLᵀ (planner/_kkt.c) against NumPy, and inside IPOPT against MUMPS."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from planner.linsolve import kkt
from planner.solve.options import SolverOptions

pytestmark = pytest.mark.skipif(kkt.library_path() is None, reason="planner._kkt was not built")

I32 = np.int32


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(ctypes.c_void_p)


def _ref(v: int):
    return ctypes.byref(ctypes.c_int(v))


class MA27:
    """The four entry points, called as IPOPT calls them (1-based triplets)."""

    def __init__(self):
        self.lib = ctypes.CDLL(kkt.library_path())

    def analyse(self, n, irn, icn):
        self.n, self.irn, self.icn = n, irn.astype(I32), icn.astype(I32)
        self.icntl, self.cntl = np.zeros(30, I32), np.zeros(5)
        self.lib.ma27id_(_ptr(self.icntl), _ptr(self.cntl))
        self.ikeep, info = np.zeros(3 * n, I32), np.zeros(20, I32)
        self.nsteps, ops = ctypes.c_int(0), ctypes.c_double(0.0)
        iw, iw1 = np.zeros(1, I32), np.zeros(2 * n, I32)
        self.lib.ma27ad_(_ref(n), _ref(len(irn)), _ptr(self.irn), _ptr(self.icn), _ptr(iw), _ref(1), _ptr(self.ikeep),
                         _ptr(iw1), ctypes.byref(self.nsteps), _ref(0), _ptr(self.icntl), _ptr(self.cntl), _ptr(info),
                         ctypes.byref(ops))
        return info

    def factor(self, values, la=None, liw=None, info=None):
        info = self.analyse_info if info is None else info
        la = int(info[4]) if la is None else la
        liw = int(info[5]) if liw is None else liw
        self.a = np.zeros(max(la, len(values)))
        self.a[: len(values)] = values
        self.iw, self.maxfrt = np.zeros(liw, I32), ctypes.c_int(0)
        out = np.zeros(20, I32)
        self.lib.ma27bd_(_ref(self.n), _ref(len(values)), _ptr(self.irn), _ptr(self.icn), _ptr(self.a), _ref(la),
                         _ptr(self.iw), _ref(liw), _ptr(self.ikeep), ctypes.byref(self.nsteps),
                         ctypes.byref(self.maxfrt), _ptr(np.zeros(2 * self.n, I32)), _ptr(self.icntl), _ptr(self.cntl),
                         _ptr(out))
        return out

    def solve(self, b):
        x = np.array(b, float)
        w, iw1 = np.zeros(self.maxfrt.value), np.zeros(self.nsteps.value, I32)
        self.lib.ma27cd_(_ref(self.n), _ptr(self.a), _ref(len(self.a)), _ptr(self.iw), _ref(len(self.iw)), _ptr(w),
                         ctypes.byref(self.maxfrt), _ptr(x), _ptr(iw1), ctypes.byref(self.nsteps), _ptr(self.icntl),
                         _ptr(np.zeros(20, I32)))
        return x

    def run(self, irn, icn, values, n):
        """Analyse and factorize; on a too-small workspace grow it to the size asked for and factorize
        again, as IPOPT does."""
        self.analyse_info = self.analyse(n, irn, icn)
        la, liw = int(self.analyse_info[4]), int(self.analyse_info[5])
        for _ in range(4):
            info = self.factor(values, la=la, liw=liw)
            if info[0] == -3:
                liw = int(info[1])
            elif info[0] == -4:
                la = int(info[1])
            else:
                return info
        return info


def kkt_matrix(rng, nx, m, dual_diag):
    """A symmetric indefinite KKT matrix [[W, Jᵀ], [J, -dual_diag I]] with a sparse W and J."""
    W = rng.normal(size=(nx, nx)) * (rng.random((nx, nx)) < 0.15)
    W = W + W.T + np.diag(rng.uniform(0.5, 3.0, nx) * rng.choice([1.0, -0.2], nx, p=[0.8, 0.2]))
    J = rng.normal(size=(m, nx)) * (rng.random((m, nx)) < 0.2)
    J[np.arange(m), rng.choice(nx, m, replace=False)] += 2.0
    return np.block([[W, J.T], [J, -dual_diag * np.eye(m)]])


def triplets(rng, K):
    """K's entries as IPOPT-style 1-based triplets: each off-diagonal entry once, in a random triangle, some split
    into two duplicates that sum to it (MA27 sums duplicates), in a random order."""
    r, c = np.nonzero(np.triu(K))
    v = K[r, c]
    swap = rng.random(len(r)) < 0.5
    r, c = np.where(swap, c, r), np.where(swap, r, c)
    split = rng.random(len(r)) < 0.2
    part = rng.uniform(-1, 2, split.sum())
    r = np.concatenate([r, r[split]])
    c = np.concatenate([c, c[split]])
    v = np.concatenate([np.where(split, 0.0, v), v[split] * part])
    v[: len(split)][split] = K[r[: len(split)][split], c[: len(split)][split]] * (1 - part)
    order = rng.permutation(len(r))
    return r[order] + 1, c[order] + 1, v[order]


@pytest.mark.parametrize("seed", range(12))
def test_inertia_and_solution_match_numpy(seed):
    rng = np.random.default_rng(seed)
    nx = int(rng.integers(8, 70))
    K = kkt_matrix(rng, nx, int(rng.integers(1, nx // 2 + 2)), dual_diag=10.0 ** rng.uniform(-3, -1))
    irn, icn, v = triplets(rng, K)
    solver = MA27()
    info = solver.run(irn, icn, v, len(K))
    eig = np.linalg.eigvalsh(K)
    assert info[0] == 0
    assert info[14] == np.sum(eig < 0)
    b = rng.normal(size=len(K))
    x = solver.solve(b)
    assert np.allclose(x, np.linalg.solve(K, b), rtol=1e-8, atol=1e-8 * np.abs(np.linalg.solve(K, b)).max())


def refined(solver, K, b, steps=10):
    """``K x = b`` by the factorization and iterative refinement against ``K`` itself, as IPOPT refines
    every solve (up to 10 steps): ``(x, the relative residual)``."""
    x = solver.solve(b)
    for _ in range(steps):
        r = b - K @ x
        if np.abs(r).max() <= 1e-14 * np.abs(b).max():
            break
        x = x + solver.solve(r)
    return x, np.abs(b - K @ x).max() / np.abs(b).max()


def test_a_zero_pivot_is_raised_and_the_inertia_stays_right():
    """[[0, 1], [1, 0]] has no 1x1 pivot (MA27 would pivot 2x2): static pivoting raises the first pivot
    to -1e-8 (a zero diagonal: a constraint row), the second is then +1e8, and the inertia (one negative
    eigenvalue) is right; refinement against the matrix itself gives the solution."""
    K = np.array([[0.0, 1.0], [1.0, 0.0]])
    solver = MA27()
    info = solver.run(np.array([1, 1, 2]), np.array([1, 2, 2]), np.array([0.0, 1.0, 0.0]), 2)
    assert info[0] == 0 and info[14] == 1
    x, residual = refined(solver, K, np.array([2.0, 3.0]))
    assert residual < 1e-14 and np.allclose(x, [3.0, 2.0], rtol=1e-14)


def test_too_small_workspaces_ask_for_the_size_they_need():
    rng = np.random.default_rng(3)
    K = kkt_matrix(rng, 30, 10, 1e-2)
    irn, icn, v = triplets(rng, K)
    solver = MA27()
    info = solver.analyse(len(K), irn, icn)
    short_a = solver.factor(v, la=len(v) + 5, info=info)
    assert short_a[0] == -4 and short_a[1] == info[4]
    short_iw = solver.factor(v, liw=40, info=info)
    assert short_iw[0] == -3 and short_iw[1] >= 40
    assert solver.factor(v, la=int(short_a[1]), liw=int(info[5]), info=info)[0] == 0


def test_the_ordering_is_computed_once_per_pattern():
    rng = np.random.default_rng(5)
    K = kkt_matrix(rng, 41, 13, 1e-2)  # a size no other test uses: a pattern new to the cache
    irn, icn, v = triplets(rng, K)
    before = kkt.counts()["orderings"]
    first, second = MA27(), MA27()
    first.run(irn, icn, v, len(K))
    rebuilt = kkt.counts()["symbolic_rebuilt"]
    second.run(irn, icn, 2.0 * v, len(K))
    assert kkt.counts()["orderings"] == before + 1
    assert kkt.counts()["symbolic_rebuilt"] == rebuilt  # the second factorization used the kept symbolic one
    b = rng.normal(size=len(K))
    assert np.allclose(second.solve(b), 0.5 * first.solve(b))


def _check_against_numpy(solver, K, rng):
    """The factorization in ``solver`` solves with K as NumPy does."""
    b = rng.normal(size=len(K))
    exact = np.linalg.solve(K, b)
    assert np.allclose(solver.solve(b), exact, rtol=1e-8, atol=1e-8 * np.abs(exact).max())


def test_a_factorization_after_its_patterns_slot_was_refilled_builds_its_own_symbolic():
    """The symbolic factorization kept per pattern is named in IKEEP; after 16 other patterns refill every
    slot of the cache, the same IKEEP names nothing kept and the factorization builds its own: the same
    numbers either way (it must not use another pattern's)."""
    rng = np.random.default_rng(11)
    K = kkt_matrix(rng, 37, 11, 1e-2)
    irn, icn, v = triplets(rng, K)
    solver = MA27()
    info = solver.run(irn, icn, v, len(K))
    kept = solver.solve(np.arange(len(K), dtype=float))
    for size in range(18, 34):  # 16 random patterns, new to the cache
        other = kkt_matrix(rng, size, 5, 1e-2)
        MA27().run(*triplets(rng, other), len(other))
    before = kkt.counts()["symbolic_rebuilt"]
    again = solver.factor(v)
    assert kkt.counts()["symbolic_rebuilt"] == before + 1
    assert again[0] == 0 and again[14] == info[14] == np.sum(np.linalg.eigvalsh(K) < 0)
    assert np.array_equal(solver.solve(np.arange(len(K), dtype=float)), kept)
    _check_against_numpy(solver, K, rng)


@pytest.mark.slow
def test_factorizations_in_threads_at_once_stay_right():
    """IPOPT solves in several threads share the process's cache of orderings and symbolic factorizations
    (ctypes releases the GIL during each call): 4 threads, each analysing, factorizing and solving 12
    patterns, more than the cache holds, while the others refill it."""
    from concurrent.futures import ThreadPoolExecutor

    def work(seed):
        rng = np.random.default_rng(100 + seed)
        for _ in range(12):
            K = kkt_matrix(rng, int(rng.integers(40, 90)), int(rng.integers(5, 20)), 1e-2)
            irn, icn, v = triplets(rng, K)
            solver = MA27()
            for scale in (1.0, 3.0):
                info = solver.run(irn, icn, scale * v, len(K))
                assert info[0] == 0 and info[14] == np.sum(np.linalg.eigvalsh(scale * K) < 0)
                _check_against_numpy(solver, scale * K, rng)
        return True

    with ThreadPoolExecutor(4) as pool:
        assert all(pool.map(work, range(4)))


@pytest.mark.slow
def test_ipopt_with_ldl_finds_mumps_optimum_on_table3():
    from planner import Planner, load_problem
    from planner.ocp.transcription import Collocation

    problem = load_problem("problems/table3.yaml")
    method = Collocation(40, 3, "radau")
    durations = {}
    for name in ("ldl", "mumps"):
        planner = Planner(problem.robot, options=SolverOptions(linear_solver=name))
        result = planner.solve(problem, method=method, starts=1, refine=False)
        assert result.verified
        assert result.solver.linear_solver == name and result.solver.linear_solver_fallbacks == 0
        durations[name] = result.duration_s
    assert durations["ldl"] == pytest.approx(durations["mumps"], rel=1e-6)


def test_an_unknown_linear_solver_is_refused_when_the_options_are_made():
    with pytest.raises(ValueError, match="linear_solver"):
        SolverOptions(linear_solver="ma57")
    assert kkt.resolved("auto") == "ldl"


@pytest.mark.parametrize("seed", range(6))
def test_a_zero_dual_block_has_the_right_inertia_and_refined_solution(seed):
    """IPOPT's KKT matrix before any perturbation: the constraint rows' diagonal is exactly zero, so a
    constraint row that the minimum-degree order puts before its variables has a zero pivot. Static
    pivoting raises it; the inertia is the matrix's and, refined, so is the solution."""
    rng = np.random.default_rng(100 + seed)
    nx = int(rng.integers(20, 60))
    K = kkt_matrix(rng, nx, int(rng.integers(3, nx // 2)), dual_diag=0.0)
    irn, icn, v = triplets(rng, K)
    irn, icn = np.concatenate([irn, np.arange(1, len(K) + 1)]), np.concatenate([icn, np.arange(1, len(K) + 1)])
    v = np.concatenate([v, np.zeros(len(K))])  # every diagonal entry present, as IPOPT passes them
    before = kkt.counts()
    solver = MA27()
    info = solver.run(irn, icn, v, len(K))
    assert info[0] == 0
    assert info[14] == np.sum(np.linalg.eigvalsh(K) < 0)
    x, residual = refined(solver, K, rng.normal(size=len(K)))
    assert residual < 1e-10
    after = kkt.counts()
    assert after["perturbed"] == before["perturbed"] + 1 and after["rank_deficient"] == before["rank_deficient"]


def test_a_solve_that_fails_with_ldl_is_solved_again_with_mumps():
    """``FallbackSolver``: an LDLᵀ solve that does not converge (here: one iteration allowed) is made
    again with MUMPS (given the iterations it needs), whose solution and statistics are returned."""
    import casadi as ca

    x = ca.MX.sym("x", 2)
    nlp = {"x": x, "f": (x[0] - 1) ** 2 + 10 * (x[1] - x[0] ** 2) ** 2, "g": x[0] + x[1]}
    opts = SolverOptions(max_iter=1).ipopt()
    assert kkt.uses_ldl(opts)

    def build(o):
        if not kkt.uses_ldl(o):
            o = {**o, "ipopt": {**o["ipopt"], "max_iter": 100}}
        return ca.nlpsol("fallback_test", "ipopt", nlp, o)

    solver = kkt.nlpsol(build, opts)
    sol = solver(x0=[-1.0, 2.0], lbg=-10, ubg=10)
    stats = solver.stats()
    assert stats["linear_solver"] == "mumps" and stats["ldl_return_status"] == "Maximum_Iterations_Exceeded"
    assert kkt.converged(stats) and solver.fallbacks == 1
    assert np.allclose(np.asarray(sol["x"]).ravel(), [1.0, 1.0], atol=1e-6)
    assert kkt.nlpsol(build, SolverOptions(linear_solver="mumps").ipopt()).__class__ is not kkt.FallbackSolver


def test_without_the_extension_auto_is_mumps_and_ldl_is_refused(monkeypatch):
    """Where ``planner._kkt`` was not built (no C compiler at install time), ``auto`` means MUMPS and
    asking for the LDLᵀ is a clear error, not a failure inside IPOPT."""
    monkeypatch.setattr(kkt, "library_path", lambda: None)
    assert kkt.resolved("auto") == "mumps"
    assert SolverOptions().ipopt()["ipopt"]["linear_solver"] == "mumps"
    assert not kkt.uses_ldl(SolverOptions().ipopt())
    with pytest.raises(ValueError, match="not built"):
        SolverOptions(linear_solver="ldl")
    assert set(kkt.counts().values()) == {0}
