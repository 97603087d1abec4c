"""Benchmark of :class:`~planner.replan.replanner.Replanner`: update latency, verification and optimality.

Five scenarios, seeded:

``goal_moves``
    The start stays the problem's; between updates the goal takes a uniform random step of up to
    0.3 m in x and y and 0.3 rad in heading, kept within 0.6 m / 0.6 rad of the problem's goal.
``goal_jumps``
    The start stays the problem's; every update has an independent goal, uniform within 0.3 m in
    x and y and 0.3 rad in heading of the problem's goal (nothing carries over from the last one
    but the warm point).
``moving_start``
    The robot keeps moving: the next start is the previous plan's state 20 ms later plus noise
    (as ``mpc``), and every :data:`MOVING_GOAL_EVERY` updates, or when less than 0.3 s of motion
    remain, the goal jumps to an independent draw as in ``goal_jumps`` (the start is never reset).
``mpc``
    Model-predictive use: the next start is the previous plan's state 20 ms later plus noise
    (2 mm, 0.01 rad, 1 cm/s, 0.01 rad/s; scaled back into the Velocity Cone when the noise pushes
    it out); the goal stays. When less than 0.3 s of motion
    remain (or an update fails) the start resets to the problem's and the re-planner to its first
    solution.
``opponents``
    An SSL-size field, 9 m x 6 m: the robot crosses it (from rest at x = -3.5 m to rest at
    x = +3.5 m, y uniform within 2 m of the centre line), its start the previous plan 20 ms later
    plus noise (as ``mpc``), among 3-6 circles of radius 0.09 m (other robots) that move at up to
    2 m/s, bounce off the field's edges and, with a chance of :data:`OPPONENT_TURN_CHANCE` per
    update, take a new direction and speed. Each update passes their positions and velocities
    (a constant-velocity prediction) as ``obstacles``; the re-planner has
    :data:`OPPONENTS_MAX` places. A crossing ends when less than 0.3 s of motion remain or an
    update fails (since the re-planner's escape, an opponent on the start is planned out of, not a
    failure), and the next one starts from the side it reached.

Every ``reference_every``-th update (and the first) is compared with a cold multi-start
:meth:`Planner.solve <planner.solve.compiled.Planner.solve>` of the same boundary conditions on the same
mesh, refinement off (cold solves take seconds, hence the subsample): ``duration_ratio_*``.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from planner.linsolve.kkt import resolved
from planner.replan.deadline import SOURCES, limits_kept
from planner.replan.replanner import (
    STATE_KEYS,
    Replanner,
    ReplanStatus,
    boundary_state,
    held_planner,
    held_problem,
)
from planner.robot.model import to_body
from planner.solve.compiled import Planner

SCENARIOS = ("goal_moves", "goal_jumps", "mpc", "moving_start", "opponents")
#: ``moving_start``: a new goal every this many updates.
MOVING_GOAL_EVERY = 10
#: The MPC period [s] and the remaining duration below which an episode restarts [s].
MPC_DT_S, MPC_MIN_REMAINING_S = 0.02, 0.3
#: Noise of the measured start: position [m], heading [rad], velocity [m/s], angular velocity [rad/s].
MPC_NOISE = (2e-3, 1e-2, 1e-2, 1e-2)
#: ``opponents``: the field's half sizes [m], the opponents' radius [m] and top speed [m/s], the
#: chance per update that one takes a new direction and speed, and the re-planner's places.
OPPONENT_FIELD_M, OPPONENT_RADIUS_M, OPPONENT_SPEED_M_S = (4.5, 3.0), 0.09, 2.0
OPPONENT_TURN_CHANCE, OPPONENTS_MAX = 0.05, 6


#: Named re-planner set-ups (``Replanner`` arguments) that :func:`run_interleaved` compares; ``"default"``:
#: 100 Hermite-Simpson intervals, held voltages. ``"ramp40"``: 40 Hermite-Simpson intervals, ramped
#: voltages (the main planner's control, second-order accurate), a 0.05 traction margin (the traction
#: bulges between 40 intervals' collocation points; at 0.03, 98 % of ``goal_moves`` verified). Measured
#: 2026-12-23 against ``"default"`` in the same runs (docs/performance.md, "Re-planner latency: what was
#: tried"): p50 and p99 lower, plans about 1 % shorter than the default's, but 1.0-1.3 % longer than a
#: cold ramped solve on its own mesh without the margin; an option, not the default.
PRESETS = {"default": {},
           "ramp40": {"intervals": 40, "scheme": "hermite_simpson", "control": "ramp", "traction_margin": 0.05}}

#: Statuses whose plan the scenarios' robot follows (the next start is on it): a stop under a deadline too,
#: after which the task goes on (a stop reaches no goal).
FOLLOWED = (ReplanStatus.OK, ReplanStatus.UNVERIFIED, ReplanStatus.STOPPING)

def _state_dict(b) -> dict:
    return dict(zip(STATE_KEYS, tuple(b.pose) + tuple(b.velocity), strict=True))


def _inside_cone(problem, state: dict) -> dict:
    """``state`` with its velocity scaled into the Velocity Cone (with the wheel-speed margin) if outside."""
    robot = problem.robot
    v = np.array([state["vx"], state["vy"], state["omega"]])
    ratio = float(np.abs(robot.wheel_speeds(to_body(state["phi"], v))).max() / robot.wheel_speed_limit_rad_s)
    allowed = 0.999 * (1.0 - problem.settings.margins.wheel_speed)
    if ratio <= allowed:
        return state
    v *= allowed / ratio
    return {**state, "vx": float(v[0]), "vy": float(v[1]), "omega": float(v[2])}


def _stop(plan) -> bool:
    """Whether ``plan`` is a deadline's stop (it reaches no goal: the task goes on after it)."""
    return plan.source == "stop"


def _finished(plan) -> bool:
    """Whether the robot following ``plan`` is as good as at its goal (a stop never is)."""
    return not _stop(plan) and plan.duration_s - MPC_DT_S < MPC_MIN_REMAINING_S


def _measured_start(problem, rng, plan) -> dict:
    """The plan's state :data:`MPC_DT_S` later plus :data:`MPC_NOISE`, scaled into the Velocity Cone."""
    s = plan.sample(MPC_DT_S)
    p, v = s.pose[0], s.velocity[0]
    dp, dphi, dv, dom = MPC_NOISE
    n = rng.normal(size=6)
    state = {"x": p[0] + dp * n[0], "y": p[1] + dp * n[1], "phi": p[2] + dphi * n[2],
             "vx": v[0] + dv * n[3], "vy": v[1] + dv * n[4], "omega": v[2] + dom * n[5]}
    return _inside_cone(problem, {k: float(x) for k, x in state.items()})


class _GoalMoves:
    """Goals of the ``goal_moves`` scenario (random walk kept near the problem's goal)."""

    def __init__(self, problem, rng):
        self.home = np.array(problem.goal.pose, float)
        self.goal = self.home.copy()
        self.rng = rng
        self.free = problem.goal.phi_free

    def next(self, plan):
        step = self.rng.uniform(-0.3, 0.3, 3)
        self.goal = np.clip(self.goal + step, self.home - 0.6, self.home + 0.6)
        goal = {"x": float(self.goal[0]), "y": float(self.goal[1])}
        if not self.free:
            goal["phi"] = float(self.goal[2])
        return None, goal, None, False


class _GoalJumps:
    """Goals of the ``goal_jumps`` scenario (independent draws around the problem's goal)."""

    def __init__(self, problem, rng):
        self.home = np.array(problem.goal.pose, float)
        self.rng = rng
        self.free = problem.goal.phi_free

    def draw(self) -> dict:
        g = self.home + self.rng.uniform(-0.3, 0.3, 3)
        return {"x": float(g[0]), "y": float(g[1])} | ({} if self.free else {"phi": float(g[2])})

    def next(self, plan):
        return None, self.draw(), None, False


class _Mpc:
    """Starts of the ``mpc`` scenario (the previous plan 20 ms later, plus noise)."""

    def __init__(self, problem, rng):
        self.problem = problem
        self.rng = rng

    def next(self, plan):
        ok = plan is not None and plan.status in FOLLOWED
        if not ok or _finished(plan):
            return None, None, None, plan is not None
        return _measured_start(self.problem, self.rng, plan), None, MPC_DT_S, False


class _MovingStart:
    """Starts and goals of the ``moving_start`` scenario (the robot moving, the goal jumping)."""

    def __init__(self, problem, rng):
        self.problem, self.rng = problem, rng
        self.jumps = _GoalJumps(problem, rng)
        self.goal, self.updates = None, 0

    def next(self, plan):
        ok = plan is not None and plan.status in FOLLOWED and (plan.duration_s > 0 or _stop(plan))
        self.updates += 1
        if self.goal is None or self.updates % MOVING_GOAL_EVERY == 0 or (ok and _finished(plan)):
            self.goal = self.jumps.draw()
        if not ok:
            return None, self.goal, None, plan is not None
        return _measured_start(self.problem, self.rng, plan), self.goal, MPC_DT_S, False


class _Opponents:
    """Crossings of the ``opponents`` scenario: the robot's starts and goals, and the circles."""

    def __init__(self, problem, rng):
        self.problem, self.rng, self.side = problem, rng, -1.0
        self.free = problem.goal.phi_free
        n = int(rng.integers(3, OPPONENTS_MAX + 1))
        self.xy = rng.uniform(-1.0, 1.0, (n, 2)) * (np.array(OPPONENT_FIELD_M) - OPPONENT_RADIUS_M)
        self.v = np.array([self._velocity() for _ in range(n)])
        self.start, self.goal = None, None
        self.new_crossing = True     # the last next() began a crossing (its first plan: before the robot sets off)

    def _velocity(self) -> np.ndarray:
        a, speed = self.rng.uniform(-np.pi, np.pi), self.rng.uniform(0.0, OPPONENT_SPEED_M_S)
        return speed * np.array([np.cos(a), np.sin(a)])

    def _move(self) -> None:
        """The circles 20 ms on: straight, bouncing off the field's edges, now and then turning."""
        self.xy += self.v * MPC_DT_S
        half = np.array(OPPONENT_FIELD_M) - OPPONENT_RADIUS_M
        out = np.abs(self.xy) > half
        self.v[out] *= -1.0
        self.xy = np.clip(self.xy, -half, half)
        for k in np.flatnonzero(self.rng.random(len(self.v)) < OPPONENT_TURN_CHANCE):
            self.v[k] = self._velocity()

    def _crossing(self) -> tuple:
        """A new crossing from the side reached last: start at rest, goal on the other side."""
        self.side = -self.side
        y0, y1 = self.rng.uniform(-2.0, 2.0, 2)
        phi = float(self.rng.uniform(-np.pi, np.pi))
        start = {"x": -3.5 * self.side, "y": float(y0), "phi": phi, "vx": 0.0, "vy": 0.0, "omega": 0.0}
        goal = {"x": 3.5 * self.side, "y": float(y1)} | ({} if self.free else {"phi": phi})
        return start, goal

    def obstacles(self) -> list:
        """The circles now, as the problem file's dicts (their positions and velocities)."""
        return [{"circle": {"x": float(p[0]), "y": float(p[1]), "radius": OPPONENT_RADIUS_M},
                 "velocity": {"x": float(v[0]), "y": float(v[1])}} for p, v in zip(self.xy, self.v, strict=True)]

    def next(self, plan):
        self._move()
        ok = plan is not None and plan.status in FOLLOWED and (plan.duration_s > 0 or _stop(plan))
        self.new_crossing = self.goal is None or not ok or _finished(plan)
        if self.new_crossing:
            self.start, self.goal = self._crossing()
            return self.start, self.goal, None, False
        return _measured_start(self.problem, self.rng, plan), self.goal, MPC_DT_S, False


#: The scenario generators, by name.
_GENERATORS = {"goal_moves": _GoalMoves, "goal_jumps": _GoalJumps, "mpc": _Mpc, "moving_start": _MovingStart,
               "opponents": _Opponents}


def _reference_ratio(reference: Planner, problem, method, start, goal, plan, obstacles=None) -> float:
    """``plan.duration_s`` over a cold multi-start solve's (refinement off) on ``method`` (among the
    same ``obstacles``)."""
    from planner.replan.obstacles import circle_obstacles

    q = problem.replace(start=boundary_state(start, problem.start, "start"),
                        goal=boundary_state(goal, problem.goal, "goal"))
    if obstacles:
        q = q.replace(field_layout=dataclasses.replace(q.field_layout, obstacles=circle_obstacles(obstacles, 99)))
    cold = reference.solve(q, method=method, refine=False)
    return plan.duration_s / cold.duration_s if cold.duration_s > 0 else float("nan")


def _percentiles(ms) -> dict:
    a = np.asarray(ms, float)
    return {"p50_ms": float(np.percentile(a, 50)), "p90_ms": float(np.percentile(a, 90)),
            "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max()), "mean_ms": float(a.mean())}


def _summary(problem, scenario, rp, ms, its, statuses, ratios, split, clearances, check, reference_every) -> dict:
    """The figures of one benchmark run's updates (latencies [ms], iterations, statuses, ratios)."""
    count = len(ms)
    verified = sum(s == ReplanStatus.OK.value for s in statuses) if check else 0
    med_split = np.median(np.asarray(split), axis=0)
    return {"problem": problem.name, "scenario": scenario, "count": int(count), **_percentiles(ms),
            "verified_fraction": verified / count, "check": check,
            "check_integrator": rp.checker.description if check else None,
            "duration_ratio_median": float(np.median(ratios)) if ratios else None,
            "duration_ratio_min": float(np.min(ratios)) if ratios else None,
            "duration_ratio_max": float(np.max(ratios)) if ratios else None,
            "duration_ratio_samples": {"count": len(ratios), "every": int(reference_every),
                                       "reference": "cold Planner.solve, default multi-start, refine=False, "
                                                    "same mesh, held voltages, tol 1e-8"},
            "linear_solver": resolved(rp.options.linear_solver), "tol": rp.tol,
            "scheme": rp.method.scheme, "degree": rp.method.degree,
            "iterations_median": float(np.median(its)),
            "iterations_p99": float(np.percentile(its, 99)),
            "status_counts": {s: statuses.count(s) for s in sorted(set(statuses))},
            "time_split_ms_median": dict(zip(("bounds", "solve", "check"), map(float, med_split), strict=True)),
            "min_clearance_m": float(np.min(clearances)) if clearances else None}


def _deadline_summary(deadline_ms, exempt, sources, kept, bound_ms) -> dict:
    """The figures of the updates that had a deadline (a new task's first update has none)."""
    return {"deadline_ms": float(deadline_ms), "updates": len(bound_ms), "exempt": int(exempt),
            **({} if not bound_ms else _percentiles(bound_ms)),
            "source_counts": {k: sources.count(k) for k in (*SOURCES, "none")},
            "limits_kept_fraction": float(np.mean(kept)) if kept else None}


@dataclasses.dataclass(frozen=True, kw_only=True)
class _BenchStep:
    """One update of :func:`run_benchmark`: its boundary conditions, circles, deadline [ms] and plan."""

    start: dict | None
    goal: dict | None
    obstacles: list | None
    deadline_ms: float | None
    plan: object


@dataclasses.dataclass
class _BenchLog:
    """The per-update figures of one :func:`run_benchmark` run (latencies [ms], statuses, ratios ...)."""

    ms: list = dataclasses.field(default_factory=list)
    its: list = dataclasses.field(default_factory=list)
    statuses: list = dataclasses.field(default_factory=list)
    ratios: list = dataclasses.field(default_factory=list)
    split: list = dataclasses.field(default_factory=list)
    clearances: list = dataclasses.field(default_factory=list)
    sources: list = dataclasses.field(default_factory=list)
    kept: list = dataclasses.field(default_factory=list)
    bound_ms: list = dataclasses.field(default_factory=list)
    fallbacks: int = 0
    exempt: int = 0

    def record(self, step: _BenchStep, deadline_ms: float | None, ratio_tol: float) -> None:
        """Add ``step``'s figures; ``deadline_ms`` is the run's, ``ratio_tol`` the limits' tolerance."""
        plan = step.plan
        self.exempt += deadline_ms is not None and step.deadline_ms is None
        if step.deadline_ms is not None:
            self.sources.append(plan.source or "none")
            self.bound_ms.append(1e3 * plan.solve_time_s)
            if plan.check is not None:
                self.kept.append(limits_kept(plan.check, ratio_tol))
        if plan.check is not None and np.isfinite(plan.check.min_clearance_m):
            self.clearances.append(plan.check.min_clearance_m)
        self.ms.append(1e3 * plan.solve_time_s)
        self.its.append(plan.iterations)
        self.statuses.append(plan.status.value)
        self.fallbacks += plan.fallback
        self.split.append([1e3 * plan.timings_s.get(k, 0.0) for k in ("bounds", "solve", "check")])


def _solved(plan) -> bool:
    """Whether ``plan`` converged (OK or UNVERIFIED) to a motion of a duration > 0 [s]."""
    return plan.status in (ReplanStatus.OK, ReplanStatus.UNVERIFIED) and plan.duration_s > 0


def _bench_step(rp, gen, plan, *, shift: bool, deadline_ms: float | None) -> _BenchStep:
    """The scenario ``gen``'s next update after ``plan``, re-planned by ``rp`` (a new task's first: no deadline)."""
    start, goal, dt, reset = gen.next(plan)
    obstacles = gen.obstacles() if hasattr(gen, "obstacles") else None
    if reset:
        rp.reset()
    shift_s = dt if (shift or deadline_ms is not None) else None
    # a new task's first plan (a reset, a new crossing) is made before the robot sets off
    deadline = None if (reset or getattr(gen, "new_crossing", False)) else deadline_ms
    plan = rp.update(start=start, goal=goal, shift_s=shift_s, obstacles=obstacles, deadline_ms=deadline)
    return _BenchStep(start=start, goal=goal, obstacles=obstacles, deadline_ms=deadline, plan=plan)


def run_benchmark(problem, count: int = 1000, scenario: str = "goal_moves", intervals: int = 100,
                  solver: str = "ipopt", seed: int = 0, reference_every: int = 50, check: bool = True,
                  shift: bool = True, deadline_ms: float | None = None, **replanner_kw) -> dict:
    """Run ``count`` updates of one scenario and summarise them.

    Parameters
    ----------
    problem : Problem
    count : int
        Updates timed.
    scenario : str
        One of :data:`SCENARIOS` (``"goal_moves"``, ``"goal_jumps"``, ``"mpc"``, ``"moving_start"``).
    intervals : int
        Mesh intervals (of the re-planner's scheme, ``replanner_kw``; by default Hermite-Simpson from
        60 intervals on, degree-3 Radau below).
    solver : str
        A :data:`planner.replan.solvers.VARIANTS` name.
    seed : int
    reference_every : int
        Compare every this-many-th update with a cold solve (0: never).
    check : bool
        The re-planner's check on/off.
    shift : bool
        ``mpc``, ``moving_start``, ``opponents``: shift the warm point by the scenario's 20 ms advance
        (``shift_s``; default on). Among opponents the circles move 20 ms too and the shifted point
        stays clear of them: measured p90 69-74 -> 36-37 ms and p99 165-167 -> 117-120 ms (100
        updates, two alternated pairs, the same median); ``mpc`` and ``moving_start`` one iteration
        fewer (median 4 -> 3), the same latency within the noise.
    deadline_ms : float, optional
        Each update's deadline [ms] (``Replanner.update(deadline_ms=)``; the scenario's advance is
        passed as ``shift_s`` so that the shifted previous plan can be a fallback). A new task's first
        update (a start not on the previous plan: a new crossing, a reset) has none: it is made
        before the robot sets off (counted in ``deadline_exempt``). The robot follows a stop.
    **replanner_kw
        More :class:`Replanner` arguments (``check_backend``, ``check_factor``, ``fallback`` ...).

    Returns
    -------
    dict
        ``count``, ``p50_ms``, ``p90_ms``, ``p99_ms``, ``max_ms``, ``verified_fraction``,
        ``duration_ratio_median`` (and min, max, ``duration_ratio_samples``), ``solver``,
        ``iterations_median``, ``status_counts``, ``time_split_ms_median``, ``deadline`` (None
        without; else over the updates that had one: ``updates``, ``exempt``, ``p50_ms`` ...
        ``max_ms``, ``source_counts`` of ``optimum``, ``shifted``, ``stop``, ``none``, and
        ``limits_kept_fraction``: returned plans whose check found every planned limit kept),
        ``warm_library_used`` (updates that started from an earlier optimum) ...
    """
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario must be one of {SCENARIOS}, got {scenario!r}")
    t0 = time.perf_counter()
    if scenario == "opponents":
        replanner_kw = {"max_obstacles": OPPONENTS_MAX, **replanner_kw}
    rp = Replanner(problem, intervals=intervals, solver=solver, check=check, **replanner_kw)
    build_s = time.perf_counter() - t0
    gen = _GENERATORS[scenario](problem, np.random.default_rng(seed))
    # the reference solves on the same mesh, with the same control
    reference, method = held_planner(rp.problem, control=rp.control), rp.method
    log, plan = _BenchLog(), None
    for i in range(count):
        step = _bench_step(rp, gen, plan, shift=shift, deadline_ms=deadline_ms)
        plan = step.plan
        log.record(step, deadline_ms, rp.options.tolerances.ratio)
        if reference_every and i % reference_every == 0 and _solved(plan):
            log.ratios.append(_reference_ratio(reference, rp.problem, method, step.start, step.goal, plan,
                                               step.obstacles))
    return {**_summary(problem, scenario, rp, log.ms, log.its, log.statuses, log.ratios, log.split,
                       log.clearances, check, reference_every),
            "solver": solver, "intervals": int(intervals), "fallbacks": int(log.fallbacks),
            "control": rp.control, "build_and_first_solve_s": build_s, "shift": bool(shift), "seed": int(seed),
            "warm_library_used": int(rp.library.used),
            "deadline": (None if deadline_ms is None
                         else _deadline_summary(deadline_ms, log.exempt, log.sources, log.kept, log.bound_ms)),
            "wall_s": time.perf_counter() - t0}


def run_interleaved(problem, setups: dict, count: int = 150, scenario: str = "goal_jumps", seed: int = 0,
                    reference_every: int = 30, baseline_intervals: int | None = 100, shift: bool = True) -> dict:
    """Several re-planner set-ups stepped one update at a time, alternating, on the same scenario and
    seed (each its own scenario generator: the same draws while their plans agree), so that a machine
    whose speed drifts slows them alike.

    Parameters
    ----------
    setups : dict
        ``{name: Replanner keyword arguments}`` (e.g. :data:`PRESETS`); ``intervals`` defaults to 100.
    baseline_intervals : int, optional
        Also compare every ``reference_every``-th plan with a cold multi-start solve of held voltages
        on this many Hermite-Simpson intervals (the default set-up's mesh): ``duration_ratio_baseline_*``.
    shift : bool
        As :func:`run_benchmark`'s (default on).

    Returns
    -------
    dict
        ``{name: summary}``, each summary with :func:`run_benchmark`'s figures (no deadline).
    """
    from planner.ocp.transcription import Collocation

    if scenario not in SCENARIOS:
        raise ValueError(f"scenario must be one of {SCENARIOS}, got {scenario!r}")
    extra = {"max_obstacles": OPPONENTS_MAX} if scenario == "opponents" else {}
    runs = {}
    for name, kw in setups.items():
        rp = Replanner(problem, **{"intervals": 100, **extra, **kw})
        runs[name] = {"rp": rp, "gen": _GENERATORS[scenario](problem, np.random.default_rng(seed)), "plan": None,
                      "ref": held_planner(rp.problem, control=rp.control), "ms": [], "its": [], "st": [],
                      "ratios": [], "base": [], "split": [], "clear": [], "fallbacks": 0}
    held = held_problem(problem)
    base_ref = held_planner(held)
    base_method = None if baseline_intervals is None else Collocation(int(baseline_intervals), 1, "hermite_simpson")
    for i in range(count):
        for r in runs.values():
            rp, gen = r["rp"], r["gen"]
            start, goal, dt, reset = gen.next(r["plan"])
            obstacles = gen.obstacles() if hasattr(gen, "obstacles") else None
            if reset:
                rp.reset()
            plan = r["plan"] = rp.update(start=start, goal=goal, obstacles=obstacles, shift_s=dt if shift else None)
            r["ms"].append(1e3 * plan.solve_time_s)
            r["its"].append(plan.iterations)
            r["st"].append(plan.status.value)
            r["fallbacks"] += plan.fallback
            r["split"].append([1e3 * plan.timings_s.get(k, 0.0) for k in ("bounds", "solve", "check")])
            if plan.check is not None and np.isfinite(plan.check.min_clearance_m):
                r["clear"].append(plan.check.min_clearance_m)
            solved = plan.status in (ReplanStatus.OK, ReplanStatus.UNVERIFIED) and plan.duration_s > 0
            if reference_every and i % reference_every == 0 and solved:
                r["ratios"].append(_reference_ratio(r["ref"], rp.problem, rp.method, start, goal, plan, obstacles))
                if base_method is not None:
                    r["base"].append(_reference_ratio(base_ref, held, base_method, start, goal, plan, obstacles))
    out = {}
    for name, r in runs.items():
        rep = _summary(problem, scenario, r["rp"], r["ms"], r["its"], r["st"], r["ratios"], r["split"], r["clear"],
                       r["rp"].check, reference_every)
        rep.update(setup=dict(setups[name]), intervals=r["rp"].method.intervals, control=r["rp"].control,
                   fallbacks=int(r["fallbacks"]), seed=int(seed),
                   duration_ratio_baseline_median=float(np.median(r["base"])) if r["base"] else None,
                   duration_ratio_baseline_max=float(np.max(r["base"])) if r["base"] else None)
        out[name] = rep
    return out


__all__ = ["MOVING_GOAL_EVERY", "MPC_DT_S", "MPC_MIN_REMAINING_S", "MPC_NOISE", "OPPONENTS_MAX", "OPPONENT_FIELD_M",
           "OPPONENT_RADIUS_M", "OPPONENT_SPEED_M_S", "OPPONENT_TURN_CHANCE", "PRESETS", "SCENARIOS", "run_benchmark",
           "run_interleaved"]
