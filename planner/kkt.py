"""IPOPT's linear solver: omniplan's sparse LDLᵀ (``"ldl"``) or MUMPS (``"mumps"``).

Every IPOPT iteration factorizes the KKT matrix of the NLP once or more (more when IPOPT corrects
its inertia) and solves with it a few times. CasADi's IPOPT ships MUMPS, which is built for large
systems: on the re-planner's KKT systems (Table III, 100 Hermite-Simpson intervals, about 4,000
rows) it spent 55 of an update's 90 ms in the linear solver (IPOPT's own timing statistics).

``planner/_kkt.c`` is a small sparse LDLᵀ for these systems, compiled at install time
(``setup.py``): a minimum-degree ordering kept per sparsity pattern (a compiled NLP's pattern does
not change from solve to solve), an up-looking factorization with 1x1 pivots and no pivoting, and
the inertia from the signs of D. A zero pivot (a constraint row, whose diagonal is zero, ordered
before all of its variables) makes it order again, keeping the rows with a zero diagonal until a
neighbour is eliminated; that ordering is kept for the pattern. IPOPT drives it through its own MA27 interface
(``linear_solver ma27``, the library named by ``hsllib``): IPOPT's inertia correction,
perturbation of singular systems and iterative refinement are unchanged. It is not HSL's MA27.

Without pivoting a factorization can be inaccurate where MUMPS's threshold pivoting would not be;
IPOPT refines every solve against the unfactored matrix and perturbs the system when that fails,
and every plan is re-simulated before it is called verified either way. ``linear_solver="mumps"``
(:class:`planner.options.SolverOptions`) goes back to MUMPS.
"""

from __future__ import annotations

import ctypes
from functools import cache

#: The linear solvers :func:`ipopt_linear_solver` knows; ``"auto"`` is ``"ldl"`` where it was built.
LINEAR_SOLVERS = ("auto", "ldl", "mumps")


@cache
def library_path() -> str | None:
    """Path of the compiled LDLᵀ (the ``planner._kkt`` extension), or None where it was not built."""
    try:
        from . import _kkt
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


def counts() -> dict:
    """What the LDLᵀ has done in this process (zeros where it was not built).

    Returns
    -------
    dict
        ``orderings``: minimum-degree orderings computed (the other analyses took the ordering
        kept for their sparsity pattern); ``reorderings``: orderings made again after a zero
        pivot, keeping rows with a zero diagonal (constraint rows) until one of their
        neighbours is eliminated; ``rank_deficient``: factorizations reported rank-deficient to
        IPOPT (it then perturbs the system).
    """
    out = (ctypes.c_long * 4)()
    path = library_path()
    if path is not None:
        ctypes.CDLL(path).omniplan_kkt_counts(out)
    return {"orderings": out[0], "reorderings": out[1], "perturbed": out[2], "rank_deficient": out[3]}
