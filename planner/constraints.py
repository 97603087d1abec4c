"""Constraint sets of the planner: each a named, documented object.

A constraint set says which model the planner transcribes and which limits it imposes, as
linear inequalities taken from the cone objects of :mod:`planner.cones` (the same code the
checker uses):

* :data:`FULL` -- the coupled EOM (20), state ``(x, y, phi, w1, w2, w3)``, control the three
  voltages held per interval; voltage limits ``|E_i| <= e`` (the Dynamics Acceleration Cone at
  every state is exactly the image of that cube), the No-Slip Acceleration Cone as
  ``A (R^T a_world) <= b`` and the Velocity Cone as ``A v_body <= b``.
* :data:`NO_SLIP_OFF` -- :data:`FULL` without the traction limits: shows what slip costs.
* :data:`CONES` -- the paper's planning view: a kinematic model in ``(x, y, phi)`` whose
  world velocity and acceleration (the control, held per interval) lie in the
  rotation-invariant Velocity and No-Slip cones, written as inscribed polygons of
  ``facets`` sides (default 16).
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from .cones import no_slip_cone, velocity_cone
from .model import S_MATRIX, Robot


@dataclasses.dataclass(frozen=True)
class ConstraintSet:
    """A named set of constraints for the planner.

    Attributes
    ----------
    name : str
    dynamic : bool
        True: the coupled EOM with voltages as controls; False: the kinematic cone model.
    traction : bool
        Whether the No-Slip cone (traction limits) is imposed.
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

    def model(self, robot: Robot, facets: int = 16) -> "PlanningModel":
        """The transcribable model of this set for ``robot``."""
        return EOMModel(robot, self) if self.dynamic else ConeModel(robot, self, facets)


FULL = ConstraintSet("full", True, True,
                     "coupled EOM (20); voltage, no-slip traction and wheel-speed limits")
NO_SLIP_OFF = ConstraintSet("no_slip_off", True, False,
                            "coupled EOM (20); voltage and wheel-speed limits, traction unlimited")
CONES = ConstraintSet("cones", False, True,
                      "kinematic model inside the rotation-invariant Velocity and No-Slip cones (polygons)")

CONSTRAINT_SETS = {c.name: c for c in (FULL, NO_SLIP_OFF, CONES)}


def constraint_set(name: str) -> ConstraintSet:
    """Look a constraint set up by name (``full``, ``cones``, ``no_slip_off``)."""
    try:
        return CONSTRAINT_SETS[name]
    except KeyError:
        raise ValueError(f"unknown constraint set {name!r}; choose one of {sorted(CONSTRAINT_SETS)}") from None


class PlanningModel:
    """What a transcription needs from a model: dynamics, scaling, bounds and path constraints.

    Subclasses define (all in physical units unless named ``_scaled``):

    * ``nx``, ``nu``; ``x_scale`` (nx,), ``u_scale`` (nu,)
    * ``dynamics`` : CasADi function ``(x, u) -> xdot``
    * ``point_constraints`` : CasADi function ``(x, u) -> g`` with rows normalised so that the
      limit is ``g <= 1 - margin`` (per row margins: :meth:`point_margins`)
    * ``interval_constraints`` : CasADi function ``(u) -> g`` (same normalisation) or ``None``
    """

    nx = 6
    nu = 3

    def boundary_state(self, pose, velocity) -> np.ndarray:
        raise NotImplementedError

    def world_velocity_expr(self, x):
        """World velocity (3,) as a CasADi expression of the state."""
        raise NotImplementedError


class EOMModel(PlanningModel):
    """The coupled EOM (20): ``x = (x, y, phi, w1, w2, w3)``, ``u = E`` [V]."""

    world_velocity_in_state = False
    #: point constraints are two-sided: ``-(1 - margin) <= g <= 1 - margin``
    point_two_sided = True

    def __init__(self, robot: Robot, cset: ConstraintSet):
        self.robot = robot
        self.cset = cset
        u = robot.wheel_speed_limit_rad_s
        self.x_scale = np.array([1.0, 1.0, 1.0, u, u, u])
        self.u_scale = np.full(3, robot.voltage_max_V)
        self.dynamics = robot.dynamics
        x = ca.SX.sym("x", 6)
        E = ca.SX.sym("E", 3)
        w = x[3:6]
        vb = ca.mtimes(ca.DM(robot.wheel_to_body), w)
        # The Velocity Cone A v_body <= b with v_body = r B^-T w: composed with the state map its
        # rows are axis-aligned (|w_i| <= u), so on the collocation variables they are imposed as
        # simple bounds, derived here from the cone's own (A, b).
        A_v, b_v = velocity_cone(robot).inequalities()
        M = (A_v / b_v[:, None]) @ robot.wheel_to_body
        self.state_box = np.full(6, np.inf)
        for row in M:
            nz = np.flatnonzero(np.abs(row) > 1e-9 * np.abs(row).max())
            if len(nz) != 1:
                raise AssertionError("velocity cone rows are not axis-aligned in wheel speeds")
            i = nz[0]
            self.state_box[3 + i] = min(self.state_box[3 + i], 1.0 / abs(row[i]))   # = u [rad/s]
        self.velocity_rows = ca.Function("g_velocity", [x, E], [ca.mtimes(ca.DM(A_v / b_v[:, None]), vb)])
        rows = []
        self._kinds = []
        if cset.traction:
            wdot = robot.dynamics(x, E)[3:6]
            dvb = ca.mtimes(ca.DM(robot.wheel_to_body), wdot)
            a_body = dvb + vb[2] * ca.mtimes(ca.DM(S_MATRIX), vb)       # R^T a_world
            # the cone's A x <= b, its rows paired into lo <= M x <= hi (half the inequalities)
            M_n, lo_n, hi_n = no_slip_cone(robot).two_sided()
            assert np.allclose(lo_n, -hi_n)
            rows.append(ca.mtimes(ca.DM(M_n / hi_n[:, None]), a_body))
            self._kinds += ["traction"] * len(hi_n)
        self.point_constraints = ca.Function("g_point", [x, E], [ca.vertcat(*rows) if rows else ca.SX(0, 1)])
        self.interval_constraints = None

    def box_margins(self, margins) -> np.ndarray:
        """Fraction kept of each :attr:`state_box` entry."""
        return np.array([1, 1, 1] + [1.0 - margins.wheel_speed] * 3)

    def velocity_margins(self, margins) -> np.ndarray:
        return np.full(6, margins.wheel_speed)

    def point_margins(self, margins) -> np.ndarray:
        """Per-row margins of :attr:`point_constraints`."""
        m = {"wheel_speed": margins.wheel_speed, "traction": margins.friction}
        return np.array([m[k] for k in self._kinds])

    def control_bound(self, margins) -> np.ndarray:
        """Bounds on ``|u|`` [V], shape (3,)."""
        return self.u_scale * (1.0 - margins.voltage)

    def interval_margins(self, margins):
        return np.zeros(0)

    def boundary_state(self, pose, velocity) -> np.ndarray:
        pose = np.asarray(pose, float)
        w = self.robot.wheel_speeds_from_world(pose[2], np.asarray(velocity, float))
        return np.concatenate([pose, w])

    def world_velocity_expr(self, x):
        vb = ca.mtimes(ca.DM(self.robot.wheel_to_body), x[3:6])
        c, s = ca.cos(x[2]), ca.sin(x[2])
        return ca.vertcat(c * vb[0] - s * vb[1], s * vb[0] + c * vb[1], vb[2])

    def guess_from_motion(self, samples) -> tuple[np.ndarray, np.ndarray]:
        """States (n, 6) and controls (n, 3) of a kinematic motion (inverse kinematics and dynamics)."""
        from .check import body_quantities

        v_body, dv_body, _ = body_quantities(self.robot, samples)
        w = self.robot.wheel_speeds(v_body)
        E = self.robot.voltages(w, self.robot.wheel_speeds(dv_body))
        return np.column_stack([samples.pose, w]), E


class ConeModel(PlanningModel):
    """The paper's planning view: ``x = (x, y, phi, xdot, ydot, phidot)`` world, ``u`` = world acceleration."""

    world_velocity_in_state = True
    point_two_sided = False

    def __init__(self, robot: Robot, cset: ConstraintSet, facets: int = 16):
        self.robot = robot
        self.cset = cset
        self.facets = facets
        vinv = velocity_cone(robot).invariant
        ainv = no_slip_cone(robot).invariant
        self.x_scale = np.array([1.0, 1.0, 1.0, vinv.radius, vinv.radius, vinv.apex])
        self.u_scale = np.array([ainv.radius, ainv.radius, ainv.apex])
        x = ca.SX.sym("x", 6)
        a = ca.SX.sym("a", 3)
        self.dynamics = ca.Function("f_kin", [x, a], [ca.vertcat(x[3:6], a)], ["state", "u"], ["state_dot"])
        A_v, b_v = vinv.polygon(facets)
        self.state_box = np.full(6, np.inf)
        self.velocity_rows = None
        self.point_constraints = ca.Function("g_point", [x, a], [ca.mtimes(ca.DM(A_v / b_v[:, None]), x[3:6])])
        A_a, b_a = ainv.polygon(facets)
        self.interval_constraints = ca.Function("g_int", [a], [ca.mtimes(ca.DM(A_a / b_a[:, None]), a)])
        self._nv, self._na = len(b_v), len(b_a)

    def point_margins(self, margins) -> np.ndarray:
        return np.full(self._nv, margins.wheel_speed)

    def box_margins(self, margins) -> np.ndarray:
        return np.ones(6)

    def interval_margins(self, margins) -> np.ndarray:
        return np.full(self._na, margins.friction)

    def control_bound(self, margins) -> np.ndarray:
        return self.u_scale * 1.0

    def boundary_state(self, pose, velocity) -> np.ndarray:
        return np.concatenate([np.asarray(pose, float), np.asarray(velocity, float)])

    def world_velocity_expr(self, x):
        return x[3:6]

    def guess_from_motion(self, samples):
        return np.column_stack([samples.pose, samples.velocity]), samples.acceleration
