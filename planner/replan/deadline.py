"""What a re-plan under a deadline returns when the optimum is not there in time.

:meth:`Replanner.update(..., deadline_ms=D) <planner.replan.replanner.Replanner.update>` stops IPOPT
through :class:`WallClockStop` (IPOPT's iteration callback; it ends the solve at the first
iteration that ends after its stop time) early enough to check what it returns, and falls back,
in this order, to

``"iterate"``
    IPOPT's last iterate, when its re-simulation verifies (every limit, the field, the goal): a
    plan to the goal that is not yet the optimum; the next update goes on from it;
``"shifted"``
    the previous plan's held voltages from the new start's time on (:func:`shifted_schedule`; a
    ramped plan's ramps, :func:`shifted_ramp_schedule`), re-simulated from the new start and checked
    against the new goal, limits and obstacles;
``"stop"``
    the fastest stop inside the cones (:func:`fastest_stop`): the world twist scaled down along
    its own direction, ``V(t) = sigma(t) V0`` with ``sigma`` from 1 to 0, at each ``sigma`` the
    largest deceleration whose voltages and traction (affine in ``d sigma / dt`` at a given
    ``sigma``) stay within the limits. The wheel speeds fall with ``sigma`` (the Velocity Cone is
    convex and holds 0); the plan reaches no goal.
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from planner.check.verdict import verify
from planner.replan.check import compiled, rk4
from planner.robot.geometry import to_world

#: The slow-down's share of its largest value, tried in turn until the stop's check passes.
STOP_SAFETY = (0.9, 0.7)
#: Intervals of a stop (the first half at the start's slow-down; the slow-down decays along each).
STOP_INTERVALS = 60
#: A stop that would last longer than this [s] is none (the limits leave almost no slow-down).
MAX_STOP_S = 30.0
#: The swerves [rad] tried, in turn, when the straight stop meets an obstacle (and time is left).
#: Beyond about 0.6 rad the slow-down along the twist is too small for the stop's last interval to end
#: at rest (measured on Table III: at 0.8 rad 0.012 m/s are left).
SWERVES_RAD = (0.6, -0.6)
#: The shifted plan is tried (and its check reserved for) while at least one of its last
#: :data:`SHIFT_RECORD` tries verified, or fewer than :data:`SHIFT_TRIAL` were made: from a measured
#: start with noise it rarely verifies (among opponents 29 of 2,750 closed-loop updates), and its
#: check is the reserve's largest part after IPOPT's.
SHIFT_RECORD = 20
SHIFT_TRIAL = 5
#: Sources of a plan returned under a deadline (``ReplanResult.source``).
SOURCES = ("optimum", "iterate", "shifted", "stop")


class ShiftRecord:
    """Whether the shifted plan has been worth trying: the outcomes of its last :data:`SHIFT_RECORD`
    tries (verified or not)."""

    def __init__(self):
        self.outcomes: list[bool] = []

    def note(self, verified: bool) -> None:
        """Fold one try's outcome in."""
        self.outcomes = [*self.outcomes[-(SHIFT_RECORD - 1):], bool(verified)]

    @property
    def worth_trying(self) -> bool:
        """Fewer than :data:`SHIFT_TRIAL` tries so far, or one of the kept ones verified."""
        return len(self.outcomes) < SHIFT_TRIAL or any(self.outcomes)


class DeadlineBudget:
    """What an update under a deadline leaves time for after IPOPT: running estimates [s] of one
    iteration, one check and one stop (its sweep and its check), each the larger of the newest
    measure and 0.98 of the previous estimate (a slowly forgetting maximum).

    IPOPT is stopped :meth:`reserve_s` before the deadline: one more iteration (the callback ends
    the solve at the first iteration that ends after its stop time), the optimum's check, the
    shifted plan's check (when there is one to check), a stop, 1 ms, and how late updates have
    returned (a slowly forgetting maximum too: the reserve grows until the updates are in time).
    """

    DECAY = 0.98

    def __init__(self, iteration_s: float, check_s: float, stop_s: float, overshoot_s: float = 0.0):
        self.iteration_s, self.check_s, self.stop_s = float(iteration_s), float(check_s), float(stop_s)
        self.overshoot_s = float(overshoot_s)

    def observe(self, kind: str, seconds: float) -> None:
        """Fold one measure of ``kind`` (``"iteration"``, ``"check"``, ``"stop"`` or ``"overshoot"``: how
        late an update under a deadline returned, 0 when in time) in."""
        name = f"{kind}_s"
        setattr(self, name, max(self.DECAY * getattr(self, name), float(seconds)))

    def reserve_s(self, shifted: bool = True, ahead: bool = False) -> float:
        """How long before the deadline IPOPT is stopped [s] (``shifted``: a shifted plan may be checked;
        ``ahead``: the fallbacks are prepared on a second thread while IPOPT solves, so only one more
        iteration, the optimum's check, 1 ms and the overshoot are reserved)."""
        if ahead:
            return self.iteration_s + self.check_s + 1e-3 + self.overshoot_s
        return self.iteration_s + (2.0 if shifted else 1.0) * self.check_s + self.stop_s + 1e-3 + self.overshoot_s


def checked_positive(value, name: str, unit: str = "") -> float:
    """``value`` as a float, named ``name`` (with ``unit``, e.g. ``" [s]"``) in the error.

    Raises
    ------
    ValueError
        Not a finite number > 0 (a bool is none).
    """
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0{unit}, got {value!r}")
    return float(value)


def checked_deadline_ms(deadline_ms) -> float:
    """``deadline_ms`` as a float [ms] (:func:`checked_positive`)."""
    return checked_positive(deadline_ms, "deadline_ms")


def limits_kept(check, tol: float) -> bool:
    """Whether every limit the plan was planned under is within ``tol`` (a ratio) on its check."""
    return all(e.ratio <= tol for e in check.limits.values() if e.checked)


def stopping_plan(robot, sweep, checker, x0, constraints, traction_N, voltage_V, tolerances, swerve_rad: float = 0.0):
    """The fastest stop from ``x0`` (:func:`fastest_stop`) re-simulated by ``checker`` and checked
    against ``constraints``' limits (the goal: rest where it ends); the first of
    :data:`STOP_SAFETY` that keeps them (``swerve_rad``: :func:`fastest_stop`'s). Segment limits (a
    constraint with a ``phase``) are not measured: the stop only slows the twist down, so a speed or
    turn-rate limit that holds at its start holds along it (a swerving stop's speed falls too, but
    for a ripple under 1 mm/s as it comes to rest).

    Returns
    -------
    (times_s, voltages_V, sim, check) or None
        None when the robot cannot slow down at all; at rest, standing still (duration 0).
    """
    out = None
    # a segment's speed or turn-rate limit held at the start holds on a stop (it only slows down)
    constraints = [c for c in constraints if getattr(c, "phase", None) is None]
    K, N = sweep.size2_in(1), robot.wheel_count
    at_rest = float(np.abs(np.asarray(x0, float)[3:]).max()) < 1e-9
    for safety in STOP_SAFETY:
        stop = (np.zeros(K + 1), np.zeros((K, N)), None) if at_rest else fastest_stop(
            sweep, x0, traction_N, voltage_V, safety=safety, swerve_rad=swerve_rad)
        if stop is None:
            return out
        times, U, _ = stop
        sim = checker.run(x0, times, U)
        end = sim.states[-1]
        check = verify(robot, sim, end[:3], (0.0, 0.0, 0.0), True, constraints, tolerances, checker.description)
        out = (times, U, sim, check)
        if limits_kept(check, tolerances.ratio):
            break
    return out


class WallClockStop(ca.Callback):
    """IPOPT's ``iteration_callback`` that asks it to stop once ``time.perf_counter()`` passes
    :attr:`stop_at_s` (default ``inf``: never). One per solver; set :attr:`stop_at_s` before a call.

    Measured: 0.06-0.07 ms per iteration (3 % of an iteration of 100 Hermite-Simpson intervals).

    Parameters
    ----------
    shapes : dict
        Shapes of the NLP's ``"x"``, ``"g"`` and ``"p"`` (:attr:`NLP.shapes
        <planner.ocp.transcription.NLP.shapes>`): IPOPT's iterate is handed to the callback.
    """

    def __init__(self, shapes: dict):
        ca.Callback.__init__(self)
        shapes = {"x": shapes["x"], "f": (1, 1), "g": shapes["g"], "lam_x": shapes["x"], "lam_g": shapes["g"],
                  "lam_p": shapes["p"]}
        self._sparsity = [ca.Sparsity.dense(*shapes[ca.nlpsol_out(i)]) for i in range(ca.nlpsol_n_out())]
        self.stop_at_s = math.inf
        self.stopped = 0
        self.calls = 0                        # since reset(): IPOPT's iterations + 1
        self.first_s = self.last_s = math.nan  # perf_counter() of the first and the last call
        self.construct("omniplan_wall_clock_stop", {})

    def reset(self, stop_at_s: float = math.inf) -> None:
        """Arm for one solve: stop after ``stop_at_s`` (``perf_counter`` seconds)."""
        self.stop_at_s, self.calls, self.first_s, self.last_s = float(stop_at_s), 0, math.nan, math.nan

    @property
    def iteration_s(self) -> float:
        """Wall time of one iteration of the last solve, its set-up excluded [s] (``nan``: < 1)."""
        return (self.last_s - self.first_s) / (self.calls - 1) if self.calls > 1 else math.nan

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        return self._sparsity[i]

    def eval(self, arg):
        now = time.perf_counter()
        self.calls += 1
        self.first_s = now if self.calls == 1 else self.first_s
        self.last_s = now
        if now > self.stop_at_s:
            self.stopped += 1
            return [1]
        return [0]


def shifted_schedule(times_s, voltages_V, dt_s: float, intervals: int):
    """The held-voltage schedule of a plan from ``dt_s`` [s] on, padded to ``intervals`` intervals.

    Parameters
    ----------
    times_s : array_like, shape (K+1,)
    voltages_V : array_like, shape (K, N)
    dt_s : float
        How far the new start is along the plan [s] (``0 < dt_s < times_s[-1]``).
    intervals : int
        Intervals of the returned schedule (the plan's own ``K``): zero-length ones hold the last
        voltages at the end.

    Returns
    -------
    (times_s, voltages_V) : ndarray (intervals+1,), ndarray (intervals, N), or None
        None when ``dt_s`` is not inside the plan.
    """
    times = np.asarray(times_s, float)
    U = np.asarray(voltages_V, float)
    if not (0.0 < dt_s < times[-1]):
        return None
    k = int(np.clip(np.searchsorted(times, dt_s, side="right") - 1, 0, len(U) - 1))
    t_new = np.concatenate([[0.0], times[k + 1:] - dt_s])
    U_new = U[k:]
    pad = intervals - len(U_new)
    t_new = np.concatenate([t_new, np.full(pad, t_new[-1])])
    U_new = np.vstack([U_new, np.repeat(U_new[-1:], pad, axis=0)])
    return t_new, U_new


def shifted_ramp_schedule(times_s, node_voltages_V, dt_s: float, intervals: int):
    """The ramped-voltage schedule of a plan from ``dt_s`` [s] on, padded to ``intervals`` intervals:
    the same voltages, linear between the plan's nodes, from the new start's time on.

    Parameters
    ----------
    times_s : array_like, shape (K+1,)
    node_voltages_V : array_like, shape (K+1, N)
        The voltages at the plan's nodes [V] (linear in time between them).
    dt_s : float
        How far the new start is along the plan [s] (``0 < dt_s < times_s[-1]``).
    intervals : int
        Intervals of the returned schedule (the plan's own ``K``): zero-length ones at the end.

    Returns
    -------
    (times_s, node_voltages_V, slew_V_s) : ndarray (intervals+1,), (intervals+1, N), (intervals, N), or None
        The nodes' times [s] and voltages [V] and each interval's slew rate [V/s] (0 on the
        zero-length ones); None when ``dt_s`` is not inside the plan.
    """
    times = np.asarray(times_s, float)
    E = np.asarray(node_voltages_V, float)
    if not (0.0 < dt_s < times[-1]):
        return None
    k = int(np.clip(np.searchsorted(times, dt_s, side="right") - 1, 0, len(times) - 2))
    t_new = np.concatenate([[0.0], times[k + 1:] - dt_s])
    E_new = np.vstack([[np.interp(dt_s, times, E[:, i]) for i in range(E.shape[1])], E[k + 1:]])
    pad = intervals + 1 - len(t_new)
    t_new = np.concatenate([t_new, np.full(pad, t_new[-1])])
    E_new = np.vstack([E_new, np.repeat(E_new[-1:], pad, axis=0)])
    h = np.diff(t_new)
    slew = np.divide(np.diff(E_new, axis=0), h[:, None], out=np.zeros((len(h), E.shape[1])), where=h[:, None] > 0)
    return t_new, E_new, slew


def _largest_slow_down(a, b, limit):
    """``(lo, hi)`` (SX): the ``s <= 0`` with ``|a_i + s b_i| <= limit`` for every ``i`` is
    ``[lo, hi]`` (none when ``lo > hi``)."""
    lo, hi = -ca.inf, 0.0
    for i in range(a.shape[0]):
        flat = ca.fabs(b[i]) < 1e-12
        safe_b = ca.if_else(flat, 1.0, b[i])
        s1, s2 = (-limit - a[i]) / safe_b, (limit - a[i]) / safe_b
        lo = ca.fmax(lo, ca.if_else(flat, ca.if_else(ca.fabs(a[i]) > limit, ca.inf, -ca.inf), ca.fmin(s1, s2)))
        hi = ca.fmin(hi, ca.if_else(flat, ca.inf, ca.fmax(s1, s2)))
    return lo, hi


def stop_sweep(robot, intervals: int, steps: int = 8, jit: bool = False) -> ca.Function:
    """The compiled stop of :func:`fastest_stop`: ``sweep(x0, P) -> (x_end, E, h)`` over ``intervals``.

    Each interval, at the predicted state ``x`` (body twist ``v``, world twist ``V``), with
    ``sigma = |W V| / size0`` (``W = diag(1, 1, length_m)``) what is left of the start's twist: the
    body-frame twist derivative under voltages ``E`` is affine, ``A + B E`` (the EOM,
    :attr:`Robot.dynamics <planner.robot.model.Robot.dynamics>`), and so is the traction
    (:attr:`Robot.traction_function <planner.robot.model.Robot.traction_function>`); the least-norm
    ``E(s) = E0 + s E1`` gives the world acceleration ``s V / sigma``; the largest ``-s`` keeping
    ``|E| <= voltage_V`` and ``|T| <= traction_N`` is a closed form per wheel; ``safety`` of it is held
    for ``min(sigma, dsigma) / rate``.

    With a swerve ``theta`` [rad] the translational part of the twist's direction is turned by
    ``theta`` (counter-clockwise) before it is decelerated along, so that the path curves to the right
    of the motion (``theta > 0``) or to the left while the speed falls at ``cos theta`` of the
    straight stop's rate (the interval lengths allow for it).

    ``P`` (columns, one per interval): ``size0, length_m, voltage_V, traction_N, safety, dsigma,
    theta``; ``jit``: the step compiled by the system's C compiler (:func:`planner.replan.check.compiled`).
    """
    f, trac = robot.dynamics, robot.traction_function
    nx, nu = f.size1_in(0), f.size1_in(1)
    x, p = ca.SX.sym("x", nx), ca.SX.sym("p", 7)
    size0, length, volt, tract, safety, dsig, theta = (p[i] for i in range(7))
    c, sn = ca.cos(x[2]), ca.sin(x[2])
    v = x[3:6]
    V = ca.vertcat(c * v[0] - sn * v[1], sn * v[0] + c * v[1], v[2])
    sigma = ca.sqrt(V[0] ** 2 + V[1] ** 2 + (length * V[2]) ** 2) / size0
    ct, st = ca.cos(theta), ca.sin(theta)
    # the world acceleration per unit slow-down: the twist's direction, its translation turned by theta
    d = ca.vertcat(ct * V[0] - st * V[1], st * V[0] + ct * V[1], V[2]) / ca.fmax(sigma, 1e-9)
    # the share of the slow-down that shrinks the twist: cos(theta) of the translation, all of the turn
    vv, ww = V[0] ** 2 + V[1] ** 2, (length * V[2]) ** 2
    shrink = (ct * vv + ww) / ca.fmax(vv + ww, 1e-18)
    d_body = ca.vertcat(c * d[0] + sn * d[1], -sn * d[0] + c * d[1], d[2])
    spin = v[2] * ca.vertcat(-v[1], v[0], 0.0)                          # omega S v
    E_sym = ca.SX.sym("E", nu)
    twist_dot = f(x, E_sym)[3:6]
    B = ca.jacobian(twist_dot, E_sym)
    A = ca.substitute(twist_dot, E_sym, ca.DM.zeros(nu))
    Bp = B.T @ ca.inv(B @ B.T)
    E0 = Bp @ (-spin - A)
    E1 = Bp @ d_body
    T0 = trac(x, E0)
    T1 = trac(x, E0 + E1) - T0
    lo_v, hi_v = _largest_slow_down(E0, E1, volt)
    lo_t, hi_t = _largest_slow_down(T0, T1, tract)
    lo, hi = ca.fmax(lo_v, lo_t), ca.fmin(hi_v, hi_t)
    rate = ca.if_else(ca.logic_and(lo <= hi, lo > -ca.inf), -lo, 0.0) * safety
    moving = ca.logic_and(sigma > 1e-4, rate > 0)
    h = ca.if_else(moving, ca.fmin(sigma, dsig) / ca.fmax(rate * shrink, 1e-12), 0.0)
    E = E0 - rate * E1
    step = ca.Function("stop_step", [x, p], [rk4(f, x, E, h / steps, steps), E, h])
    if jit:
        step = compiled(step)[0]
    return step.mapaccum("omniplan_stop", int(intervals))


def fastest_stop(sweep: ca.Function, state0, traction_N: float | None, voltage_V: float,
                 safety: float = STOP_SAFETY[0], length_m: float = 0.1, swerve_rad: float = 0.0):
    """Held voltages that bring the robot at ``state0`` to rest (:func:`stop_sweep`).

    The world twist shrinks along its own direction (``-V / sigma`` per unit rate: what is left of
    the start twist goes at the same pace in each component); each interval starts at the predicted
    state and holds the voltages that give ``safety`` times the largest slow-down there. Braking,
    the back EMF falls along an interval, and with it the braking torque: the traction is largest
    at its start, where it is computed. The intervals share the start twist out evenly, the last
    takes what is left; zero-length intervals follow an early end.

    Parameters
    ----------
    sweep : casadi.Function
        :func:`stop_sweep` of the robot (``intervals`` intervals).
    state0 : array_like, shape (6,)
        ``(x, y, phi, vx_body, vy_body, omega)`` [m, m, rad, m/s, m/s, rad/s].
    traction_N : float or None
        Traction limit per wheel [N] (None: not limited).
    voltage_V : float
        Voltage limit [V].
    safety : float
        Share of the largest slow-down (0 < safety <= 1).
    length_m : float
        Length that weighs the turn rate in the twist's size ``|(vx, vy, length_m omega)|`` [m].
    swerve_rad : float
        The twist's translation turned by this angle [rad] before the slow-down along it
        (``|swerve_rad| < pi / 2``; 0: the straight stop; > 0 curves to the right of the motion): a
        stop that steers away from an obstacle ahead (:data:`SWERVES_RAD`).

    Returns
    -------
    (times_s, voltages_V, end_state) : ndarray (K+1,), ndarray (K, N), ndarray (6,); or None
        None when the robot is at rest, cannot slow down at all, or would take more than
        :data:`MAX_STOP_S`.
    """
    x = np.asarray(state0, float)
    V = to_world(x[2], x[3:])
    size0 = float(np.linalg.norm(V * np.array([1.0, 1.0, length_m])))
    K = sweep.size2_in(1)
    if size0 < 1e-9:
        return None
    dsig = np.full(K, 2.0 / K)   # half the intervals at the start rate; the slow-down decays along each
    dsig[-1] = 1.0
    tract = 1e12 if traction_N is None else float(traction_N)
    if not abs(swerve_rad) < 0.5 * math.pi:
        raise ValueError(f"swerve_rad must be within (-pi/2, pi/2), got {swerve_rad!r}")
    P = np.vstack([np.full((5, K), [[size0], [length_m], [float(voltage_V)], [tract], [float(safety)]]), dsig,
                   np.full(K, float(swerve_rad))])
    X, E, h = (np.asarray(r) for r in sweep(x, P))
    if h[0, 0] <= 0 or not (np.all(np.isfinite(X)) and np.sum(h) <= MAX_STOP_S):
        return None
    return np.concatenate([[0.0], np.cumsum(h.ravel())]), E.T, X[:, -1]


__all__ = ["SHIFT_RECORD", "SHIFT_TRIAL", "SOURCES", "STOP_INTERVALS", "STOP_SAFETY", "SWERVES_RAD",
           "DeadlineBudget", "ShiftRecord", "WallClockStop", "checked_positive", "fastest_stop",
           "limits_kept", "shifted_ramp_schedule", "shifted_schedule", "stop_sweep", "stopping_plan"]
