"""The time-optimal planner: problem -> transcription -> IPOPT -> independent check -> result.

:func:`solve` minimises the duration ``T`` of a boundary-condition problem under the problem's
constraint set (:mod:`planner.constraints`), transcribed by :class:`~planner.transcription.Collocation`
and solved by IPOPT (through CasADi) with :class:`SolverOptions`.

Multi-start
    The problem is non-convex: rotating during the motion can put a fast direction of the
    velocity hexagon along the path. Start ``j`` takes the cubic baseline at the cones' limits
    as its guess, with the heading profile bent by ``A_j sin(pi t / T)``,
    ``A = 0, +pi/6, -pi/6, +pi/3, -pi/3, ...`` (:func:`orientation_offsets`). Every converged
    start is verified; the shortest verified one is kept.
Mesh refinement
    The kept solution is re-solved (warm-started from it) on a mesh whose flagged intervals are
    halved (:func:`refine_mesh`: where a state-dependent limit is active and varies, or the
    control switches) until the duration changes by less than ``SolverOptions.mesh_tolerance``
    (0.5 %) between successive meshes, or ``max_intervals`` is reached; the last change is
    reported as the accuracy estimate.
Fallbacks
    If no start converges, the ladder tries a 1.5x longer duration guess, then a mesh half as
    fine (refined afterwards); what was tried is in ``result.notes``.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .baselines import CubicTrajectory, Samples
from .cones import no_slip_cone, velocity_cone
from .constraints import ConstraintSet, constraint_set
from .errors import InfeasibleProblem
from .pipeline import cubic_at_limits
from .problem import Problem
from .result import PlanResult, Status, Verification
from .transcription import NLP, Collocation
from .verify import INTEGRATORS, Tolerances, resimulate_accelerations, resimulate_voltages, verify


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
    check_factor: int = 10
    tolerances: Tolerances = Tolerances()

    def ipopt(self) -> dict:
        """The ``nlpsol`` options dict."""
        return {"print_time": False, "expand": self.expand,
                "ipopt": {"max_iter": self.max_iter, "tol": self.tol, "print_level": self.print_level,
                          "sb": "yes", "linear_solver": self.linear_solver,
                          "mumps_pivot_order": self.mumps_pivot_order,
                          "acceptable_tol": 1e-6, "acceptable_iter": 10}}


_NLP_CACHE: dict = {}


def transcription_for(problem: Problem, method: Collocation, cset: ConstraintSet) -> NLP:
    """The NLP of a problem's robot, constraint set and mesh (built once and cached)."""
    key = (problem.robot, cset.name, problem.planner.facets, method, problem.goal.phi_free)
    if key not in _NLP_CACHE:
        _NLP_CACHE[key] = method.transcribe(cset.model(problem.robot, problem.planner.facets),
                                            problem.goal.phi_free)
    return _NLP_CACHE[key]


def orientation_offsets(starts: int) -> list[float]:
    """Heading-profile amplitudes [rad] of the multi-start: 0, +pi/6, -pi/6, +pi/3, -pi/3, ..."""
    out = [0.0]
    k = 1
    while len(out) < starts:
        out += [k * math.pi / 6, -k * math.pi / 6]
        k += 1
    return out[:starts]


def _bent(samples: Samples, T: float, amplitude: float) -> Samples:
    if amplitude == 0 or T <= 0:
        return samples
    w = math.pi / T
    t = samples.t
    pose, vel, acc = samples.pose.copy(), samples.velocity.copy(), samples.acceleration.copy()
    pose[:, 2] += amplitude * np.sin(w * t)
    vel[:, 2] += amplitude * w * np.cos(w * t)
    acc[:, 2] -= amplitude * w * w * np.sin(w * t)
    return Samples(t, pose, vel, acc)


def check_boundaries(problem: Problem, cset: ConstraintSet) -> None:
    """Reject boundary conditions no motion can meet, before any solve.

    Raises
    ------
    InfeasibleProblem
        A start or goal velocity outside the Velocity Cone (exact polytope at its heading, or at the
        best heading when it is free, for the dynamic sets; the inscribed polygon of the
        rotation-invariant cone for ``cones``), with the margins kept in reserve, or a field bound
        that excludes the start or goal.
    """
    robot = problem.robot
    m = problem.planner.margins
    vc = velocity_cone(robot)
    for which, b in (("start", problem.start), ("goal", problem.goal)):
        v = np.asarray(b.velocity, float)
        if cset.dynamic and not b.phi_free:
            ratio = float(vc.ratio(robot.body_velocity(robot.wheel_speeds_from_world(b.pose[2], v))))
            cone = "Velocity Cone (exact polytope at its heading)"
        elif cset.dynamic:  # free heading: the polytope at the best heading
            phis = np.linspace(0.0, 2.0 * np.pi, 721)
            w = robot.wheel_speeds_from_world(phis, np.broadcast_to(v, (len(phis), 3)))
            ratio = float(vc.ratio(robot.body_velocity(w)).min())
            cone = "Velocity Cone (exact polytope at the best heading)"
        else:  # the polygon the cones model imposes
            A, bb = vc.invariant.polygon(problem.planner.facets)
            ratio = float(np.max(A @ v / bb))
            cone = f"rotation-invariant Velocity Cone ({problem.planner.facets}-facet inscribed polygon)"
        allowed = 1.0 - m.wheel_speed
        if ratio > allowed + 1e-12:
            raise InfeasibleProblem(
                f"{problem.name}: the {which} velocity lies outside the {cone}: it uses {ratio:.4f} of the "
                f"limit, {allowed:.4f} allowed (wheel-speed margin {m.wheel_speed}); lower the {which} speed "
                f"or omega, or the margin",
                {"where": which, "cone": "velocity", "ratio": ratio, "allowed": allowed,
                 "margin": allowed - ratio})
        if problem.field is not None:
            for i, axis in enumerate("xy"):
                lo, hi = problem.field[i]
                if not lo <= b.pose[i] <= hi:
                    raise InfeasibleProblem(
                        f"{problem.name}: the {which} {axis} = {b.pose[i]} lies outside the field "
                        f"[{lo}, {hi}]; widen field.{axis} or move the {which}",
                        {"where": which, "field": axis})


def _zero_motion(problem, cset, t0):
    robot = problem.robot
    x = np.concatenate([problem.start.pose, robot.wheel_speeds_from_world(problem.start.pose[2], [0, 0, 0])])
    check = Verification(True, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1, "none (no motion)", cset.checked_limits)
    return PlanResult(problem.name, Status.VERIFIED, cset.name, 0.0, np.zeros(1), np.zeros((0, 3)),
                      np.zeros(1), x[None], np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3)), check,
                      time.perf_counter() - t0, 0, 0, problem.planner.degree, problem.planner.scheme, 0, 0,
                      (), 0.0, (), "no motion needed", robot, ("start equals goal at rest: T = 0",))


class _Attempt:
    """One IPOPT solve and its verification."""

    def __init__(self, nlp: NLP, sol: dict, stats: dict, problem: Problem, cset: ConstraintSet,
                 options: SolverOptions, x_start, margins, alpha_used):
        self.nlp = nlp
        self.margins = margins
        self.alpha_used = np.asarray(alpha_used)
        #: the primal-dual point, for a warm re-solve on the same NLP
        self.solver_state = {"nlp": id(nlp), "alpha": self.alpha_used, "x": np.asarray(sol["x"]).ravel(),
                             "lam_x": np.asarray(sol["lam_x"]).ravel(), "lam_g": np.asarray(sol["lam_g"]).ravel()}
        self.values = nlp.unpack(sol["x"])
        self.T = self.values["T"]
        self.success = bool(stats.get("success")) or stats.get("return_status") in (
            "Solved_To_Acceptable_Level",)
        self.status = str(stats.get("return_status"))
        self.iterations = int(stats.get("iter_count", 0))
        self.intervals = nlp.layout.N
        d = nlp.layout.d
        H = np.maximum(self.values["H"], 0.0)
        times = np.concatenate([[0.0], np.cumsum(H)])
        self.times = times
        self.alpha = H / H.sum() if H.sum() > 0 else nlp.uniform()
        self.ppi = ppi = options.check_factor * (d + 1) + 1
        robot = problem.robot
        U = self.values["U"]
        if cset.dynamic:
            self.sim = resimulate_voltages(robot, x_start, times, U, ppi, options.check_integrator)
            integrator = INTEGRATORS[options.check_integrator]
        else:
            self.sim = resimulate_accelerations(robot, x_start, times, U, ppi)
            integrator = "exact (piecewise-constant accelerations)"
        g = problem.goal
        self.check = verify(robot, self.sim, g.pose, g.velocity, g.phi_free, cset.checked_limits,
                            options.tolerances, integrator, problem.field)

    @property
    def verified(self):
        return self.success and self.check.verified


def _interp_guess(nlp: NLP, prev: _Attempt, alpha):
    """Guess for ``nlp`` (a finer mesh) from a previous solution."""
    P = prev.values
    T = P["T"]
    Nprev = prev.intervals
    tk_prev, tc_prev = prev.nlp.node_times(T, prev.alpha)
    t_all = np.concatenate([tk_prev, tc_prev])
    X_all = np.vstack([P["X"], P["Xc"]])
    order = np.argsort(t_all, kind="stable")
    t_all, X_all = t_all[order], X_all[order]

    def state_at(t):
        return np.column_stack([np.interp(t, t_all, X_all[:, i]) for i in range(X_all.shape[1])])

    def control_on(tm):
        k = np.clip(np.searchsorted(prev.times, tm, side="right") - 1, 0, Nprev - 1)
        return P["U"][k]

    return nlp.guess(T, state_at, control_on, alpha)


def refine_mesh(att: _Attempt, robot) -> np.ndarray:
    """New mesh fractions: halve the intervals where the ZOH control costs time.

    An interval is split when a state-dependent limit (traction or wheel speed) is active in it
    (>= 0.98 of the limit) and varies across it (the held control can use the limit only at one
    point of the interval), or when the control switches there (a jump of more than 20 % of its
    range to a neighbour). When nothing is flagged, every interval is split.
    """
    sim, N, ppi = att.sim, att.intervals, att.ppi
    r_t = np.abs(sim.traction_N).max(axis=1) / robot.traction_limit_N
    r_w = np.abs(sim.states[:, 3:]).max(axis=1) / robot.wheel_speed_limit_rad_s
    r = np.maximum(r_t, r_w).reshape(N, ppi)
    flagged = (r.max(axis=1) >= 0.98) & (np.ptp(r, axis=1) > 0.005)
    U = att.values["U"] / att.nlp.model.u_scale
    jump = np.abs(np.diff(U, axis=0)).max(axis=1) > 0.4
    flagged[1:] |= jump
    flagged[:-1] |= jump
    if not flagged.any():
        flagged[:] = True
    alpha = []
    for a, f in zip(att.alpha, flagged, strict=True):
        alpha += [a / 2, a / 2] if f else [a]
    return np.array(alpha)


def _guess_from_result(nlp: NLP, result: PlanResult, alpha):
    """Initial guess for ``nlp`` from a previous plan (a re-solve with new boundary conditions)."""
    t, X = result.t_s, result.states
    if not nlp.model.cset.dynamic:  # the cone model's state holds the world velocity
        X = np.column_stack([X[:, :3], result.robot.world_velocity(X[:, 2], X[:, 3:])])
    U = result.controls if result.controls is not None else result.voltages_V

    def state_at(tt):
        return np.column_stack([np.interp(tt, t, X[:, i]) for i in range(X.shape[1])])

    def control_on(tm):
        k = np.clip(np.searchsorted(result.times_s, tm, side="right") - 1, 0, len(U) - 1)
        return U[k]

    return nlp.guess(result.duration_s, state_at, control_on, alpha)


def solve(problem: Problem, options: SolverOptions = SolverOptions(), method: Collocation | None = None,
          starts: int | None = None, refine: bool | None = None,
          warm_start: PlanResult | None = None) -> PlanResult:
    """Plan the fastest motion of ``problem`` and verify it independently.

    Parameters
    ----------
    problem : Problem
    options : SolverOptions
    method : Collocation, optional
        The initial mesh; defaults to the problem's ``planner: {intervals, degree, scheme}``.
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
    """
    t0 = time.perf_counter()
    ps = problem.planner
    cset = constraint_set(ps.constraints)
    method = method or Collocation(ps.intervals, ps.degree, ps.scheme)
    starts = ps.starts if starts is None else starts
    refine = ps.refine if refine is None else refine
    if problem.start is None or problem.goal is None:
        raise InfeasibleProblem(f"{problem.name}: a tracking problem has no boundary conditions to plan between")
    check_boundaries(problem, cset)
    start, goal = problem.start, problem.goal
    p0, p1 = np.array(start.pose, float), np.array(goal.pose, float)
    if goal.phi_free:
        p1[2] = p0[2]
    if (np.allclose(p0, p1, atol=1e-9) and np.allclose(start.velocity, 0, atol=1e-12)
            and np.allclose(goal.velocity, 0, atol=1e-12)):
        return _zero_motion(problem, cset, t0)

    _cubic = []

    def cubic_guess() -> CubicTrajectory:
        """The cubic at the cones' limits (the first guess), computed only when needed."""
        if not _cubic:
            try:
                _cubic.append(cubic_at_limits(problem.replace(goal=dataclasses.replace(goal, pose=tuple(p1)))))
            except InfeasibleProblem:
                dist = float(np.hypot(*(p1 - p0)[:2])) + 0.1 * abs(p1[2] - p0[2])
                _cubic.append(CubicTrajectory.through(p0, start.velocity, p1, goal.velocity, max(1.0, 2 * dist)))
        return _cubic[0]

    notes = []
    opts = options.ipopt()

    def run(meth: Collocation, T: float, amplitude: float = 0.0, warm: _Attempt | None = None, alpha=None,
            margins=None, previous: PlanResult | None = None):
        nlp = transcription_for(problem, meth, cset)
        model = nlp.model
        x_start = model.boundary_state(start.pose, start.velocity)
        x_goal = model.boundary_state(p1, goal.velocity)
        margins = ps.margins if margins is None else margins
        b = nlp.bounds(x_start, x_goal, margins, problem.field, (1e-3, 50 * T + 10), goal.velocity, alpha)
        if warm is not None:
            x0 = _interp_guess(nlp, warm, b["p"])
        elif previous is not None:
            x0 = _guess_from_result(nlp, previous, b["p"])
        else:
            cubic = cubic_guess()
            scale = T / cubic.duration_s if cubic.duration_s > 0 else 1.0
            tt = np.linspace(0, cubic.duration_s, 801)
            s = cubic.sample(tt)
            s = Samples(tt * scale, s.pose, s.velocity / scale, s.acceleration / scale**2)
            s = _bent(s, T, amplitude)
            X, U = model.guess_from_motion(s)

            def state_at(t, X=X, s=s):
                return np.column_stack([np.interp(t, s.t, X[:, i]) for i in range(X.shape[1])])

            def control_on(tm, U=U, s=s):
                return np.column_stack([np.interp(tm, s.t, U[:, i]) for i in range(U.shape[1])])

            x0 = nlp.guess(T, state_at, control_on, b["p"])
        duals = {}
        state = None if previous is None else previous.solver_state
        if state is not None and state.get("nlp") == id(nlp) and np.allclose(state["alpha"], b["p"]):
            # the same NLP: start from the previous primal-dual point with a small barrier
            x0 = state["x"]
            duals = {"lam_x0": state["lam_x"], "lam_g0": state["lam_g"]}
            warm_opts = {**opts, "ipopt": {**opts["ipopt"], "warm_start_init_point": "yes", "mu_init": 1e-5,
                                           "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9,
                                           "warm_start_slack_bound_push": 1e-9}}
            solver = nlp.solver(warm_opts)
        elif previous is not None:  # near the solution already: start the barrier low
            warm_opts = {**opts, "ipopt": {**opts["ipopt"], "mu_init": 1e-3}}
            solver = nlp.solver(warm_opts)
        else:
            solver = nlp.solver(opts)
        sol = solver(x0=x0, **b, **duals)
        return _Attempt(nlp, sol, solver.stats(), problem, cset, options, x_start, margins, b["p"])

    def backed_off(att: _Attempt) -> _Attempt:
        """Re-solve with the limits the check found exceeded between grid points tightened.

        The collocation enforces limits at its points only; a limit may be crossed slightly in
        between. Each round tightens the offending margin by the excess found (plus 0.1 %),
        warm-started from the attempt; at most three rounds.
        """
        for _ in range(3):
            if not att.success or att.check.verified:
                return att
            c, m = att.check, att.margins
            tol = options.tolerances.ratio
            over = {"traction": c.max_traction_ratio, "wheel_speed": c.max_wheel_speed_ratio}
            if not any(over[k] > tol for k in over if k in cset.checked_limits):
                # not a limit crossed between points: the mesh is too coarse for the dynamics
                # (the re-simulation drifts from the collocation polynomials); halve every interval once
                if any(r.startswith("goal") for r in c.reasons) and att.intervals * 2 <= options.max_intervals:
                    finer = Collocation(att.intervals * 2, method.degree, method.scheme)
                    alpha = np.repeat(att.alpha_used / 2, 2)
                    nxt = run(finer, att.T, warm=att, alpha=alpha, margins=att.margins)
                    notes.append(f"goal missed on re-simulation ({'; '.join(c.reasons)}): re-solved on "
                                 f"{finer.intervals} intervals")
                    if nxt.success and nxt.check.verified:
                        return nxt
                return att
            new = m
            for name, field in (("traction", "friction"), ("wheel_speed", "wheel_speed")):
                if name in cset.checked_limits and over[name] > tol:
                    allowed = 1.0 - getattr(m, field)
                    kept = 1.0 - getattr(ps.margins, field)
                    excess = over[name] / kept
                    new = dataclasses.replace(new, **{field: 1.0 - allowed / excess + 0.001})
            notes.append(f"back-off: re-solved {att.intervals} intervals with margins {new} "
                         f"(check found traction {c.max_traction_ratio:.4f}, "
                         f"wheel speed {c.max_wheel_speed_ratio:.4f})")
            nxt = run(Collocation(att.intervals, method.degree, method.scheme), att.T, warm=att,
                      alpha=att.alpha_used, margins=new)
            if not nxt.success:
                return att
            att = nxt
        return att

    # multi-start on the first mesh (or one start from a previous plan)
    amps = orientation_offsets(starts)
    usable = (warm_start is not None and warm_start.constraints == cset.name and warm_start.robot == problem.robot
              and warm_start.duration_s > 0 and len(warm_start.t_s) > 1)
    if usable:
        method = Collocation(warm_start.intervals, warm_start.degree, warm_start.scheme)
        prev_alpha = np.diff(warm_start.times_s) / warm_start.duration_s  # the previous plan's own mesh
        attempts = [run(method, warm_start.duration_s, previous=warm_start, alpha=prev_alpha)]
        notes.append("warm-started from a previous plan")
    else:
        T_guess = max(cubic_guess().duration_s, 0.05)
        attempts = [run(method, T_guess, a) for a in amps]
    converged = [a for a in attempts if a.success]
    if not converged:
        T_guess = max(cubic_guess().duration_s, 0.05)
        notes.append(f"no start converged from the cubic guess (T = {T_guess:.3f} s); tried 1.5x duration guess")
        attempts += [run(method, 1.5 * T_guess, a) for a in amps[:2]]
        converged = [a for a in attempts if a.success]
    if not converged and method.intervals >= 8:
        coarse = Collocation(method.intervals // 2, method.degree, method.scheme)
        notes.append(f"tried a coarser mesh of {coarse.intervals} intervals")
        attempts += [run(coarse, T_guess, 0.0)]
        converged = [a for a in attempts if a.success]
    first_mesh = [a for a in attempts if a.success and a.intervals == attempts[0].intervals]
    start_durations = tuple(sorted(a.T for a in first_mesh))
    pool = [a for a in converged if a.check.verified] or converged or attempts
    best = backed_off(min(pool, key=lambda a: (not a.success, a.T)))

    history = [(best.intervals, best.T)]
    change = math.nan
    if best.success and refine:
        while True:
            alpha = refine_mesh(best, problem.robot)
            if len(alpha) > options.max_intervals:
                notes.append(f"refinement stopped at the {options.max_intervals}-interval cap")
                break
            meth = Collocation(len(alpha), method.degree, method.scheme)
            nxt = backed_off(run(meth, best.T, warm=best, alpha=alpha))
            if not nxt.success:
                notes.append(f"refinement to {meth.intervals} intervals did not converge ({nxt.status}); "
                             f"kept {best.intervals}")
                break
            change = abs(nxt.T - best.T) / nxt.T
            history.append((nxt.intervals, nxt.T))
            if not nxt.check.verified and best.check.verified:
                notes.append(f"the {meth.intervals}-interval solution failed the check; kept {best.intervals}")
                break
            best = nxt
            if change < options.mesh_tolerance:
                break
    if best.success and not math.isnan(change) and change >= options.mesh_tolerance:
        notes.append(f"mesh change {100 * change:.2f} % still above {100 * options.mesh_tolerance:.1f} % "
                     f"at {best.intervals} intervals")

    if not best.success:
        status = Status.SOLVER_FAILED
    elif best.check.verified:
        status = Status.VERIFIED
    else:
        status = Status.UNVERIFIED
    sim = best.sim
    U = best.values["U"]
    if cset.dynamic:
        volts = U
    else:
        volts = sim.voltages_V[::best.ppi]
    return PlanResult(
        problem.name, status, cset.name, best.T, best.times, volts, sim.t_s, sim.states, sim.accelerations,
        sim.traction_N, sim.voltages_V, best.check, time.perf_counter() - t0, best.iterations,
        best.intervals, method.degree, method.scheme, len(attempts), len(converged), start_durations,
        0.0 if math.isnan(change) else float(change), tuple(history), best.status, problem.robot, tuple(notes),
        kind="optimal", controls=U, control_kind="voltage" if cset.dynamic else "acceleration",
        solver_state=best.solver_state)


def relaxation_lower_bound(problem: Problem) -> float:
    """Lower bound [s] for ``full``: a point mass with the largest translational speed
    (``4 r u / 3``) and acceleration (``2 mu g / 3``) of the whole Velocity and No-Slip polytopes
    (see :func:`planner.bounds.point_mass_lower_bound`).
    """
    from .bounds import point_mass_lower_bound

    robot = problem.robot
    vmax = float(np.hypot(*velocity_cone(robot).vertices[:, :2].T).max())
    amax = float(np.hypot(*no_slip_cone(robot).vertices[:, :2].T).max())
    return point_mass_lower_bound(problem.start.pose[:2], problem.start.velocity[:2],
                                  problem.goal.pose[:2], problem.goal.velocity[:2], vmax, amax)
