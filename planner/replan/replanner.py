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
a bad state is a status with a reason, never an exception. The first solve starts from the cubic
guess, or from a given plan (``first_plan=solve(problem)``, or later :meth:`Replanner.seed`)
interpolated onto the mesh (:func:`~planner.replan.seeding.guess_from_plan`). A start inside
circles is planned out of them on a second NLP whose places relax those circles' rows
(:mod:`planner.replan.escape`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time

from planner.errors import InfeasibleProblem
from planner.ocp.transcription import Collocation
from planner.problem.frozen import Problem, require_boundaries
from planner.problem.layout import CircleObstacle
from planner.replan.check import MeshCheck
from planner.replan.deadline import (
    STOP_INTERVALS,
    ShiftRecord,
    WallClockStop,
    checked_deadline_ms,
    checked_positive,
    stop_sweep,
)
from planner.replan.escape import escape_notes
from planner.replan.fallback import FallbackMixin
from planner.replan.jobs import JobsMixin
from planner.replan.kept import KeptMixin
from planner.replan.library import LIBRARY_SIZE, WarmLibrary, boundary_key
from planner.replan.obstacles import circle_obstacles
from planner.replan.result import STATE_KEYS, ReplanResult, ReplanStatus, boundary_state
from planner.replan.seeding import checked_first_plan, plan_segment_durations_s
from planner.replan.setup import (
    HS_FROM_INTERVALS,
    CompiledSolvers,
    LazyCold,
    ReplanJob,
    held_planner,
    held_problem,
    replanner_options,
)
from planner.replan.solvers import WARM_TOL, build_cold_solver, build_solver, converged
from planner.replan.solving import SolveMixin, collector_held, followed_of
from planner.replan.starts import StartsMixin
from planner.replan.verdicts import VerdictsMixin
from planner.solve.compiled import Job
from planner.solve.options import SolverOptions
from planner.solve.preflight import duration_lower_bound_s, speed_bound_m_s


class Replanner(JobsMixin, KeptMixin, StartsMixin, VerdictsMixin, FallbackMixin, SolveMixin):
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
    fallback_max_s : float, optional
        Wall time [s] an update without a deadline may spend in that fallback, from the update's
        start (IPOPT variants; the cold solve is stopped by the same clock as a deadline's, and the
        main planner's frozen-circle plans, which cannot be stopped, are not tried): past it the
        update is NOT_CONVERGED, its reason saying so. ``None`` (default): no limit (measured among
        opponents: fallbacks of 1–12 s, once 97 s).
    stop_on_failure : bool
        When an update without a deadline finds no plan (the warm solve and the fallback fail),
        return what an update under a deadline returns then: the previous plan shifted by
        ``shift_s`` when it still verifies (source ``"shifted"``), else the fastest stop, swerving
        round an obstacle the straight one meets (status STOPPING, source ``"stop"``); the reason
        says why no plan was found. A converged plan that the check rejects is still returned
        UNVERIFIED. Default False: such an update is NOT_CONVERGED, with no motion.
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
        The problem's waypoints (their count fixed: one phase per segment) may be changed by each
        :meth:`update` (``waypoints=``): their numbers enter through the NLP's bounds and parameters.
    parallel_fallback : bool
        Under a deadline, prepare the fallbacks (the shifted plan's check, the stop) on a second
        thread while IPOPT solves (default; CasADi lets go of Python's lock while it evaluates), so
        that IPOPT is stopped only one iteration and one check before the deadline instead of also
        a stop and a second check (:meth:`DeadlineBudget.reserve_s
        <planner.replan.deadline.DeadlineBudget.reserve_s>`). Measured: see docs/replanning.md. Off
        on a machine with one core.
    resume_stopped : bool
        Under a deadline, the next update's warm start is where a stopped solve stopped (default),
        not the last converged point: measured on ``goal_moves`` at 50 ms, 126 of 150 updates
        returned the optimum against 25 (:mod:`planner.replan.deadline`). An update without a
        deadline starts from the last converged point either way (from a stopped iterate a new
        task took up to thousands of iterations).
    control : str
        ``"hold"`` (default: the voltages held per interval) or ``"ramp"`` (the main planner's default:
        each voltage ramps linearly across an interval, continuous in time; the plan's
        ``node_voltages_V`` and ``controls``). Under a deadline a ramped re-planner's fallback is the
        stop (held voltages), never the shifted plan.
    first_plan : PlanResult or ReplanResult, optional
        A plan of the problem's own boundary conditions (e.g. ``solve(problem)``: the main planner's
        multi-start over the ways around the obstacles, refined; held or ramped voltages) to start the
        first (cold) solve from, interpolated onto this mesh
        (:func:`~planner.replan.seeding.guess_from_plan`), instead of the cubic guess; with waypoints,
        the mesh is split into phases in proportion to its segment durations (:meth:`Collocation.in_proportion
        <planner.ocp.transcription.Collocation.in_proportion>`). When that solve does not converge, the
        first solve is the cubic's (``first_seeded`` False). A plan is only a guess: the NLP's bounds hold the
        problem's start, goal and field. Measured on ``field_benchmark`` (docs/replanning.md): ramped,
        100 intervals, 5.83 s from ``solve(p)`` (5.80 s) against 6.25 s from the cubic; held, the
        ramped plan's way is not the held optimum's (7.78 s against the cubic's 7.42 s).
    escape : bool
        With places (``max_obstacles`` >= 1), a start whose footprint overlaps circles (static or
        moving, at ``t = 0``; the update's or the problem's own) is planned out of them (default):
        each circle's rows keep the plan as far from its centre as a reference escape at the
        acceleration the robot surely has (:mod:`planner.replan.escape`) until that reference is out,
        the check measures the overlap against that allowance, and the result says so (``escape``,
        ``reason``). Such updates are solved on a second compiled NLP (:attr:`escape_nlp`, built here:
        about 1-2 s more), the others on the plain one as before. False: such a start is
        ``INFEASIBLE`` naming the circle. Either way a start inside a polygon or outside the keep-in
        region is ``INFEASIBLE``, and so is a goal inside a circle.
    warm_library : int
        Keep this many verified optima (default :data:`~planner.replan.library.LIBRARY_SIZE`, 0: none):
        an update whose start is not advanced along the kept plan (no ``shift_s``) starts from the
        nearest of them instead when its boundary conditions (start, goal, waypoints, circles) are
        nearer the new ones than the kept point's (:mod:`planner.replan.library`).

    Attributes
    ----------
    first_duration_s : float
        The first solve's duration [s].
    first_seeded : bool
        The first solve started from ``first_plan`` and converged.
    nlp : NLP
        The compiled NLP of the updates.
    escape_nlp : NLP or None
        The same NLP with places whose rows a start inside their circle relaxes
        (:class:`~planner.replan.escape.EscapeSlot`; 8 more parameters each), for the updates that
        escape; ``None`` with ``escape`` off or no places.

    Raises
    ------
    TypeError
        ``first_plan`` neither a ``PlanResult`` nor a ``ReplanResult``.
    ValueError
        A bad argument; a ``first_plan`` without a motion, of accelerations (``cones``), or of another
        number of wheels or waypoints (:func:`~planner.replan.seeding.checked_first_plan`).
    InfeasibleProblem
        The first solve did not converge (from the cubic either).
    """

    def __init__(self, problem: Problem, intervals: int = 100, degree: int | None = None, scheme: str | None = None,
                 options: SolverOptions | None = None, solver: str = "ipopt", check: bool = True,
                 check_factor: int = 2, check_backend: str = "rk4", fallback: bool = True,
                 traction_margin: float = 0.005, tol: float = WARM_TOL, extra_limits: tuple = (),
                 backoff: bool = True, max_obstacles: int = 0, resume_stopped: bool = True,
                 control: str = "hold", first_plan=None, escape: bool = True, warm_library: int = LIBRARY_SIZE,
                 fallback_max_s: float | None = None, stop_on_failure: bool = False,
                 parallel_fallback: bool = True):
        if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0):
            raise ValueError(f"tol must be a positive number, got {tol!r}")
        if control not in ("hold", "ramp"):
            raise ValueError(f"control must be 'hold' or 'ramp', got {control!r}")
        require_boundaries(problem, "re-plan between")
        if first_plan is not None:
            first_plan = checked_first_plan(first_plan, problem.field_layout.segment_count,
                                            problem.robot.wheel_count)
        self.control = control
        self.escape = bool(escape)
        self.ramp = control == "ramp"
        if not self.ramp:
            problem = held_problem(problem)
        elif getattr(problem.settings, "control", "ramp") != "ramp":
            problem = problem.with_settings(control="ramp")
        self.problem = problem
        m = problem.settings.margins
        self.margins = dataclasses.replace(m, friction=m.friction + float(traction_margin))
        self.options = replanner_options(SolverOptions()) if options is None else options
        self.planner = held_planner(problem, self.options, tuple(extra_limits), control=control)
        self.backoff = bool(backoff)
        self.resume_stopped = bool(resume_stopped)
        if scheme is None:
            scheme = "hermite_simpson" if intervals >= HS_FROM_INTERVALS else "radau"
        if degree is None:
            degree = 1 if scheme == "hermite_simpson" else 3
        self.method = Collocation(intervals, degree, scheme)
        if not (isinstance(max_obstacles, int) and max_obstacles >= 0):
            raise ValueError(f"max_obstacles must be an integer >= 0, got {max_obstacles!r}")
        self.max_obstacles = max_obstacles
        layout = problem.field_layout
        if layout.waypoints and first_plan is not None:   # one phase per segment, in proportion to the
            self.method = self.method.in_proportion(plan_segment_durations_s(first_plan))  # plan's
        elif layout.waypoints:                            # segment durations, or to the guess's
            self.method = Job(self.planner, problem).phased(self.method)
        self._fixed = tuple(o for o in layout.obstacles if not (max_obstacles and isinstance(o, CircleObstacle)))
        self.obstacles = circle_obstacles((o for o in layout.obstacles if o not in self._fixed), max_obstacles)
        self.waypoints = layout.waypoints
        self.solver_name = solver
        self.tol = float(tol)
        self.fallback_max_s = (None if fallback_max_s is None          # checked before anything is built
                               else checked_positive(fallback_max_s, "fallback_max_s", " [s] or None"))
        if not isinstance(stop_on_failure, bool):
            raise ValueError(f"stop_on_failure must be True or False, got {stop_on_failure!r}")
        self.stop_on_failure = stop_on_failure
        if not isinstance(parallel_fallback, bool):
            raise ValueError(f"parallel_fallback must be True or False, got {parallel_fallback!r}")
        self.parallel_fallback, self._executor = parallel_fallback, None
        self._build_solvers(problem, solver)
        self.check = bool(check)
        self.fallback = bool(fallback)
        ppi = int(check_factor) * (degree + 1) + 1
        self.checker = MeshCheck(problem.robot, self.method.intervals, ppi, backend=check_backend, jit=True,
                                 ramp=self.ramp)
        import planner.field.geometry  # noqa: F401  (the preflight's field check, with shapely: now, not in an update)
        self._stop = stop_sweep(problem.robot, STOP_INTERVALS, jit=True)
        self._stop_check = (MeshCheck(problem.robot, STOP_INTERVALS, ppi, backend=check_backend, jit=True)
                            if self.ramp else self.checker.with_intervals(STOP_INTERVALS))
        self._v_max = speed_bound_m_s(problem.robot)
        self._point = self._converged = self._followed = None
        self.shift_record = ShiftRecord()   # whether the shifted fallback has been verifying
        self._scale = None     # the back-off factors carried to the next update (verdicts.carried_scale)
        self._scale_hold = 0   # updates left that carry them unrelaxed (verdicts.CARRY_HOLD)
        self.library, self._kept_key = WarmLibrary(warm_library), None   # earlier optima, the kept point's key
        self._kept_last = True      # the last plan returned is the kept point's (what shift_s advances)
        self._first_solve(problem, first_plan)

    def _build_solvers(self, problem: Problem, solver: str) -> None:
        """Compile the NLP of the updates with its warm and cold solvers and its deadline clock, and
        (with escape and places) the escape's NLP, whose cold solver is built when first used."""
        job = self._job(problem, None)          # the plain places: the NLP's rows
        self.nlp = self.planner.nlp(self.method, job.constraints)
        self._clock = WallClockStop(self.nlp.shapes) if solver.startswith("ipopt") else None
        self._warm = build_solver(self.nlp, self.options, solver, tol=self.tol, callback=self._clock)
        self._cold = build_cold_solver(self.nlp, self.options, solver, callback=self._clock)
        self._plain = CompiledSolvers(self.nlp, self._warm, self._cold, self._clock)
        self.escape_nlp, self._escaping = None, None
        if self.escape and self.max_obstacles:   # the same NLP with places that a start inside relaxes
            places = ReplanJob(self.planner, problem, obstacle_slots=self.max_obstacles, per_solve_waypoints=True,
                               escape_slots=True)
            self.escape_nlp = self.planner.nlp(self.method, places.constraints)
            clock = WallClockStop(self.escape_nlp.shapes) if solver.startswith("ipopt") else None
            self._escaping = CompiledSolvers(self.escape_nlp, build_solver(self.escape_nlp, self.options, solver,
                                                                    tol=self.tol, callback=clock),
                                      LazyCold(self.escape_nlp, self.options, solver, clock), clock)

    # ----------------------------------------------------------------- solving
    def reset(self) -> None:
        """Restart the next update from the first solve's point (the problem's own boundary conditions)."""
        self._point = self._converged = self._first_point
        self._followed, self._kept_last, self._scale, self._scale_hold = None, True, None, 0
        self._kept_key = self._first_key

    def _bounds(self, job: Job, T_s: float, interval_scale: dict | None = None) -> dict:
        return self.nlp.bounds(job.boundary(self.margins, interval_scale), (1e-3, 50 * T_s + 10))

    @contextlib.contextmanager
    def _on(self, job: Job):
        """Solve ``job`` on the escape's NLP (:attr:`escape_nlp`, its solvers and clock) when its start
        is inside circles, else on the plain one (the same variables and rows: the kept point serves both)."""
        use = self._escaping if getattr(job, "escape", None) is not None and self._escaping is not None \
            else self._plain
        saved = (self.nlp, self._warm, self._cold, self._clock)
        self.nlp, self._warm, self._cold, self._clock = use.nlp, use.warm, use.cold, use.clock
        try:
            yield
        finally:
            self.nlp, self._warm, self._cold, self._clock = saved

    def update(self, start=None, goal=None, shift_s: float | None = None, obstacles=None,
               deadline_ms: float | None = None, waypoints=None) -> ReplanResult:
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
        waypoints : list of dict or Waypoint, optional
            The waypoints now, in order, as many as the problem has (a problem file's ``waypoints:``
            entries, windows in seconds from the new plan's ``t = 0``): position, tolerance, heading,
            stop, velocity and time window may all change; they replace the previous ones and stay
            until the next update that gives them. ``None``: unchanged. The mesh's split into phases
            stays the one computed at construction.
        deadline_ms : float, optional
            Return within this many milliseconds of the call [ms] (IPOPT variants only): IPOPT is
            stopped early enough to check what there is (:class:`~planner.replan.deadline.DeadlineBudget`);
            the converged optimum if it verifies (``source`` ``"optimum"``), else the stopped solve's last
            iterate if its re-simulation verifies (``"iterate"``: a plan to the goal, not yet the
            optimum), else the previous plan from
            ``shift_s`` on if it still reaches the goal within every limit and clearance (``"shifted"``),
            else the fastest stop (``"stop"``, status STOPPING; ``verified``: its limits hold). No cold
            fallback solve. A stopped solve's last iterate is the next update's warm start
            (``resume_stopped``).

        Returns
        -------
        ReplanResult
            Never raises for a bad state: INFEASIBLE with the reason.

        Raises
        ------
        ValueError
            An unknown key or a non-number (a programming error, not a bad state); more obstacles
            than ``max_obstacles`` or a bad obstacle entry (naming ``obstacles[i]`` and the key); another
            number of waypoints than the problem's, or a bad waypoint entry (naming ``waypoints[i]``
            and the key).
        """
        t0 = time.perf_counter()
        if deadline_ms is None:
            return self._update(t0, None, start, goal, shift_s, obstacles, waypoints)
        deadline_ms = checked_deadline_ms(deadline_ms)
        if self._clock is None:
            raise ValueError(f"deadline_ms needs an IPOPT solver variant, not {self.solver_name!r}")
        with collector_held():
            return self._update(t0, t0 + 1e-3 * deadline_ms, start, goal, shift_s, obstacles, waypoints)

    def _update(self, t0: float, t_end: float | None, start, goal, shift_s, obstacles, waypoints) -> ReplanResult:
        """:meth:`update` from its call at ``t0`` (``perf_counter()`` [s]), by ``t_end`` [s] (None: no deadline)."""
        q = self._told(start, goal, obstacles, waypoints)
        if q is None:
            return ReplanResult(status=ReplanStatus.INFEASIBLE, reason="non-finite start or goal value",
                                solve_time_s=time.perf_counter() - t0)
        try:
            escape = self._checked_escape(q)
        except InfeasibleProblem as exc:
            return ReplanResult(status=ReplanStatus.INFEASIBLE, reason=str(exc), solve_time_s=time.perf_counter() - t0)
        job = self._job(q, escape)
        if job.no_motion():
            self._followed = None
            return ReplanResult(status=ReplanStatus.OK, duration_s=0.0, verified=self.check,
                                reason="" if self.check else "check off", solve_time_s=time.perf_counter() - t0)
        bound = duration_lower_bound_s(q, self.planner.cset, self._v_max)
        warm_shift_s = shift_s if self._kept_last else None
        key = boundary_key(q, self.max_obstacles)
        if not warm_shift_s and job.escape is None:
            self._from_library(key)
        kept = self._point
        with self._on(job):
            res = self._solve(job, t0, warm_shift_s, shift_s, t_end, bound_s=bound)
        self._noted_point(res, job, key, kept)
        res = dataclasses.replace(res, duration_lower_bound_s=bound)
        if t_end is not None:
            self.budget.observe("overshoot", self._overshoot_s(res, t0, t_end))
        self._followed = followed_of(res)
        self._kept_last = res.source not in ("shifted", "stop")   # a fallback's start is not on the kept plan
        return self._noted(res, job)

    def _overshoot_s(self, res: ReplanResult, t0: float, t_end: float) -> float:
        """How late an update under a deadline returned [s] that a larger reserve before IPOPT's stop
        would have saved: 0 when in time, and 0 when the fallbacks' thread itself ran until after its
        own time (``t_end - check - 1 ms``; measured once among opponents: a 25.8 ms stop). Folded into
        the overshoot estimate, such a one-off would stop IPOPT 8 ms early for the next 100 updates."""
        late = max(0.0, time.perf_counter() - t_end)
        ahead_s = res.timings_s.get("fallback_ahead")     # the thread starts when IPOPT does, after the bounds
        own_s = (t_end - t0) - res.timings_s.get("bounds", 0.0) - self.budget.check_s - 1e-3
        if late and ahead_s is not None and ahead_s > own_s:
            return 0.0
        return late

    @staticmethod
    def _noted(res: ReplanResult, job: Job) -> ReplanResult:
        """``res`` with what it did about the circles its start was inside (``escape``, and in ``reason``)."""
        if getattr(job, "escape", None) is None:
            return res
        notes = escape_notes(job.escape, res.t_s, res.states)
        text = "; ".join(n.describe() for n in notes)
        return dataclasses.replace(res, escape=notes, reason=f"{res.reason}; {text}" if res.reason else text)

    def seed(self, plan) -> ReplanResult:
        """Re-solve the problem's own start and goal, among the circles and waypoints now, from ``plan``
        (as ``first_plan`` does at construction: :func:`guess_from_plan` on the phases built then), and
        keep the solution as the next update's warm start.

        Parameters
        ----------
        plan : PlanResult or ReplanResult
            Held or ramped voltages, as many segments as the problem
            (:func:`~planner.replan.seeding.checked_first_plan`).

        Returns
        -------
        ReplanResult
            Checked (and backed off) like an update; NOT_CONVERGED, the warm start unchanged, when
            the solve from ``plan`` fails (no fallback). :meth:`reset` still returns to the first
            solve's point.

        Raises
        ------
        TypeError, ValueError
            A bad ``plan`` (:func:`~planner.replan.seeding.checked_first_plan`, naming ``plan``).
        """
        t0 = time.perf_counter()
        plan = checked_first_plan(plan, self.problem.field_layout.segment_count, self.problem.robot.wheel_count,
                                  name="plan")
        q = self._current(self.problem.start, self.problem.goal)
        job = self._job(q)
        t1 = time.perf_counter()
        kept = self._point
        with self._on(job):
            sol, stats = self._seeded_solve(job, plan)
            timings = {"bounds": t1 - t0, "solve": time.perf_counter() - t1, "check": 0.0}
            iterations = int(stats.get("iter_count", 0))
            if not converged(stats):
                return self._noted(ReplanResult(status=ReplanStatus.NOT_CONVERGED,
                                                reason=f"solver: {stats.get('return_status')}", iterations=iterations,
                                                solve_time_s=time.perf_counter() - t0, timings_s=timings), job)
            self._keep(sol)
            res = self._result(job, sol, t0, timings, iterations, False)
        self._noted_point(res, job, boundary_key(q, self.max_obstacles), kept)
        res = dataclasses.replace(res, duration_lower_bound_s=duration_lower_bound_s(q, self.planner.cset,
                                                                                     self._v_max))
        self._followed = followed_of(res)
        self._kept_last = True
        return self._noted(res, job)


__all__ = ["STATE_KEYS", "ReplanResult", "ReplanStatus", "Replanner", "boundary_state", "circle_obstacles",
           "held_planner", "held_problem", "replanner_options"]
