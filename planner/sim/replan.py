"""Closed-loop re-planning: the PI loop of :mod:`planner.sim.loop` following a plan that a
:class:`~planner.replan.replanner.Replanner` renews from the measured state (``omniplan simulate --replan-hz``).

Semantics of :func:`simulate_replanning`
----------------------------------------
* At ``t = 0`` the reference is the re-planner's first plan, from the problem's start to its goal.
* Every ``rate_hz / replan_hz`` control periods (a whole number) the loop re-plans from the
  *measured* state to the problem's goal: the pose the controller sees (delayed and noisy per
  :class:`~planner.sim.settings.SimulationSettings`) and the velocity of the wheel encoders
  (:meth:`Robot.body_velocity <planner.robot.model.Robot.body_velocity>`, least squares for N > 3,
  turned into the world frame at the measured heading). A plan rides the Velocity Cone's
  boundary and the feedback overshoots it by up to ~0.1 %, which the re-planner rejects as an
  infeasible start: such a velocity is scaled back to 0.999 of the allowed wheel speed (as the
  ``mpc`` scenario of :mod:`planner.runs.replan_bench` does; counted in ``projected_starts``).
* The solve takes no simulated time: an accepted plan is the reference from that control instant
  on, sampled from its ``t = 0`` (and continued past its end at its final velocity, as any
  reference). The controller's integrators carry over each switch.
* A plan is accepted when its status is OK or UNVERIFIED (:data:`ACCEPTED`; UNVERIFIED: converged,
  but the open-loop re-simulation check found a small violation, which the feedback absorbs)
  *and* it arrives at most ``max_delay_s`` (default one re-plan period) after the followed plan.
  Without that guard a failed warm start near the end falls back to a worse local optimum (table3
  with voltage feed-forward: +0.8 s), and without feed-forward the PI loop's lag makes each plan
  from the measured state a little later: the robot never settles (table3: 0.3 rad off after 8 s).
* Among moving circles a verified stop is followed too (``follow_stops``; the re-planner returns one
  under a deadline, or when it finds no plan: ``Replanner(stop_on_failure=True)``). The reference
  becomes the stop from that instant on, and re-planning goes on from it until a plan to the goal is
  accepted, however late that plan arrives.
* Re-planning stops once the followed plan has less than two re-plan periods left; the PI loop
  finishes it. The run lasts the first plan's duration plus ``settle_s``, longer if the planned
  arrival (start of the last accepted plan plus its duration) is later -- by at most ``max_overrun_s``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.problem.layout import CircleObstacle
from planner.replan.deadline import SOURCES, checked_deadline_ms
from planner.replan.replanner import STATE_KEYS, Replanner, ReplanStatus, replanner_options
from planner.robot.model import to_world
from planner.sim.gains import ControllerGains
from planner.sim.loop import _run, prepare_run, run_length
from planner.sim.opponents import PredictedMotion, acceleration_bound_m_s2, footprint_contact
from planner.sim.reference import feedforward_voltages, reference_duration_s, reference_on_grid
from planner.sim.result import SimulationResult, robot_limits
from planner.sim.settings import SimulationError, SimulationSettings
from planner.solve.options import SolverOptions

#: Statuses whose plan may replace the reference.
ACCEPTED = (ReplanStatus.OK, ReplanStatus.UNVERIFIED)
#: What became of a re-plan: it replaced the reference, it arrived too late, its status was not accepted,
#: it was a verified stop that replaced the reference (``follow_stops``).
OUTCOMES = ("accepted", "later", "failed", "stopped")


def _moves(res) -> bool:
    """Whether the re-plan ``res`` has a motion to follow: a finite duration > 0 and finite states."""
    return math.isfinite(res.duration_s) and res.duration_s > 0 and bool(np.all(np.isfinite(res.states)))


def replan_period(settings: SimulationSettings, replan_hz: float) -> int:
    """Control periods between two re-plans, ``rate_hz / replan_hz``.

    Raises
    ------
    SimulationError
        When ``replan_hz`` is not a finite number > 0, exceeds the control rate, or does not divide
        it into a whole number of control periods.
    """
    try:
        hz = float(replan_hz)
    except (TypeError, ValueError):
        hz = math.nan
    if not (math.isfinite(hz) and hz > 0):
        raise SimulationError(f"the re-plan rate must be a finite number > 0 Hz, got {replan_hz!r}")
    ratio = settings.rate_hz / hz
    period = round(ratio)
    if period < 1 or abs(ratio - period) > 1e-9 * ratio:
        raise SimulationError(f"the re-plan rate {hz:g} Hz must divide the control rate {settings.rate_hz:g} Hz "
                              f"into a whole number of control periods (rate_hz / replan_hz = {ratio:g})")
    return int(period)


class ReplanHook:
    """The hook of :func:`planner.sim.loop._run` that re-plans (one instance per run).

    Parameters
    ----------
    robot : Robot
    replanner : Replanner or alike
        Anything with ``update(start=dict, shift_s=float) -> ReplanResult``.
    period : int
        Control periods between re-plans.
    dt_s : float
        Control period [s].
    first_duration_s : float
        Duration of the plan followed from ``t = 0`` [s].
    feedforward : float
        ``gains.voltage_feedforward``: the weight of an accepted plan's voltages fed forward.
    accept : tuple of ReplanStatus
    speed_allowed : float
        Largest wheel-speed use ``max |w_i| / u`` of a start velocity (larger ones are scaled down).
    max_delay_s : float
        How much later than the followed plan a new plan may arrive [s].
    truth : PredictedMotion or RandomOpponents, optional
        Moving circles: each re-plan is told where they are and how they move at its time
        (``truth.at(t)``, ``update(obstacles=...)``).
    deadline_ms : float, optional
        Each re-plan's deadline [ms] (``update(deadline_ms=)``); None: none.
    follow_stops : bool
        A verified stop (status STOPPING, ``verified``) replaces the reference, and re-planning goes
        on from it whatever the followed plan's arrival; the next plan to the goal is accepted however
        late it arrives.
    """

    def __init__(self, robot, replanner, period: int, dt_s: float, first_duration_s: float, *,
                 feedforward: float = 0.0, accept=ACCEPTED, speed_allowed: float = 1.0,
                 max_delay_s: float = math.inf, truth=None, deadline_ms: float | None = None,
                 follow_stops: bool = False):
        self.robot, self.replanner = robot, replanner
        self.period, self.dt, self.ff, self.accept = int(period), float(dt_s), float(feedforward), tuple(accept)
        self.speed_allowed, self.max_delay_s = float(speed_allowed), float(max_delay_s)
        self.truth = truth
        self.deadline = {} if deadline_ms is None else {"deadline_ms": float(deadline_ms)}
        self.arrival_s = float(first_duration_s)   # end of the followed plan [s]
        self.accepted_s = 0.0                      # start of the followed plan [s]
        self.converged_s = 0.0                     # start of the re-planner's kept solution [s]
        self.projected = 0                         # start velocities scaled into the cone
        self.follow_stops = bool(follow_stops)
        self.stopped = False                       # the reference is a stop: re-plan until a plan is accepted
        self.log = []                              # (t [s], ReplanResult, outcome) per re-plan

    def due(self, k: int) -> bool:
        """Re-plan at instant ``k``: a multiple of the period, with two periods of plan left."""
        return k > 0 and k % self.period == 0 and (self.stopped
                                                   or self.arrival_s - k * self.dt >= 2 * self.period * self.dt)

    def measured_state(self, pose, wheel_speeds) -> dict:
        """A start dict of :data:`~planner.replan.replanner.STATE_KEYS` (world frame) from the measured
        pose [m, m, rad] and the encoders' wheel speeds [rad/s], inside the Velocity Cone."""
        v_body = self.robot.body_velocity(np.array(wheel_speeds, float))
        use = float(np.abs(self.robot.wheel_speeds(v_body)).max() / self.robot.wheel_speed_limit_rad_s)
        if use > self.speed_allowed:
            v_body, self.projected = v_body * (self.speed_allowed / use), self.projected + 1
        v = to_world(pose[2], v_body)
        return dict(zip(STATE_KEYS, [float(x) for x in (*pose, *v)], strict=True))

    def update(self, k, pose, wheel_speeds, ref_pose, ref_velocity, E_ff) -> None:
        """Re-plan from the measured state; an accepted plan rewrites the rows ``k:`` in place."""
        t = k * self.dt
        seen = {} if self.truth is None else {"obstacles": list(self.truth.at(t))}
        res = self.replanner.update(start=self.measured_state(pose, wheel_speeds), shift_s=t - self.converged_s,
                                    **seen, **self.deadline)
        solved = res.status in ACCEPTED and _moves(res)   # an unverified plan whose check diverged is none
        if solved:   # the re-planner keeps every converged solution as its next warm start
            self.converged_s = t
        if self._followed_stop(res):
            outcome = "stopped"
        elif not (solved and res.status in self.accept):
            outcome = "failed"
        elif t + res.duration_s > self.arrival_s + self.max_delay_s and not self.stopped:
            outcome = "later"
        else:
            outcome = "accepted"
        self.log.append((t, res, outcome))
        if outcome not in ("accepted", "stopped"):
            return
        grid = reference_on_grid(res, np.arange(len(ref_pose) - k) * self.dt)
        ref_pose[k:] = grid.pose.tolist()
        ref_velocity[k:] = grid.velocity.tolist()
        if self.ff > 0:
            E_ff[k:] = self.ff * feedforward_voltages(self.robot, res, grid)
        self.accepted_s, self.stopped = t, outcome == "stopped"
        if not self.stopped:
            self.arrival_s = t + float(res.duration_s)

    def _followed_stop(self, res) -> bool:
        """Whether ``res`` is a stop to follow: ``follow_stops``, STOPPING, verified, with a motion."""
        return self.follow_stops and res.status == ReplanStatus.STOPPING and bool(res.verified) and _moves(res)


@dataclasses.dataclass(frozen=True, kw_only=True)
class ReplannedRun:
    """A closed-loop run with re-planning and its re-planning figures (built by keyword).

    Attributes
    ----------
    result : SimulationResult
        The run; its reference is the plans as followed, ``reference_duration_s`` the planned arrival.
    rate_hz : float
        Re-plan rate [Hz].
    intervals : int or None
        Mesh intervals of the re-planner (None: a re-planner without ``method.intervals``).
    first_duration_s : float
        Duration of the first plan [s].
    update_times_s, solve_times_s : tuple of float
        Time of each re-plan in the run [s] and its wall time [s] (the first plan excluded).
    statuses : tuple of str
        ``ReplanStatus`` value of each re-plan.
    verified : tuple of bool
        Whether each re-plan passed the re-planner's check.
    outcomes : tuple of str
        What became of each re-plan (:data:`OUTCOMES`).
    projected_starts : int
        Re-plans whose measured velocity was scaled into the Velocity Cone.
    last_accept_s : float
        Time of the last accepted re-plan [s] (0: none, the first plan ran to its end).
    planned_arrival_s : float
        End of the followed plan [s] (its start time plus its duration); the run's end when the run
        ended on a followed stop (no plan to the goal since).
    contact : dict or None
        With moving circles, :func:`~planner.sim.opponents.footprint_contact` of the run against
        their true motion (``min_clearance_m``, ``collisions``, ``overlap_s``, and
        ``collisions_after_arrival``: those that began after the planned arrival, the robot at rest
        on its goal, where it no longer re-plans; ``unavoidable_collisions``: those no motion within
        :func:`~planner.sim.opponents.acceleration_bound_m_s2` could have avoided from the robot's
        state when the circle's motion last changed, :func:`~planner.sim.opponents.unavoidable_collision`);
        None without.
    sources : tuple of str
        ``ReplanResult.source`` of each re-plan (``"optimum"``, ``"iterate"``, ``"shifted"``, ``"stop"``,
        or ``""`` without a plan).
    deadline_ms : float or None
        Each re-plan's deadline [ms] (None: none).
    """

    result: SimulationResult
    rate_hz: float
    intervals: int | None
    first_duration_s: float
    update_times_s: tuple
    solve_times_s: tuple
    statuses: tuple
    verified: tuple
    outcomes: tuple
    projected_starts: int
    last_accept_s: float
    planned_arrival_s: float
    contact: dict | None = None
    sources: tuple = ()
    deadline_ms: float | None = None

    @property
    def updates(self) -> int:
        """Number of re-plans (the first plan excluded)."""
        return len(self.statuses)

    @property
    def status_counts(self) -> dict:
        """Re-plans per :class:`ReplanStatus` value (every status, zeros included)."""
        return {s.value: self.statuses.count(s.value) for s in ReplanStatus}

    def solve_ms(self, q: float) -> float | None:
        """Percentile ``q`` (0-100) of the re-plans' wall times [ms]; None without re-plans."""
        return float(np.percentile(self.solve_times_s, q) * 1e3) if self.solve_times_s else None

    @property
    def verified_fraction(self) -> float | None:
        """Share of re-plans that passed the check; None without re-plans."""
        return float(np.mean(self.verified)) if self.verified else None

    def summary(self) -> dict:
        """JSON-ready figures (the ``"replan"`` object of ``omniplan simulate --replan-hz --json``)."""
        return {"rate_hz": self.rate_hz, "intervals": self.intervals, "updates": self.updates,
                "p50_ms": self.solve_ms(50), "p99_ms": self.solve_ms(99), "max_ms": self.solve_ms(100),
                "statuses": self.status_counts, "outcomes": {o: self.outcomes.count(o) for o in OUTCOMES},
                "verified_fraction": self.verified_fraction, "projected_starts": self.projected_starts,
                "first_duration_s": self.first_duration_s, "last_accept_s": self.last_accept_s,
                "planned_arrival_s": self.planned_arrival_s, "deadline_ms": self.deadline_ms,
                "source_counts": {k: self.sources.count(k) for k in SOURCES},
                **({} if self.contact is None else {k: self.contact[k] for k in (
                    "min_clearance_m", "collisions", "collisions_after_arrival", "unavoidable_collisions",
                    "overlap_s")})}

    def describe(self) -> str:
        """A few human-readable lines (after :meth:`SimulationResult.describe`)."""
        s = self.summary()

        def ms(v):
            return "-" if v is None else f"{v:.1f}"

        vf = "-" if s["verified_fraction"] is None else f"{100 * s['verified_fraction']:.0f} %"
        return "\n".join([
            self.result.describe(),
            f"  re-planning at {self.rate_hz:g} Hz ({self.intervals} intervals): {self.updates} updates ("
            + ", ".join(f"{v} {k}" for k, v in s["outcomes"].items()) + "); statuses "
            + ", ".join(f"{k} {v}" for k, v in s["statuses"].items()),
            f"  solve time p50 {ms(s['p50_ms'])} ms, p99 {ms(s['p99_ms'])} ms, max {ms(s['max_ms'])} ms; "
            f"verified {vf}; {self.projected_starts} starts scaled into the Velocity Cone",
            f"  first plan {self.first_duration_s:.3f} s; last accepted plan at {self.last_accept_s:.3f} s; "
            f"planned arrival {self.planned_arrival_s:.3f} s",
        ] + ([] if self.contact is None else [
            f"  moving circles: smallest clearance {1e3 * self.contact['min_clearance_m']:.1f} mm, "
            f"{self.contact['collisions']} collisions ({self.contact['collisions_after_arrival']} after the "
            f"arrival, {self.contact['unavoidable_collisions']} unavoidable; {self.contact['overlap_s']:.3f} s "
            "overlapping)"]))


def field_truth(problem):
    """The problem's circles moving as predicted (:class:`~planner.sim.opponents.PredictedMotion`) when
    one of them moves, else None."""
    circles = [o for o in problem.field_layout.obstacles if isinstance(o, CircleObstacle)]
    return PredictedMotion(circles) if any(c.moving for c in circles) else None


@dataclasses.dataclass(frozen=True, kw_only=True)
class _ReplanSetup:
    """The inputs of one :func:`simulate_replanning` run, checked and with their defaults filled in."""

    settings: SimulationSettings
    rate_hz: float
    periods_per_replan: int     # control periods between two re-plans
    deadline_ms: float | None
    gains: ControllerGains
    truth: object               # how the circles really move; None: no moving circles
    follow_stops: bool
    replanner: object


def _replan_setup(problem, replan_hz, intervals, gains, settings, *, replanner, control, truth, deadline_ms,
                  obstacle_margin_m, follow_stops, fallback_max_s) -> _ReplanSetup:
    """:func:`simulate_replanning`'s arguments checked and completed, its re-planner built when None.

    Raises
    ------
    SimulationError
        A bad re-plan rate or deadline.
    """
    settings = SimulationSettings() if settings is None else settings
    period = replan_period(settings, replan_hz)
    if deadline_ms is not None:
        try:
            deadline_ms = checked_deadline_ms(deadline_ms)
        except ValueError as exc:
            raise SimulationError(f"the re-plan deadline: {exc}") from None
    gains = ControllerGains.for_problem(problem) if gains is None else gains
    truth = field_truth(problem) if truth is None else truth
    follow_stops = truth is not None if follow_stops is None else bool(follow_stops)
    if replanner is None:
        slots = {} if truth is None else {"max_obstacles": len(truth.at(0.0)), "stop_on_failure": follow_stops}
        if fallback_max_s is not None:
            slots["fallback_max_s"] = fallback_max_s
        if obstacle_margin_m is not None:
            slots["options"] = replanner_options(SolverOptions(obstacle_margin_m=float(obstacle_margin_m)))
        replanner = Replanner(problem, intervals=intervals, control=control, **slots)
    return _ReplanSetup(settings=settings, rate_hz=float(replan_hz), periods_per_replan=period,
                        deadline_ms=deadline_ms, gains=gains, truth=truth, follow_stops=follow_stops,
                        replanner=replanner)


def _first_plan(problem, setup: _ReplanSetup) -> tuple:
    """The re-planner's first plan and its duration [s].

    Raises
    ------
    SimulationError
        When the first plan failed.
    """
    first = setup.replanner.update(**({} if setup.truth is None else {"obstacles": list(setup.truth.at(0.0))}))
    if first.status not in ACCEPTED or not first.duration_s > 0:
        raise SimulationError(f"{problem.name}: the first plan failed ({first.status.value}: {first.reason})")
    return first, reference_duration_s(first)


def _closed_loop(problem, setup: _ReplanSetup, first, first_duration_s: float, *, accept, max_delay_s,
                 max_overrun_s) -> tuple:
    """Run the PI loop from ``first`` with a :class:`ReplanHook`: the hook and the run up to the planned arrival."""
    robot, settings, T1, period = problem.robot, setup.settings, first_duration_s, setup.periods_per_replan
    n_max = run_length(T1 + max(float(max_overrun_s), 0.0), settings)
    ref, E_ff, plant, ctrl, z0 = prepare_run(robot, first, setup.gains, settings, n_max)
    if max_delay_s is None:
        max_delay_s = period * settings.dt_s if setup.truth is None else math.inf
    hook = ReplanHook(robot, setup.replanner, period, settings.dt_s, T1, feedforward=setup.gains.voltage_feedforward,
                      accept=accept, speed_allowed=0.999 * (1.0 - problem.settings.margins.wheel_speed),
                      max_delay_s=max_delay_s, truth=setup.truth, deadline_ms=setup.deadline_ms,
                      follow_stops=setup.follow_stops)
    hist = _run(plant, ctrl, ref, E_ff, z0, settings, hook)
    if hook.stopped:    # the run ended on a stop: no plan to the goal since
        hook.arrival_s = n_max * settings.dt_s
    n = min(n_max, max(run_length(T1, settings), run_length(hook.arrival_s, settings)))
    result = SimulationResult(t_s=ref.t[:n].copy(), **{k: v[:n].copy() for k, v in hist.items()},
                              dt_s=settings.dt_s, reference_duration_s=hook.arrival_s, gains=setup.gains,
                              settings=settings, **robot_limits(robot),
                              label=f"{problem.name}: optimal, re-planned at {setup.rate_hz:g} Hz")
    return hook, result


def _replanned_run(problem, setup: _ReplanSetup, first_duration_s: float, hook: ReplanHook,
                   result: SimulationResult) -> ReplannedRun:
    """The :class:`ReplannedRun` of a finished run: its re-plans' log and, among circles, the footprint's contact."""
    log, robot, truth = hook.log, problem.robot, setup.truth
    return ReplannedRun(result=result, rate_hz=setup.rate_hz,
                        intervals=getattr(getattr(setup.replanner, "method", None), "intervals", None),
                        first_duration_s=first_duration_s, update_times_s=tuple(t for t, _, _ in log),
                        solve_times_s=tuple(float(r.solve_time_s) for _, r, _ in log),
                        statuses=tuple(r.status.value for _, r, _ in log),
                        verified=tuple(bool(r.verified) for _, r, _ in log),
                        outcomes=tuple(o for _, _, o in log), projected_starts=hook.projected,
                        last_accept_s=hook.accepted_s, planned_arrival_s=hook.arrival_s,
                        sources=tuple(r.source for _, r, _ in log), deadline_ms=setup.deadline_ms,
                        contact=None if truth is None else footprint_contact(
                            result.t_s, result.pose[:, :2], truth, robot.footprint_radius_m,
                            arrival_s=hook.arrival_s, accel_max_m_s2=acceleration_bound_m_s2(robot)))


def simulate_replanning(problem, replan_hz: float = 50.0, intervals: int = 30, gains: ControllerGains | None = None,
                        settings: SimulationSettings | None = None, *, replanner=None, accept=ACCEPTED,
                        control: str = "hold", max_delay_s: float | None = None, max_overrun_s: float = 1.0,
                        truth=None, deadline_ms: float | None = None,
                        obstacle_margin_m: float | None = None, follow_stops: bool | None = None,
                        fallback_max_s: float | None = None) -> ReplannedRun:
    """Execute a problem's time-optimal motion closed loop, re-planning from the measured state.

    See the module docstring for the semantics.

    Parameters
    ----------
    problem : planner.problem.Problem
        With a start and a goal; constraint set ``full`` or ``no_slip_off`` (the re-planner's).
    replan_hz : float
        Re-plan rate [Hz]; ``settings.rate_hz / replan_hz`` must be a whole number.
    intervals : int
        Mesh intervals of the :class:`~planner.replan.replanner.Replanner` built when ``replanner`` is None.
    control : str
        The voltages of that re-planner: ``"hold"`` (default) or ``"ramp"`` (:class:`Replanner`'s
        ``control``; the ramps are fed forward as ramps).
    gains : ControllerGains, optional
        Default: :meth:`ControllerGains.for_problem`. With ``voltage_feedforward > 0`` each accepted
        plan's own held voltages are fed forward (:func:`~planner.sim.reference.feedforward_voltages`).
    settings : SimulationSettings, optional
    replanner : Replanner or alike, optional
        Used instead of building one; its first ``update()`` gives the first plan.
    accept : tuple of ReplanStatus
        Statuses whose plan may replace the reference (default :data:`ACCEPTED`: OK and UNVERIFIED).
        The first plan is used if OK or UNVERIFIED whatever ``accept`` says.
    max_delay_s : float, optional
        How much later than the followed plan a new plan may arrive [s]; default one re-plan
        period, ``math.inf``: no guard.
    max_overrun_s : float
        Longest extension of the run past the first plan's duration plus ``settle_s`` [s].
    truth : PredictedMotion or RandomOpponents, optional
        How the circles really move (:mod:`planner.sim.opponents`). Default: when the problem's
        field has a moving circle, its circles as predicted (:class:`~planner.sim.opponents.PredictedMotion`).
        With circles, the re-planner gets a place for each (``max_obstacles``), every re-plan is told
        where they are, a new plan may arrive later than the followed one (``max_delay_s`` default
        ``inf``: a detour is longer), and the run's footprint is measured against their true motion
        (:attr:`ReplannedRun.contact`).
    deadline_ms : float, optional
        Each re-plan returns within this many milliseconds [ms] (``Replanner.update(deadline_ms=)``:
        the optimum if converged and verified in time, else the previous plan shifted, else a stop).
        Default None: each re-plan runs to convergence (and falls back to cold solves, which can take
        seconds; the simulation counts none of their time).
    follow_stops : bool, optional
        Follow a verified stop (status STOPPING): the reference becomes the stop, and re-planning goes
        on from it until a plan to the goal is accepted, however late it arrives. A stop that is not
        verified, or with ``follow_stops`` False, is not followed: the robot goes on with the plan it
        follows. Default: True among moving circles (``truth``), where the re-planner built here also
        stops when it finds no plan (``Replanner(stop_on_failure=True)``: the plan followed knows
        nothing of where the circles went since), else False.
    fallback_max_s : float, optional
        The wall time [s] each re-plan of the re-planner built here may spend in its fallback
        (``Replanner(fallback_max_s=)``; default None: no limit). The simulation counts none of a
        solve's time; a cap keeps a re-plan that would take seconds from finding a plan no loop
        would wait for.
    obstacle_margin_m : float, optional
        The distance [m] the re-planner built here keeps between the footprint and each obstacle
        (:attr:`SolverOptions.obstacle_margin_m <planner.solve.options.SolverOptions.obstacle_margin_m>`,
        default 3 mm): room for the feedback's tracking error and the circles' turns, which its plans
        do not know.

    Returns
    -------
    ReplannedRun

    Raises
    ------
    SimulationError
        A bad re-plan rate or deadline (before anything is solved), a first plan that failed, or a
        diverging run.
    InfeasibleProblem, ValueError
        From the :class:`~planner.replan.replanner.Replanner` (no start or goal, first solve failed).
    """
    setup = _replan_setup(problem, replan_hz, intervals, gains, settings, replanner=replanner, control=control,
                          truth=truth, deadline_ms=deadline_ms, obstacle_margin_m=obstacle_margin_m,
                          follow_stops=follow_stops, fallback_max_s=fallback_max_s)
    first, first_duration_s = _first_plan(problem, setup)
    hook, result = _closed_loop(problem, setup, first, first_duration_s, accept=accept, max_delay_s=max_delay_s,
                                max_overrun_s=max_overrun_s)
    return _replanned_run(problem, setup, first_duration_s, hook, result)


__all__ = ["ACCEPTED", "OUTCOMES", "ReplanHook", "ReplannedRun", "field_truth", "replan_period",
           "simulate_replanning"]
