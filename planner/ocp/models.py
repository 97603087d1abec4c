"""Constraint sets of the planner and the planning models they transcribe.

A constraint set names a model and the list of limits (:mod:`planner.ocp.limits`) it imposes:

* :data:`FULL` -- the coupled EOM (:attr:`planner.robot.model.Robot.dynamics`), state
  ``(x, y, phi, vx_body, vy_body, omega)``, control the N voltages held per interval; voltage
  limits ``|E_i| <= e`` (the Dynamics Acceleration Cone at every state is exactly the image of
  that box), traction limits ``|T_i| <= mu m g / N`` on the traction forces the EOM gives (the
  No-Slip Acceleration Cone) and wheel-speed limits ``|J v / r| <= u`` (the Velocity Cone).
* :data:`NO_SLIP_OFF` -- :data:`FULL` without the traction limits: shows what slip costs.
* :data:`CONES` -- the paper's planning view: a kinematic model in ``(x, y, phi)`` whose world
  velocity and acceleration (the control, held per interval) lie in the rotation-invariant
  Velocity and No-Slip cones, written as inscribed polygons of ``facets`` sides (default 16).
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from planner.ocp.limits import (
    BatteryCurrentLimit,
    BusVoltageLimit,
    ControlBox,
    CurrentLimit,
    PolygonLimit,
    TipLimit,
    TractionLimit,
    VoltageLimit,
    WheelSpeedLimit,
)
from planner.robot.model import HEADING, STATE_DIM, TWIST, Robot, to_body


@dataclasses.dataclass(frozen=True)
class ConstraintSet:
    """A named set of constraints for the planner.

    Attributes
    ----------
    name : str
    dynamic : bool
        True: the coupled EOM with voltages as controls; False: the kinematic cone model.
    traction : bool
        Whether the traction limits (No-Slip cone) are imposed.
    description : str
    """

    name: str
    dynamic: bool
    traction: bool
    description: str

    @property
    def checked_limits(self) -> tuple:
        """The physical limits this set promises (what verification requires)."""
        if self.dynamic:
            return ("voltage", "traction", "wheel_speed") if self.traction else ("voltage", "wheel_speed")
        return ("traction", "wheel_speed")

    def model(self, robot: Robot, facets: int = 16, control: str = "hold",
              slew_V_s: float | None = None) -> "PlanningModel":
        """The transcribable model of this set for ``robot``.

        Parameters
        ----------
        control : str
            ``"hold"`` (voltages held per interval) or ``"ramp"`` (voltages as states, ramping
            linearly across each interval: :class:`RampModel`); the ``cones`` set always holds its
            accelerations.
        slew_V_s : float, optional
            A voltage slew-rate limit [V/s] of the ramp model.
        """
        if not self.dynamic:
            return ConeModel(robot, self, facets)
        if control == "ramp":
            return RampModel(robot, self, slew_V_s)
        if control != "hold":
            raise ValueError(f"control must be 'hold' or 'ramp', got {control!r}")
        return EOMModel(robot, self)


FULL = ConstraintSet("full", True, True,
                     "coupled EOM; voltage, no-slip traction and wheel-speed limits")
NO_SLIP_OFF = ConstraintSet("no_slip_off", True, False,
                            "coupled EOM; voltage and wheel-speed limits, traction unlimited")
CONES = ConstraintSet("cones", False, True,
                      "kinematic model inside the rotation-invariant Velocity and No-Slip cones (polygons)")

CONSTRAINT_SETS = {c.name: c for c in (FULL, NO_SLIP_OFF, CONES)}


def constraint_set(name) -> ConstraintSet:
    """Look a constraint set up by name (``full``, ``cones``, ``no_slip_off``); a set is returned as is."""
    if isinstance(name, ConstraintSet):
        return name
    try:
        return CONSTRAINT_SETS[name]
    except KeyError:
        raise ValueError(f"unknown constraint set {name!r}; choose one of {sorted(CONSTRAINT_SETS)}") from None


class PlanningModel:
    """What a transcription needs from a model.

    Attributes (physical units)
    ---------------------------
    robot : Robot
    nx, nu : int
        State and control dimensions.
    x_scale : ndarray, shape (nx,)
        Typical magnitudes of the state (the NLP works on ``x / x_scale``).
    x_range : ndarray, shape (nx,)
        Default bound on ``|x / x_scale|`` (``inf`` for none).
    u_scale : ndarray, shape (nu,)
    dynamics : casadi.Function
        ``(x, u) -> xdot``.
    limits : tuple of Constraint
        The set's limits (:mod:`planner.ocp.limits`).
    world_velocity_in_state : bool
        Whether the state holds the world velocity (else the body velocity).
    """

    nx = STATE_DIM
    #: whether some states at the start are not given (the ramp model's voltages): the
    #: transcription then also imposes the state-only rows at the first mesh point
    free_start_states = False

    def boundary_state(self, pose, velocity_world) -> np.ndarray:
        """The model state (nx,) of a world pose and velocity."""
        raise NotImplementedError

    def world_velocity_expr(self, x):
        """World velocity (3,) as a CasADi expression of the state."""
        raise NotImplementedError

    def guess_from_motion(self, samples) -> tuple[np.ndarray, np.ndarray]:
        """States (n, nx) and controls (n, nu) of a kinematic motion."""
        raise NotImplementedError


def _velocity_scales(robot: Robot) -> tuple[float, float]:
    """Translational [m/s] and rotational [rad/s] speeds at which some wheel reaches ``u``."""
    ru = robot.wheel_radius_m * robot.wheel_speed_limit_rad_s
    return ru / float(np.abs(robot.J[:, :2]).sum(axis=1).max()), ru / float(np.abs(robot.J[:, 2]).max())


def robot_limits(robot: Robot, cset: ConstraintSet, on_state: bool) -> tuple:
    """The robot's own limits on the EOM: voltage, wheel speed, traction (with the constraint set's
    traction), the driver's current (with ``current_max_A``), the least normal load (with load
    transfer), the sagging bus and the battery's current (with a battery). ``on_state``: the voltages
    are states (the ramp model)."""
    transfer = robot.has_load_transfer
    return ((VoltageLimit(), WheelSpeedLimit())
            + ((TractionLimit(on_state=on_state, transfer=transfer),) if cset.traction else ())
            + ((CurrentLimit(on_state=on_state),) if robot.current_max_A is not None else ())
            + ((TipLimit(on_state=on_state),) if transfer else ())
            + ((BusVoltageLimit(on_state=on_state),) if robot.has_battery else ())
            + ((BatteryCurrentLimit(on_state=on_state),) if robot.battery_current_max_A is not None else ()))


class EOMModel(PlanningModel):
    """The coupled EOM: ``x = (x, y, phi, vx_body, vy_body, omega)``, ``u = E`` [V] (N)."""

    world_velocity_in_state = False

    def __init__(self, robot: Robot, cset: ConstraintSet):
        self.robot = robot
        self.cset = cset
        self.nu = robot.wheel_count
        v, om = _velocity_scales(robot)
        self.x_scale = np.array([1.0, 1.0, 1.0, v, v, om])
        self.x_range = np.array([np.inf, np.inf, np.inf, 4.0, 4.0, 4.0])
        self.u_scale = np.full(self.nu, robot.voltage_max_V)
        self.dynamics = robot.dynamics
        self.limits = robot_limits(robot, cset, on_state=False)

    def boundary_state(self, pose, velocity_world) -> np.ndarray:
        pose = np.asarray(pose, float)
        return np.concatenate([pose, to_body(pose[HEADING], velocity_world)])

    def robot_inputs(self, x, u):
        """``(robot state (6,), voltages (N,))`` of a model state and control."""
        return x, u

    def bound_voltages(self, box, e: float) -> None:
        """``|E_i| <= e`` [V]: here bounds on the controls."""
        box.controls(np.full(self.nu, -e), np.full(self.nu, e))

    def integrator(self, backend: str):
        """The check's integrator of this model's dynamics."""
        return self.robot.integrator(backend)

    def world_velocity_expr(self, x):
        v = x[TWIST]
        c, s = ca.cos(x[HEADING]), ca.sin(x[HEADING])
        return ca.vertcat(c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])

    def guess_from_motion(self, samples) -> tuple[np.ndarray, np.ndarray]:
        """States (n, 6) and voltages (n, N) of a kinematic motion (the one inverse dynamics)."""
        from planner.motion.membership import body_quantities

        v_body, dv_body, _ = body_quantities(self.robot, samples)
        _, E = self.robot.inverse_dynamics(v_body, dv_body)
        return np.column_stack([samples.pose, v_body]), E


class RampModel(EOMModel):
    """The coupled EOM with the voltages as states: ``x = (x, y, phi, vx_body, vy_body, omega,
    E_1..E_N)``, ``u = dE/dt`` [V/s] held per interval, so each voltage ramps linearly across an
    interval and is continuous in time (first-order hold). Where a state-dependent limit binds (the
    traction while the back-EMF grows), a held voltage converges at first order in the interval
    length; a ramped one at second order.

    Parameters
    ----------
    robot : Robot
    cset : ConstraintSet
    slew_V_s : float or None
        A voltage slew-rate limit [V/s] (``planner.smooth``); ``None``: none.
    """

    #: the time over which a typical ramp sweeps the full voltage range [s] (scales the control)
    RAMP_SCALE_S = 0.05
    free_start_states = True

    def __init__(self, robot: Robot, cset: ConstraintSet, slew_V_s: float | None = None):
        from planner.ocp.limits import SlewLimit

        super().__init__(robot, cset)
        n = robot.wheel_count
        self.nx = STATE_DIM + n
        e = robot.voltage_max_V
        self.x_scale = np.concatenate([self.x_scale, np.full(n, e)])
        self.x_range = np.concatenate([self.x_range, np.full(n, 1.0)])
        self.u_scale = np.full(n, e / self.RAMP_SCALE_S)
        x = ca.SX.sym("x", self.nx)
        s = ca.SX.sym("s", n)
        self.dynamics = ca.Function("f_ramp", [x, s], [ca.vertcat(robot.dynamics(x[:STATE_DIM], x[STATE_DIM:]), s)],
                                    ["state", "u"], ["state_dot"])
        self.limits = (robot_limits(robot, cset, on_state=True)
                       + ((SlewLimit(slew_V_s),) if slew_V_s is not None else ()))

    def robot_inputs(self, x, u):
        return x[:STATE_DIM], x[STATE_DIM:]

    def bound_voltages(self, box, e: float) -> None:
        box.states(slice(STATE_DIM, self.nx), -e, e)

    def integrator(self, backend: str):
        from planner.robot.integrate import ZOHIntegrator

        robot = self.robot

        def rhs(x, s):
            return np.concatenate([robot.state_derivative(x[:STATE_DIM], x[STATE_DIM:]), s])

        return ZOHIntegrator(self.dynamics, backend, rhs=rhs)

    def guess_from_motion(self, samples) -> tuple[np.ndarray, np.ndarray]:
        """States (n, 6 + N) and slew rates (n, N) of a kinematic motion (the one inverse dynamics)."""
        X, E = super().guess_from_motion(samples)
        t = np.asarray(samples.t, float)
        dE = np.gradient(E, t, axis=0) if len(t) > 1 and np.ptp(t) > 0 else np.zeros_like(E)
        return np.column_stack([X, E]), dE


class ConeModel(PlanningModel):
    """The paper's planning view: ``x = (x, y, phi, xdot, ydot, phidot)`` world, ``u`` = world acceleration."""

    world_velocity_in_state = True
    nu = 3

    def __init__(self, robot: Robot, cset: ConstraintSet, facets: int = 16):
        from planner.cones.cones import no_slip_cone, velocity_cone

        self.robot = robot
        self.cset = cset
        self.facets = facets
        vinv = velocity_cone(robot).invariant
        ainv = no_slip_cone(robot).invariant
        self.x_scale = np.array([1.0, 1.0, 1.0, vinv.radius, vinv.radius, vinv.apex])
        self.x_range = np.full(STATE_DIM, np.inf)
        self.u_scale = np.array([ainv.radius, ainv.radius, ainv.apex])
        x = ca.SX.sym("x", STATE_DIM)
        a = ca.SX.sym("a", 3)
        self.dynamics = ca.Function("f_kin", [x, a], [ca.vertcat(x[TWIST], a)], ["state", "u"], ["state_dot"])
        A_v, b_v = vinv.polygon(facets)
        A_a, b_a = ainv.polygon(facets)
        self.limits = (ControlBox(), PolygonLimit("wheel_speed", A_v, b_v, "velocity", "wheel_speed"),
                       PolygonLimit("traction", A_a, b_a, "control", "friction"))

    def boundary_state(self, pose, velocity_world) -> np.ndarray:
        return np.concatenate([np.asarray(pose, float), np.asarray(velocity_world, float)])

    def world_velocity_expr(self, x):
        return x[TWIST]

    def guess_from_motion(self, samples):
        return np.column_stack([samples.pose, samples.velocity]), samples.acceleration

    def robot_inputs(self, x, u):
        raise NotImplementedError("the cone model has no voltages")

    def bound_voltages(self, box, e: float) -> None:
        raise NotImplementedError("the cone model has no voltages")

    def integrator(self, backend: str):
        return self.robot.integrator(backend)


__all__ = ["CONES", "CONSTRAINT_SETS", "FULL", "NO_SLIP_OFF", "ConeModel", "ConstraintSet", "EOMModel",
           "PlanningModel", "RampModel", "constraint_set"]
