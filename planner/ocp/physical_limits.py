"""The robot's physical limits: voltages, traction, wheel loads, motor and battery currents, the bus
voltage, voltage slew, wheel speeds, and the cone models' polygons and control box.

Each is a :class:`~planner.ocp.constraint.Constraint` whose rows or bounds come from the robot model
and whose check is the matching measure of :mod:`planner.check.measures`. Re-exported by
:mod:`planner.ocp.limits`.
"""

from __future__ import annotations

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
from planner.ocp.constraint import Constraint, Where
from planner.robot.model import TWIST

__all__ = ["BatteryCurrentLimit", "BusVoltageLimit", "ControlBox", "CurrentLimit", "PolygonLimit", "SlewLimit",
           "TipLimit", "TractionLimit", "VoltageLimit", "WheelSpeedLimit"]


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
