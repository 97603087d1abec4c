"""The record of a closed-loop run (:class:`SimulationResult`) and the figures that judge it."""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.robot.model import HEADING, POSITION, to_body
from planner.sim.gains import ControllerGains
from planner.sim.settings import SimulationSettings


def wrap_angle(a):
    """Angles wrapped to ``[-pi, pi)`` [rad], same shape as ``a``."""
    return (np.asarray(a, float) + np.pi) % (2.0 * np.pi) - np.pi


def robot_limits(robot) -> dict:
    """The robot's limits a :class:`SimulationResult` reports against (keyword arguments)."""
    return {"voltage_max_V": robot.voltage_max_V, "traction_limit_N": robot.traction_limit_N,
            "current_max_A": robot.current_max_A, "friction": robot.friction}


@dataclasses.dataclass(frozen=True, kw_only=True)
class SimulationResult:
    """A closed-loop run: histories and the figures that judge it.

    Histories are sampled at the control instants ``t_s``, shape (n,); ``N`` is the robot's
    wheel count.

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
        Actual world velocity (of the body, not of the wheels) [m/s, m/s, rad/s].
    wheel_speeds_rad_s : ndarray, shape (n, N)
        Actual wheel speeds.
    wheel_speed_commands_rad_s : ndarray, shape (n, N)
        Output of the inverse kinematics.
    voltages_V : ndarray, shape (n, N)
        Applied (saturated) voltages, held from ``t_s[k]`` to ``t_s[k+1]``.
    saturated : ndarray of bool, shape (n, N)
        The wheel's PI output exceeded ``e``.
    traction_N : ndarray, shape (n, N)
        Traction of the ground on each wheel.
    slip_velocity_m_s : ndarray, shape (n, N)
        ``r w - J v``.
    slipping : ndarray of bool, shape (n, N)
        The wheel was in kinetic friction during the period.
    slip_power_W : ndarray, shape (n, N)
        Power ``T_i s_i`` dissipated by slipping (mean over the period).
    dt_s : float
        Control period [s].
    reference_duration_s : float
        Duration of the reference [s]; after it the reference goes on at its final velocity.
    gains : ControllerGains
    settings : SimulationSettings
    voltage_max_V : float
        The robot's voltage limit ``e``.
    traction_limit_N : float
        The robot's traction limit ``mu m g / N``.
    motor_currents_A : ndarray, shape (n, N), optional
        ``(E - k_E n w) / R`` [A] at each control instant (the applied voltage, the wheel speed then).
    current_max_A : float or None
        The motor driver's current limit [A] (None: none).
    normal_loads_N : ndarray, shape (n, N), optional
        Each wheel's normal load in the plant [N] (static, or moved by the acceleration).
    friction : float or None
        ``mu``: with ``normal_loads_N``, each wheel's traction limit is ``mu N_i``.
    bus_voltage_V : ndarray, shape (n,), optional
        With a battery: the bus voltage under the motors' power at each control instant [V].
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
    motor_currents_A: np.ndarray | None = None
    current_max_A: float | None = None
    normal_loads_N: np.ndarray | None = None
    friction: float | None = None
    bus_voltage_V: np.ndarray | None = None
    label: str = ""

    @property
    def wheel_count(self) -> int:
        """Number of wheels ``N`` (from the histories)."""
        return int(self.voltages_V.shape[1])

    @property
    def states(self) -> np.ndarray:
        """Actual states ``(x, y, phi, vx_body, vy_body, omega)``, shape (n, 6) (the model's convention)."""
        return np.column_stack([self.pose, to_body(self.pose[:, HEADING], self.velocity)])

    @property
    def position_error_m(self) -> np.ndarray:
        """Distance of the actual from the commanded position [m], shape (n,)."""
        d = self.pose[:, POSITION] - self.reference_pose[:, POSITION]
        return np.hypot(d[:, 0], d[:, 1])

    @property
    def heading_error_rad(self) -> np.ndarray:
        """Actual minus commanded heading, wrapped to [-pi, pi) [rad], shape (n,)."""
        return wrap_angle(self.pose[:, HEADING] - self.reference_pose[:, HEADING])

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
        """Saturated time of each wheel [s], N values."""
        return [float(v) for v in self.saturated.sum(axis=0) * self.dt_s]

    @property
    def slip_time_s(self) -> list:
        """Time each wheel slipped [s], N values."""
        return [float(v) for v in self.slipping.sum(axis=0) * self.dt_s]

    @property
    def slip_energy_J(self) -> list:
        """Energy dissipated at each wheel's contact by slipping, ``integral T_i s_i dt`` [J], N values."""
        return [float(v) for v in self.slip_power_W.sum(axis=0) * self.dt_s]

    @property
    def max_traction_ratio(self) -> float:
        """Largest ``|T_i| / (mu N_i)`` (each wheel's load when known, else ``mu m g / N``)."""
        if self.normal_loads_N is None or self.friction is None:
            return float(np.abs(self.traction_N).max() / self.traction_limit_N)
        cap = self.friction * np.asarray(self.normal_loads_N, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            use = np.where(cap > 0, np.abs(self.traction_N) / np.where(cap > 0, cap, 1.0), np.inf)
        return float(use.max()) if use.size else 0.0

    @property
    def max_voltage_ratio(self) -> float:
        """Largest ``|E_i| / e`` applied (1 when saturated)."""
        return float(np.abs(self.voltages_V).max() / self.voltage_max_V)

    @property
    def max_current_A(self) -> float:
        """Largest ``|I_i|`` at the control instants [A] (0 without currents)."""
        I = self.motor_currents_A
        return float(np.abs(I).max()) if I is not None and I.size else 0.0

    @property
    def slipped(self) -> bool:
        """Any wheel slipped at any time."""
        return bool(self.slipping.any())

    def summary(self) -> dict:
        """JSON-ready figures (the ``omniplan simulate --json`` object)."""
        return {
            "label": self.label, "wheels": self.wheel_count,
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
            "max_current_A": self.max_current_A,
            "current_max_A": self.current_max_A,
            "min_bus_voltage_V": None if self.bus_voltage_V is None else float(np.nanmin(self.bus_voltage_V)),
            "slipped": self.slipped,
            "gains": self.gains.to_dict(),
        }

    def describe(self) -> str:
        """A few human-readable lines."""
        st, se = self.slip_time_s, self.slip_energy_J
        return "\n".join([
            f"{self.label}: simulated {self.t_s[-1]:.3f} s at {1.0 / self.dt_s:.0f} Hz "
            f"(reference {self.reference_duration_s:.3f} s, {self.wheel_count} wheels)",
            f"  tracking error: RMS {1e3 * self.tracking_error_rms_m:.2f} mm, "
            f"max {1e3 * self.tracking_error_max_m:.2f} mm, final {1e3 * self.final_position_error_m:.2f} mm; "
            f"heading max {self.heading_error_max_rad:.4f} rad",
            f"  voltage saturation: {self.saturation_time_s:.3f} s (per wheel "
            + ", ".join(f"{v:.3f}" for v in self.saturation_time_per_wheel_s) + " s)",
            "  slip time per wheel: " + ", ".join(f"{v:.3f}" for v in st) + " s; slip energy: "
            + ", ".join(f"{v:.4f}" for v in se) + " J",
            f"  peak traction {self.max_traction_ratio:.3f} of mu m g/{self.wheel_count}"
            + ("; WHEELS SLIPPED" if self.slipped else "; no slip"),
        ])
