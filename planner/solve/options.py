"""Options of the NLP solver and of the planner's solve loop."""

from __future__ import annotations

import dataclasses

from planner.check.verdict import Tolerances
from planner.linsolve.kkt import LDL_MAX_ITER_KEY, ipopt_linear_solver, resolved


@dataclasses.dataclass(frozen=True)
class SolverOptions:
    """Options of the NLP solver and of the solve loop.

    Attributes
    ----------
    max_iter : int
        IPOPT iteration limit per solve.
    ldl_max_iter : int
        The iteration limit of a solve with omniplan's LDLᵀ (default 300): past it the solve is made
        again with MUMPS, which keeps ``max_iter``. On the shipped problems a converging LDLᵀ solve
        took at most 246 iterations except two that crawled (1059 and 841 iterations, where MUMPS
        takes tens) and two that ran into ``max_iter`` (measured; docs/linear-solver.md).
    tol : float
        IPOPT's convergence tolerance (its scaled NLP error). 1e-6 (was 1e-8): on Table III's
        default pipeline the duration moves by 9e-5 s (2e-5 of it), far inside the mesh's error
        estimate (1.5e-3 s), for 4 and 8 fewer IPOPT iterations on its two fine meshes (measured:
        README, Speed).
    print_level : int
        IPOPT verbosity (0 silent).
    linear_solver : str
        IPOPT's linear solver (:mod:`planner.linsolve.kkt`): ``"auto"`` (default: ``"ldl"`` where it was
        built at install time, else ``"mumps"``), ``"ldl"`` (omniplan's sparse LDLᵀ, through
        IPOPT's MA27 interface; re-plans 1.7-1.9x and cold 40-interval solves 1.45x faster than MUMPS,
        measured: README, Speed)
        or ``"mumps"`` (ships with CasADi).
    mumps_pivot_order : int
        MUMPS ordering; 0 (AMD) measured ~30 % faster than the default on these banded KKT systems.
    mumps_scaling : bool
        MUMPS's own row/column scaling and permuting scaling; off (the NLP is scaled by the model)
        measured ~20 % faster per iteration on Table III's 200-interval mesh, same iterates.
    expand : bool
        Expand the NLP to CasADi SX before solving: building takes ~1 s longer (100 intervals)
        but each IPOPT iteration evaluates ~2x faster; worth it when one mesh is re-solved many
        times (re-planning with new boundary conditions), not for a single solve.
    assembled_derivatives : bool
        Without ``expand``: hand IPOPT the NLP's Jacobian and Lagrangian Hessian assembled from
        one interval's derivatives (:mod:`planner.ocp.derivatives`; equal to CasADi's own to rounding)
        instead of CasADi's directional derivatives through the mapped graph: 4-5x cheaper to
        evaluate, built in 0.04-0.14 s per mesh (measured: README, Speed).
    check_integrator : str
        Integrator of the verification: ``"cvodes"`` (CasADi's CVODES, default; agrees with scipy
        to ~1e-7 on Table III) or ``"scipy"`` (``solve_ivp`` DOP853, about 1.3x slower on the
        4 kHz grid of a ramped plan, and 0.4 s to import).
    mesh_tolerance : float
        Relative Richardson error estimate of the duration that ends refinement (0.002 = 0.2 %).
    max_intervals : int
        Finest mesh refinement may reach.
    warm_mu_init : float
        IPOPT's initial barrier parameter when a solve starts from an earlier solution (a finer mesh,
        tighter margins): small, so that IPOPT stays in that solution's basin.
    warm_bound_push : float
        IPOPT's ``bound_push``/``bound_frac`` (the variables') for those solves: the earlier
        solution sits on its active limits and is pushed off them by this little only (IPOPT's
        1e-2 cost 53 instead of 34 iterations on Table III's 200-interval mesh).
    restart_mu_init : float
        IPOPT's initial barrier parameter when a solve restarts from the same NLP's primal-dual
        point (a back-off with tightened limits, a re-plan with ``warm_start``); the bounds and
        multipliers are pushed by 1e-9 only. 1e-6 (was 1e-5): 234 instead of 329 IPOPT iterations
        over the 13-15 back-offs of 12 random bench problems, the same plans to 2e-5 s.
    warm_slack_push : float
        IPOPT's ``slack_bound_push``/``slack_bound_frac`` for the solves from an earlier solution:
        how far the slacks of the inequality rows (traction, wheel speed, clearance) start inside
        their bounds. 1e-2 (was ``warm_bound_push``, 1e-6): a slack pushed by 1e-6 makes its barrier
        term stiff and IPOPT's first steps tiny; on the field benchmark 38 -> 30 iterations on 99
        intervals and 46 -> 34 on 198, and over the default bench's ``full`` solves 1377 -> 910
        iterations, the same durations to 2e-7 relative but one (+0.13 %, another local optimum,
        verified) (README, Speed).
    restart_slack_push : float
        IPOPT's ``warm_start_slack_bound_push``/``..._frac`` for the restarts of
        ``restart_mu_init``: a back-off tightens rows that the previous point crosses, and slacks
        put 1e-9 inside their new bounds cut the first 16 steps to 1e-8-0.1 of Newton's. 1e-3: the
        field benchmark's back-off on 198 intervals 29 -> 16 iterations, the same plan to 1e-9 s.
    race_factor : float
        Every distinct converged start is re-solved on a mesh this many times finer than the
        first before the best one is kept (:func:`planner.solve.strategy.race`).
    race_distinct : float
        Relative duration difference above which two converged starts count as distinct local
        optima (and both race).
    race_window : float
        Starts more than this fraction slower than the fastest converged one do not race (on the
        field benchmark the two others were 4 % and 4.5 % slower and stayed slower once refined).
    obstacle_margin_m : float
        Extra distance [m] the optimizer keeps from obstacles and the keep-in edge at its points, so
        that the path between points (checked densely, -1 mm accepted) stays clear.
    field_paths : int
        On a field with obstacles, the most distinct ways around that the multi-start tries
        (each its own first guess; :func:`planner.field.visibility.candidate_paths`).
    ramp_rows_hz : float
        With ramped voltages, the check grid (and ``trajectory.csv``, whose rows hold their
        voltages) has at least this many points per second [Hz]. Held at 1 kHz, a ramp that rides
        the traction limit near top speed overshoots it by about 1 % (the back-EMF nearly cancels
        the voltage, so the traction is very sensitive to it); at 4 kHz the rows pass the check
        (tested).
    check_factor : int
        The check grid has ``check_factor * (degree + 1)`` points per interval (>= 10x the
        collocation points).
    start_processes : int or None
        Processes the multi-start's first attempts are solved in side by side (forked, parent
        included; :mod:`planner.solve.parallel`); ``None`` (default): 2 where forking is safe and two
        CPUs are free, else 1; 1: one after the other. The results do not depend on it.
    tolerances : Tolerances
        Acceptance thresholds of the verification.
    """

    max_iter: int = 1500
    ldl_max_iter: int = 300
    tol: float = 1e-6
    print_level: int = 0
    linear_solver: str = "auto"
    mumps_pivot_order: int = 0
    mumps_scaling: bool = False
    expand: bool = False
    assembled_derivatives: bool = True
    check_integrator: str = "cvodes"
    mesh_tolerance: float = 0.002
    max_intervals: int = 320
    race_factor: float = 2.5
    race_distinct: float = 1e-4
    race_window: float = 0.02
    warm_mu_init: float = 1e-4
    warm_bound_push: float = 1e-6
    restart_mu_init: float = 1e-6
    warm_slack_push: float = 1e-2
    restart_slack_push: float = 1e-3
    obstacle_margin_m: float = 0.003
    field_paths: int = 3
    ramp_rows_hz: float = 4000.0
    check_factor: int = 10
    start_processes: int | None = None
    tolerances: Tolerances = Tolerances()

    def __post_init__(self):
        resolved(self.linear_solver)  # a clear error now rather than inside the first solve

    def ipopt(self) -> dict:
        """The ``nlpsol`` options dict."""
        return {"print_time": False, "expand": self.expand, LDL_MAX_ITER_KEY: self.ldl_max_iter,
                "ipopt": {"max_iter": self.max_iter, "tol": self.tol, "print_level": self.print_level,
                          "sb": "yes",
                          **ipopt_linear_solver(self.linear_solver, self.mumps_pivot_order, self.mumps_scaling),
                          "acceptable_tol": 1e-6, "acceptable_iter": 10}}

    def warm_ipopt(self) -> dict:
        """:meth:`ipopt` for a solve from an earlier solution (small barrier, small bound push)."""
        base = self.ipopt()
        push, slack = self.warm_bound_push, self.warm_slack_push
        return {**base, "ipopt": {**base["ipopt"], "mu_init": self.warm_mu_init, "bound_push": push,
                                  "bound_frac": push, "slack_bound_push": slack, "slack_bound_frac": slack}}

    def restart_ipopt(self, base: dict) -> dict:
        """``base`` (an :meth:`ipopt` dict) for a restart from the same NLP's primal-dual point."""
        push = {k: 1e-9 for k in ("warm_start_bound_push", "warm_start_mult_bound_push")}
        return {**base, "ipopt": {**base["ipopt"], "warm_start_init_point": "yes", "mu_init": self.restart_mu_init,
                                  "warm_start_slack_bound_push": self.restart_slack_push,
                                  "warm_start_slack_bound_frac": self.restart_slack_push, **push}}
