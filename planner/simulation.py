"""Closed-loop simulation: the paper's controller (Figures 3-4) on the robot, with saturation and wheel slip.

The controller (Section 2.2)
----------------------------
Every control period ``dt`` (1 kHz by default) the controller, as in Figures 3 and 4:

1. compares the commanded pose ``p_ref(t)`` with the measured pose ``p_meas`` (machine vision;
   optionally delayed and noisy, :class:`SimulationSettings`) and runs an independent PI loop
   per world axis ``x, y, phi`` ("PID with zero D"):
   ``v_cmd = v_ref(t) + K_p,pose (p_ref - p_meas) + K_i,pose * integral(p_ref - p_meas)``
   -- the plan's world velocity ``v_ref`` is the feed-forward;
2. inverse kinematics: ``w_cmd = (B^T / r) R(phi_meas)^T v_cmd`` (eq. 4-5);
3. a PI loop per wheel on the wheel speed (encoders, exact):
   ``E = E_ff + K_p,w (w_cmd - w) + K_i,w * integral(w_cmd - w)``, ``E_ff`` the optional
   feed-forward voltage (:attr:`ControllerGains.voltage_feedforward`, off by default: the
   paper's Figure 3 has none);
4. saturation ``|E_i| <= e`` with clamping anti-windup: a wheel integrator stops integrating
   while its voltage is saturated in the direction its error pushes; the pose integrators stop
   while any wheel is saturated.

The plant integrates the *body* and the *wheels* separately (forward kinematics of the actual
motion, not of the wheel speeds), so that a wheel can slip.

The slip model
--------------
The simplest faithful form of the slip model of Williams et al. (2002), cited in Section 2.1:
Coulomb friction along each wheel's driving direction, none across it (the rollers). State:
world pose ``p`` (3), body-frame velocity ``v`` (3), wheel speeds ``w`` (3).

* slip velocity of wheel ``i``: ``s_i = r w_i - (B^T v)_i`` [m/s] (zero when it rolls, eq. 4);
* body (eq. 8 in the body frame): ``M (dv/dt + phidot S v) = B T``;
* wheel ``i`` reflected to the wheel axis (eq. 10-12, 19):
  ``J_w dw_i/dt = n k_lr k_M (E_i - k_E n w_i) - c_w w_i - r T_i``, with
  ``J_w = J_m n^2 + J_L`` and ``c_w = c_m n^2 + c_L``;
* a rolling ("stuck") wheel transmits whatever traction keeps ``ds_i/dt = 0``: with
  ``ds/dt = b - A T``, ``A = (r^2/J_w) I + B^T M^-1 B`` and
  ``b = (r/J_w) tau_w + phidot B^T S v``, the stuck set ``K`` solves
  ``A_KK T_K = b_K - A_KF T_F``;
* if that needs ``|T_i| > mu m g / 3`` (eq. 30) the wheel slips and transmits the kinetic
  friction force ``T_i = mu_k m g / 3 * sign(s_i)`` (``mu_k = mu`` unless given); it sticks
  again when ``s_i`` returns through zero.

With every wheel rolling the body velocity is ``r B^-T w`` at all times and these equations
reduce exactly to the EOM (20) of :meth:`planner.model.Robot.f` (tested). The power
``T_i s_i >= 0`` is dissipated at the contact: its integral is the slip energy of each wheel.

Integration: fixed step, Heun's method (RK2) with the contact modes held over a step, then a
momentum-consistent projection that puts the rolling wheels back on ``s_i = 0``. Everything is
deterministic; noise comes from a seeded generator.

Default gains (the paper's are not printed)
-------------------------------------------
Chosen by a stated criterion from the robot's own model (:meth:`ControllerGains.design`):

* wheel loop: the PI loop on the *translational* mode of (20) (modal inertia ``k1 - k2``,
  the heavier one: planar translation at ``phidot = 0``) has the closed-loop characteristic
  polynomial ``s^2 + 2 zeta w_n s + w_n^2`` with ``w_n = 60 rad/s`` (about 9 times the
  open-loop pole ``(k3 + k_lr k_M k_E)/(k1 - k2) = 6.7 rad/s``) and ``zeta = 2.5``: the
  smallest damping (in steps of 0.5) for which the whole cascade's step response overshoots
  by less than 5 % (4.9 %; :func:`translational_response`). A step of commanded acceleration
  then overshoots by less than 5 %, so a plan that keeps 5 % of the no-slip cone in reserve
  does not slip through its own controller (``zeta = 1`` overshoots by 18 %). For Table I:
  ``K_p,w = 8.92 V s/rad``, ``K_i,w = 109 V/rad`` (closed-loop poles 13 and 275 rad/s; the
  rotational mode ``k1 + 2 k2``: 12 and 874 rad/s);
* pose loop: with an ideal velocity loop each axis is ``s^2 + K_p s + K_i``; critically
  damped at one tenth of the wheel-loop bandwidth, ``w_p = 6 rad/s``: ``K_p = 12 1/s``,
  ``K_i = 36 1/s^2`` on ``x``, ``y`` and ``phi``.

Override any of them in the robot file's ``controller:`` section (:data:`CONTROLLER_KEYS`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .baselines import Samples
from .errors import InfeasibleProblem, PlannerError, ProblemFileError
from .model import Robot, rotation

#: Keys accepted in a robot file's ``controller:`` section, with their meaning.
CONTROLLER_KEYS = {
    "wheel_bandwidth": "w_n of the wheel PI loop's translational mode [rad/s] (default 60)",
    "wheel_damping": "zeta of the wheel PI loop's translational mode (default 2.5)",
    "pose_bandwidth": "w_n of each pose PI loop with an ideal velocity loop [rad/s] (default 6)",
    "pose_damping": "zeta of each pose PI loop (default 1)",
    "wheel_kp": "wheel loop proportional gain [V s/rad] (overrides the design)",
    "wheel_ki": "wheel loop integral gain [V/rad] (overrides the design)",
    "pose_kp": "pose loop proportional gain [1/s], one value or [x, y, phi] (overrides the design)",
    "pose_ki": "pose loop integral gain [1/s^2], one value or [x, y, phi] (overrides the design)",
    "voltage_feedforward": "weight of the feed-forward voltage, 0 (off, default) to 1",
}


class SimulationError(PlannerError):
    """A simulation cannot be set up (bad reference, settings or controller section)."""

    exit_code = 2


# ------------------------------------------------------------------------------ gains


def _triple(value, name: str) -> tuple:
    if isinstance(value, (int, float)):
        return (float(value),) * 3
    vals = tuple(float(v) for v in value)
    if len(vals) != 3:
        raise SimulationError(f"{name} needs one value or three [x, y, phi], got {len(vals)}")
    return vals


@dataclasses.dataclass(frozen=True)
class ControllerGains:
    """Gains of the controller of Figures 3-4.

    Attributes
    ----------
    wheel_kp_V_s_rad : float
        Wheel-speed loop proportional gain [V/(rad/s)].
    wheel_ki_V_rad : float
        Wheel-speed loop integral gain [V/rad].
    pose_kp_1_s : tuple of 3 float
        Pose loop proportional gains on ``x, y, phi`` [1/s] (velocity per pose error).
    pose_ki_1_s2 : tuple of 3 float
        Pose loop integral gains on ``x, y, phi`` [1/s^2].
    voltage_feedforward : float
        Weight (0..1) of the feed-forward voltage added before saturation: the plan's own held
        voltages when it carries them (``times_s``/``voltages_V``), else the inverse dynamics
        (20) of the reference. 0 (the paper's controller) by default.
    """

    wheel_kp_V_s_rad: float
    wheel_ki_V_rad: float
    pose_kp_1_s: tuple
    pose_ki_1_s2: tuple
    voltage_feedforward: float = 0.0

    def __post_init__(self):
        vals = [self.wheel_kp_V_s_rad, self.wheel_ki_V_rad, *self.pose_kp_1_s, *self.pose_ki_1_s2]
        if len(self.pose_kp_1_s) != 3 or len(self.pose_ki_1_s2) != 3:
            raise SimulationError("pose gains need three values (x, y, phi)")
        if not all(math.isfinite(v) and v >= 0 for v in vals):
            raise SimulationError(f"controller gains must be finite and >= 0, got {vals}")
        if not 0.0 <= self.voltage_feedforward <= 1.0:
            raise SimulationError(f"voltage_feedforward must be in [0, 1], got {self.voltage_feedforward}")

    @classmethod
    def design(cls, robot: Robot, wheel_bandwidth_rad_s: float = 60.0, wheel_damping: float = 2.5,
               pose_bandwidth_rad_s: float = 6.0, pose_damping: float = 1.0,
               voltage_feedforward: float = 0.0) -> "ControllerGains":
        """Gains by pole placement (the documented default criterion).

        The wheel PI loop on the translational mode of (20), ``(k1 - k2) wdot = (k_lr k_M / n) E
        - (k3 + k_lr k_M k_E) w``, gets the characteristic polynomial
        ``s^2 + 2 zeta w_n s + w_n^2``; each pose loop, with an ideal velocity loop
        (``pdot = v_cmd``), gets ``s^2 + 2 zeta_p w_p s + w_p^2``.

        Parameters
        ----------
        robot : Robot
        wheel_bandwidth_rad_s, wheel_damping : float
            ``w_n`` [rad/s] and ``zeta`` of the wheel loop.
        pose_bandwidth_rad_s, pose_damping : float
            ``w_p`` [rad/s] and ``zeta_p`` of the pose loops.
        voltage_feedforward : float
            See the attribute.

        Raises
        ------
        SimulationError
            When the requested wheel loop needs a negative proportional gain (slower than the
            open-loop pole).
        """
        g = robot.k_lr * robot.torque_constant_N_m_A / robot.gear_ratio  # [N m / V] at the motor, per rad/s of wheel
        inertia = robot.k1 - robot.k2
        damping = robot.k3 + robot.k_lr * robot.torque_constant_N_m_A * robot.back_emf_V_s_rad
        kp = (2.0 * wheel_damping * wheel_bandwidth_rad_s * inertia - damping) / g
        ki = wheel_bandwidth_rad_s**2 * inertia / g
        if kp < 0 or ki <= 0:
            raise SimulationError(f"a wheel loop of {wheel_bandwidth_rad_s} rad/s, damping {wheel_damping} "
                                  f"is slower than the open-loop pole {damping / inertia:.3g} rad/s")
        pkp = 2.0 * pose_damping * pose_bandwidth_rad_s
        pki = pose_bandwidth_rad_s**2
        return cls(float(kp), float(ki), (pkp,) * 3, (pki,) * 3, float(voltage_feedforward))

    @classmethod
    def from_mapping(cls, robot: Robot, mapping: dict | None, path: str = "") -> "ControllerGains":
        """Gains from a robot file's ``controller:`` section (``None``: the defaults).

        Design parameters (``wheel_bandwidth``, ...) feed :meth:`design`; explicit gains
        (``wheel_kp``, ...) override the designed ones. Keys: :data:`CONTROLLER_KEYS`.

        Raises
        ------
        ProblemFileError
            On an unknown key or a value of the wrong shape (naming ``path``).
        """
        m = dict(mapping or {})
        for key in m:
            if key not in CONTROLLER_KEYS:
                raise ProblemFileError(path, f"controller.{key}",
                                       f"unknown key; allowed keys: {', '.join(CONTROLLER_KEYS)}")
        scalar = ["wheel_bandwidth", "wheel_damping", "pose_bandwidth", "pose_damping", "wheel_kp",
                  "wheel_ki", "voltage_feedforward"]
        for key in scalar:
            if key in m and not isinstance(m[key], (int, float)):
                raise ProblemFileError(path, f"controller.{key}", f"expected one number, got {m[key]!r}")
        try:
            base = cls.design(robot, m.get("wheel_bandwidth", 60.0), m.get("wheel_damping", 2.5),
                              m.get("pose_bandwidth", 6.0), m.get("pose_damping", 1.0),
                              m.get("voltage_feedforward", 0.0))
            return dataclasses.replace(
                base,
                wheel_kp_V_s_rad=float(m.get("wheel_kp", base.wheel_kp_V_s_rad)),
                wheel_ki_V_rad=float(m.get("wheel_ki", base.wheel_ki_V_rad)),
                pose_kp_1_s=_triple(m["pose_kp"], "pose_kp") if "pose_kp" in m else base.pose_kp_1_s,
                pose_ki_1_s2=_triple(m["pose_ki"], "pose_ki") if "pose_ki" in m else base.pose_ki_1_s2)
        except SimulationError as exc:
            raise ProblemFileError(path, "controller", str(exc)) from None

    @classmethod
    def for_problem(cls, problem) -> "ControllerGains":
        """Gains of a problem's robot file (its ``controller:`` section, else the defaults)."""
        if not problem.robot_path:
            return cls.design(problem.robot)
        from .problem import load_robot_file

        spec = load_robot_file(problem.robot_path)
        return cls.from_mapping(problem.robot, spec.controller, problem.robot_path)

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        d = dataclasses.asdict(self)
        d["pose_kp_1_s"] = list(self.pose_kp_1_s)
        d["pose_ki_1_s2"] = list(self.pose_ki_1_s2)
        return d


# --------------------------------------------------------------------------- settings


@dataclasses.dataclass(frozen=True)
class SimulationSettings:
    """How to simulate (all defaults: the ideal machine vision of the paper's simulation).

    Attributes
    ----------
    rate_hz : float
        Control (and integration) rate [Hz]; the controller holds its voltages for ``1/rate_hz``.
    substeps : int
        Plant integration steps per control period.
    settle_s : float
        Time simulated after the reference ends [s]; the reference then goes on at its final
        velocity (a rest-to-rest motion holds its final pose).
    slip : bool
        Model wheel slip (``False``: every wheel rolls, whatever traction that needs).
    kinetic_friction : float or None
        ``mu_k`` of a slipping wheel; ``None``: the robot's ``mu``.
    pose_delay_s : float
        Delay of the pose feedback [s] (rounded to whole control periods).
    pose_noise_std : tuple of 3 float
        Standard deviation of white noise on the measured ``x [m], y [m], phi [rad]``.
    seed : int
        Seed of the noise generator.
    """

    rate_hz: float = 1000.0
    substeps: int = 1
    settle_s: float = 0.5
    slip: bool = True
    kinetic_friction: float | None = None
    pose_delay_s: float = 0.0
    pose_noise_std: tuple = (0.0, 0.0, 0.0)
    seed: int = 0

    def __post_init__(self):
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise SimulationError(f"rate_hz must be > 0, got {self.rate_hz}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise SimulationError(f"substeps must be an integer >= 1, got {self.substeps}")
        if not (self.settle_s >= 0 and self.pose_delay_s >= 0):
            raise SimulationError("settle_s and pose_delay_s must be >= 0")
        if self.kinetic_friction is not None and not self.kinetic_friction >= 0:
            raise SimulationError(f"kinetic_friction must be >= 0, got {self.kinetic_friction}")
        if len(self.pose_noise_std) != 3 or not all(s >= 0 for s in self.pose_noise_std):
            raise SimulationError("pose_noise_std needs three values >= 0")


# ------------------------------------------------------------------------- reference


@dataclasses.dataclass(frozen=True)
class CircleReference:
    """The circle of Section 2.3, eq. (24): ``p(t) = c + R (cos(rate t), sin(rate t))``, constant heading.

    Attributes
    ----------
    center_m : tuple of 2 float
    radius_m : float
    rate_rad_s : float
        Angular rate of the radius [rad/s] (sign: direction).
    phi_rad : float
        Constant heading [rad].
    revolutions : float
    """

    center_m: tuple
    radius_m: float
    rate_rad_s: float
    phi_rad: float = 0.0
    revolutions: float = 1.0
    kind: str = "circle"

    @classmethod
    def from_problem(cls, reference) -> "CircleReference":
        """From a :class:`planner.problem.Reference`."""
        if reference.kind != "circle":
            raise SimulationError(f"unknown reference kind {reference.kind!r}")
        if reference.rate_rad_s == 0:
            raise SimulationError("a circle reference needs a nonzero rate")
        return cls(tuple(reference.center), float(reference.radius_m), float(reference.rate_rad_s),
                   float(reference.phi_rad), float(reference.revolutions))

    @property
    def duration_s(self) -> float:
        """Time of the requested revolutions [s]."""
        return 2.0 * math.pi * self.revolutions / abs(self.rate_rad_s)

    def sample(self, t) -> Samples:
        """World samples at ``t`` [s] (clipped to ``[0, duration_s]``)."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        R, w = self.radius_m, self.rate_rad_s
        c, s = np.cos(w * t), np.sin(w * t)
        z = np.zeros_like(t)
        pose = np.column_stack([self.center_m[0] + R * c, self.center_m[1] + R * s, z + self.phi_rad])
        vel = np.column_stack([-R * w * s, R * w * c, z])
        acc = np.column_stack([-R * w * w * c, -R * w * w * s, z])
        # held at the end: zero velocity after the last revolution (the reference stops there)
        return Samples(t, pose, vel, acc)


def translational_response(robot: Robot, gains: ControllerGains, s):
    """Closed-loop transfer ``G(s)`` from commanded to actual position of one translational axis.

    The linear model of the cascade at ``phidot = 0`` without saturation, slip or delay: the
    wheel loop on the translational mode ``(k1 - k2) wdot = (k_lr k_M/n) E - (k3 + k_lr k_M k_E) w``
    gives ``H = b K/(s + a + b K)``, ``K = K_p,w + K_i,w/s``; the pose loop with velocity
    feed-forward gives ``G = H (s + C)/(s + H C)``, ``C = K_p + K_i/s``. ``|G(j w)| - 1`` is the
    relative radial error of a circle tracked at ``w`` rad/s in steady state.

    Parameters
    ----------
    robot : Robot
    gains : ControllerGains
        (Voltage feed-forward is ignored: the model is the paper's controller.)
    s : complex or ndarray of complex
        Laplace variable [1/s].

    Returns
    -------
    complex or ndarray of complex
    """
    g = robot.k_lr * robot.torque_constant_N_m_A
    J = robot.k1 - robot.k2
    a, b = (robot.k3 + g * robot.back_emf_V_s_rad) / J, g / (robot.gear_ratio * J)
    s = np.asarray(s, complex)
    K = gains.wheel_kp_V_s_rad + gains.wheel_ki_V_rad / s
    H = b * K / (s + a + b * K)
    C = gains.pose_kp_1_s[0] + gains.pose_ki_1_s2[0] / s
    return H * (s + C) / (s + H * C)


# ----------------------------------------------------------------------------- plant


@dataclasses.dataclass(frozen=True)
class StepOutput:
    """One plant step of :meth:`SlipPlant.step`.

    Attributes
    ----------
    pose, v_body, w : 3-tuples of float
        The new state: world pose, body velocity, wheel speeds.
    slipping, direction : 3-tuples
        Contact modes for the next step (a slipping wheel whose ``s_i`` crossed zero rolls again).
    traction_N : 3-tuple of float
        Traction at the start of the step [N].
    slip_velocity_m_s : 3-tuple of float
        Slip velocity at the start of the step.
    slipped : 3-tuple of bool
        Wheels in kinetic friction during the step.
    slip_power_W : 3-tuple of float
        Mean power dissipated by each slipping wheel over the step.
    """

    pose: tuple
    v_body: tuple
    w: tuple
    slipping: tuple
    direction: tuple
    traction_N: tuple
    slip_velocity_m_s: tuple
    slipped: tuple
    slip_power_W: tuple


class SlipPlant:
    """The robot with wheel slip (module docstring): body velocity and wheel speeds apart.

    The per-step arithmetic works on Python floats (3-vectors as tuples): a closed loop is
    sequential, and for 3-vectors plain floats are several times faster than NumPy calls.

    Parameters
    ----------
    robot : Robot
    kinetic_friction : float or None
        ``mu_k`` [-] of a slipping wheel (``None``: ``robot.friction``).
    slip : bool
        ``False``: every wheel always rolls (the EOM (20), whatever the traction).
    """

    def __init__(self, robot: Robot, kinetic_friction: float | None = None, slip: bool = True):
        self.robot = robot
        n = robot.gear_ratio
        self.r = robot.wheel_radius_m
        #: wheel + rotor inertia reflected to the wheel axis, ``J_m n^2 + J_L`` [kg m^2]
        self.Jw = robot.motor_inertia_kg_m2 * n**2 + robot.wheel_inertia_kg_m2
        #: damping at the wheel axis, ``c_m n^2 + c_L`` [N m s]
        self.cw = robot.motor_damping_N_m_s * n**2 + robot.wheel_damping_N_m_s
        self.gE = n * robot.k_lr * robot.torque_constant_N_m_A          # [N m / V] at the wheel
        self.kEn = robot.back_emf_V_s_rad * n                             # [V s / rad] of wheel speed
        self.BT = robot.B.T.copy()
        self.Minv_B = np.linalg.inv(robot.mass_matrix) @ robot.B
        #: ``A = (r^2/J_w) I + B^T M^-1 B``: ``ds/dt = b - A T``
        self.A = (self.r**2 / self.Jw) * np.eye(3) + self.BT @ self.Minv_B
        self.A_inv = np.linalg.inv(self.A)
        self.static_N = robot.traction_limit_N
        mu_k = robot.friction if kinetic_friction is None else float(kinetic_friction)
        self.kinetic_N = mu_k * robot.mass_kg * robot.gravity_m_s2 / 3.0
        self.slip = bool(slip)
        self._BT = tuple(map(tuple, self.BT.tolist()))
        self._MB = tuple(map(tuple, self.Minv_B.tolist()))
        self._Ai = tuple(map(tuple, self.A_inv.tolist()))
        self._A = tuple(map(tuple, self.A.tolist()))

    # -- pieces of the model (NumPy, for inspection and tests)
    def slip_velocity(self, v_body, w):
        """Slip velocities ``s = r w - B^T v`` [m/s], shape (..., 3)."""
        return self.r * np.asarray(w, float) - np.asarray(v_body, float) @ self.BT.T

    def state_derivative(self, state, E):
        """``state_dot`` for the model's 6-state ``(x, y, phi, w1, w2, w3)`` with every wheel rolling.

        The body velocity is ``r B^-T w`` (no slip). Compare with :meth:`Robot.f`.

        Parameters
        ----------
        state : array_like, shape (6,)
        E : array_like, shape (3,)
            Voltages [V].

        Returns
        -------
        state_dot : ndarray, shape (6,)
        v_dot : ndarray, shape (3,)
            ``d/dt v_body`` from the body equation (equal to ``r B^-T w_dot`` when rolling).
        T : ndarray, shape (3,)
            Traction [N] of the stick system.
        """
        state = np.asarray(state, float)
        v = tuple(self.robot.body_velocity(state[3:]).tolist())
        w = tuple(state[3:].tolist())
        posed, vd, wd, T = self.derivative(float(state[2]), v, w, tuple(np.asarray(E, float).tolist()),
                                           (False,) * 3, (0.0,) * 3)
        return np.array(posed + wd), np.array(vd), np.array(T)

    # -- the fast scalar core
    def _tau(self, w, E):
        gE, kEn, cw = self.gE, self.kEn, self.cw
        return (gE * (E[0] - kEn * w[0]) - cw * w[0], gE * (E[1] - kEn * w[1]) - cw * w[1],
                gE * (E[2] - kEn * w[2]) - cw * w[2])

    def contact(self, v, w, E, slipping, direction):
        """Traction [N] (3-tuple) in given contact modes.

        Parameters
        ----------
        v, w, E : 3-tuples of float
            Body velocity, wheel speeds [rad/s], voltages [V].
        slipping : 3-tuple of bool
            Wheels in kinetic friction.
        direction : 3-tuple of float
            ``sign(s_i)`` of the slipping wheels.

        Returns
        -------
        T : 3-tuple of float
        tau : 3-tuple of float
            Motor torque minus damping at each wheel axis [N m].
        """
        tau = self._tau(w, E)
        q = self.r / self.Jw
        pd, s0, s1 = v[2], -v[1], v[0]
        BT = self._BT
        b0 = q * tau[0] + pd * (BT[0][0] * s0 + BT[0][1] * s1)
        b1 = q * tau[1] + pd * (BT[1][0] * s0 + BT[1][1] * s1)
        b2 = q * tau[2] + pd * (BT[2][0] * s0 + BT[2][1] * s1)
        if not (slipping[0] or slipping[1] or slipping[2]):
            Ai = self._Ai
            return ((Ai[0][0] * b0 + Ai[0][1] * b1 + Ai[0][2] * b2,
                     Ai[1][0] * b0 + Ai[1][1] * b1 + Ai[1][2] * b2,
                     Ai[2][0] * b0 + Ai[2][1] * b1 + Ai[2][2] * b2), tau)
        fk = self.kinetic_N
        T = [fk * direction[i] if slipping[i] else 0.0 for i in range(3)]
        A = self._A
        rhs = [b0, b1, b2]
        K = [i for i in range(3) if not slipping[i]]
        for i in K:
            rhs[i] -= sum(A[i][j] * T[j] for j in range(3) if slipping[j])
        self._solve_sub(K, rhs, T)
        return tuple(T), tau

    def _solve_sub(self, K, rhs, out):
        """Solve ``A_KK x = rhs_K`` into ``out[K]`` (K has 0, 1 or 2 indices here)."""
        A = self._A
        if len(K) == 1:
            i = K[0]
            out[i] = rhs[i] / A[i][i]
        elif len(K) == 2:
            i, j = K
            det = A[i][i] * A[j][j] - A[i][j] * A[j][i]
            out[i] = (A[j][j] * rhs[i] - A[i][j] * rhs[j]) / det
            out[j] = (A[i][i] * rhs[j] - A[j][i] * rhs[i]) / det
        elif len(K) == 3:
            Ai = self._Ai
            out[:] = [Ai[m][0] * rhs[0] + Ai[m][1] * rhs[1] + Ai[m][2] * rhs[2] for m in range(3)]

    def modes(self, v, w, E, slipping, direction):
        """Contact modes at a state: which wheels slip and their friction directions.

        Wheels slipping keep slipping; of the rolling ones, the wheel that needs the largest
        traction beyond ``mu m g / 3`` starts to slip (in the direction of the traction it
        needed), and the stick system is solved again, until the rolling wheels' tractions fit.

        Returns
        -------
        slipping : 3-tuple of bool
        direction : 3-tuple of float
        T : 3-tuple of float
            Traction [N] in those modes.
        """
        while True:
            T, _ = self.contact(v, w, E, slipping, direction)
            if not self.slip:
                return slipping, direction, T
            over = [(-math.inf if slipping[i] else abs(T[i]) - self.static_N) for i in range(3)]
            i = max(range(3), key=over.__getitem__)
            if over[i] <= 0:
                return slipping, direction, T
            slipping = tuple(True if j == i else slipping[j] for j in range(3))
            direction = tuple((1.0 if T[i] > 0 else -1.0) if j == i else direction[j] for j in range(3))

    def derivative(self, phi, v, w, E, slipping, direction):
        """Time derivatives in given modes.

        Returns
        -------
        pose_dot, v_dot, w_dot, T : 3-tuples of float
        """
        T, tau = self.contact(v, w, E, slipping, direction)
        r, Jw, MB = self.r, self.Jw, self._MB
        wd = ((tau[0] - r * T[0]) / Jw, (tau[1] - r * T[1]) / Jw, (tau[2] - r * T[2]) / Jw)
        pd = v[2]
        vd = (MB[0][0] * T[0] + MB[0][1] * T[1] + MB[0][2] * T[2] + pd * v[1],
              MB[1][0] * T[0] + MB[1][1] * T[1] + MB[1][2] * T[2] - pd * v[0],
              MB[2][0] * T[0] + MB[2][1] * T[1] + MB[2][2] * T[2])
        c, s = math.cos(phi), math.sin(phi)
        return (c * v[0] - s * v[1], s * v[0] + c * v[1], pd), vd, wd, T

    def _slip(self, v, w):
        r, BT = self.r, self._BT
        return (r * w[0] - (BT[0][0] * v[0] + BT[0][1] * v[1] + BT[0][2] * v[2]),
                r * w[1] - (BT[1][0] * v[0] + BT[1][1] * v[1] + BT[1][2] * v[2]),
                r * w[2] - (BT[2][0] * v[0] + BT[2][1] * v[1] + BT[2][2] * v[2]))

    def project(self, v, w, rolling):
        """Put the rolling wheels back on ``s_i = 0`` by the least (kinetic-energy-weighted) contact impulse.

        The impulse ``P`` changes ``v`` by ``M^-1 B P`` and ``w`` by ``-r P / J_w``, hence ``s`` by
        ``-A P``: ``P_K = A_KK^-1 s_K`` on the rolling set ``K``.
        """
        s = self._slip(v, w)
        if rolling[0] and rolling[1] and rolling[2]:
            Ai = self._Ai
            P = (Ai[0][0] * s[0] + Ai[0][1] * s[1] + Ai[0][2] * s[2],
                 Ai[1][0] * s[0] + Ai[1][1] * s[1] + Ai[1][2] * s[2],
                 Ai[2][0] * s[0] + Ai[2][1] * s[1] + Ai[2][2] * s[2])
        elif not (rolling[0] or rolling[1] or rolling[2]):
            return v, w
        else:
            Pl = [0.0, 0.0, 0.0]
            self._solve_sub([i for i in range(3) if rolling[i]], list(s), Pl)
            P = tuple(Pl)
        MB, q = self._MB, self.r / self.Jw
        v = (v[0] + MB[0][0] * P[0] + MB[0][1] * P[1] + MB[0][2] * P[2],
             v[1] + MB[1][0] * P[0] + MB[1][1] * P[1] + MB[1][2] * P[2],
             v[2] + MB[2][0] * P[0] + MB[2][1] * P[1] + MB[2][2] * P[2])
        return v, (w[0] - q * P[0], w[1] - q * P[1], w[2] - q * P[2])

    def step(self, pose, v, w, E, slipping, direction, h):
        """One Heun (RK2) step of length ``h`` [s] with the contact modes found at its start.

        Parameters
        ----------
        pose, v, w, E : 3-tuples of float
            World pose, body velocity, wheel speeds [rad/s], voltages [V].
        slipping, direction : 3-tuples
            Modes of the previous step.
        h : float
            Step [s].

        Returns
        -------
        StepOutput
        """
        s0 = self._slip(v, w)
        slipping, direction, T0 = self.modes(v, w, E, slipping, direction)
        p1, v1, w1, _ = self.derivative(pose[2], v, w, E, slipping, direction)
        ve = (v[0] + h * v1[0], v[1] + h * v1[1], v[2] + h * v1[2])
        we = (w[0] + h * w1[0], w[1] + h * w1[1], w[2] + h * w1[2])
        p2, v2, w2, _ = self.derivative(pose[2] + h * p1[2], ve, we, E, slipping, direction)
        k = 0.5 * h
        pose = (pose[0] + k * (p1[0] + p2[0]), pose[1] + k * (p1[1] + p2[1]), pose[2] + k * (p1[2] + p2[2]))
        v = (v[0] + k * (v1[0] + v2[0]), v[1] + k * (v1[1] + v2[1]), v[2] + k * (v1[2] + v2[2]))
        w = (w[0] + k * (w1[0] + w2[0]), w[1] + k * (w1[1] + w2[1]), w[2] + k * (w1[2] + w2[2]))
        used = slipping
        power = (0.0, 0.0, 0.0)
        if slipping[0] or slipping[1] or slipping[2]:
            s1 = self._slip(v, w)
            fk = self.kinetic_N
            power = tuple(fk * direction[i] * 0.5 * (s0[i] + s1[i]) if slipping[i] else 0.0 for i in range(3))
            slipping = tuple(slipping[i] and s1[i] * direction[i] > 0.0 for i in range(3))
            direction = tuple(direction[i] if slipping[i] else 0.0 for i in range(3))
        v, w = self.project(v, w, (not slipping[0], not slipping[1], not slipping[2]))
        return StepOutput(pose, v, w, slipping, direction, T0, s0, used, power)


# ---------------------------------------------------------------------------- result


@dataclasses.dataclass(frozen=True)
class SimulationResult:
    """A closed-loop run: histories and the figures that judge it.

    Histories are sampled at the control instants ``t_s``, shape (n,).

    Attributes
    ----------
    t_s : ndarray, shape (n,)
        Times [s].
    reference_pose : ndarray, shape (n, 3)
        Commanded ``(x [m], y [m], phi [rad])``.
    reference_velocity : ndarray, shape (n, 3)
        Commanded world velocity [m/s, m/s, rad/s].
    pose : ndarray, shape (n, 3)
        Actual pose.
    velocity : ndarray, shape (n, 3)
        Actual world velocity (of the body, not of the wheels).
    wheel_speeds_rad_s : ndarray, shape (n, 3)
    wheel_speed_commands_rad_s : ndarray, shape (n, 3)
        Output of the inverse kinematics.
    voltages_V : ndarray, shape (n, 3)
        Applied (saturated) voltages, held from ``t_s[k]`` to ``t_s[k+1]``.
    saturated : ndarray of bool, shape (n, 3)
        The wheel's PI output exceeded ``e``.
    traction_N : ndarray, shape (n, 3)
        Traction of the ground on each wheel.
    slip_velocity_m_s : ndarray, shape (n, 3)
        ``r w - B^T v``.
    slipping : ndarray of bool, shape (n, 3)
        The wheel was in kinetic friction during the period.
    slip_power_W : ndarray, shape (n, 3)
        Power ``T_i s_i`` dissipated by slipping (mean over the period).
    dt_s : float
        Control period [s].
    reference_duration_s : float
        Duration of the reference; after it the reference holds its final pose.
    gains : ControllerGains
    settings : SimulationSettings
    label : str
    """

    t_s: np.ndarray
    reference_pose: np.ndarray
    reference_velocity: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    wheel_speeds_rad_s: np.ndarray
    wheel_speed_commands_rad_s: np.ndarray
    voltages_V: np.ndarray
    saturated: np.ndarray
    traction_N: np.ndarray
    slip_velocity_m_s: np.ndarray
    slipping: np.ndarray
    slip_power_W: np.ndarray
    dt_s: float
    reference_duration_s: float
    gains: ControllerGains
    settings: SimulationSettings
    voltage_max_V: float
    traction_limit_N: float
    label: str = ""

    @property
    def position_error_m(self) -> np.ndarray:
        """Distance of the actual from the commanded position [m], shape (n,)."""
        d = self.pose[:, :2] - self.reference_pose[:, :2]
        return np.hypot(d[:, 0], d[:, 1])

    @property
    def heading_error_rad(self) -> np.ndarray:
        """Actual minus commanded heading, wrapped to (-pi, pi] [rad], shape (n,)."""
        return _wrap(self.pose[:, 2] - self.reference_pose[:, 2])

    @property
    def tracking_error_rms_m(self) -> float:
        """RMS position error over the whole run [m]."""
        return float(np.sqrt(np.mean(self.position_error_m**2)))

    @property
    def tracking_error_max_m(self) -> float:
        """Largest position error [m]."""
        return float(self.position_error_m.max())

    @property
    def heading_error_max_rad(self) -> float:
        """Largest |heading error| [rad]."""
        return float(np.abs(self.heading_error_rad).max())

    @property
    def final_position_error_m(self) -> float:
        """Position error at the end of the run (after ``settle_s``) [m]."""
        return float(self.position_error_m[-1])

    @property
    def saturation_time_s(self) -> float:
        """Time during which at least one wheel's voltage was saturated [s]."""
        return float(self.saturated.any(axis=1).sum() * self.dt_s)

    @property
    def saturation_time_per_wheel_s(self) -> list:
        """Saturated time of each wheel [s], 3 values."""
        return [float(v) for v in self.saturated.sum(axis=0) * self.dt_s]

    @property
    def slip_time_s(self) -> list:
        """Time each wheel slipped [s], 3 values."""
        return [float(v) for v in self.slipping.sum(axis=0) * self.dt_s]

    @property
    def slip_energy_J(self) -> list:
        """Energy dissipated at each wheel's contact by slipping, ``integral T_i s_i dt`` [J], 3 values."""
        return [float(v) for v in self.slip_power_W.sum(axis=0) * self.dt_s]

    @property
    def max_traction_ratio(self) -> float:
        """Largest ``|T_i| / (mu m g / 3)``."""
        return float(np.abs(self.traction_N).max() / self.traction_limit_N)

    @property
    def max_voltage_ratio(self) -> float:
        """Largest ``|E_i| / e`` applied (1 when saturated)."""
        return float(np.abs(self.voltages_V).max() / self.voltage_max_V)

    @property
    def slipped(self) -> bool:
        """Any wheel slipped at any time."""
        return bool(self.slipping.any())

    def summary(self) -> dict:
        """JSON-ready figures (the ``omniplan simulate --json`` object)."""
        return {
            "label": self.label,
            "duration_s": float(self.t_s[-1]), "reference_duration_s": float(self.reference_duration_s),
            "rate_hz": float(1.0 / self.dt_s),
            "tracking_error_rms_m": self.tracking_error_rms_m,
            "tracking_error_max_m": self.tracking_error_max_m,
            "final_position_error_m": self.final_position_error_m,
            "heading_error_max_rad": self.heading_error_max_rad,
            "saturation_time_s": self.saturation_time_s,
            "saturation_time_per_wheel_s": self.saturation_time_per_wheel_s,
            "slip_time_s": self.slip_time_s,
            "slip_energy_J": self.slip_energy_J,
            "max_voltage_ratio": self.max_voltage_ratio,
            "max_traction_ratio": self.max_traction_ratio,
            "slipped": self.slipped,
            "gains": self.gains.to_dict(),
        }

    def describe(self) -> str:
        """A few human-readable lines."""
        st, se = self.slip_time_s, self.slip_energy_J
        return "\n".join([
            f"{self.label}: simulated {self.t_s[-1]:.3f} s at {1.0 / self.dt_s:.0f} Hz "
            f"(reference {self.reference_duration_s:.3f} s)",
            f"  tracking error: RMS {1e3 * self.tracking_error_rms_m:.2f} mm, "
            f"max {1e3 * self.tracking_error_max_m:.2f} mm, final {1e3 * self.final_position_error_m:.2f} mm; "
            f"heading max {self.heading_error_max_rad:.4f} rad",
            f"  voltage saturation: {self.saturation_time_s:.3f} s (per wheel "
            + ", ".join(f"{v:.3f}" for v in self.saturation_time_per_wheel_s) + " s)",
            "  slip time per wheel: " + ", ".join(f"{v:.3f}" for v in st) + " s; slip energy: "
            + ", ".join(f"{v:.4f}" for v in se) + " J",
            f"  peak traction {self.max_traction_ratio:.3f} of mu m g/3"
            + ("; WHEELS SLIPPED" if self.slipped else "; no slip"),
        ])


# ------------------------------------------------------------------------ simulation


def _wrap(a):
    return (np.asarray(a, float) + np.pi) % (2.0 * np.pi) - np.pi


def _body_reference(robot: Robot, s: Samples):
    """Wheel speeds and accelerations of a world-frame reference (inverse kinematics), shape (n, 3) each."""
    R = rotation(s.pose[:, 2])
    vb = np.einsum("nji,nj->ni", R, s.velocity)
    ab = np.einsum("nji,nj->ni", R, s.acceleration)
    ab = ab - s.velocity[:, 2:3] * np.column_stack([-vb[:, 1], vb[:, 0], np.zeros(len(vb))])
    return robot.wheel_speeds(vb), robot.wheel_speeds(ab)


def _feedforward(robot: Robot, reference, t: np.ndarray, s: Samples) -> np.ndarray:
    """Feed-forward voltages [V], shape (n, 3): the plan's held voltages, else inverse dynamics."""
    times = getattr(reference, "times_s", None)
    volts = getattr(reference, "voltages_V", None)
    if times is not None and volts is not None and len(volts):
        times, volts = np.asarray(times, float), np.asarray(volts, float)
        k = np.clip(np.searchsorted(times, t + 1e-9, side="right") - 1, 0, len(volts) - 1)  # float-noise safe
        E = volts[k].copy()
        after = t >= times[-1]
        if after.any():  # past the plan: the inverse dynamics of the constant-velocity continuation
            w_ref, wd_ref = _body_reference(robot, s)
            E[after] = robot.voltages(w_ref[after], wd_ref[after])
        return E
    w, wd = _body_reference(robot, s)
    return robot.voltages(w, wd)


def simulate(robot: Robot, reference, gains: ControllerGains | None = None,
             settings: SimulationSettings | None = None, initial_state=None,
             label: str = "") -> SimulationResult:
    """Run the closed loop of Figures 3-4 along ``reference``.

    Parameters
    ----------
    robot : Robot
    reference : object
        Anything with ``duration_s`` [s] and ``sample(t) -> Samples`` (world pose, velocity,
        acceleration); a plan with ``times_s``/``voltages_V`` also offers its feed-forward
        voltages. After ``duration_s`` the reference goes on at its final velocity, without
        acceleration (a rest-to-rest motion holds its goal pose).
    gains : ControllerGains, optional
        Default: :meth:`ControllerGains.design` of ``robot``.
    settings : SimulationSettings, optional
    initial_state : array_like, shape (6,), optional
        ``(x, y, phi, w1, w2, w3)``, every wheel rolling; default: the reference's pose and
        velocity at ``t = 0``.
    label : str

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        On a reference without a positive finite duration or with non-finite samples.
    """
    gains = ControllerGains.design(robot) if gains is None else gains
    settings = SimulationSettings() if settings is None else settings
    T_ref = float(getattr(reference, "duration_s", float("nan")))
    if not (math.isfinite(T_ref) and T_ref >= 0):
        raise SimulationError(f"the reference needs a finite duration_s >= 0, got {T_ref!r}")
    dt = 1.0 / settings.rate_hz
    n = int(math.floor((T_ref + settings.settle_s) / dt + 1e-9)) + 1
    t = np.arange(n) * dt
    s = reference.sample(t)
    ref_pose = np.array(s.pose, float)
    ref_vel = np.array(s.velocity, float)
    acc = np.array(s.acceleration, float)
    after = t > T_ref
    if after.any():  # constant-velocity continuation past the end
        end = reference.sample(np.array([T_ref]))
        ref_vel[after] = end.velocity[0]
        ref_pose[after] = end.pose[0] + (t[after] - T_ref)[:, None] * end.velocity[0]
        acc[after] = 0.0
    s = Samples(t, ref_pose, ref_vel, acc)
    if not (np.isfinite(ref_pose).all() and np.isfinite(ref_vel).all()):
        raise SimulationError("the reference has non-finite samples")
    ff = gains.voltage_feedforward
    E_ff = ff * _feedforward(robot, reference, t, s) if ff > 0 else np.zeros((n, 3))

    if initial_state is None:
        pose = ref_pose[0].copy()
        w = robot.wheel_speeds_from_world(pose[2], ref_vel[0])
    else:
        x0 = np.asarray(initial_state, float)
        if x0.shape != (6,) or not np.isfinite(x0).all():
            raise SimulationError(f"initial_state needs 6 finite values, got {initial_state!r}")
        pose, w = x0[:3].copy(), x0[3:].copy()
    v = robot.body_velocity(w)
    kpw, kiw = gains.wheel_kp_V_s_rad, gains.wheel_ki_V_rad
    # bumpless start: the wheel integrators hold the voltage that keeps the initial wheel speeds
    I_w = (1.0 - ff) * robot.voltages(w, np.zeros(3)) / kiw if kiw > 0 else np.zeros(3)

    plant = SlipPlant(robot, settings.kinetic_friction, settings.slip)
    delay = int(round(settings.pose_delay_s / dt))
    rng = np.random.default_rng(settings.seed)
    std = np.asarray(settings.pose_noise_std, float)
    noise = (rng.standard_normal((n, 3)) * std).tolist() if std.any() else None
    e_max = robot.voltage_max_V
    kpx, kpy, kpf = (float(k) for k in gains.pose_kp_1_s)
    kix, kiy, kif = (float(k) for k in gains.pose_ki_1_s2)
    Bw = tuple(map(tuple, robot.body_to_wheel.tolist()))
    h = dt / settings.substeps
    two_pi = 2.0 * math.pi

    RP, RV, EF = ref_pose.tolist(), ref_vel.tolist(), E_ff.tolist()
    P, V, W, WC, U, SAT, TR, SV, SL, PW = ([None] * n for _ in range(10))
    pose, v, w = tuple(pose.tolist()), tuple(v.tolist()), tuple(w.tolist())
    Iw = list(I_w.tolist())
    Ix = Iy = If = 0.0
    slipping, direction = (False,) * 3, (0.0,) * 3
    for k in range(n):
        P[k] = pose
        c, sn = math.cos(pose[2]), math.sin(pose[2])
        V[k] = (c * v[0] - sn * v[1], sn * v[0] + c * v[1], v[2])
        W[k] = w
        # outer pose loop on the (delayed, noisy) measurement: v_cmd = v_ref + Kp e + Ki int(e)
        pm = P[k - delay] if k >= delay else P[0]
        if noise is not None:
            z = noise[k]
            pm = (pm[0] + z[0], pm[1] + z[1], pm[2] + z[2])
        rp, rv = RP[k], RV[k]
        ex, ey = rp[0] - pm[0], rp[1] - pm[1]
        ef = (rp[2] - pm[2] + math.pi) % two_pi - math.pi
        vx = rv[0] + kpx * ex + kix * Ix
        vy = rv[1] + kpy * ey + kiy * Iy
        vf = rv[2] + kpf * ef + kif * If
        # inverse kinematics at the measured heading: w_cmd = (B^T/r) R^T v_cmd
        cm, sm = math.cos(pm[2]), math.sin(pm[2])
        bx, by = cm * vx + sm * vy, -sm * vx + cm * vy
        wc = (Bw[0][0] * bx + Bw[0][1] * by + Bw[0][2] * vf,
              Bw[1][0] * bx + Bw[1][1] * by + Bw[1][2] * vf,
              Bw[2][0] * bx + Bw[2][1] * by + Bw[2][2] * vf)
        WC[k] = wc
        # wheel PI loops, saturation |E| <= e, clamping anti-windup
        ff = EF[k]
        E = [0.0, 0.0, 0.0]
        sat = [False, False, False]
        for i in range(3):
            ew = wc[i] - w[i]
            eu = ff[i] + kpw * ew + kiw * Iw[i]
            if eu > e_max or eu < -e_max:
                sat[i] = True
                E[i] = e_max if eu > 0 else -e_max
                if ew * eu <= 0:
                    Iw[i] += ew * dt
            else:
                E[i] = eu
                Iw[i] += ew * dt
        if not (sat[0] or sat[1] or sat[2]):
            Ix += ex * dt
            Iy += ey * dt
            If += ef * dt
        E = tuple(E)
        U[k], SAT[k] = E, tuple(sat)
        # the plant over one control period
        slipped = [False, False, False]
        power = [0.0, 0.0, 0.0]
        for j in range(settings.substeps):
            out = plant.step(pose, v, w, E, slipping, direction, h)
            pose, v, w, slipping, direction = out.pose, out.v_body, out.w, out.slipping, out.direction
            if j == 0:
                TR[k], SV[k] = out.traction_N, out.slip_velocity_m_s
            for i in range(3):
                slipped[i] = slipped[i] or out.slipped[i]
                power[i] += out.slip_power_W[i] / settings.substeps
        SL[k], PW[k] = tuple(slipped), tuple(power)
        if not (math.isfinite(pose[0] + pose[1] + pose[2]) and math.isfinite(w[0] + w[1] + w[2])):
            raise SimulationError(f"the simulation diverged at t = {t[k]:.4f} s")
    A = np.array
    return SimulationResult(t, ref_pose, ref_vel, A(P), A(V), A(W), A(WC), A(U), A(SAT, bool), A(TR), A(SV),
                            A(SL, bool), A(PW), dt, T_ref, gains, settings, e_max, robot.traction_limit_N, label)


# --------------------------------------------------------------------------- problems


PLAN_KINDS = ("optimal", "cubic", "trapezoid")


def plan_for(problem, plan: str | None = None):
    """The motion to execute for a problem.

    Parameters
    ----------
    problem : planner.problem.Problem
    plan : {"optimal", "cubic", "trapezoid"} or None
        ``None``: the problem's tracking reference if it has one, else its baseline kind.
        ``"optimal"`` runs :func:`planner.solve.solve` (imported only then).

    Returns
    -------
    reference : object
        With ``duration_s`` and ``sample(t)``.
    kind : str
        ``"reference"``, ``"optimal"``, ``"cubic"`` or ``"trapezoid"``.

    Raises
    ------
    InfeasibleProblem
        A tracking problem asked for a plan between boundary states, a trapezoid asked for a
        motion that is not rest to rest, or the planner found no motion.
    SimulationError
        An unknown plan kind.
    """
    from .baselines import Limits, TrapezoidTrajectory
    from .pipeline import baseline_motion, cubic_at_limits
    from .problem import goal_pose_array

    if plan is not None and plan not in PLAN_KINDS:
        raise SimulationError(f"unknown plan {plan!r}; expected one of {', '.join(PLAN_KINDS)}")
    if problem.reference is not None:
        if plan is None:
            return CircleReference.from_problem(problem.reference), "reference"
        if problem.start is None or problem.goal is None:
            raise InfeasibleProblem(f"{problem.name} is a tracking problem (a {problem.reference.kind} reference); "
                                    f"it has no start and goal to plan a {plan} motion between")
    kind = plan or problem.baseline.kind
    if kind == "optimal":
        from .solve import solve

        result = solve(problem)
        if not (math.isfinite(result.duration_s) and len(getattr(result, "t_s", [0.0])) > 0):
            raise InfeasibleProblem(f"{problem.name}: the planner found no motion "
                                    f"(status {getattr(result.status, 'value', result.status)})")
        return result, "optimal"
    if kind == problem.baseline.kind:
        return baseline_motion(problem), kind
    b = problem.baseline
    if kind == "cubic":
        return cubic_at_limits(problem, b.v_max_m_s, b.a_max_m_s2), "cubic"
    if problem.start is None or problem.goal is None:
        raise InfeasibleProblem(f"{problem.name} has no start and goal")
    if any(abs(x) > 0 for x in (*problem.start.velocity, *problem.goal.velocity)):
        raise InfeasibleProblem(f"{problem.name}: the trapezoid baseline is rest to rest, "
                                "but the start or goal velocity is not zero")
    limits = Limits.for_robot(problem.robot)
    v = b.v_max_m_s if b.v_max_m_s is not None else limits.velocity.radius
    a = b.a_max_m_s2 if b.a_max_m_s2 is not None else limits.acceleration.radius
    return TrapezoidTrajectory(np.array(problem.start.pose), goal_pose_array(problem), float(v), float(a)), "trapezoid"


def simulate_problem(problem, plan: str | None = None, gains: ControllerGains | None = None,
                     settings: SimulationSettings | None = None) -> SimulationResult:
    """Execute a problem's motion closed loop (:func:`plan_for`, then :func:`simulate`).

    The gains are the robot file's ``controller:`` section (:meth:`ControllerGains.for_problem`)
    unless given; the robot starts on the motion's initial pose and velocity. A tracking
    reference is simulated over its own duration (``settle_s = 0``) unless ``settings`` say otherwise.

    Returns
    -------
    SimulationResult
        Labelled ``"<problem>: <kind>"``.
    """
    reference, kind = plan_for(problem, plan)
    gains = ControllerGains.for_problem(problem) if gains is None else gains
    if settings is None and kind == "reference":
        settings = SimulationSettings(settle_s=0.0)  # a tracking problem is its reference's duration
    return simulate(problem.robot, reference, gains, settings, label=f"{problem.name}: {kind}")


# -------------------------------------------------------------------------------- CLI


def register_cli(subparsers) -> None:
    """Add ``simulate`` to an ``argparse`` subparsers object (``func=`` the handler).

    ``omniplan simulate PROBLEM.yaml [--plan optimal|cubic|trapezoid] [--json] [--plot DIR]``
    """
    p = subparsers.add_parser("simulate", help="execute a problem's motion with the paper's controller "
                                               "(saturation and wheel slip)")
    p.add_argument("problem", help="problem file (problems/*.yaml)")
    p.add_argument("--plan", choices=list(PLAN_KINDS),
                   help="motion to execute (default: the tracking reference, else the problem's baseline kind)")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--plot", metavar="DIR", help="write commanded-vs-actual PNGs into DIR")
    p.set_defaults(func=cli_simulate)


def cli_simulate(args) -> int:
    """Handler of ``omniplan simulate``: prints the figures; returns 0 whatever it observed.

    Errors (bad file, infeasible plan) are raised as :class:`~planner.errors.PlannerError`.
    """
    import json

    from .problem import load_problem

    problem = load_problem(args.problem)
    result = simulate_problem(problem, args.plan)
    rep = {"problem": problem.name, "plan": result.label.split(": ", 1)[-1], **result.summary()}
    text = result.describe()
    if getattr(args, "plot", None):
        from .sim_plots import write_simulation_plots

        paths = write_simulation_plots(result, args.plot, stem=f"{problem.name}_{rep['plan']}")
        rep["plots"] = [str(p) for p in paths]
        text += "\n  plots: " + ", ".join(str(p) for p in paths)
    if getattr(args, "json", False):
        print(json.dumps(rep))
    else:
        print(text)
    return 0
