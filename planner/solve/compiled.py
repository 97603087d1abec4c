"""The planner object: build once, solve many.

:class:`Planner` owns, for one robot and constraint set, the planning model, its transcribed
NLPs (one per mesh and constraint structure, compiled when first needed and kept) and the check
integrator, and runs the solve strategy of :mod:`planner.solve.strategy`::

    planner = Planner(robot, "full")
    result = planner.solve(problem)                      # multi-start, back-off, refinement
    again = planner.solve(problem2, warm_start=result)   # same NLP: restarts from result's point

A :class:`Job` is one problem being solved: its boundary conditions, the constraint list (the
model's limits, the start and goal, the field) and the :class:`~planner.solve.strategy.SolveLog`.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from planner.check.measures import PHYSICAL
from planner.check.verdict import measured_limits
from planner.check.verification import LimitCheck, Verification
from planner.errors import InfeasibleProblem
from planner.linsolve.kkt import resolved
from planner.motion.baselines import CubicTrajectory
from planner.ocp.field_limits import ObstacleSlot, field_constraints
from planner.ocp.limits import Boundary, FieldLimit, GoalState, StartState
from planner.ocp.models import constraint_set
from planner.ocp.transcription import NLP, Collocation
from planner.problem.frozen import Problem, goal_pose_array
from planner.problem.layout import CircleObstacle
from planner.result import ControlPlan, PlanResult, Provenance, SolverStats, Status, Trajectory, segment_summaries
from planner.robot.model import HEADING, TWIST
from planner.solve import strategy
from planner.solve.attempt import Attempt, guess_from_attempt, guess_from_motion, guess_from_result
from planner.solve.options import SolverOptions
from planner.solve.preflight import check_boundaries


def _trajectory(sim) -> Trajectory:
    """A re-simulation as the :class:`~planner.result.Trajectory` of a result."""
    return Trajectory(t_s=sim.t_s, states=sim.states, accelerations=sim.accelerations,
                      wheel_speeds_rad_s=sim.wheel_speeds_rad_s, traction_N=sim.traction_N, voltages_V=sim.voltages_V)


class Planner:
    """Time-optimal planning for one robot under one constraint set.

    Parameters
    ----------
    robot : Robot
    constraints : str or ConstraintSet
        ``"full"`` (default), ``"no_slip_off"`` or ``"cones"``.
    options : SolverOptions, optional
        Defaults to ``SolverOptions()``.
    facets : int
        Sides of the inscribed polygons of the ``cones`` set.
    extra_limits : tuple of Constraint
        Constraints imposed besides the set's own (:mod:`planner.ocp.limits`), e.g. a user's class.
        The check verifies the set's physical limits; what an extra limit promises is its own.
    control : str
        ``"ramp"`` (default: voltages ramp linearly across each interval, continuous in time:
        :class:`~planner.ocp.models.RampModel`) or ``"hold"`` (voltages held per interval).
    slew_V_s : float, optional
        A voltage slew-rate limit [V/s] of the ramp model (``planner.smooth``).
    """

    def __init__(self, robot, constraints="full", options: SolverOptions | None = None, facets: int = 16,
                 extra_limits: tuple = (), control: str = "ramp", slew_V_s: float | None = None):
        self.robot = robot
        self.cset = constraint_set(constraints)
        self.options = SolverOptions() if options is None else options
        self.facets = int(facets)
        self.control = control if self.cset.dynamic else "hold"
        self.slew_V_s = slew_V_s if self.control == "ramp" else None
        self.model = self.cset.model(robot, self.facets, self.control, self.slew_V_s)
        self.extra_limits = tuple(extra_limits)
        self.limits = self.model.limits + self.extra_limits
        self.integrator = self.model.integrator(self.options.check_integrator)
        self._nlps: dict = {}

    @classmethod
    def for_problem(cls, problem: Problem, options: SolverOptions | None = None, extra_limits: tuple = ()) -> "Planner":
        """The planner of a problem's robot, constraint set, facets and voltage control (and ``extra_limits``)."""
        ps = problem.settings
        return cls(problem.robot, ps.constraints, options, ps.facets, extra_limits=extra_limits, control=ps.control,
                   slew_V_s=ps.smooth_V_s)

    def accepts(self, problem: Problem) -> bool:
        """Whether ``problem`` has this planner's robot, constraint set, facets and voltage control."""
        ps = problem.settings
        control = ps.control if self.cset.dynamic else "hold"
        return (problem.robot == self.robot and ps.constraints == self.cset.name and ps.facets == self.facets
                and control == self.control and (ps.smooth_V_s if control == "ramp" else None) == self.slew_V_s)

    @property
    def convergence_order(self) -> int:
        """The nominal order at which the duration converges with the mesh: 2 for ramped voltages,
        1 for held ones (the Richardson estimate's ceiling)."""
        return 2 if self.control == "ramp" else 1

    def nlp(self, method: Collocation, constraints: tuple) -> NLP:
        """The NLP of a mesh and constraint list (transcribed on first use, then kept)."""
        key = (method, constraints)
        if key not in self._nlps:
            self._nlps[key] = method.transcribe(self.model, constraints)
        return self._nlps[key]

    def owns(self, nlp: NLP) -> bool:
        """Whether ``nlp`` is one of this planner's NLPs."""
        return any(n is nlp for n in self._nlps.values())

    def solve(self, problem: Problem, method: Collocation | None = None, starts: int | None = None,
              refine: bool | None = None, warm_start: PlanResult | None = None) -> PlanResult:
        """Plan the fastest motion of ``problem`` and verify it independently.

        Parameters
        ----------
        problem : Problem
            Must have this planner's robot and constraint set (:meth:`accepts`).
        method : Collocation, optional
            The first mesh; defaults to the problem's ``planner: {intervals, degree, scheme}``.
        starts : int, optional
            Multi-start count (default: the problem's ``planner.starts``).
        refine : bool, optional
            Mesh refinement on/off (default: the problem's ``planner.refine``).
        warm_start : PlanResult, optional
            A previous plan (same robot and constraint set) to start from instead of the cubic and
            the multi-start: the fast path for re-planning when only the boundary conditions change.

        Returns
        -------
        PlanResult
            Always a result; ``result.status`` says whether it is verified.

        Raises
        ------
        InfeasibleProblem
            When the boundary conditions cannot be met (found before any solve).
        ValueError
            When the problem's robot or constraint set is not this planner's.
        """
        t0 = time.perf_counter()
        if not self.accepts(problem):
            raise ValueError(f"{problem.name}: robot, constraint set or facets differ from this planner's")
        if problem.start is None or problem.goal is None:
            raise InfeasibleProblem(f"{problem.name}: a tracking problem has no boundary conditions to plan between")
        check_boundaries(problem, self.cset)
        ps = problem.settings
        job = Job(self, problem)
        method = job.phased(method or Collocation(ps.intervals, ps.degree, ps.scheme))
        if job.no_motion():
            return job.zero_motion_result(time.perf_counter() - t0)
        refining = ps.refine if refine is None else refine
        attempts = strategy.first_attempts(job, method, ps.starts if starts is None else starts, warm_start,
                                           prepare=refining)
        attempts = strategy.with_fallbacks(job, method, attempts)
        change = float("nan")
        if refining and any(a.success for a in attempts):
            best, history = strategy.race(job, attempts, self.options.race_factor)
            if best.success:
                best, change = strategy.refine(job, best, method, history)
        else:
            best = strategy.back_off(job, strategy.pick_best(attempts), method)
            history = [(best.intervals, best.T)]
        best = strategy.finish(job, best, method)
        first = [a for a in attempts if a.success and a.intervals == attempts[0].intervals]
        stats = SolverStats(solve_time_s=time.perf_counter() - t0, iterations=best.iterations,
                            intervals=best.intervals, degree=method.degree, scheme=method.scheme,
                            starts_tried=len(attempts), starts_converged=sum(a.success for a in attempts),
                            start_durations_s=tuple(sorted(a.T for a in first)),
                            mesh_change=0.0 if np.isnan(change) else float(change),
                            duration_error_estimate_s=strategy.duration_error_estimate(
                                history, self.convergence_order)[0],
                            mesh_history=tuple(history), solver_status=best.status,
                            phase_intervals=best.nlp.method.phase_counts,
                            linear_solver=resolved(self.options.linear_solver),
                            linear_solver_fallbacks=job.linear_solver_fallbacks)
        return job.result(best, stats)


@dataclasses.dataclass(frozen=True)
class SolveCall:
    """One IPOPT call of an attempt, prepared: the NLP, its solver and the call's arguments.

    Attributes
    ----------
    nlp : NLP
    solver : casadi.Function
        The ``nlpsol`` of ``nlp`` for this call's options.
    arguments : dict
        ``x0``, the bounds and mesh fractions ``p``, and the multipliers of a warm restart.
    margins : Margins
        The margins of the call.
    interval_scale : dict or None
        Per-interval limit factors (the local back-off).
    """

    nlp: NLP
    solver: object
    arguments: dict
    margins: object
    interval_scale: dict | None = None

    def attempt(self, job: "Job", sol: dict, stats: dict, dense: bool) -> Attempt:
        """The :class:`Attempt` (solution and check) of this call's ``sol`` and ``stats``."""
        if "ldl_return_status" in stats:
            job.linear_solver_fallbacks += 1
            job.log.note(f"IPOPT with omniplan's LDLᵀ ended {stats['ldl_return_status']} on "
                         f"{self.nlp.method.intervals} intervals; solved again with MUMPS")
        return Attempt(job, self.nlp, sol, stats, self.margins, self.arguments["p"], dense=dense,
                       interval_scale=self.interval_scale)


class Job:
    """One problem being solved by a :class:`Planner`.

    Attributes
    ----------
    planner : Planner
    problem : Problem
    constraints : tuple of Constraint
        The model's limits, the start and goal states and the field.
    log : SolveLog
    linear_solver_fallbacks : int
        IPOPT solves that did not converge with omniplan's LDLᵀ and were solved again with MUMPS.
    slotted : tuple of CircleObstacle
        With ``obstacle_slots``: the field's circles, given to the NLP's slots as parameters.

    Parameters
    ----------
    obstacle_slots : int
        Places for this many circle obstacles given as NLP parameters
        (:class:`~planner.ocp.field_limits.ObstacleSlot`): the field's circles go there instead of
        into constant rows, so that the same NLP takes other circles (the re-planner's). 0: none.
    per_solve_waypoints : bool
        The waypoints' numbers enter through the bounds and parameters of each solve
        (:class:`~planner.ocp.field_limits.WaypointLimit` with ``per_solve``, a window row at every
        waypoint), so that the same NLP takes other waypoints of the same count (the re-planner's).

    Raises
    ------
    ValueError
        More circles in the field than ``obstacle_slots`` (when it is > 0).
    """

    def __init__(self, planner: Planner, problem: Problem, obstacle_slots: int = 0, per_solve_waypoints: bool = False):
        self.planner = planner
        self.problem = problem
        self.robot = planner.robot
        self.cset = planner.cset
        self.options = planner.options
        self.goal_pose = goal_pose_array(problem)
        self.layout = problem.field_layout
        constant, self.slotted, slots = self.layout, (), ()
        if obstacle_slots:
            self.slotted = tuple(o for o in self.layout.obstacles if isinstance(o, CircleObstacle))
            if len(self.slotted) > obstacle_slots:
                raise ValueError(f"obstacles: {len(self.slotted)} circles, but there are places for "
                                 f"{obstacle_slots} (max_obstacles)")
            constant = dataclasses.replace(self.layout, obstacles=tuple(
                o for o in self.layout.obstacles if not isinstance(o, CircleObstacle)))
            slots = tuple(ObstacleSlot(k, self.robot.footprint_radius_m + self.options.obstacle_margin_m)
                          for k in range(int(obstacle_slots)))
        self.constraints = (planner.limits + (StartState(), GoalState(problem.goal.phi_free), FieldLimit())
                            + field_constraints(constant, self.robot.footprint_radius_m,
                                                self.options.obstacle_margin_m, per_solve_waypoints) + slots)
        self.log = strategy.SolveLog()
        self.linear_solver_fallbacks = 0   # IPOPT solves redone with MUMPS (SolveCall.attempt)
        self._cubic = None
        self._paths = None

    # ------------------------------------------------------------------ guesses
    def paths(self) -> list:
        """The guess motions of a field problem: one :class:`~planner.field.guess.PathMotion` per
        distinct collision-free way through the waypoints (computed once); ``[]`` without a field."""
        if self._paths is None and self.layout.empty:
            self._paths = []
        elif self._paths is None:
            from planner.field.paths import path_motions  # shapely only for field problems

            self._paths = path_motions(self.problem, self.options.field_paths)
        return self._paths

    def first_motion(self):
        """The main guess motion: the shortest way around a field, else the cubic."""
        return self.paths()[0] if self.paths() else self.cubic()

    def guesses(self, starts: int) -> list:
        """``(motion, heading amplitude [rad])`` of each first attempt of the multi-start.

        A field problem tries each distinct way around first, then heading bends of the shortest;
        a problem without a field tries the cubic with ``starts`` heading bends.
        """
        ways = [(m, 0.0) for m in self.paths()[:starts]]
        if not ways:
            return [(self.cubic(), a) for a in strategy.orientation_offsets(starts)]
        bends = strategy.orientation_offsets(starts - len(ways) + 1)[1:]    # 0 is the first way itself
        return ways + [(ways[0][0], a) for a in bends]

    def phased(self, method: Collocation) -> Collocation:
        """``method`` with one phase per segment (intervals in proportion to the guess's segment
        durations, at least 4 each) when the problem has waypoints; else ``method`` itself."""
        K = self.layout.segment_count
        if K == 1 or len(method.phase_counts) == K:
            return method
        return method.in_proportion(self.first_motion().phase_durations_s)

    def motion_alpha(self, method: Collocation, motion) -> np.ndarray | None:
        """Mesh fractions matching ``motion``'s segment durations on ``method``'s phases (``None``:
        one phase, uniform)."""
        if len(method.phase_counts) == 1:
            return None
        durations = np.asarray(motion.phase_durations_s, float)
        counts = np.asarray(method.phase_counts)
        return np.repeat(durations / counts, counts) / durations.sum()

    @property
    def integrator_description(self) -> str:
        """What re-simulates this job's plans."""
        if self.cset.dynamic:
            return self.planner.integrator.description
        return "exact (piecewise-constant accelerations)"

    def x_start(self, model) -> np.ndarray:
        """The start as a model state."""
        return model.boundary_state(self.problem.start.pose, self.problem.start.velocity)

    def boundary(self, margins, interval_scale: dict | None = None) -> Boundary:
        """The numbers of one solve (boundary states, margins, field, per-interval limit factors, the
        circles in the obstacle slots, the waypoints)."""
        model, g = self.planner.model, self.problem.goal
        return Boundary(x_start=self.x_start(model), x_goal=model.boundary_state(self.goal_pose, g.velocity),
                        goal_velocity_world=np.asarray(g.velocity, float), margins=margins, field=self.problem.field,
                        interval_scale=interval_scale, obstacles=self.slotted, waypoints=self.layout.waypoints)

    def no_motion(self) -> bool:
        """Start equals goal, both at rest."""
        s, g = self.problem.start, self.problem.goal
        return bool(np.allclose(s.pose, self.goal_pose, atol=1e-9) and np.allclose(s.velocity, 0, atol=1e-12)
                    and np.allclose(g.velocity, 0, atol=1e-12))

    def cubic(self) -> CubicTrajectory:
        """The cubic at the cones' limits (the first guess), computed once when needed."""
        if self._cubic is None:
            from planner.field.problem_baseline import cubic_at_limits

            p0, p1 = np.array(self.problem.start.pose, float), self.goal_pose
            try:
                goal = dataclasses.replace(self.problem.goal, pose=tuple(p1))
                self._cubic = cubic_at_limits(self.problem.replace(goal=goal))
            except InfeasibleProblem:
                dist = float(np.hypot(*(p1 - p0)[:2])) + 0.1 * abs(p1[HEADING] - p0[HEADING])
                self._cubic = CubicTrajectory.through(p0, self.problem.start.velocity, p1, self.problem.goal.velocity,
                                                      max(1.0, 2 * dist))
        return self._cubic

    def attempt(self, method: Collocation, T: float, *, amplitude: float = 0.0, warm: Attempt | None = None,
                alpha=None, margins=None, previous: PlanResult | None = None, motion=None,
                dense: bool = True, interval_scale: dict | None = None) -> Attempt:
        """One IPOPT solve on ``method``'s mesh from a guess, and its check.

        The guess is ``warm`` (an earlier attempt), else ``previous`` (an earlier plan), else
        ``motion`` (default :meth:`first_motion`) stretched to ``T`` with its heading bent by
        ``amplitude`` [rad]. When ``warm`` or ``previous`` was solved on the same NLP and mesh (a
        back-off with tighter margins, a re-plan with new boundary conditions), IPOPT restarts
        from its primal-dual point. ``dense``: check on the returned plan's grid (else on the
        collocation's own, coarser: the multi-start and the race). ``interval_scale``: per-interval
        factors on limits (:attr:`~planner.ocp.limits.Boundary.interval_scale`; the local back-off).
        """
        call = self.solve_call(method, T, amplitude=amplitude, warm=warm, alpha=alpha, margins=margins,
                               previous=previous, motion=motion, interval_scale=interval_scale)
        sol = call.solver(**call.arguments)
        return call.attempt(self, sol, call.solver.stats(), dense)

    def attempts(self, method: Collocation, starts: list, dense: bool = True, prepare: bool = False) -> list:
        """Independent first attempts on one mesh, solved side by side (:mod:`planner.solve.parallel`).

        Parameters
        ----------
        method : Collocation
        starts : list of dict
            Keyword arguments of :meth:`solve_call` (``T``, ``amplitude``, ``motion``) per attempt.
        dense : bool
            As in :meth:`attempt`.
        prepare : bool
            While forked processes still solve starts, build the NLPs and solvers of the race and
            refinement meshes that follow (:meth:`prepare_meshes`) and solve the race leg of the
            fastest start so far (:class:`planner.solve.strategy.StartsIdle`).

        Returns
        -------
        list of Attempt
            In the order of ``starts``; the same attempts :meth:`attempt` gives one by one.
        """
        from planner.solve.parallel import solve_all

        calls = [self.solve_call(method, **kw) for kw in starts]
        made: dict = {}   # the Attempts the idle parent already made (with their race legs), by index
        idle = strategy.StartsIdle(self, method, calls, made, dense) if prepare else None
        solved = solve_all([(c.solver, c.arguments) for c in calls], self.options.start_processes, idle=idle)
        return [made[i] if i in made else c.attempt(self, sol, stats, dense)
                for i, (c, (sol, stats)) in enumerate(zip(calls, solved, strict=True))]

    def prepare_meshes(self, method: Collocation) -> None:
        """Build the NLPs and IPOPT solvers that follow first attempts on ``method`` when refining:
        the race mesh (``race_factor`` times finer) and its first refinement (twice finer again),
        each with the warm solver, the latter with the back-off's restart solver too. They are
        kept by the planner and the NLP (the same objects the later solves get), so building them
        early changes no result; the multi-start calls this while its forked processes still
        solve (:func:`planner.solve.parallel.solve_all`'s ``idle``)."""
        opts = self.options
        race = method.scaled(opts.race_factor)
        fine = race.scaled(strategy.REFINE_FACTOR)
        warm = opts.warm_ipopt()
        for m, o in ((race, warm), (fine, warm), (fine, opts.restart_ipopt(warm))):
            self.planner.nlp(m, self.constraints).solver(o, opts.assembled_derivatives)

    def solve_call(self, method: Collocation, T: float, *, amplitude: float = 0.0, warm: Attempt | None = None,
                   alpha=None, margins=None, previous: PlanResult | None = None, motion=None,
                   interval_scale: dict | None = None) -> "SolveCall":
        """The IPOPT call of one attempt (its solver and arguments), not yet made: see :meth:`attempt`."""
        planner = self.planner
        nlp = planner.nlp(method, self.constraints)
        motion = self.first_motion() if motion is None else motion
        if alpha is None and warm is None and previous is None:
            alpha = self.motion_alpha(method, motion)
        margins = self.problem.settings.margins if margins is None else margins
        b = nlp.bounds(self.boundary(margins, interval_scale), (1e-3, 50 * T + 10), alpha)
        opts = self.options.ipopt()
        duals = {}
        state = warm.solver_state if warm is not None else getattr(previous, "solver_state", None)
        if warm is not None:   # a finer mesh or tighter margins: near the solution already, keep its basin
            x0 = guess_from_attempt(nlp, warm, b["p"])
            opts = self.options.warm_ipopt()
        elif previous is not None:
            x0 = guess_from_result(nlp, previous, b["p"])
            opts = {**opts, "ipopt": {**opts["ipopt"], "mu_init": 1e-3}}  # near the solution already
        else:
            x0 = guess_from_motion(nlp, motion, T, amplitude, b["p"])
        if state is not None and state.nlp is nlp and np.allclose(state.alpha, b["p"]):
            x0 = state.x   # the same NLP: start from the previous primal-dual point with a small barrier
            duals = {"lam_x0": state.lam_x, "lam_g0": state.lam_g}
            opts = self.options.restart_ipopt(opts)
        solver = nlp.solver(opts, self.options.assembled_derivatives)
        return SolveCall(nlp=nlp, solver=solver, arguments={"x0": x0, **b, **duals}, margins=margins,
                         interval_scale=interval_scale)

    def result(self, best: Attempt, stats: SolverStats) -> PlanResult:
        """The :class:`PlanResult` of the kept attempt."""
        if not best.success:
            status = Status.SOLVER_FAILED
        elif best.check.verified:
            status = Status.VERIFIED
        else:
            status = Status.UNVERIFIED
        sim, U = best.sim, best.values["U"]
        if self.planner.control == "ramp":
            nodes = best.values["X"][:, -self.robot.wheel_count:]
            controls = ControlPlan(times_s=best.times, values=U, kind="voltage_ramp", voltages_V=nodes[:-1],
                                   node_voltages_V=nodes)
        else:
            volts = U if self.cset.dynamic else sim.voltages_V[::best.ppi]
            controls = ControlPlan(times_s=best.times, values=U,
                                   kind="voltage" if self.cset.dynamic else "acceleration", voltages_V=volts)
        return PlanResult(status=status, duration_s=best.T, trajectory=_trajectory(sim), controls=controls,
                          check=best.check, solver=stats, provenance=self._provenance(),
                          segments=segment_summaries(sim, best.phase_times_s), solver_state=best.solver_state)

    def _provenance(self) -> Provenance:
        return Provenance(problem_name=self.problem.name, constraints=self.cset.name, robot=self.robot,
                          notes=tuple(self.log.notes))

    def zero_motion_result(self, elapsed_s: float) -> PlanResult:
        """The plan of a problem whose start is its goal, at rest: ``T = 0``."""
        robot, N = self.robot, self.robot.wheel_count
        x = np.concatenate([self.problem.start.pose, np.zeros(3)])
        limits = {name: LimitCheck(ratio=0.0, worst_t_s=0.0, checked=False) for name in PHYSICAL}
        limits.update({c.label: LimitCheck(ratio=0.0, worst_t_s=0.0) for c in measured_limits(self.constraints)})
        check = Verification(verified=True, limits=limits, goal_position_error_m=0.0, goal_phi_error_rad=0.0,
                             goal_velocity_error_m_s=0.0, goal_omega_error_rad_s=0.0, grid_points=1,
                             integrator="none (no motion)")
        traj = Trajectory(t_s=np.zeros(1), states=x[None], accelerations=np.zeros((1, 3)),
                          wheel_speeds_rad_s=robot.wheel_speeds(x[None, TWIST]), traction_N=np.zeros((1, N)),
                          voltages_V=np.zeros((1, N)))
        nu = self.planner.model.nu
        controls = ControlPlan(times_s=np.zeros(1), values=np.zeros((0, nu)),
                               kind="voltage" if self.cset.dynamic else "acceleration", voltages_V=np.zeros((0, N)))
        ps = self.problem.settings
        stats = SolverStats(solve_time_s=elapsed_s, iterations=0, intervals=0, degree=ps.degree, scheme=ps.scheme,
                            solver_status="no motion needed")
        self.log.note("start equals goal at rest: T = 0")
        return PlanResult(status=Status.VERIFIED, duration_s=0.0, trajectory=traj, controls=controls, check=check,
                          solver=stats, provenance=self._provenance())


__all__ = ["Job", "Planner", "SolveCall"]
