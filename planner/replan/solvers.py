"""NLP solver variants of the re-planner, all on one compiled :class:`~planner.ocp.transcription.NLP`.

Every variant is a CasADi ``nlpsol`` function called with ``x0, lam_x0, lam_g0`` and the bounds of
:meth:`NLP.bounds <planner.ocp.transcription.NLP.bounds>`; the IPOPT variants through CasADi's buffers
(:class:`~planner.linsolve.buffered.BufferedFunction`, NumPy results):

``ipopt``
    IPOPT, NLP expanded to SX, restarted from the previous primal-dual point (the default: fastest
    measured, see ``benchmarks/replan.py``).
``ipopt-assembled``
    The same, not expanded: the derivatives assembled from one interval's
    (:mod:`planner.ocp.derivatives`), its cold solver too. Built and first-solved in 0.50 s against
    1.55 s (100 Hermite-Simpson intervals of Table III), each update a little slower (200 moved
    goals: p50 94 against 89 ms, p99 292 against 261 ms; measured 2026-12-16, README).
``ipopt-mx``
    The same, not expanded, CasADi's own derivatives (directional derivatives through the map).
``sqp-qrqp`` / ``sqp-osqp``
    CasADi's ``sqpmethod`` (exact Hessian, regularised) with the sparse active-set QP ``qrqp`` or
    the ADMM QP ``osqp``, up to 20 SQP iterations.
``rti-qrqp``
    The real-time iteration: one SQP step per update (``max_iter`` 1).
``fatrop``
    Not available here: FATROP needs the decision variables ordered stage by stage
    (``s0, u0, s1, u1, ...``) with each stage's gap-closing rows ``s_{k+1} - F(s_k, u_k)`` first;
    the transcription stores ``[H, X, Xc, U]`` by kind and couples the interval lengths ``H``
    across stages, so its structure detection fails ("constraint found depending on a state of the
    previous interval"). ``benchmarks/fatrop_compare.py`` builds a stage-ordered Hermite-Simpson
    NLP of the same physics by hand and measures FATROP against IPOPT on it (README, "Re-planning"):
    FATROP's iterations are cheaper but 1.6-2x as many, and it was not faster.
"""

from __future__ import annotations

import casadi as ca

from planner.linsolve.kkt import LDL_MAX_ITER_KEY, converged
from planner.solve.options import SolverOptions

#: The variants :func:`build_solver` knows.
VARIANTS = ("ipopt", "ipopt-assembled", "ipopt-mx", "sqp-qrqp", "sqp-osqp", "rti-qrqp", "fatrop")

#: IPOPT options of a warm restart from the previous primal-dual point: a small barrier and almost
#: no push of the variables and multipliers off their bounds
#: (measured on Table III, 60 updates each: median 322 -> 120 ms and 36 -> 16 iterations in the
#: model-predictive scenario, 233 -> 147 ms with the goal moved, against mu 1e-3 and pushes 1e-3).
#: ``fast_step_computation``: no residual check and refinement of each step's linear solve (the
#: plan is re-simulated anyway); 1000 updates each, the same plans, iterations and verified
#: fractions, p50 44.9 -> 37.3 ms (goal moved) and 42.4 -> 33.9 ms (model-predictive) (README).
#: ``warm_start_slack_bound_push`` / ``_frac`` 1e-3 (was 1e-8): the slacks of the inequality rows
#: start that far inside their bounds, so that the first steps after a moved goal are not cut to a few
#: percent of Newton's; 400 updates each, the same plans to 1.5e-4: median iterations 19 -> 17 and
#: p99 91 -> 75 ms with the goal moved, 16 -> 15 iterations model-predictive (README).
#: ``constr_viol_tol`` and ``acceptable_constr_viol_tol`` 1e-6: the plan's rows (defects, boundary states,
#: limits) are met to 1e-6 whatever the optimality tolerance (:data:`WARM_TOL`), also when IPOPT stops at
#: its acceptable level.
WARM_IPOPT = {"warm_start_init_point": "yes", "mu_init": 1e-5, "warm_start_bound_push": 1e-8,
              "warm_start_mult_bound_push": 1e-8, "warm_start_slack_bound_push": 1e-3,
              "warm_start_slack_bound_frac": 1e-3, "fast_step_computation": "yes", "constr_viol_tol": 1e-6,
              "acceptable_constr_viol_tol": 1e-6}

#: IPOPT's ``tol`` (its scaled NLP error) of the warm solves: 1e-4 (was the cold solve's 1e-6). IPOPT then
#: stops at the restart's barrier (``mu_init`` 1e-5 = ``tol / 10``) instead of lowering it to 1e-7, which
#: cost 6-8 iterations of short steps. Measured on Table III, 100 Hermite-Simpson intervals, 300 updates
#: each: median iterations 18 -> 8 (goal moved) and 15 -> 4 (model-predictive), p50 27.2 -> 17.7 ms and
#: 23.5 -> 11.6 ms; the plans 0.08-0.11 % longer than at 1e-6 (100 moved goals, paired); their ratio to
#: the cold multi-start (median of every 50th update) 1.0038 / 1.0023 over 1000 updates, against 1.0031 /
#: 1.0010 at 1e-6; 100 % verified either way (README).
WARM_TOL = 1e-4

#: IPOPT's iteration limit of a warm update (the cold solves keep ``SolverOptions.max_iter``, 1500): a
#: warm start that needs more goes on to the cold fallback. 200 was tried and is too low: among moving
#: opponents (``replan-bench --scenario opponents``, 100 updates, the same hour) two warm solves that
#: converge in 200-1000 iterations fell back to cold solves that fail among the circles (p99 4.5 s,
#: max 39 s against 0.14 s and 4.4 s); with 1000 the run is the uncapped one's (p99 142.5 / 139.6 ms).
WARM_MAX_ITER = 1000


def ipopt_options(options: SolverOptions, warm: bool, expand: bool | None = None, tol: float = WARM_TOL) -> dict:
    """The ``nlpsol`` options of IPOPT, for a warm restart (IPOPT's ``tol``: ``tol``) or a cold solve
    (``options.tol``)."""
    base = options.ipopt()
    ip = {**base["ipopt"], **(WARM_IPOPT if warm else {})}
    if warm:
        ip = {**ip, "tol": float(tol), "acceptable_tol": max(float(tol), ip.get("acceptable_tol", 0.0)),
              "max_iter": min(int(ip.get("max_iter", WARM_MAX_ITER)), WARM_MAX_ITER)}
        if LDL_MAX_ITER_KEY in base:
            base = {**base, LDL_MAX_ITER_KEY: min(int(base[LDL_MAX_ITER_KEY]), WARM_MAX_ITER)}
    return {**base, "expand": options.expand if expand is None else expand, "ipopt": ip}


def build_cold_solver(nlp, options: SolverOptions, variant: str, callback: ca.Callback | None = None) -> ca.Function:
    """The cold IPOPT solver (first solve, fallbacks) that goes with ``variant``: not expanded for
    ``ipopt-assembled``, else as ``options`` say; ``callback``: IPOPT's ``iteration_callback`` (a
    deadline's :class:`~planner.replan.deadline.WallClockStop`; the IPOPT variants only)."""
    stop = {} if callback is None or not variant.startswith("ipopt") else {"iteration_callback": callback}
    if variant == "ipopt-assembled":
        return nlp.solver({**ipopt_options(options, warm=False, expand=False), **stop}, assembled=True,
                          buffered=True)
    return nlp.solver({**ipopt_options(options, warm=False), **stop}, buffered=True)


def _problem(nlp, options: SolverOptions) -> dict:
    """The ``{x, p, f, g}`` dict of ``nlp`` (through the public ``oracle()`` of its IPOPT function)."""
    oracle = nlp.solver(ipopt_options(options, warm=False)).oracle()
    x = ca.MX.sym("x", oracle.sparsity_in(0))
    p = ca.MX.sym("p", oracle.sparsity_in(1))
    out = oracle(x, p)
    return {"x": x, "p": p, "f": out[0], "g": out[1]}


def _sqp(nlp, options: SolverOptions, qpsol: str, max_iter: int) -> ca.Function:
    qp_opts = {"error_on_fail": False}
    if qpsol == "qrqp":
        qp_opts.update(print_iter=False, print_header=False, print_info=False)
    elif qpsol == "osqp":
        qp_opts.update(osqp={"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7, "max_iter": 10000},
                       warm_start_primal=True)
    opts = {"qpsol": qpsol, "qpsol_options": qp_opts, "max_iter": int(max_iter), "print_header": False,
            "print_iteration": False, "print_status": False, "print_time": False,
            "hessian_approximation": "exact", "convexify_strategy": "regularize", "tol_pr": options.tol,
            "tol_du": options.tol, "error_on_fail": False, "expand": True}
    return ca.nlpsol("omniplan_sqp", "sqpmethod", _problem(nlp, options), opts)


def build_solver(nlp, options: SolverOptions, variant: str = "ipopt", tol: float = WARM_TOL,
                 callback: ca.Callback | None = None) -> ca.Function:
    """The warm-restart solver ``variant`` (:data:`VARIANTS`) of ``nlp``; ``tol``: IPOPT's tolerance
    of the IPOPT variants (:data:`WARM_TOL`); ``callback``: IPOPT's ``iteration_callback`` (e.g.
    :class:`planner.replan.deadline.WallClockStop`; the IPOPT variants only).

    Raises
    ------
    ValueError
        An unknown variant.
    NotImplementedError
        ``fatrop`` (see the module docstring).
    """
    stop = {} if callback is None else {"iteration_callback": callback}
    if variant == "ipopt":
        return nlp.solver({**ipopt_options(options, warm=True, expand=True, tol=tol), **stop}, buffered=True)
    if variant == "ipopt-assembled":
        return nlp.solver({**ipopt_options(options, warm=True, expand=False, tol=tol), **stop}, assembled=True,
                          buffered=True)
    if variant == "ipopt-mx":
        return nlp.solver({**ipopt_options(options, warm=True, expand=False, tol=tol), **stop}, assembled=False,
                          buffered=True)
    if variant in ("sqp-qrqp", "sqp-osqp"):
        return _sqp(nlp, options, variant.split("-")[1], 20)
    if variant == "rti-qrqp":
        return _sqp(nlp, options, "qrqp", 1)
    if variant == "fatrop":
        raise NotImplementedError("fatrop: the NLP's variables are ordered by kind ([H, X, Xc, U]), not stage by "
                                  "stage, and H couples the stages: structure detection fails (see "
                                  "planner.replan.solvers)")
    raise ValueError(f"solver must be one of {VARIANTS}, got {variant!r}")


__all__ = ["VARIANTS", "WARM_IPOPT", "WARM_MAX_ITER", "WARM_TOL", "build_solver", "converged", "ipopt_options"]
