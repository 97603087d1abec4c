"""IPOPT's linear solver: omniplan's sparse LDLᵀ (``"ldl"``) or MUMPS (``"mumps"``).

Every IPOPT iteration factorizes the KKT matrix of the NLP once or more (more when IPOPT corrects
its inertia) and solves with it a few times. CasADi's IPOPT ships MUMPS, which is built for large
systems: on the re-planner's KKT systems (Table III, 100 Hermite-Simpson intervals, 6,508 rows)
it spent 55 of an update's 90 ms in the linear solver (IPOPT's own timing statistics).

``planner/_kkt.c`` is a small sparse LDLᵀ for these systems, compiled at install time
(``setup.py``): a minimum-degree ordering and the symbolic factorization in it, both kept per
sparsity pattern (a compiled NLP's pattern does not change from solve to solve; keeping the
symbolic part made a 40-interval Radau factorization 1.04 -> 0.75 ms, the same numbers; 0.59 ms with
the row maxima found without libm's ``fmax``), an
up-looking factorization with 1x1 pivots and no pivot search,
the inertia from the signs of D, and static pivoting (as PARDISO does): a pivot below
``ma27_pivtol`` (1e-8) times the largest entry of its row (a constraint row ordered before its
variables has a zero pivot) is raised to that size. IPOPT drives it through its own MA27 interface
(``linear_solver ma27``, the library named by ``hsllib``): IPOPT's inertia correction,
perturbation of singular systems and iterative refinement are unchanged. It is not HSL's MA27.

Without pivoting a factorization can be inaccurate where MUMPS's threshold pivoting would not be;
IPOPT refines every solve against the unperturbed matrix (and perturbs the system when that
fails), and every plan is re-simulated before it is called verified either way. ``linear_solver="mumps"``
(:class:`planner.solve.options.SolverOptions`) goes back to MUMPS.
"""

from __future__ import annotations

import ctypes
from functools import cache

from planner.linsolve.buffered import BufferedFunction

#: The linear solvers :func:`ipopt_linear_solver` knows; ``"auto"`` is ``"ldl"`` where it was built.
LINEAR_SOLVERS = ("auto", "ldl", "mumps")


@cache
def library_path() -> str | None:
    """Path of the compiled LDLᵀ (the ``planner._kkt`` extension), or None where it was not built."""
    try:
        from planner.linsolve import _kkt
    except ImportError:
        return None
    return _kkt.__file__


def resolved(name: str) -> str:
    """The linear solver ``name`` stands for: ``"auto"`` -> ``"ldl"`` if built, else ``"mumps"``.

    Raises
    ------
    ValueError
        For a name not in :data:`LINEAR_SOLVERS`, or ``"ldl"`` where it was not built.
    """
    if name not in LINEAR_SOLVERS:
        raise ValueError(f"linear_solver must be one of {LINEAR_SOLVERS}, got {name!r}")
    if name == "auto":
        return "ldl" if library_path() is not None else "mumps"
    if name == "ldl" and library_path() is None:
        raise ValueError("linear_solver 'ldl': planner._kkt was not built (no C compiler at install time?); "
                         "reinstall with a C compiler or use 'mumps'")
    return name


def ipopt_linear_solver(name: str, mumps_pivot_order: int = 0, mumps_scaling: bool = False) -> dict:
    """IPOPT options selecting the linear solver ``name`` (see :func:`resolved`)."""
    if resolved(name) == "ldl":
        # MC19 scaling is HSL's and is not in the library: IPOPT's scaling of the NLP stays.
        return {"linear_solver": "ma27", "hsllib": library_path(), "linear_system_scaling": "none"}
    scaling = {} if mumps_scaling else {"mumps_scaling": 0, "mumps_permuting_scaling": 0}
    return {"linear_solver": "mumps", "mumps_pivot_order": mumps_pivot_order, **scaling}


def uses_ldl(options: dict) -> bool:
    """Whether the ``nlpsol`` options ``options`` select the LDLᵀ (:func:`ipopt_linear_solver`)."""
    ip = options.get("ipopt", {})
    return ip.get("linear_solver") == "ma27" and ip.get("hsllib") is not None and ip.get("hsllib") == library_path()


def with_mumps(options: dict) -> dict:
    """The ``nlpsol`` options ``options`` with MUMPS as the linear solver instead of the LDLᵀ."""
    ip = {k: v for k, v in options["ipopt"].items() if k not in ("linear_solver", "hsllib", "linear_system_scaling")}
    return {**options, "ipopt": {**ip, **ipopt_linear_solver("mumps")}}


def converged(stats: dict) -> bool:
    """Whether an IPOPT solve succeeded (its acceptable level included), from its ``stats()``."""
    return bool(stats.get("success")) or stats.get("return_status") == "Solved_To_Acceptable_Level"


#: The key of an ``nlpsol`` options dict that carries the LDLᵀ's own iteration limit (not CasADi's).
LDL_MAX_ITER_KEY = "omniplan_ldl_max_iter"


class FallbackSolver:
    """An IPOPT solver with the LDLᵀ that solves again with MUMPS when it does not converge.

    Called like the CasADi ``nlpsol`` function it wraps (keyword arguments ``x0``, ``lbx`` ...), and
    ``stats()`` gives the statistics of the solve that produced the returned solution. After a
    fallback they hold ``linear_solver: "mumps"`` and ``ldl_return_status``, the LDLᵀ solve's status;
    otherwise ``linear_solver: "ldl"``. Without pivoting the LDLᵀ can be inaccurate where MUMPS is not
    (measured: the 200-interval refinement solve of one field problem of the tests, a triangle
    obstacle for the four-wheel robot, IPOPT's restoration ending in ``Infeasible_Problem_Detected``).
    A solve that fails for another reason (an infeasible problem, the iteration limit) is also made
    again: each failed solve costs a second one.

    Parameters
    ----------
    build : callable
        ``build(options) -> casadi.Function``, the ``nlpsol`` of the NLP for some options.
    options : dict
        ``nlpsol`` options selecting the LDLᵀ (:func:`uses_ldl`).
    ldl_max_iter : int or None
        The LDLᵀ solve's own iteration limit (below IPOPT's ``max_iter``, which MUMPS keeps): where
        the LDLᵀ's steps are poor it crawls (measured: 841 iterations on a mecanum robot's straight
        move where MUMPS takes 21; a sideways one ran into the 1500 limit, 28 s against 1.6 s), so
        past this it is given up for MUMPS early. ``None``: IPOPT's own.
    """

    def __init__(self, build, options: dict, ldl_max_iter: int | None = None):
        options = dict(options)
        key_cap = options.pop(LDL_MAX_ITER_KEY, None)      # CasADi must not see omniplan's key
        ldl_max_iter = key_cap if ldl_max_iter is None else ldl_max_iter
        self._build, self._options = build, options
        primary = options
        if ldl_max_iter is not None:
            ip = options.get("ipopt", {})
            cap = min(int(ldl_max_iter), int(ip.get("max_iter", ldl_max_iter)))
            primary = {**options, "ipopt": {**ip, "max_iter": cap}}
        self.primary = build(primary)
        self._fallback = None
        self._stats: dict = {}
        self.fallbacks = 0

    def oracle(self):
        """The NLP (``casadi.Function.oracle`` of the LDLᵀ solver)."""
        return self.primary.oracle()

    def __call__(self, **arguments) -> dict:
        sol = self.primary(**arguments)
        stats = dict(self.primary.stats())
        if converged(stats) or stats.get("return_status") == "User_Requested_Stop":
            self._stats = {**stats, "linear_solver": "ldl"}   # a stop asked for is no failure of the LDLᵀ
            return sol
        if self._fallback is None:
            self._fallback = self._build(with_mumps(self._options))
        self.fallbacks += 1
        sol = self._fallback(**arguments)
        self._stats = {**dict(self._fallback.stats()), "linear_solver": "mumps",
                       "ldl_return_status": stats.get("return_status")}
        return sol

    def stats(self) -> dict:
        """The statistics of the last call's returned solve (see the class docstring)."""
        return self._stats


def nlpsol(build, options: dict, buffered: bool = False):
    """``build(options)``, wrapped in a :class:`FallbackSolver` when the options select the LDLᵀ
    (with the options' :data:`LDL_MAX_ITER_KEY`, which is taken out before CasADi sees them);
    ``buffered``: each CasADi function called through its buffers
    (:class:`~planner.linsolve.buffered.BufferedFunction`: NumPy results, about 1.5 ms less per call
    on the re-planner's NLPs)."""
    options = dict(options)
    cap = options.pop(LDL_MAX_ITER_KEY, None)
    if buffered:
        build = _buffered(build)
    return FallbackSolver(build, options, ldl_max_iter=cap) if uses_ldl(options) else build(options)


def _buffered(build):
    """``build``, its function wrapped in a :class:`~planner.linsolve.buffered.BufferedFunction`."""
    def built(options: dict) -> BufferedFunction:
        return BufferedFunction(build(options))
    return built


def counts() -> dict:
    """What the LDLᵀ has done in this process (zeros where it was not built).

    Returns
    -------
    dict
        ``orderings``: minimum-degree orderings computed (the other analyses took the ordering
        kept for their sparsity pattern); ``perturbed``: factorizations in which a pivot was raised
        (static pivoting); ``rank_deficient``: factorizations reported rank-deficient to IPOPT (a
        pivot that is not finite; IPOPT then perturbs the system); ``factorizations`` and
        ``solves``: calls; ``factor_time_s`` and ``solve_time_s``: their summed wall time [s];
        ``factor_flops``: the factorizations' multiply-adds (the sum over columns of the squared
        column counts of L); ``symbolic_rebuilt``: factorizations that found no symbolic
        factorization kept for their pattern (its cache slot refilled since the analysis) and built
        their own.
    """
    out = (ctypes.c_long * 6)()
    times = (ctypes.c_double * 3)()
    path = library_path()
    if path is not None:
        lib = ctypes.CDLL(path)
        lib.omniplan_kkt_counts(out)
        lib.omniplan_kkt_times(times)
    return {"orderings": out[0], "perturbed": out[1], "rank_deficient": out[2], "factorizations": out[3],
            "solves": out[4], "symbolic_rebuilt": out[5],
            "factor_time_s": times[0], "solve_time_s": times[1], "factor_flops": times[2]}
