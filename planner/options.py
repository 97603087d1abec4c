"""Options of the NLP solver and of the planner's solve loop."""

from __future__ import annotations

import dataclasses

from .verify import Tolerances


@dataclasses.dataclass(frozen=True)
class SolverOptions:
    """Options of the NLP solver and of the solve loop.

    Attributes
    ----------
    max_iter : int
        IPOPT iteration limit per solve.
    tol : float
        IPOPT convergence tolerance.
    print_level : int
        IPOPT verbosity (0 silent).
    linear_solver : str
        IPOPT's linear solver (``mumps`` ships with CasADi).
    mumps_pivot_order : int
        MUMPS ordering; 0 (AMD) measured ~30 % faster than the default on these banded KKT systems.
    expand : bool
        Expand the NLP to CasADi SX before solving: building takes ~1 s longer (100 intervals)
        but each IPOPT iteration evaluates ~2x faster; worth it when one mesh is re-solved many
        times (re-planning with new boundary conditions), not for a single solve.
    check_integrator : str
        Integrator of the verification: ``"scipy"`` (``solve_ivp`` DOP853, default) or
        ``"cvodes"`` (CasADi's CVODES, about 5x faster; agrees with scipy to ~1e-7 on Table III).
    mesh_tolerance : float
        Relative duration change between meshes that ends refinement (0.005 = 0.5 %).
    max_intervals : int
        Finest mesh refinement may reach.
    warm_mu_init : float
        IPOPT's initial barrier parameter when a solve starts from an earlier solution (a finer mesh,
        tighter margins): small, so that IPOPT stays in that solution's basin.
    race_intervals : int
        Every distinct converged start is refined to about this many intervals before the best
        one is kept (:func:`planner.strategy.race`).
    obstacle_margin_m : float
        Extra distance [m] the optimizer keeps from obstacles and the keep-in edge at its points, so
        that the path between points (checked densely, -1 mm accepted) stays clear.
    field_paths : int
        On a field with obstacles, the most distinct ways around that the multi-start tries
        (each its own first guess; :func:`planner.field_geometry.candidate_paths`).
    ramp_rows_hz : float
        With ramped voltages, the check grid (and ``trajectory.csv``, whose rows hold their
        voltages) has at least this many points per second [Hz]. Held at 1 kHz, a ramp that rides
        the traction limit near top speed overshoots it by about 1 % (the back-EMF nearly cancels
        the voltage, so the traction is very sensitive to it); at 4 kHz the rows pass the check
        (tested).
    check_factor : int
        The check grid has ``check_factor * (degree + 1)`` points per interval (>= 10x the
        collocation points).
    tolerances : Tolerances
        Acceptance thresholds of the verification.
    """

    max_iter: int = 1500
    tol: float = 1e-8
    print_level: int = 0
    linear_solver: str = "mumps"
    mumps_pivot_order: int = 0
    expand: bool = False
    check_integrator: str = "scipy"
    mesh_tolerance: float = 0.005
    max_intervals: int = 320
    race_intervals: int = 100
    warm_mu_init: float = 1e-3
    obstacle_margin_m: float = 0.003
    field_paths: int = 3
    ramp_rows_hz: float = 4000.0
    check_factor: int = 10
    tolerances: Tolerances = Tolerances()

    def ipopt(self) -> dict:
        """The ``nlpsol`` options dict."""
        return {"print_time": False, "expand": self.expand,
                "ipopt": {"max_iter": self.max_iter, "tol": self.tol, "print_level": self.print_level,
                          "sb": "yes", "linear_solver": self.linear_solver,
                          "mumps_pivot_order": self.mumps_pivot_order,
                          "acceptable_tol": 1e-6, "acceptable_iter": 10}}
