"""Gains of the paper's controller (Figures 3-4) and the linear model they are designed on.

Default gains (the paper's are not printed)
-------------------------------------------
Chosen by a stated criterion from the robot's own model (:meth:`ControllerGains.design`):

* wheel loop: every wheel has the same PI loop on its speed. Designed on the *translational*
  mode (:func:`translational_mode`): at ``omega = 0`` a pure translation ``v = (u, 0)`` of the
  rolling robot, seen from one wheel axle, is ``I_t wdot = (n k_M/R) E - D w`` with the modal
  inertia ``I_t = r^2 u^T M_eff u / |J u|^2`` (the motion's kinetic energy over
  ``sum_i w_i^2 / 2``; the heaviest translation direction when it depends on the direction) and
  ``D = c_w + n^2 k_M k_E / R``. For the paper's robot ``I_t = n^2 (k1 - k2)`` of (20) in every
  direction (the heavier mode: planar translation). The loop gets the closed-loop characteristic
  polynomial ``s^2 + 2 zeta w_n s + w_n^2`` with ``w_n = 60 rad/s`` (about 9 times the open-loop
  pole ``D / I_t = 6.7 rad/s`` of Table I) and ``zeta = 2.5``: the smallest damping (in steps
  of 0.5) for which the whole cascade's step response overshoots by less than 5 % (4.9 %;
  :func:`translational_response`). A step of commanded acceleration then overshoots by less
  than 5 %, so a plan that keeps 5 % of the no-slip cone in reserve does not slip through its own
  controller (``zeta = 1`` overshoots by 18 %). For Table I: ``K_p,w = 8.92 V s/rad``,
  ``K_i,w = 109 V/rad`` (closed-loop poles 12.5 and 287 rad/s; the rotational mode
  ``k1 + 2 k2``: 12 and 874 rad/s);
* pose loop: with an ideal velocity loop each axis is ``s^2 + K_p s + K_i``; critically
  damped at one tenth of the wheel-loop bandwidth, ``w_p = 6 rad/s``: ``K_p = 12 1/s``,
  ``K_i = 36 1/s^2`` on ``x``, ``y`` and ``phi``.

Override any of them in the robot file's ``controller:`` section (:data:`CONTROLLER_KEYS`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.errors import ProblemFileError
from planner.robot.model import Robot
from planner.sim.settings import SimulationError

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


@dataclasses.dataclass(frozen=True)
class WheelMode:
    """One wheel's view of a rigid-body mode: ``inertia wdot = gain E - damping w``.

    Attributes
    ----------
    inertia_kg_m2 : float
        Modal inertia at the wheel axle [kg m^2].
    damping_N_m_s : float
        Damping plus back-EMF at the wheel axle ``D`` [N m s].
    gain_N_m_V : float
        Wheel-axle torque per volt ``n k_M / R`` [N m/V].
    """

    inertia_kg_m2: float
    damping_N_m_s: float
    gain_N_m_V: float

    @property
    def pole_rad_s(self) -> float:
        """Open-loop pole ``D / I`` [rad/s]."""
        return self.damping_N_m_s / self.inertia_kg_m2


def translational_mode(robot: Robot) -> WheelMode:
    """The translational mode of the rolling robot at the wheel axle (module docstring).

    ``I_t = max_u r^2 (u^T M_eff u) / |J u|^2`` over pure translations ``u = (cos a, sin a, 0)``:
    the largest generalised eigenvalue of the translational blocks of ``r^2 M_eff`` and ``J^T J``
    (``M_eff`` = :attr:`Robot.effective_mass_matrix`, ``J`` = :attr:`Robot.J`).

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    WheelMode
        For a robot whose translations are isotropic (the paper's) ``I_t = n^2 (k1 - k2)``.
    """
    r = robot.wheel_radius_m
    Mt = r**2 * robot.effective_mass_matrix[:2, :2]
    Gt = (robot.J.T @ robot.J)[:2, :2]
    import scipy.linalg  # only here (0.2 s to import)

    inertia = float(scipy.linalg.eigh(Mt, Gt, eigvals_only=True).max())
    return WheelMode(inertia, float(robot.axle_friction_N_m_s), float(robot.torque_per_volt_N_m_V))


def _triple(value, name: str) -> tuple:
    """A pose gain: one value for ``x, y, phi`` or three."""
    if isinstance(value, (int, float)):
        return (float(value),) * 3
    vals = tuple(float(v) for v in value)
    if len(vals) != 3:
        raise SimulationError(f"{name} needs one value or three [x, y, phi], got {len(vals)}")
    return vals


@dataclasses.dataclass(frozen=True)
class ControllerGains:
    """Gains of the controller of Figures 3-4 (the same wheel loop on each of the N wheels).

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
        (:meth:`Robot.inverse_dynamics`) of the reference. 0 (the paper's controller) by default.
    """

    wheel_kp_V_s_rad: float
    wheel_ki_V_rad: float
    pose_kp_1_s: tuple
    pose_ki_1_s2: tuple
    voltage_feedforward: float = 0.0

    def __post_init__(self):
        if len(self.pose_kp_1_s) != 3 or len(self.pose_ki_1_s2) != 3:
            raise SimulationError("pose gains need three values (x, y, phi)")
        vals = [self.wheel_kp_V_s_rad, self.wheel_ki_V_rad, *self.pose_kp_1_s, *self.pose_ki_1_s2]
        if not all(math.isfinite(v) and v >= 0 for v in vals):
            raise SimulationError(f"controller gains must be finite and >= 0, got {vals}")
        if not 0.0 <= self.voltage_feedforward <= 1.0:
            raise SimulationError(f"voltage_feedforward must be in [0, 1], got {self.voltage_feedforward}")

    @classmethod
    def design(cls, robot: Robot, wheel_bandwidth_rad_s: float = 60.0, wheel_damping: float = 2.5,
               pose_bandwidth_rad_s: float = 6.0, pose_damping: float = 1.0,
               voltage_feedforward: float = 0.0) -> "ControllerGains":
        """Gains by pole placement (the documented default criterion).

        The wheel PI loop on the translational mode ``I_t wdot = (n k_M/R) E - D w``
        (:func:`translational_mode`) gets the characteristic polynomial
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
        mode = translational_mode(robot)
        inertia, damping, gain = mode.inertia_kg_m2, mode.damping_N_m_s, mode.gain_N_m_V
        kp = (2.0 * wheel_damping * wheel_bandwidth_rad_s * inertia - damping) / gain
        ki = wheel_bandwidth_rad_s**2 * inertia / gain
        if kp < 0 or ki <= 0:
            raise SimulationError(f"a wheel loop of {wheel_bandwidth_rad_s} rad/s, damping {wheel_damping} "
                                  f"is slower than the open-loop pole {mode.pole_rad_s:.3g} rad/s")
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
        from planner.problem.frozen import load_robot_file

        spec = load_robot_file(problem.robot_path)
        return cls.from_mapping(problem.robot, spec.controller, problem.robot_path)

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        d = dataclasses.asdict(self)
        d["pose_kp_1_s"] = list(self.pose_kp_1_s)
        d["pose_ki_1_s2"] = list(self.pose_ki_1_s2)
        return d


def translational_response(robot: Robot, gains: ControllerGains, s):
    """Closed-loop transfer ``G(s)`` from commanded to actual position of one translational axis.

    The linear model of the cascade at ``omega = 0`` without saturation, slip or delay: the
    wheel loop on the translational mode ``I_t wdot = (n k_M/R) E - D w`` (:func:`translational_mode`)
    gives ``H = b K/(s + a + b K)`` with ``a = D/I_t``, ``b = (n k_M/R)/I_t``,
    ``K = K_p,w + K_i,w/s``; the pose loop with velocity feed-forward gives
    ``G = H (s + C)/(s + H C)``, ``C = K_p + K_i/s``. ``|G(j w)| - 1`` is the relative radial
    error of a circle tracked at ``w`` rad/s in steady state (exact for robots whose
    translations are isotropic and decoupled from the rotation, e.g. N equally spaced wheels).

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
        Same shape as ``s``.
    """
    mode = translational_mode(robot)
    a, b = mode.pole_rad_s, mode.gain_N_m_V / mode.inertia_kg_m2
    s = np.asarray(s, complex)
    K = gains.wheel_kp_V_s_rad + gains.wheel_ki_V_rad / s
    H = b * K / (s + a + b * K)
    C = gains.pose_kp_1_s[0] + gains.pose_ki_1_s2[0] / s
    return H * (s + C) / (s + H * C)
