"""Re-planning in a loop: one compiled NLP, new boundary conditions, a warm restart each update.

::

    rp = Replanner(load_problem("problems/table3.yaml"), intervals=100)   # compiles once, solves once
    plan = rp.update(start={"x": -1.2, "y": -1.5, "vx": 0.2}, goal={"x": 1.9, "y": 2.1, "phi": 0.1})
    plan.status, plan.duration_s, plan.verified, plan.solve_time_s, plan.sample(0.02)

The NLP is the one a :class:`~planner.solve.compiled.Job` builds (the planner's limits, the start, the
goal with the problem's heading mode, the field) on one :class:`~planner.ocp.transcription.Collocation`
mesh; boundary conditions enter only through :meth:`NLP.bounds <planner.ocp.transcription.NLP.bounds>`.
Each update restarts the solver from the previous primal-dual point (shifted in time by the
start's advance when ``shift_s`` is given), with no multi-start and no refinement; a solve that
fails is tried once more from the cubic guess of the new boundary conditions (``fallback``).
Every plan is re-simulated (:class:`~planner.replan.check.MeshCheck`) unless ``check=False``, and
a bad state is a status with a reason, never an exception.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time
from collections.abc import Mapping

import numpy as np

from planner.check.field import check_field
from planner.check.verdict import verify
from planner.errors import InfeasibleProblem
from planner.motion.baselines import Samples
from planner.ocp.transcription import Collocation
from planner.problem.frozen import BoundaryState, Problem, require_boundaries
from planner.problem.layout import CircleObstacle
from planner.replan.check import MeshCheck
from planner.replan.obstacles import circle_obstacles
from planner.replan.solvers import WARM_TOL, build_cold_solver, build_solver, converged
from planner.robot.model import HEADING, POSE, TWIST, to_world
from planner.solve.attempt import guess_from_motion
from planner.solve.backoff import tightened_scales
from planner.solve.compiled import Job, Planner
from planner.solve.options import SolverOptions
from planner.solve.preflight import check_boundaries

#: Keys of a start or goal dict (world frame: m, m, rad, m/s, m/s, rad/s).
STATE_KEYS = ("x", "y", "phi", "vx", "vy", "omega")


class ReplanStatus(str, enum.Enum):
    """Outcome of one :meth:`Replanner.update`."""

    OK = "ok"                          #: solved; verified unless the check is off
    UNVERIFIED = "unverified"          #: solved, but the re-simulation check failed
    NOT_CONVERGED = "not_converged"    #: the solver failed (also from the cubic guess, if tried)
    INFEASIBLE = "infeasible"          #: bad boundary conditions, found before any solve


@dataclasses.dataclass(frozen=True, kw_only=True)
class ReplanResult:
    """One re-planned motion.

    Attributes
    ----------
    status : ReplanStatus
    reason : str
        Why it is not OK (or a note: "check off"); "" when OK and verified.
    duration_s : float
        Duration ``T`` [s] (``nan`` without a solution).
    verified : bool
        The re-simulation check ran and passed (never True with the check off).
    solve_time_s : float
        Wall time of the update (bounds, solve, check) [s].
    iterations : int
        Solver iterations (the fallback's included).
    times_s : ndarray, shape (K+1,)
        Control switching times [s].
    voltages_V : ndarray, shape (K, N)
        Held voltages [V].
    t_s : ndarray, shape (n,)
        Times of ``states`` [s]: the check grid, or the mesh and collocation points with the check off.
    states : ndarray, shape (n, 6)
        ``(x, y, phi, vx_body, vy_body, omega)`` [m, m, rad, m/s, m/s, rad/s].
    accelerations : ndarray, shape (n, 3)
        World accelerations [m/s^2, m/s^2, rad/s^2].
    check : Verification or None
        The check's figures (None with the check off or without a solution).
    timings_s : dict
        ``bounds``, ``solve``, ``check`` wall times [s].
    fallback : bool
        Whether the solve from the cubic guess was needed.
    """

    status: ReplanStatus
    reason: str = ""
    duration_s: float = math.nan
    verified: bool = False
    solve_time_s: float = 0.0
    iterations: int = 0
    times_s: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    voltages_V: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 0)))
    t_s: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    states: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 6)))
    accelerations: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 3)))
    check: object = None
    timings_s: dict = dataclasses.field(default_factory=dict)
    fallback: bool = False

    def sample(self, t) -> Samples:
        """World-frame samples at times ``t`` [s], shape (n,) (clipped to ``[0, T]``; linear
        interpolation of :attr:`states`; ``nan`` without a solution)."""
        t = np.atleast_1d(np.asarray(t, float))
        if len(self.t_s) == 0:
            nan = np.full((len(t), 3), np.nan)
            return Samples(t, nan, nan.copy(), nan.copy())
        tc = np.clip(t, 0.0, self.t_s[-1])
        X = self.states
        vel = to_world(X[:, HEADING], X[:, TWIST])

        def interp(Y):
            return np.column_stack([np.interp(tc, self.t_s, Y[:, i]) for i in range(Y.shape[1])])

        return Samples(t, interp(X[:, POSE]), interp(vel), interp(self.accelerations))


def boundary_state(value, default: BoundaryState, which: str) -> BoundaryState:
    """A :class:`BoundaryState` from a dict of :data:`STATE_KEYS` (missing keys: ``default``'s).

    Raises
    ------
    ValueError
        Unknown keys, a non-number, or a heading given for a goal whose heading is free (or the
        reverse): the compiled NLP has one heading mode.
    """
    if value is None:
        return default
    if isinstance(value, BoundaryState):
        if value.phi_free != default.phi_free:
            raise ValueError(f"{which}: phi_free={value.phi_free}, but the compiled NLP has {default.phi_free}")
        return value
    if not isinstance(value, Mapping):
        raise ValueError(f"{which}: expected a dict of {STATE_KEYS} or a BoundaryState, got {type(value).__name__}")
    unknown = sorted(set(value) - set(STATE_KEYS))
    if unknown:
        raise ValueError(f"{which}: unknown key(s) {unknown}; expected some of {STATE_KEYS}")
    if default.phi_free and "phi" in value:
        raise ValueError(f"{which}: the problem's goal heading is free; 'phi' cannot be given")
    old = dict(zip(STATE_KEYS, tuple(default.pose) + tuple(default.velocity), strict=True))
    try:
        v = {k: float(value.get(k, old[k])) for k in STATE_KEYS}
    except (TypeError, ValueError):
        raise ValueError(f"{which}: every value must be a number, got {dict(value)!r}") from None
    return BoundaryState(pose=(v["x"], v["y"], v["phi"]), velocity=(v["vx"], v["vy"], v["omega"]),
                         phi_free=default.phi_free)


def held_problem(problem: Problem) -> Problem:
    """``problem`` with held voltages (``planner.control: hold``) where the settings have that choice."""
    if getattr(problem.settings, "control", "hold") != "hold":
        return problem.with_settings(control="hold")
    return problem


def replanner_options(options: SolverOptions) -> SolverOptions:
    """``options`` as the re-planner uses them: the NLP expanded to SX (it is solved again and again),
    IPOPT's tolerance 1e-6; the rest (the linear solver, the check's tolerances ...) as given."""
    return dataclasses.replace(options, expand=True, tol=1e-6)


def held_planner(problem: Problem, options: SolverOptions | None = None, extra_limits: tuple = ()) -> Planner:
    """The :class:`Planner` of ``problem`` with the voltages held per interval (the re-planner's model).

    Raises
    ------
    ValueError
        When the planning model is not the held-voltage EOM (``cones``, or a planner without it).
    """
    ps = problem.settings
    try:
        planner = Planner(problem.robot, ps.constraints, options, ps.facets, extra_limits=extra_limits, control="hold")
    except TypeError:   # a Planner without a choice of voltage control holds them
        planner = Planner(problem.robot, ps.constraints, options, ps.facets, extra_limits=extra_limits)
    model = planner.model
    if not planner.cset.dynamic or model.nx != 6 or model.nu != problem.robot.wheel_count:
        raise ValueError("the re-planner needs held voltages on the EOM: constraint set 'full' or 'no_slip_off'")
    return planner


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Checked:
    """What the back-off reads of one checked solve (:func:`planner.solve.backoff.tightened_scales`)."""

    nlp: object
    intervals: int
    sim: object
    check: object
    phase_times_s: np.ndarray
    interval_scale: dict | None = None


#: The re-planner's default mesh is Hermite-Simpson from this many intervals on (degree-3 Radau below).
HS_FROM_INTERVALS = 60


class Replanner:
    """Re-plans one robot's motion with new start and goal states on one compiled NLP.

    Parameters
    ----------
    problem : Problem
        The robot, constraint set (``full`` or ``no_slip_off``), margins, field and the first
        boundary conditions (solved once in the constructor: compiles and gives the first point).
    intervals : int
    degree : int, optional
    scheme : str, optional
        The mesh (:class:`~planner.ocp.transcription.Collocation`). Default: Hermite-Simpson (degree 1,
        the main planner's scheme) from :data:`HS_FROM_INTERVALS` intervals on, degree-3 Radau on
        coarser meshes (where Hermite-Simpson's held-voltage plans miss the goal's turn rate on
        re-simulation). ``degree`` defaults to 1 for Hermite-Simpson, else 3.
    options : SolverOptions, optional
        Default ``replanner_options(SolverOptions())`` (expanded to SX, tolerance 1e-6).
    solver : str
        A variant of :data:`planner.replan.solvers.VARIANTS` (default ``"ipopt"``).
    check : bool
        Re-simulate each plan (default); off: ``verified`` is False.
    check_factor : int
        Check grid of ``check_factor * (degree + 1) + 1`` points per interval (default 2).
    check_backend : str
        ``"rk4"`` (default: 4 fixed steps per grid spacing, within 7e-8 of CVODES at 1e-10 on Table III)
        or ``"cvodes"`` (rtol = atol = 1e-10, about 10x slower).
    fallback : bool
        Try once from the cubic guess when the warm solve fails.
    traction_margin : float
        Added to the problem's friction margin in the NLP (default 0.005): the traction limit is
        imposed at the collocation points only and was measured up to 0.6 % over between them
        (the full planner's back-off step, which the loop does not run); the check's 1.005 then holds.
    tol : float
        IPOPT's tolerance (its scaled NLP error) of the warm updates, default
        :data:`planner.replan.solvers.WARM_TOL` (1e-4): the plans are about 0.1 % longer than at
        1e-6 (measured on Table III) for half the iterations or fewer; their rows (defects, boundary
        states, limits) are met to 1e-6 either way, and the check is the same. The first (cold)
        solve and the fallbacks use ``options.tol``.
    extra_limits : tuple of Constraint
        Limits of your own (:mod:`planner.ocp.limits`), planned and checked like the robot's (each
        appears in ``check.limits``).
    backoff : bool
        When the check finds a limit exceeded between the collocation points, re-solve once (warm,
        on the same NLP) with that limit tightened in the intervals where it was
        (:func:`planner.solve.backoff.tightened_scales`); the backed-off plan is kept when verified.
    max_obstacles : int
        Places for this many circle obstacles (static or moving) that each :meth:`update` may
        change (``obstacles=``): their positions and motions are the NLP's parameters, so nothing is
        recompiled; an empty place has no rows that act. The problem's own circles fill them first.
        0 (default): the problem's obstacles are fixed in the NLP.
    """

    def __init__(self, problem: Problem, intervals: int = 100, degree: int | None = None, scheme: str | None = None,
                 options: SolverOptions | None = None, solver: str = "ipopt", check: bool = True,
                 check_factor: int = 2, check_backend: str = "rk4", fallback: bool = True,
                 traction_margin: float = 0.005, tol: float = WARM_TOL, extra_limits: tuple = (),
                 backoff: bool = True, max_obstacles: int = 0):
        if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0):
            raise ValueError(f"tol must be a positive number, got {tol!r}")
        require_boundaries(problem, "re-plan between")
        problem = held_problem(problem)
        self.problem = problem
        m = problem.settings.margins
        self.margins = dataclasses.replace(m, friction=m.friction + float(traction_margin))
        self.options = replanner_options(SolverOptions()) if options is None else options
        self.planner = held_planner(problem, self.options, tuple(extra_limits))
        self.backoff = bool(backoff)
        if scheme is None:
            scheme = "hermite_simpson" if intervals >= HS_FROM_INTERVALS else "radau"
        if degree is None:
            degree = 1 if scheme == "hermite_simpson" else 3
        self.method = Collocation(intervals, degree, scheme)
        if not (isinstance(max_obstacles, int) and max_obstacles >= 0):
            raise ValueError(f"max_obstacles must be an integer >= 0, got {max_obstacles!r}")
        self.max_obstacles = max_obstacles
        layout = problem.field_layout
        if layout.waypoints:   # one phase per segment, in proportion to the guess's segment durations
            self.method = Job(self.planner, problem).phased(self.method)
        self._fixed = tuple(o for o in layout.obstacles if not (max_obstacles and isinstance(o, CircleObstacle)))
        self.obstacles = circle_obstacles((o for o in layout.obstacles if o not in self._fixed), max_obstacles)
        job = Job(self.planner, problem, obstacle_slots=max_obstacles)
        self.nlp = self.planner.nlp(self.method, job.constraints)
        self.solver_name = solver
        self.tol = float(tol)
        self._warm = build_solver(self.nlp, self.options, solver, tol=self.tol)
        self._cold = build_cold_solver(self.nlp, self.options, solver)
        self.check = bool(check)
        self.fallback = bool(fallback)
        ppi = int(check_factor) * (degree + 1) + 1
        self.checker = MeshCheck(problem.robot, intervals, ppi, backend=check_backend)
        self._point = None
        first = self._cold_solve(job)
        if not converged(first[1]):
            raise InfeasibleProblem(f"{problem.name}: the first (cold) solve did not converge: "
                                    f"{first[1].get('return_status')}")
        self._keep(first[0])
        self._first_point = self._point
        self.first_duration_s = float(self.nlp.unpack(first[0]["x"])["T"])

    # ----------------------------------------------------------------- solving
    def _keep(self, sol) -> None:
        self._point = tuple(np.asarray(sol[k], float).ravel() for k in ("x", "lam_x", "lam_g"))

    def reset(self) -> None:
        """Restart the next update from the first solve's point (the problem's own boundary conditions)."""
        self._point = self._first_point

    def _bounds(self, job: Job, T_s: float, interval_scale: dict | None = None) -> dict:
        return self.nlp.bounds(job.boundary(self.margins, interval_scale), (1e-3, 50 * T_s + 10))

    def _cold_solve(self, job: Job):
        """IPOPT from the cubic guess of ``job``'s boundary conditions: ``(sol, stats)``."""
        T = max(job.cubic().duration_s, 0.05)
        b = self._bounds(job, T)
        x0 = guess_from_motion(self.nlp, job.cubic(), T, 0.0, b["p"])
        sol = self._cold(x0=x0, **b)
        return sol, self._cold.stats()

    def shifted(self, dt_s: float) -> np.ndarray:
        """The kept primal point advanced by ``dt_s`` [s]: the remaining motion on the same mesh."""
        v = self.nlp.unpack(self._point[0])
        T = v["T"]
        T_new = max(T - dt_s, 0.5 * T)
        tk, tc = self.nlp.node_times(T)
        t_all = np.concatenate([tk, tc])
        order = np.argsort(t_all, kind="stable")
        ts, Xs = t_all[order], np.vstack([v["X"], v["Xc"]])[order]
        U, times = v["U"], np.concatenate([[0.0], np.cumsum(v["H"])])

        def state_at(t):
            return np.column_stack([np.interp(t + dt_s, ts, Xs[:, i]) for i in range(Xs.shape[1])])

        def control_on(t):
            return U[np.clip(np.searchsorted(times, t + dt_s, side="right") - 1, 0, len(U) - 1)]

        return self.nlp.guess(T_new, state_at, control_on)

    def update(self, start=None, goal=None, shift_s: float | None = None, obstacles=None) -> ReplanResult:
        """Plan from ``start`` to ``goal`` (dicts of :data:`STATE_KEYS` or :class:`BoundaryState`).

        Parameters
        ----------
        start, goal : dict or BoundaryState, optional
            Missing keys (or a missing state) take the problem's own values.
        shift_s : float, optional
            The start is the previous plan's state this much later [s]: restart from the previous
            point shifted in time (the multipliers are kept as they are).
        obstacles : list of dict or CircleObstacle, optional
            The circles now (at most ``max_obstacles``; a problem file's ``obstacles:`` entries,
            positions at the new plan's ``t = 0``); they replace the previous ones and stay until
            the next update that gives them. ``None``: unchanged.

        Returns
        -------
        ReplanResult
            Never raises for a bad state: INFEASIBLE with the reason.

        Raises
        ------
        ValueError
            An unknown key or a non-number (a programming error, not a bad state); more obstacles
            than ``max_obstacles`` or a bad obstacle entry (naming ``obstacles[i]`` and the key).
        """
        t0 = time.perf_counter()
        s = boundary_state(start, self.problem.start, "start")
        g = boundary_state(goal, self.problem.goal, "goal")
        if obstacles is not None:
            self.obstacles = circle_obstacles(obstacles, self.max_obstacles)
        values = np.array(s.pose + s.velocity + g.velocity + (g.pose[:2] if g.phi_free else g.pose), float)
        if not np.all(np.isfinite(values)):
            return ReplanResult(status=ReplanStatus.INFEASIBLE, reason="non-finite start or goal value",
                                solve_time_s=time.perf_counter() - t0)
        layout = dataclasses.replace(self.problem.field_layout, obstacles=self._fixed + self.obstacles)
        q = self.problem.replace(start=s, goal=g, field_layout=layout)
        try:
            check_boundaries(q, self.planner.cset)
        except InfeasibleProblem as exc:
            return ReplanResult(status=ReplanStatus.INFEASIBLE, reason=str(exc), solve_time_s=time.perf_counter() - t0)
        job = Job(self.planner, q, obstacle_slots=self.max_obstacles)
        if job.no_motion():
            return ReplanResult(status=ReplanStatus.OK, duration_s=0.0, verified=self.check,
                                reason="" if self.check else "check off", solve_time_s=time.perf_counter() - t0)
        return self._solve(job, t0, shift_s)

    def _solve(self, job: Job, t0: float, shift_s) -> ReplanResult:
        x, lam_x, lam_g = self._point
        b = self._bounds(job, float(self.nlp.unpack(x)["T"]))
        if shift_s:
            x = self.shifted(float(shift_s))
        t1 = time.perf_counter()
        sol = self._warm(x0=x, lam_x0=lam_x, lam_g0=lam_g, **b)
        stats = self._warm.stats()
        iterations, fell_back = int(stats.get("iter_count", 0)), False
        if not converged(stats) and self.fallback:
            sol, stats = self._cold_solve(job)
            iterations, fell_back = iterations + int(stats.get("iter_count", 0)), True
        t2 = time.perf_counter()
        timings = {"bounds": t1 - t0, "solve": t2 - t1, "check": 0.0}
        if not converged(stats):
            return ReplanResult(status=ReplanStatus.NOT_CONVERGED, reason=f"solver: {stats.get('return_status')}",
                                iterations=iterations, solve_time_s=time.perf_counter() - t0, timings_s=timings,
                                fallback=fell_back)
        self._keep(sol)
        return self._result(job, sol, t0, timings, iterations, fell_back)

    def _result(self, job: Job, sol, t0: float, timings: dict, iterations: int, fell_back: bool) -> ReplanResult:
        v = self.nlp.unpack(sol["x"])
        times = np.concatenate([[0.0], np.cumsum(np.maximum(v["H"], 0.0))])
        common = {"duration_s": v["T"], "iterations": iterations, "times_s": times, "voltages_V": v["U"],
                  "fallback": fell_back}
        if not self.check:
            t, X, acc = self._mesh_states(v)
            timings["total"] = time.perf_counter() - t0
            return ReplanResult(status=ReplanStatus.OK, reason="check off", verified=False, t_s=t, states=X,
                                accelerations=acc, solve_time_s=timings["total"], timings_s=timings, **common)
        t1 = time.perf_counter()
        sim, ver = self._checked(job, times, v["U"])
        if not ver.verified and self.backoff:
            backed = self._backed_off(job, sol, sim, ver, times)
            if backed is not None:
                sol, v, times, sim, ver = backed
                common.update(duration_s=v["T"], times_s=times, voltages_V=v["U"])
                self._keep(sol)
        timings["check"] = time.perf_counter() - t1
        timings["total"] = time.perf_counter() - t0
        status = ReplanStatus.OK if ver.verified else ReplanStatus.UNVERIFIED
        return ReplanResult(status=status, reason="; ".join(ver.reasons), verified=ver.verified, t_s=sim.t_s,
                            states=sim.states, accelerations=sim.accelerations, check=ver,
                            solve_time_s=timings["total"], timings_s=timings, **common)

    def _checked(self, job: Job, times, voltages_V):
        """The dense re-simulation of held voltages and its verdict over the job's constraint list."""
        sim = self.checker.run(job.x_start(self.nlp.model), times, voltages_V)
        g = job.problem.goal
        phase_times = np.asarray(times, float)[self.method.phase_starts]
        ver = verify(self.problem.robot, sim, g.pose, g.velocity, g.phi_free, job.constraints,
                     self.options.tolerances, self.checker.description, job.problem.field, phase_times)
        ver = check_field(ver, sim, job.problem, phase_times, self.options.tolerances)
        return sim, ver

    def _backed_off(self, job: Job, sol, sim, ver, times):
        """One warm re-solve with the limits the check found exceeded tightened where they were;
        ``(sol, values, times, sim, verdict)`` when it converges and verifies, else None."""
        probe = _Checked(nlp=self.nlp, intervals=self.method.intervals, sim=sim, check=ver,
                         phase_times_s=np.asarray(times, float)[self.method.phase_starts])
        scale = tightened_scales(job, probe)
        if scale is None:
            return None
        b = self._bounds(job, float(times[-1]), scale)
        sol2 = self._warm(x0=sol["x"], lam_x0=sol["lam_x"], lam_g0=sol["lam_g"], **b)
        if not converged(self._warm.stats()):
            return None
        v = self.nlp.unpack(sol2["x"])
        times2 = np.concatenate([[0.0], np.cumsum(np.maximum(v["H"], 0.0))])
        sim2, ver2 = self._checked(job, times2, v["U"])
        return (sol2, v, times2, sim2, ver2) if ver2.verified else None

    def _mesh_states(self, v: dict):
        """Mesh and collocation states of a solution, sorted in time, and their world accelerations."""
        tk, tc = self.nlp.node_times(v["T"], v["H"] / v["H"].sum())
        t_all = np.concatenate([tk, tc])
        order = np.argsort(t_all, kind="stable")
        X = np.vstack([v["X"], v["Xc"]])[order]
        t = t_all[order]
        times = np.concatenate([[0.0], np.cumsum(v["H"])])
        U = v["U"][np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(v["U"]) - 1)]
        robot = self.problem.robot
        xdot = robot.f(X, U)
        acc = to_world(X[:, HEADING], robot.body_acceleration(X[:, TWIST], xdot[:, TWIST]))
        return t, X, acc


__all__ = ["STATE_KEYS", "ReplanResult", "ReplanStatus", "Replanner", "boundary_state", "circle_obstacles",
           "held_planner", "held_problem", "replanner_options"]
