"""The LDLᵀ solve's own iteration limit: the primary solver gets ``min(ldl_max_iter, max_iter)``, the
MUMPS fallback the full ``max_iter``, and CasADi never sees omniplan's key."""

from planner.linsolve.kkt import LDL_MAX_ITER_KEY, FallbackSolver, nlpsol
from planner.solve.options import SolverOptions


class _Fake:
    """A stand-in nlpsol: records its options; 'converges' only when told."""

    def __init__(self, options, ok):
        self.options, self.ok = options, ok

    def __call__(self, **arguments):
        return {"x": 0.0}

    def stats(self):
        return {"success": self.ok, "return_status": "Solve_Succeeded" if self.ok else "Maximum_Iterations_Exceeded"}


def test_the_ldl_gets_its_own_limit_and_mumps_the_full_one():
    built = []

    def build(options):
        assert LDL_MAX_ITER_KEY not in options
        fake = _Fake(options, ok="mumps" in str(options))
        built.append(fake)
        return fake

    opts = SolverOptions(linear_solver="ldl", max_iter=1500, ldl_max_iter=300).ipopt()
    assert opts[LDL_MAX_ITER_KEY] == 300
    solver = nlpsol(build, opts)
    assert isinstance(solver, FallbackSolver)
    assert built[0].options["ipopt"]["max_iter"] == 300
    solver(x0=0.0)
    assert solver.stats()["linear_solver"] == "mumps" and solver.stats()["ldl_return_status"] == \
        "Maximum_Iterations_Exceeded"
    assert built[1].options["ipopt"]["max_iter"] == 1500
    # a limit above max_iter changes nothing; without the LDLᵀ the key is dropped and nothing wraps
    FallbackSolver(build, SolverOptions(linear_solver="ldl", max_iter=200, ldl_max_iter=300).ipopt())
    assert built[-1].options["ipopt"]["max_iter"] == 200
    plain = nlpsol(build, SolverOptions(linear_solver="mumps").ipopt())
    assert isinstance(plain, _Fake) and plain.options["ipopt"]["max_iter"] == 1500
