"""Constraint objects: each limit is a small class that says what it bounds and where.

A constraint reduces to one of two canonical forms, which the transcription
(:class:`planner.ocp.transcription.NLP`) walks without knowing what the limit is:

* **rows** -- ``lo <= g(x, u) <= hi`` with ``g`` a CasADi expression of one state and the
  control in force (:meth:`Constraint.expression`, :meth:`Constraint.bounds`), imposed
  ``where`` the constraint says (:class:`Where`): at every constraint point of every interval,
  once per interval on the control, at the start or at the goal. Rows are normalised so that
  the physical limit is ``|g| <= 1``; a planning margin ``m`` keeps ``|g| <= 1 - m``.
* **box** -- bounds on the decision variables themselves (:meth:`Constraint.narrow`): a
  voltage limit, the field, the boundary states.

The expressions depend only on the robot and the constraint's structure; the numbers that
change between solves (margins, boundary values, field bounds) enter through the bounds, so an
NLP built once is solved many times.

A limit also carries its own check (:meth:`Constraint.ratios`): how much of it a re-simulated
plan uses at each grid point, as a fraction of the limit (1 = at the limit, before margins). The
verdict (:func:`planner.check.verdict.verify`) and the back-off (:mod:`planner.solve.backoff`)
loop over the constraint list and ask each limit; neither names a limit. A new limit is one new
small class -- its rows or bounds, its measure, the power of the ratio in its rows -- given to
``solve(..., extra_limits=...)``, a :class:`~planner.solve.compiled.Planner` or a
:class:`~planner.replan.replanner.Replanner`; nothing else changes.
"""

from __future__ import annotations

import dataclasses
import enum

import casadi as ca
import numpy as np

from planner.check.measures import (
    PHYSICAL,
    battery_current_ratios,
    bus_voltage_ratios,
    current_ratios,
    tip_ratios,
    traction_ratios,
    voltage_ratios,
    wheel_speed_ratios,
)
from planner.robot.model import HEADING, POSE, POSITION, TWIST


class Where(str, enum.Enum):
    """Where a row constraint applies."""

    POINTS = "points"        #: every constraint point of every interval, under that interval's control
    INTERVAL = "interval"    #: once per interval, on the held control alone
    START = "start"          #: the first mesh point
    GOAL = "goal"            #: the last mesh point (under the last interval's control)
    WAYPOINT = "waypoint"    #: the mesh point where phase ``waypoint`` starts (under the arriving control)


@dataclasses.dataclass
class Box:
    """Bounds on the scaled decision variables, narrowed by the box constraints.

    Arrays are in physical units here (the NLP scales them): ``X`` (nx, N+1) mesh points,
    ``Xc`` (nx, d N) collocation points, ``U`` (nu, N) controls; each has ``lo`` and ``hi``.
    """

    X_lo: np.ndarray
    X_hi: np.ndarray
    Xc_lo: np.ndarray
    Xc_hi: np.ndarray
    U_lo: np.ndarray
    U_hi: np.ndarray
    phase_starts: np.ndarray | None = None

    def phase_nodes(self, phase: int) -> tuple[slice, slice]:
        """Mesh points (both ends included) and collocation columns of ``phase``."""
        N = self.X_lo.shape[1] - 1
        starts = np.array([0, N]) if self.phase_starts is None else np.asarray(self.phase_starts)
        d = self.Xc_lo.shape[1] // N
        a, b = int(starts[phase]), int(starts[phase + 1])
        return slice(a, b + 1), slice(a * d, b * d)

    def node(self, waypoint: int) -> int:
        """The mesh point of phase boundary ``waypoint`` (where phase ``waypoint`` starts)."""
        return int(self.phase_starts[waypoint])

    def phase_states(self, index, lo, hi, phase: int, interval_factor=None) -> None:
        """Intersect the bounds of state components ``index`` with ``[lo, hi]`` on one phase.

        ``interval_factor`` (N,), optional: ``lo`` and ``hi`` times the factor of each interval at
        its collocation points, and times the smaller of the two adjacent intervals' at a mesh point.
        """
        nodes, cols = self.phase_nodes(phase)
        f_nodes = f_cols = 1.0
        if interval_factor is not None:
            f = np.asarray(interval_factor, float)[nodes.start:nodes.stop - 1]
            f_cols = np.repeat(f, (cols.stop - cols.start) // max(len(f), 1))
            f_nodes = np.minimum(np.append(f, f[-1]), np.insert(f, 0, f[0]))
        for X_lo, X_hi, sl, fac in ((self.X_lo, self.X_hi, nodes, f_nodes), (self.Xc_lo, self.Xc_hi, cols, f_cols)):
            X_lo[index, sl] = np.maximum(X_lo[index, sl], lo * fac)
            X_hi[index, sl] = np.minimum(X_hi[index, sl], hi * fac)

    def states(self, index, lo, hi, nodes=slice(None), collocation: bool = True) -> None:
        """Intersect the bounds of state components ``index`` with ``[lo, hi]`` at mesh ``nodes``."""
        self.X_lo[index, nodes] = np.maximum(self.X_lo[index, nodes], lo)
        self.X_hi[index, nodes] = np.minimum(self.X_hi[index, nodes], hi)
        if collocation:
            self.Xc_lo[index] = np.maximum(self.Xc_lo[index], lo)
            self.Xc_hi[index] = np.minimum(self.Xc_hi[index], hi)

    def fix(self, index, value, node: int) -> None:
        """Fix state components ``index`` at mesh ``node`` to ``value``."""
        self.X_lo[index, node] = value
        self.X_hi[index, node] = value

    def controls(self, lo, hi) -> None:
        """Intersect every control's bounds with ``[lo, hi]`` (arrays of shape (nu,))."""
        self.U_lo = np.maximum(self.U_lo, np.asarray(lo, float)[:, None])
        self.U_hi = np.minimum(self.U_hi, np.asarray(hi, float)[:, None])


@dataclasses.dataclass(frozen=True)
class Boundary:
    """The numbers of one solve that constraints read when their bounds are set.

    Attributes
    ----------
    x_start, x_goal : ndarray, shape (nx,)
        Model states at the start and the goal (the goal's heading ignored when free).
    goal_velocity_world : ndarray, shape (3,)
        Goal world velocity ``(xdot, ydot, phidot)`` [m/s, m/s, rad/s].
    margins : planner.problem.Margins
        Fractions of the limits kept in reserve.
    field : tuple ((x_min, x_max), (y_min, y_max)) or None
        Field bounds [m].
    interval_scale : dict or None
        ``{limit name: ndarray (N,)}``: factors (<= 1) on that limit's row bounds in each mesh
        interval, on top of the margin (the local back-off of :func:`planner.solve.backoff.back_off`).
    obstacles : tuple of CircleObstacle
        The circles in the NLP's obstacle slots this solve (:class:`planner.ocp.field_limits.ObstacleSlot`;
        a slot past the end is empty).
    waypoints : tuple of Waypoint
        The waypoints of this solve (:class:`planner.problem.layout.Waypoint`, positions [m], headings
        [rad], windows [s]), in order, one per phase boundary: the numbers a
        :class:`~planner.ocp.field_limits.WaypointLimit` and an
        :class:`~planner.ocp.field_limits.ArrivalWindow` read (a re-planner's update may move them on
        the same NLP). Empty: each constraint's own waypoint.
    """

    x_start: np.ndarray
    x_goal: np.ndarray
    goal_velocity_world: np.ndarray
    margins: object
    field: tuple | None = None
    interval_scale: dict | None = None
    obstacles: tuple = ()
    waypoints: tuple = ()


class Constraint:
    """Base class: a limit with a name, the margin that shrinks it and where it applies.

    Subclasses override :meth:`expression` (row constraints) and/or :meth:`narrow` (box
    constraints). Instances must be immutable and hashable: the NLP is cached by them.
    """

    name = "constraint"
    where = Where.POINTS
    #: attribute of :class:`~planner.problem.frozen.Margins` that shrinks this limit ("" for none)
    margin = ""
    #: ``-hi <= g <= hi`` when True, else ``g <= hi``
    two_sided = True
    #: whether the rows depend on the control; a state-only row is not repeated at an interval's start,
    #: which is the previous interval's end (and, for the first interval, the given start state)
    uses_control = True
    #: whether the rows depend on the time [s from the plan's start] (a moving obstacle, a time
    #: window): the transcription then calls ``expression(model, x, u, t)`` with the point's time
    uses_time = False
    #: numbers the rows read per solve, given through the NLP's parameters (an obstacle slot's
    #: position and motion): the transcription then calls ``expression(model, x, u, t, theta)`` with
    #: its ``theta`` (shape (parameters,)) and fills it from ``parameter_values(boundary)``
    parameters = 0
    #: the phase (segment) a :attr:`Where.POINTS` / :attr:`Where.INTERVAL` row applies on; None: all
    phase = None
    #: the phase boundary a :attr:`Where.WAYPOINT` constraint applies at (1 = the first waypoint)
    waypoint = None
    #: the power of the measured ratio in the rows (a row on a squared speed: 2): the back-off
    #: multiplies a row's bounds by ``(kept / ratio) ** ratio_power`` where the check found it exceeded
    ratio_power = 1
    #: the limit holds exactly between the collocation points when it holds at them (a bound on a
    #: held or linearly ramped control): a finer mesh cannot help it
    exact_between_points = False
    #: a box limit that reads its per-interval back-off factors from :attr:`Boundary.interval_scale`
    #: itself (a row limit's factors are applied to its rows by the transcription)
    reads_interval_scale = False

    @property
    def label(self) -> str:
        """The limit's key in :attr:`planner.check.verification.Verification.limits`: its name, with the
        segment (phase) it applies on when it applies on one (``segment_speed[1]``)."""
        return self.name if self.phase is None else f"{self.name}[{self.phase}]"

    @property
    def scale_key(self) -> str:
        """The key of this limit's per-interval back-off factors in :attr:`Boundary.interval_scale`
        (its name: every constraint of a kind shares them; an obstacle slot has its own)."""
        return self.name

    def ratios(self, robot, sim, phase_times_s=None):
        """The use of this limit at each point of a re-simulation, as a fraction of the limit.

        Parameters
        ----------
        robot : Robot
        sim : planner.check.resimulate.Resimulation
            The dense re-simulation (``t_s`` (n,), ``states`` (n, 6), ``controls``, ``voltages_V``,
            ``traction_N``, ``wheel_speeds_rad_s``, ``accelerations``).
        phase_times_s : ndarray, shape (K+1,), optional
            Segment start times and the duration [s] (for a limit on one segment).

        Returns
        -------
        ndarray, shape (n,), or None
            ``1`` at the limit itself (before planning margins); 0 where it does not apply.
            ``None``: not a limit the check measures (boundary conditions; the field's geometry,
            which :mod:`planner.check.field` measures as distances).
        """
        return None

    def excess_reason(self, ratio: float, worst_t_s: float, tol: float) -> str:
        """Why a plan that uses ``ratio`` of this limit (> ``tol``) at ``worst_t_s`` is rejected."""
        return f"{self.label} ratio {ratio:.4f} > {tol}"

    def in_phase(self, t_s, phase_times_s) -> np.ndarray:
        """Mask (n,) of the grid times ``t_s`` on this limit's segment (both ends; all without one)."""
        t = np.asarray(t_s, float)
        if self.phase is None or phase_times_s is None:
            return np.ones(t.shape, bool)
        a, b = float(phase_times_s[self.phase]), float(phase_times_s[self.phase + 1])
        eps = 1e-12 * max(1.0, float(phase_times_s[-1]))
        return (t >= a - eps) & (t <= b + eps)

    def expression(self, model, x, u):
        """Rows ``g`` (CasADi, shape (m,)) at one state ``x`` under control ``u``; ``None``: no rows.

        A constraint with :attr:`uses_time` takes a fourth argument ``t``, the point's time [s]."""
        return None

    def bounds(self, boundary: Boundary, m: int) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` of the ``m`` rows: ``1 - margin`` on each side (or one side)."""
        keep = 1.0 - (getattr(boundary.margins, self.margin) if self.margin else 0.0)
        hi = np.full(m, keep)
        return (-hi if self.two_sided else np.full(m, -np.inf)), hi

    def narrow(self, model, box: Box, boundary: Boundary) -> None:
        """Narrow the variable bounds (box constraints); rows-only constraints do nothing."""

    def __eq__(self, other):
        return type(self) is type(other) and vars(self) == vars(other)

    def __hash__(self):
        return hash((type(self).__name__, tuple(sorted(vars(self).items()))))

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in sorted(vars(self).items()))
        return f"{type(self).__name__}({args})"


# ------------------------------------------------------------------ the physical limits


class VoltageLimit(Constraint):
    """``|E_i| <= e (1 - margin)``: bounds on the voltage controls."""

    name = "voltage"
    margin = "voltage"
    exact_between_points = True

    def ratios(self, robot, sim, phase_times_s=None):
        return voltage_ratios(robot, sim)

    def narrow(self, model, box, boundary):
        e = model.robot.voltage_max_V * (1.0 - boundary.margins.voltage)
        model.bound_voltages(box, e)


class _RobotRows(Constraint):
    """A limit whose rows read the robot's state and voltages (``model.robot_inputs``): with the ramp
    model (``on_state``) the voltages are states, so the rows are state-only (not repeated at an
    interval's start)."""

    def __init__(self, on_state: bool = False):
        self.on_state = bool(on_state)
        self.uses_control = not self.on_state


class TractionLimit(_RobotRows):
    """``|T_i| <= mu N_i``: no wheel slips; ``T`` from the EOM at the state and voltages, ``N_i`` each
    wheel's normal load (:meth:`Robot.normal_loads_N <planner.robot.model.Robot.normal_loads_N>`).

    With the static loads (``com_height_m = 0``) the rows are ``T_i / (mu N_static,i)``, two-sided,
    under the ``friction`` margin. With load transfer ``N_i`` moves with the acceleration the same
    state and voltages give, and the rows are the one-sided, linear pair
    ``(+-T_i - mu (N_i - N_static,i)) / (mu N_static,i) <= 1 - margin``: at no margin exactly
    ``|T_i| <= mu N_i``; a margin keeps ``margin mu N_static,i`` in reserve.

    Parameters
    ----------
    on_state : bool
        The voltages are part of the state (:class:`~planner.ocp.models.RampModel`): the rows
        are state-only (not repeated at an interval's start).
    transfer : bool
        The loads move with the acceleration (the robot's ``com_height_m > 0``).
    """

    name = "traction"
    margin = "friction"

    def __init__(self, on_state: bool = False, transfer: bool = False):
        super().__init__(on_state)
        self.transfer = bool(transfer)
        self.two_sided = not self.transfer

    def expression(self, model, x, u):
        robot = model.robot
        state, E = model.robot_inputs(x, u)
        T = robot.traction_function(state, E)
        cap = ca.DM(robot.traction_limits_N)
        if not self.transfer:
            return T / cap
        loads = robot.normal_loads_expr(state, robot.dynamics(state, E))
        shift = robot.friction * (loads - ca.DM(robot.static_loads_N))
        return ca.vertcat((T - shift) / cap, (-T - shift) / cap)

    def ratios(self, robot, sim, phase_times_s=None):
        return traction_ratios(robot, sim)


class TipLimit(_RobotRows):
    """``N_i >= tip_margin m g / N``: no wheel lifts (with load transfer, ``com_height_m > 0``).

    One-sided rows ``(N_static,i - N_i) / (N_static,i - N_min) <= 1`` with ``N_min = tip_margin m g / N``
    and ``N_i`` the load the state and voltages give through the EOM's acceleration: the row is the
    check's measure (:func:`~planner.check.measures.tip_ratios`), 0 at rest and 1 at the least load.
    No margin of its own (``tip_margin`` is the reserve).

    Parameters
    ----------
    on_state : bool
        The voltages are part of the state (:class:`~planner.ocp.models.RampModel`).
    """

    name = "normal_load"
    two_sided = False

    def expression(self, model, x, u):
        robot = model.robot
        state, E = model.robot_inputs(x, u)
        static = robot.static_loads_N
        loads = robot.normal_loads_expr(state, robot.dynamics(state, E))
        return (ca.DM(static) - loads) / ca.DM(static - robot.tip_margin * robot.normal_load_N)

    def ratios(self, robot, sim, phase_times_s=None):
        return tip_ratios(robot, sim)


class CurrentLimit(_RobotRows):
    """``|E_i - k_E n w_i| / R <= current_max``: the motor driver's current limit on every wheel.

    Rows ``I_i / current_max`` (:meth:`Robot.current_expr <planner.robot.model.Robot.current_expr>`),
    two-sided, under the ``current`` margin. At zero speed it narrows the voltage box to
    ``|E_i| <= R current_max``; with the back-EMF it moves with the wheel speed.

    Parameters
    ----------
    on_state : bool
        The voltages are part of the state (:class:`~planner.ocp.models.RampModel`).
    """

    name = "current"
    margin = "current"

    def expression(self, model, x, u):
        robot = model.robot
        return robot.current_expr(*model.robot_inputs(x, u)) / robot.current_max_A

    def ratios(self, robot, sim, phase_times_s=None):
        return current_ratios(robot, sim)


class BusVoltageLimit(_RobotRows):
    """``|E_i| <= V_bus``: no motor is given more than the sagging battery's bus
    (``V_bus = (V + sqrt(V^2 - 4 R_b P)) / 2`` under the motors' electrical power ``P = sum E_i I_i``;
    :meth:`Robot.battery_expr <planner.robot.model.Robot.battery_expr>`), and the bus does not collapse.

    Rows: ``E_i / V_bus`` (N, two-sided) and ``4 R_b P / V^2`` (one row; its bound is 1 - margin
    too, which keeps the bus above ``V / 2``), under the ``voltage`` margin. The motors' own
    ``|E_i| <= e`` stays a box (:class:`VoltageLimit`).

    Parameters
    ----------
    on_state : bool
        The voltages are part of the state (:class:`~planner.ocp.models.RampModel`).
    """

    name = "bus_voltage"
    margin = "voltage"

    def expression(self, model, x, u):
        state, E = model.robot_inputs(x, u)
        _, v_bus, load = model.robot.battery_expr(state, E)
        return ca.vertcat(E / v_bus, load)

    def bounds(self, boundary, m):
        keep = 1.0 - boundary.margins.voltage
        lo = np.full(m, -keep)
        lo[-1] = -np.inf
        return lo, np.full(m, keep)

    def ratios(self, robot, sim, phase_times_s=None):
        return bus_voltage_ratios(robot, sim)


class BatteryCurrentLimit(_RobotRows):
    """``P / V_bus <= battery_current_max``: the battery's current (its discharge; regenerating
    is not limited). One row, one-sided, under the ``current`` margin.

    Parameters
    ----------
    on_state : bool
        The voltages are part of the state (:class:`~planner.ocp.models.RampModel`).
    """

    name = "battery_current"
    margin = "current"
    two_sided = False

    def expression(self, model, x, u):
        robot = model.robot
        state, E = model.robot_inputs(x, u)
        P, v_bus, _ = robot.battery_expr(state, E)
        return ca.vertcat(P / v_bus / robot.battery_current_max_A)

    def ratios(self, robot, sim, phase_times_s=None):
        return battery_current_ratios(robot, sim)


class SlewLimit(Constraint):
    """``|dE_i/dt| <= slew`` [V/s]: bounds on the voltage slew rates (the controls of the ramp model).

    Parameters
    ----------
    slew_V_s : float
        Largest voltage rate of change [V/s].
    """

    name = "slew"
    exact_between_points = True

    def __init__(self, slew_V_s: float):
        self.slew_V_s = float(slew_V_s)

    def ratios(self, robot, sim, phase_times_s=None):
        """``max_i |dE_i/dt| / slew`` on the grid: the ramp model's controls are the slew rates."""
        rates = np.asarray(sim.controls, float)
        return np.abs(rates).max(axis=1) / self.slew_V_s if rates.size else np.zeros(len(rates))

    def narrow(self, model, box, boundary):
        box.controls(np.full(model.nu, -self.slew_V_s), np.full(model.nu, self.slew_V_s))


class WheelSpeedLimit(Constraint):
    """``|w_i| <= u`` with ``w = J v_body / r``: the Velocity Cone on the body velocity."""

    name = "wheel_speed"
    margin = "wheel_speed"
    uses_control = False

    def expression(self, model, x, u):
        robot = model.robot
        return ca.mtimes(ca.DM(robot.body_to_wheel / robot.wheel_speed_limit_rad_s), x[TWIST])

    def ratios(self, robot, sim, phase_times_s=None):
        return wheel_speed_ratios(robot, sim)


class PolygonLimit(Constraint):
    """``A z / b <= 1`` for a polygon ``(A, b)`` on the state's world velocity or on the control.

    Parameters
    ----------
    name : str
    A : tuple of tuples, shape (m, 3)
    b : tuple, shape (m,)
    on : str
        ``"velocity"`` (the world velocity in the state; :attr:`Where.POINTS`) or ``"control"``
        (:attr:`Where.INTERVAL`).
    margin : str
        The :class:`~planner.problem.frozen.Margins` attribute that shrinks it.
    """

    two_sided = False

    def __init__(self, name: str, A, b, on: str, margin: str):
        self.name = name
        self.A = tuple(map(tuple, np.asarray(A, float).tolist()))
        self.b = tuple(np.asarray(b, float).tolist())
        self.on = on
        self.margin = margin
        self.where = Where.POINTS if on == "velocity" else Where.INTERVAL
        self.uses_control = on != "velocity"

    def expression(self, model, x, u):
        rows = ca.DM(np.asarray(self.A) / np.asarray(self.b)[:, None])
        return ca.mtimes(rows, model.world_velocity_expr(x) if self.on == "velocity" else u)

    def ratios(self, robot, sim, phase_times_s=None):
        """A polygon named for a physical limit (the cones' ``traction`` and ``wheel_speed``) is
        checked on that limit itself, not on the polygon that stands in for it in the plan."""
        measure = PHYSICAL.get(self.name)
        return None if measure is None else measure(robot, sim)


class ControlBox(Constraint):
    """``|u_i| <= scale_i``: a plain box on the controls (the cone model's accelerations)."""

    name = "control_box"

    def narrow(self, model, box, boundary):
        box.controls(-model.u_scale, model.u_scale)


# -------------------------------------------------------------- boundary conditions


class StartState(Constraint):
    """The start state is fixed."""

    name = "start"

    def narrow(self, model, box, boundary):
        box.fix(slice(0, len(boundary.x_start)), boundary.x_start, 0)   # a ramp model's voltages stay free


class GoalState(Constraint):
    """The goal: position always; heading unless free; velocity.

    With a fixed heading (or a model whose state holds the world velocity) every goal component
    is a bound. With a free heading and the body velocity in the state, the goal's world velocity
    ``R(phi) v_body`` is a row constraint at the goal (an equality).

    Parameters
    ----------
    heading_free : bool
        The goal heading is left to the optimizer.
    """

    name = "goal"
    where = Where.GOAL

    def __init__(self, heading_free: bool = False):
        self.heading_free = bool(heading_free)

    def _velocity_rows(self, model) -> bool:
        return self.heading_free and not model.world_velocity_in_state

    def expression(self, model, x, u):
        return model.world_velocity_expr(x) if self._velocity_rows(model) else None

    def bounds(self, boundary, m):
        v = np.asarray(boundary.goal_velocity_world, float)
        return v, v

    def narrow(self, model, box, boundary):
        N = box.X_lo.shape[1] - 1
        goal = np.asarray(boundary.x_goal, float)
        box.fix(POSITION, goal[POSITION], N)
        if not self.heading_free:
            box.fix(HEADING, goal[HEADING], N)
        if not self._velocity_rows(model):
            box.fix(TWIST, goal[TWIST], N)


class FieldLimit(Constraint):
    """The position stays inside the field ``x_min <= x <= x_max``, ``y_min <= y <= y_max``
    (bounds at every mesh and collocation point; the values come from :attr:`Boundary.field`)."""

    name = "field"

    def narrow(self, model, box, boundary):
        if boundary.field is None:
            return
        for i, (lo, hi) in zip(range(POSE.start, POSITION.stop), boundary.field, strict=True):
            box.states(i, lo, hi)
