"""The simulated robot: body and N wheels integrated apart, so that a wheel can slip.

The slip model
--------------
The simplest faithful form of the slip model of Williams et al. (2002), cited in Section 2.1:
Coulomb friction along each wheel's driving direction, none across it (the rollers). Plant
state ``z`` (6 + N): the model's state ``(x, y, phi, vx_body, vy_body, omega)``
(:data:`planner.robot.model.STATE_NAMES`) followed by the N wheel speeds ``w`` [rad/s].

* slip velocity of wheel ``i``: ``s_i = r w_i - (J v)_i`` [m/s] (zero when it rolls);
* body (eq. 8 in the body frame): ``M (dv/dt + omega S v) = J^T T``;
* wheel ``i`` at its axle (eq. 10-12, 19): ``J_w dw_i/dt = tau_i - r T_i`` with
  ``tau_i = (n k_M/R) E_i - D w_i`` (motor torque minus damping and back-EMF,
  ``D = c_w + n^2 k_M k_E / R``; :attr:`Robot.axle_friction_N_m_s`);
* hence ``ds/dt = b - A T`` with ``A = (r^2/J_w) I + J M^-1 J^T`` (N x N) and
  ``b = (r/J_w) tau + omega J S v``. ``A`` is symmetric positive definite for any N: the wheel
  inertia term makes it so even when ``J M^-1 J^T`` (rank 3) is singular (N > 3);
* a rolling ("stuck") wheel transmits whatever traction keeps ``ds_i/dt = 0``: the rolling set
  ``K`` solves ``A_KK T_K = b_K - A_KF T_F`` given the slipping set's ``T_F``;
* if that needs ``|T_i| > mu N_i`` (``N_i`` the wheel's normal load, :meth:`Robot.normal_loads_N`)
  the wheel slips and transmits the kinetic friction force ``T_i = mu_k N_i sign(s_i)``
  (``mu_k = mu`` unless given); it sticks again when ``s_i`` returns through zero. With load
  transfer (``com_height_m > 0``) the loads are those of the acceleration the contact mode's
  traction gives at the step's start (``M^-1 J^T T``; a few fixed-point passes when wheels slip,
  since a slipping wheel's friction depends on its load), held over the step.

Mecanum wheels (rollers at ``roller_i`` from the drive direction): the same equations in the axle's
force ``T_J = cos(roller) T`` and the slip ``s = r w - J v``, with the limits ``mu N_i cos(roller_i)``;
the outputs (:class:`StepOutput`, :meth:`SlipPlant.contact`, :meth:`SlipPlant.derivative`) are the
ground's traction ``T`` along the roller axis and the slip along it, ``cos(roller) s``
(:meth:`SlipPlant.ground`).

With every wheel rolling the body velocity is the one of the wheels and these equations reduce
exactly to the model's EOM (:meth:`Robot.f`, :meth:`Robot.traction_from_controls`; tested for
N = 3, 4, 5). The power ``T_i s_i >= 0`` is dissipated at the contact: its integral is the slip
energy of each wheel.

Integration: fixed step, Heun's method (RK2) with the contact modes held over a step, then a
momentum-consistent projection that puts the rolling wheels back on ``s_i = 0``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.robot.model import HEADING, POSE, S_MATRIX, STATE_DIM, TWIST, Robot
from planner.sim.settings import SimulationError

#: The velocities ``y = (vx_body, vy_body, omega, w_1 .. w_N)`` (3 + N,) inside a plant state ``z``.
VELOCITIES = slice(TWIST.start, None)
#: Index of ``omega`` inside ``y``.
Y_OMEGA = TWIST.stop - TWIST.start - 1


@dataclasses.dataclass(frozen=True)
class StepOutput:
    """One plant step of :meth:`SlipPlant.step`.

    Attributes
    ----------
    z : ndarray, shape (6 + N,)
        The new plant state: ``(x, y, phi, vx_body, vy_body, omega, w_1 .. w_N)``.
    slipping : ndarray of bool, shape (N,)
        Contact modes for the next step (a slipping wheel whose ``s_i`` crossed zero rolls again).
    direction : ndarray, shape (N,)
        ``sign(s_i)`` of the wheels slipping in the next step (0 for rolling wheels).
    traction_N : ndarray, shape (N,)
        Traction at the start of the step [N].
    slip_velocity_m_s : ndarray, shape (N,)
        Slip velocity at the start of the step [m/s].
    slipped : ndarray of bool, shape (N,)
        Wheels in kinetic friction during the step.
    slip_power_W : ndarray, shape (N,)
        Mean power dissipated by each slipping wheel over the step [W].
    any_slipped : bool
        ``slipped.any()``.
    """

    z: np.ndarray
    slipping: np.ndarray
    direction: np.ndarray
    traction_N: np.ndarray
    slip_velocity_m_s: np.ndarray
    slipped: np.ndarray
    slip_power_W: np.ndarray
    any_slipped: bool = False


@dataclasses.dataclass(frozen=True)
class ContactMode:
    """The plant's dynamics in one contact mode, as affine maps of ``y = (v_body, w)`` (3 + N,).

    With the slipping wheels' kinetic traction ``t_F`` (N,) [N] (zero on the rolling wheels)
    and ``omega = y[2]``::

        T     = TE E + TF t_F + (TY + omega TS) y                  (traction [N], N)
        dy/dt = YE E + YF t_F + (YY + omega YS) y                  (body and wheel accelerations)

    ``QT = [TY; TS]`` and ``QY = [YY; YS]`` are stacked so that one product serves both terms.

    Attributes
    ----------
    slipping : ndarray of bool, shape (N,)
    any_slipping : bool
        ``slipping.any()``.
    TE, TF : ndarray, shape (N, N)
    QT : ndarray, shape (2 N, 3 + N)
    YE, YF : ndarray, shape (3 + N, N)
    QY : ndarray, shape (2 (3 + N), 3 + N)
    Pi : ndarray, shape (3 + N, N)
        Projection: ``y += Pi s`` puts the rolling wheels back on zero slip ``s`` [m/s].
    """

    slipping: np.ndarray
    any_slipping: bool
    TE: np.ndarray
    TF: np.ndarray
    QT: np.ndarray
    YE: np.ndarray
    YF: np.ndarray
    QY: np.ndarray
    Pi: np.ndarray

    def traction(self, y, E, t_F) -> np.ndarray:
        """Traction [N], shape (N,), at ``y`` (3 + N,) under voltages ``E`` (N,) [V]."""
        a = self.QT @ y
        N = len(E)
        T = self.TE @ E + a[:N] + y[Y_OMEGA] * a[N:]
        return T + self.TF @ t_F if self.any_slipping else T

    def forcing(self, E, t_F) -> np.ndarray:
        """The part of ``dy/dt`` held over a step, ``YE E + YF t_F`` (3 + N,)."""
        u = self.YE @ E
        return u + self.YF @ t_F if self.any_slipping else u

    def rates(self, y, forcing) -> np.ndarray:
        """``dy/dt`` (3 + N,) at ``y`` given :meth:`forcing`."""
        a = self.QY @ y
        n = len(y)
        return forcing + a[:n] + y[Y_OMEGA] * a[n:]


@dataclasses.dataclass(frozen=True)
class RollingMode:
    """The all-rolling :class:`ContactMode` restricted to its invariant set ``w = J v / r``.

    With every wheel rolling, ``s = r w - J v`` is a linear invariant of the dynamics (the stick
    traction keeps ``ds/dt = 0``), which Heun's method preserves: integrating ``v`` alone with
    these maps and setting ``w = J v / r`` is the full step without its (round-off) projection.
    Built from the :class:`ContactMode`'s matrices through ``W = [I; J/r]`` (``y = W v``)::

        [dv/dt; T] = EQ E + (Q_0 + omega Q_1) v      (3 + N rows)

    Attributes
    ----------
    EQ : ndarray, shape (3 + N, N)
        ``[YE[:3]; TE]``.
    Q : ndarray, shape (6 + 2 N, 3)
        ``[(YY W)[:3]; (YS W)[:3]; TY W; TS W]``.
    QV : ndarray, shape (6, 3)
        The first six rows of ``Q`` (the body accelerations only).
    body_to_wheel : ndarray, shape (N, 3)
        ``J / r``.
    """

    EQ: np.ndarray
    Q: np.ndarray
    QV: np.ndarray
    body_to_wheel: np.ndarray

    @classmethod
    def of(cls, mode: ContactMode, body_to_wheel: np.ndarray) -> "RollingMode":
        """Restrict the all-rolling ``mode`` to ``w = body_to_wheel @ v``."""
        N = body_to_wheel.shape[0]
        ny = 3 + N
        W = np.vstack([np.eye(3), body_to_wheel])
        QYW, QTW = mode.QY @ W, mode.QT @ W
        QV = np.vstack([QYW[:3], QYW[ny:ny + 3]])
        return cls(EQ=np.vstack([mode.YE[:3], mode.TE]), Q=np.vstack([QV, QTW]), QV=QV,
                   body_to_wheel=body_to_wheel)


class SlipPlant:
    """The robot with wheel slip (module docstring): body velocity and wheel speeds apart.

    Every coefficient comes from the model (:attr:`Robot.J`, :attr:`Robot.mass_matrix`,
    :attr:`Robot.wheel_axle_inertia_kg_m2`, :attr:`Robot.torque_per_volt_N_m_V`,
    :attr:`Robot.axle_friction_N_m_s`, :meth:`Robot.normal_loads_N`).
    The equations are written once, in :meth:`contact_mode`, as the affine maps of a
    :class:`ContactMode` (one per set of slipping wheels, built when first met and kept by the
    plant): a step is a handful of small matrix-vector products for any N.

    Parameters
    ----------
    robot : Robot
    kinetic_friction : float or None
        ``mu_k`` [-] of a slipping wheel (``None``: ``robot.friction``).
    slip : bool
        ``False``: every wheel always rolls (the model's EOM, whatever the traction).

    Raises
    ------
    SimulationError
        For a robot without wheel inertia (``J_w = 0``: the slip model needs it).
    """

    def __init__(self, robot: Robot, kinetic_friction: float | None = None, slip: bool = True):
        self.robot = robot
        self.wheel_count = N = robot.wheel_count
        self.r = robot.wheel_radius_m
        self.Jw = robot.wheel_axle_inertia_kg_m2
        if not self.Jw > 0:
            raise SimulationError("the slip model needs a wheel-axle inertia J_L + n^2 J_m > 0")
        self.J = robot.J                                                 # (N, 3)
        self.Minv_JT = np.linalg.solve(robot.mass_matrix, robot.J.T)     # (3, N)
        #: ``A = (r^2/J_w) I + J M^-1 J^T`` (N, N): ``ds/dt = b - A T``
        self.A = (self.r**2 / self.Jw) * np.eye(N) + self.J @ self.Minv_JT
        # the traction's limits in the units of the axle's force T_J = cos(roller) T (the plant's own)
        self._rollers = robot.has_rollers
        self._mu_k = robot.friction if kinetic_friction is None else float(kinetic_friction)
        self._transfer = robot.has_load_transfer
        self._set_loads(robot.static_loads_N)
        self.slip = bool(slip)
        #: ``s = Sy @ y`` (N, 3 + N): slip velocities of ``y = (v_body, w)``
        self.Sy = np.hstack([-self.J, self.r * np.eye(N)])
        self._modes = {}  # ContactMode of each slipping mask met, keyed by its bytes
        self._no_power = np.zeros(N)
        self._no_power.setflags(write=False)
        #: the all-rolling ContactMode (built up front: the common case) and its reduced form
        self.rolling = self.contact_mode(np.zeros(N, bool))
        self._rolling_key = self.rolling.slipping.tobytes()
        self._reduced = RollingMode.of(self.rolling, robot.body_to_wheel)

    def contact_mode(self, slipping) -> ContactMode:
        """The :class:`ContactMode` of a set of slipping wheels (bool (N,)); the physics, written once.

        The rolling set ``K`` solves ``A_KK T_K = b_K - A_KF T_F`` with
        ``b = (r/J_w)((n k_M/R) E - D w) + omega J S v``: ``T = P b + (I - P A) t_F`` with ``P``
        holding ``A_KK^-1`` on ``K``; then ``dv/dt = M^-1 J^T T - omega S v`` and
        ``dw/dt = ((n k_M/R) E - D w - r T) / J_w``.
        """
        slipping = np.asarray(slipping, bool)
        key = slipping.tobytes()
        if key in self._modes:
            return self._modes[key]
        robot, N, r, Jw = self.robot, self.wheel_count, self.r, self.Jw
        g, D, q = robot.torque_per_volt_N_m_V, robot.axle_friction_N_m_s, r / Jw
        K = np.flatnonzero(~slipping)
        P = np.zeros((N, N))
        if K.size:
            P[np.ix_(K, K)] = np.linalg.inv(self.A[np.ix_(K, K)])
        zN3, I = np.zeros((N, 3)), np.eye(N)
        TE, TF = q * g * P, I - P @ self.A
        TY = np.hstack([zN3, -q * D * P])
        TS = np.hstack([P @ self.J @ S_MATRIX, np.zeros((N, N))])
        L = np.vstack([self.Minv_JT, -q * I])                              # T -> dy/dt
        own_E = np.vstack([zN3.T, (g / Jw) * I])
        own_Y = np.vstack([np.zeros((3, 3 + N)), np.hstack([zN3, -(D / Jw) * I])])
        own_S = np.vstack([np.hstack([S_MATRIX, zN3.T]), np.zeros((N, 3 + N))])
        slipping = slipping.copy()
        slipping.setflags(write=False)  # shared by every step in this mode
        mode = ContactMode(slipping=slipping, any_slipping=bool(slipping.any()), TE=TE, TF=TF, QT=np.vstack([TY, TS]),
                           YE=L @ TE + own_E, YF=L @ TF, QY=np.vstack([L @ TY + own_Y, L @ TS - own_S]),
                           Pi=L @ P)
        self._modes[key] = mode
        return mode

    # ------------------------------------------------------------------ state
    def rolling_state(self, state) -> np.ndarray:
        """Plant state ``z`` (6 + N,) of a model state (6,) with every wheel rolling (``w = J v / r``)."""
        state = np.asarray(state, float)
        return np.concatenate([state, self.robot.wheel_speeds(state[TWIST])])

    def slip_velocity(self, z) -> np.ndarray:
        """Slip velocities ``s = r w - J v`` [m/s], shape (..., N), of plant states ``z`` (..., 6 + N)."""
        z = np.asarray(z, float)
        return self.r * z[..., STATE_DIM:] - z[..., TWIST] @ self.J.T

    # ---------------------------------------------------------------- contact
    def contact(self, z, E, slipping, direction) -> np.ndarray:
        """Traction [N], shape (N,), in given contact modes.

        Parameters
        ----------
        z : ndarray, shape (6 + N,)
            Plant state.
        E : ndarray, shape (N,)
            Voltages [V].
        slipping : ndarray of bool, shape (N,)
            Wheels in kinetic friction.
        direction : ndarray, shape (N,)
            ``sign(s_i)`` of the slipping wheels (0 for the rolling ones).
        """
        mode = self.contact_mode(slipping)
        T = mode.traction(z[VELOCITIES], np.asarray(E, float), self.kinetic_N * np.asarray(direction, float))
        return T / self.robot.roller_cos if self._rollers else T

    def modes(self, z, E, slipping, direction):
        """Contact modes at a state: which wheels slip and their friction directions.

        Wheels slipping keep slipping; of the rolling ones, the wheel that needs the largest
        traction beyond ``mu m g / N`` starts to slip (in the direction of the traction it
        needed), and the stick system is solved again, until the rolling wheels' tractions fit.

        Returns
        -------
        mode : ContactMode
        direction : ndarray, shape (N,)
            ``sign(s_i)`` of the slipping wheels, 0 for the rolling ones.
        T : ndarray, shape (N,)
            Traction [N] in that mode.
        """
        y = z[VELOCITIES]
        while True:
            mode = self.contact_mode(slipping)
            T = mode.traction(y, E, self.kinetic_N * direction)
            if self._transfer:   # the loads of the acceleration this traction gives (a slipping wheel's
                for _ in range(3):  # friction depends on its load: a short fixed-point iteration)
                    self._loads_of(T)
                    T = mode.traction(y, E, self.kinetic_N * direction)
            if not self.slip:
                return mode, direction, T
            use = self._use(T)
            if not mode.any_slipping and max(use) <= 1.0:
                return mode, direction, T
            over = [-math.inf if f else u - 1.0 for u, f in zip(use, mode.slipping.tolist(), strict=True)]
            i = max(range(len(over)), key=over.__getitem__)
            if over[i] <= 0:
                return mode, direction, T
            slipping, direction = mode.slipping.copy(), direction.copy()
            slipping[i], direction[i] = True, (1.0 if T[i] > 0 else -1.0)

    def _set_loads(self, loads_N) -> None:
        """The normal loads in force [N] (N,), and with them each wheel's limits: ``static_N`` =
        ``mu N_i cos(roller_i)``, the largest axle force a rolling wheel transmits, and ``kinetic_N`` =
        ``mu_k N_i cos(roller_i)``, a slipping wheel's (a lifted wheel, ``N_i <= 0``, transmits nothing)."""
        #: the normal loads in force [N], shape (N,)
        self.loads_N = np.maximum(np.asarray(loads_N, float), 0.0)
        cos = self.robot.roller_cos
        self.static_N = self.robot.friction * self.loads_N * cos
        self._static_inv = [1.0 / c if c > 0 else math.inf for c in self.static_N.tolist()]
        self.kinetic_N = self._mu_k * self.loads_N * cos

    def _loads_of(self, T) -> None:
        """With load transfer: the loads of the body acceleration ``M^-1 J^T T`` (= ``dv/dt + omega S v``)
        that the axle forces ``T`` (N,) give, in force from now on (:meth:`_set_loads`)."""
        a = self.Minv_JT[:2] @ T
        self._set_loads(self.robot.normal_loads_N(a))

    def _use(self, T) -> list:
        """``|T_J,i| / (mu N_i cos(roller_i))`` of axle forces ``T`` (N,): the traction's use per wheel."""
        return [abs(t) * k for t, k in zip(T.tolist(), self._static_inv, strict=True)]

    def ground(self, out: "StepOutput") -> "StepOutput":
        """``out`` with the ground's traction ``T = T_J / cos(roller)`` [N] and the slip along the
        roller axis ``cos(roller) s`` [m/s] (the same for omni wheels)."""
        if not self._rollers:
            return out
        cos = self.robot.roller_cos
        return dataclasses.replace(out, traction_N=out.traction_N / cos, slip_velocity_m_s=out.slip_velocity_m_s * cos)

    def derivative(self, z, E, slipping, direction):
        """``(dz/dt (6 + N,), T (N,))`` in given contact modes (:meth:`contact_mode`)."""
        mode = self.contact_mode(slipping)
        E, t_F = np.asarray(E, float), self.kinetic_N * np.asarray(direction, float)
        y = z[VELOCITIES]
        z_dot = np.empty(len(z))
        z_dot[POSE] = _pose_rate(float(z[HEADING]), y)
        z_dot[VELOCITIES] = mode.rates(y, mode.forcing(E, t_F))
        T = mode.traction(y, E, t_F)
        return z_dot, (T / self.robot.roller_cos if self._rollers else T)

    def state_derivative(self, state, E):
        """The model's ``state_dot`` with every wheel rolling (compare with :meth:`Robot.f`).

        Parameters
        ----------
        state : array_like, shape (6,)
            ``(x, y, phi, vx_body, vy_body, omega)`` [m, m, rad, m/s, m/s, rad/s].
        E : array_like, shape (N,)
            Voltages [V].

        Returns
        -------
        state_dot : ndarray, shape (6,)
        w_dot : ndarray, shape (N,)
            Wheel accelerations [rad/s^2] from the wheel equations (``= J v_dot / r`` when rolling).
        T : ndarray, shape (N,)
            Traction [N] of the stick system.
        """
        z = self.rolling_state(state)
        z_dot, T = self.derivative(z, E, np.zeros(self.wheel_count, bool), np.zeros(self.wheel_count))
        return z_dot[:STATE_DIM], z_dot[STATE_DIM:], T

    # ------------------------------------------------------------- integration
    def project(self, z, rolling) -> np.ndarray:
        """Put the rolling wheels back on ``s_i = 0`` by the least (kinetic-energy-weighted) contact impulse.

        The impulse ``P`` (N,) [N s] changes ``v`` by ``M^-1 J^T P`` and ``w`` by ``-r P / J_w``,
        hence ``s`` by ``-A P``: ``P_K = A_KK^-1 s_K`` on the rolling set ``K`` (bool (N,)).
        """
        mode = self.contact_mode(~np.asarray(rolling, bool))
        z = z.copy()
        z[VELOCITIES] += mode.Pi @ (self.Sy @ z[VELOCITIES])
        return z

    def step(self, z, E, slipping, direction, h: float) -> StepOutput:
        """One Heun (RK2) step of length ``h`` [s] with the contact modes found at its start.

        Parameters
        ----------
        z : ndarray, shape (6 + N,)
            Plant state.
        E : ndarray, shape (N,)
            Voltages [V], held over the step.
        slipping, direction : ndarray, shape (N,)
            Modes of the previous step (bool; ``sign(s_i)`` or 0).
        h : float
            Step [s].

        Returns
        -------
        StepOutput
        """
        out = self._rolling_step(z, E, h) if slipping.tobytes() == self._rolling_key else None
        if out is None:
            out = self.step_in_modes(z, E, slipping, direction, h)
        return self.ground(out)

    def step_in_modes(self, z, E, slipping, direction, h: float) -> StepOutput:
        """:meth:`step` through the full :class:`ContactMode` dynamics of ``y = (v, w)``, then the
        projection (any modes; :meth:`step` takes a shorter way while every wheel rolls)."""
        y = z[VELOCITIES]
        s0 = self.Sy @ y
        mode, direction, T0 = self.modes(z, E, slipping, direction)
        u = mode.forcing(E, self.kinetic_N * direction)
        y1 = mode.rates(y, u)
        ye = y + h * y1
        y2 = mode.rates(ye, u)
        k = 0.5 * h
        x, yw, phi = z[POSE].tolist()
        a0, a1, a2 = _pose_rate(phi, y)
        b0, b1, b2 = _pose_rate(phi + h * a2, ye)
        y = y + k * (y1 + y2)
        slipping, power = mode.slipping, self._no_power
        if mode.any_slipping:
            s1 = self.Sy @ y
            power = np.where(slipping, self.kinetic_N * direction * 0.5 * (s0 + s1), 0.0)
            slipping = slipping & (s1 * direction > 0.0)
            direction = np.where(slipping, direction, 0.0)
            y = y + self.contact_mode(slipping).Pi @ (self.Sy @ y)
        else:
            y = y + mode.Pi @ (self.Sy @ y)
        z_new = np.concatenate([(x + k * (a0 + b0), yw + k * (a1 + b1), phi + k * (a2 + b2)), y])
        return StepOutput(z_new, slipping, direction, T0, s0, mode.slipping, power, mode.any_slipping)


    def _rolling_step(self, z, E, h: float) -> StepOutput | None:
        """:meth:`step` when every wheel rolls and keeps rolling (:class:`RollingMode`); ``None``
        when some wheel needs more than ``mu m g / N`` at the start (then the modes change)."""
        N, red = self.wheel_count, self._reduced
        s0 = self.Sy @ z[VELOCITIES]
        e = red.EQ @ E
        v = z[TWIST]
        a = red.Q @ v
        om = float(v[2])
        T0 = e[3:] + a[6:6 + N] + om * a[6 + N:]
        if self._transfer:
            self._loads_of(T0)
        if self.slip and max(self._use(T0)) > 1.0:
            return None
        u = e[:3]
        v1 = u + a[:3] + om * a[3:6]
        ve = v + h * v1
        a2 = red.QV @ ve
        v2 = u + a2[:3] + float(ve[2]) * a2[3:]
        v_new = v + (0.5 * h) * (v1 + v2)
        x, yw, phi = z[POSE].tolist()
        p1, p2 = _pose_rate(phi, v), _pose_rate(phi + h * om, ve)
        k = 0.5 * h
        pose = (x + k * (p1[0] + p2[0]), yw + k * (p1[1] + p2[1]), phi + k * (p1[2] + p2[2]))
        z_new = np.concatenate([pose, v_new, red.body_to_wheel @ v_new])
        return StepOutput(z_new, self.rolling.slipping, self._no_power, T0, s0, self.rolling.slipping,
                          self._no_power, False)


def _pose_rate(phi: float, y) -> tuple:
    """World pose rate ``R(phi) v_body`` (3 floats) from ``y = (v_body, ...)``."""
    vx, vy, om = y[:Y_OMEGA + 1].tolist()
    c, s = math.cos(phi), math.sin(phi)
    return (c * vx - s * vy, s * vx + c * vy, om)
