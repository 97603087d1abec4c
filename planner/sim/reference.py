"""What the closed loop follows: references on the control grid and their feed-forward.

A *reference* is anything with ``duration_s`` [s] and ``sample(t) -> Samples`` (world pose,
velocity and acceleration): the baselines of :mod:`planner.motion.baselines`, a
:class:`planner.result.PlanResult`, or the :class:`CircleReference` of Section 2.3. A plan also
carries its held voltages (``times_s`` (K+1,), ``voltages_V`` (K, N)), which the controller can
use as feed-forward.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.motion.baselines import Samples
from planner.robot.model import Robot
from planner.sim.settings import SimulationError


@dataclasses.dataclass(frozen=True)
class CircleReference:
    """The circle of Section 2.3, eq. (24): ``p(t) = c + R (cos(rate t), sin(rate t))``, constant heading.

    Attributes
    ----------
    center_m : tuple of 2 float
        Centre ``c`` [m], world frame.
    radius_m : float
        Radius ``R`` [m].
    rate_rad_s : float
        Angular rate of the radius [rad/s] (sign: direction).
    phi_rad : float
        Constant heading [rad].
    revolutions : float
        Number of turns.
    """

    center_m: tuple
    radius_m: float
    rate_rad_s: float
    phi_rad: float = 0.0
    revolutions: float = 1.0
    kind: str = "circle"

    @classmethod
    def from_problem(cls, reference) -> "CircleReference":
        """From a :class:`planner.problem.frozen.Reference`."""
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
        """World samples at ``t`` [s], shape (n,) (clipped to ``[0, duration_s]``)."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        R, w = self.radius_m, self.rate_rad_s
        c, s = np.cos(w * t), np.sin(w * t)
        z = np.zeros_like(t)
        pose = np.column_stack([self.center_m[0] + R * c, self.center_m[1] + R * s, z + self.phi_rad])
        vel = np.column_stack([-R * w * s, R * w * c, z])
        acc = np.column_stack([-R * w * w * c, -R * w * w * s, z])
        return Samples(t, pose, vel, acc)


def reference_duration_s(reference) -> float:
    """The reference's ``duration_s`` [s], checked finite and >= 0.

    Raises
    ------
    SimulationError
        Otherwise.
    """
    T = float(getattr(reference, "duration_s", float("nan")))
    if not (math.isfinite(T) and T >= 0):
        raise SimulationError(f"the reference needs a finite duration_s >= 0, got {T!r}")
    return T


def reference_on_grid(reference, t_s: np.ndarray) -> Samples:
    """The reference at the control instants, continued past its end at its final velocity.

    Parameters
    ----------
    reference : object
        With ``duration_s`` and ``sample(t)``.
    t_s : ndarray, shape (n,)
        Control instants [s].

    Returns
    -------
    Samples
        World pose, velocity and acceleration, each (n, 3). After ``duration_s`` the pose moves
        on at the final velocity, without acceleration (a rest-to-rest motion holds its goal).

    Raises
    ------
    SimulationError
        On non-finite samples.
    """
    T = reference_duration_s(reference)
    s = reference.sample(t_s)
    pose, vel, acc = (np.array(a, float) for a in (s.pose, s.velocity, s.acceleration))
    after = t_s > T
    if after.any():
        end = reference.sample(np.array([T]))
        vel[after] = end.velocity[0]
        pose[after] = end.pose[0] + (t_s[after] - T)[:, None] * end.velocity[0]
        acc[after] = 0.0
    if not (np.isfinite(pose).all() and np.isfinite(vel).all() and np.isfinite(acc).all()):
        raise SimulationError("the reference has non-finite samples")
    return Samples(np.asarray(t_s, float), pose, vel, acc)


def body_reference(samples: Samples) -> tuple[np.ndarray, np.ndarray]:
    """Body velocity and its derivative along a world-frame reference.

    ``v_body = R(phi)^T v_world`` and ``d/dt v_body = R^T a_world - omega S v_body`` (so that
    :meth:`Robot.body_acceleration` gives back ``R^T a_world``).

    Parameters
    ----------
    samples : Samples
        World pose, velocity and acceleration, each (n, 3).

    Returns
    -------
    v_body : ndarray, shape (n, 3)
        [m/s, m/s, rad/s].
    dv_body : ndarray, shape (n, 3)
        [m/s^2, m/s^2, rad/s^2].
    """
    v_body, dv_body, _ = samples.in_body_frame()
    return v_body, dv_body


def feedforward_voltages(robot: Robot, reference, samples: Samples) -> np.ndarray:
    """Feed-forward voltages [V], shape (n, N), at the instants of ``samples``.

    A plan's own voltages when it carries them (``times_s`` (K+1,), ``voltages_V`` (K, N)): the
    one held at each instant, or a ramped plan's ramp (``controls.voltages_at``); past the plan's
    end, and for every other reference, the inverse dynamics (:meth:`Robot.inverse_dynamics`) of
    the reference's body motion.

    Parameters
    ----------
    robot : Robot
    reference : object
    samples : Samples
        The reference on the control grid (:func:`reference_on_grid`).
    """
    t = samples.t
    times = getattr(reference, "times_s", None)
    volts = getattr(reference, "voltages_V", None)
    _, E = robot.inverse_dynamics(*body_reference(samples))
    if times is None or volts is None or not len(volts):
        return E
    times, volts = np.asarray(times, float), np.asarray(volts, float)
    if volts.ndim != 2 or volts.shape[1] != robot.wheel_count:
        raise SimulationError(f"the plan's voltages have shape {volts.shape}; "
                              f"the robot has {robot.wheel_count} wheels")
    controls = getattr(reference, "controls", None)
    if getattr(controls, "continuous", False):   # a ramp: its value at each instant
        return np.where((t >= times[-1])[:, None], E, controls.voltages_at(t))
    k = np.clip(np.searchsorted(times, t + 1e-9, side="right") - 1, 0, len(volts) - 1)  # float-noise safe
    return np.where((t >= times[-1])[:, None], E, volts[k])
