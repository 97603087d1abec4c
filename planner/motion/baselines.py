"""The paper's baseline motions: the cubic of Section 6.1 and the trapezoid of Section 6.2.

Both are kinematic trajectories in the world frame, sampled with ``sample(t)``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.cones.cones import RotationInvariantCone, dynamics_cone, no_slip_cone, velocity_cone
from planner.robot.model import HEADING, Robot, rotation_term, to_body


@dataclasses.dataclass(frozen=True)
class Samples:
    """A kinematic trajectory sampled in the world frame.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times [s].
    pose : ndarray, shape (n, 3)
        ``(x [m], y [m], phi [rad])``.
    velocity : ndarray, shape (n, 3)
        ``(xdot [m/s], ydot [m/s], phidot [rad/s])``.
    acceleration : ndarray, shape (n, 3)
        ``(xddot [m/s^2], yddot [m/s^2], phiddot [rad/s^2])``.
    """

    t: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @property
    def speed_m_s(self) -> np.ndarray:
        """Translational speed ``|(xdot, ydot)|`` [m/s], shape (n,)."""
        return np.hypot(self.velocity[:, 0], self.velocity[:, 1])

    @property
    def accel_m_s2(self) -> np.ndarray:
        """Translational acceleration norm [m/s^2], shape (n,)."""
        return np.hypot(self.acceleration[:, 0], self.acceleration[:, 1])

    def in_body_frame(self):
        """Body-frame velocity, its derivative and ``R^T a_world`` along the motion.

        Returns
        -------
        v_body : ndarray, shape (n, 3)
            ``R^T v_world`` [m/s, m/s, rad/s].
        dv_body : ndarray, shape (n, 3)
            ``d/dt v_body = R^T a_world - omega S v_body`` [m/s^2, m/s^2, rad/s^2].
        a_body : ndarray, shape (n, 3)
            ``R^T a_world`` [m/s^2, m/s^2, rad/s^2].
        """
        phi = self.pose[:, HEADING]
        v_body = to_body(phi, self.velocity)
        a_body = to_body(phi, self.acceleration)
        return v_body, a_body - rotation_term(v_body), a_body


class PeakMixin:
    """Peak speed and acceleration of any motion with a ``samples()`` method."""

    @property
    def peak_speed_m_s(self) -> float:
        """Largest translational speed [m/s] over :meth:`samples`."""
        return float(self.samples().speed_m_s.max())

    @property
    def peak_accel_m_s2(self) -> float:
        """Largest translational acceleration norm [m/s^2] over :meth:`samples`."""
        return float(self.samples().accel_m_s2.max())


@dataclasses.dataclass(frozen=True)
class Limits:
    """Planning limits of a kinematic baseline.

    The translational limits at each instant are ``min(v_max, v_cone(phidot))`` and
    ``min(a_max, a_cone(phiddot))`` with the rotation-invariant cones of the robot, so that
    a rotating motion gets the cone's rotation-dependent limits (READING-NOTES on eq. 33).

    Attributes
    ----------
    v_max_m_s, a_max_m_s2 : float
        The user's limits (``inf`` for the cones' own).
    velocity : RotationInvariantCone
        Rotation-invariant Velocity Cone.
    acceleration : RotationInvariantCone
        The tighter of the rotation-invariant No-Slip and (zero-speed) Dynamics cones.
    """

    v_max_m_s: float
    a_max_m_s2: float
    velocity: RotationInvariantCone
    acceleration: RotationInvariantCone

    @classmethod
    def for_robot(cls, robot: Robot, v_max_m_s: float | None = None,
                  a_max_m_s2: float | None = None) -> "Limits":
        """Limits of ``robot``; ``None`` for a limit means the cone's own."""
        vel = velocity_cone(robot).invariant
        ns, dy = no_slip_cone(robot).invariant, dynamics_cone(robot).invariant
        acc = RotationInvariantCone(min(ns.radius, dy.radius), min(ns.apex, dy.apex))
        return cls(math.inf if v_max_m_s is None else float(v_max_m_s),
                   math.inf if a_max_m_s2 is None else float(a_max_m_s2), vel, acc)

    def shortest_duration_s(self, displacement) -> float:
        """A lower bound [s] on the duration of any motion within these limits over ``displacement``.

        Inside the velocity cone ``|v_xy| / D' + |omega| / P' <= 1`` at every instant; integrated over
        the motion, ``|d_xy| / D' + |d_phi| / P' <= T``; and ``|d_xy| <= v_max T``.

        Parameters
        ----------
        displacement : array_like, shape (3,)
            ``(dx [m], dy [m], dphi [rad])``.
        """
        d = np.asarray(displacement, float)
        dist, turn = float(np.hypot(d[0], d[1])), abs(float(d[2]))
        cone = dist / self.velocity.radius + turn / self.velocity.apex
        return max(cone, dist / self.v_max_m_s if self.v_max_m_s > 0 else math.inf)

    def ratio(self, s: Samples) -> float:
        """Largest use of the limits along ``s`` (<= 1 when the motion respects them)."""
        vlim = np.minimum(self.v_max_m_s, self.velocity.limit(s.velocity[:, 2]))
        alim = np.minimum(self.a_max_m_s2, self.acceleration.limit(s.acceleration[:, 2]))
        with np.errstate(divide="ignore", invalid="ignore"):
            rv = np.where(vlim > 0, s.speed_m_s / vlim, np.inf)
            ra = np.where(alim > 0, s.accel_m_s2 / alim, np.inf)
        rv = np.where((s.speed_m_s == 0) & (vlim >= 0), 0.0, rv)
        ra = np.where((s.accel_m_s2 == 0) & (alim >= 0), 0.0, ra)
        return float(max(rv.max(), ra.max()))


@dataclasses.dataclass(frozen=True)
class CubicTrajectory(PeakMixin):
    """Per-axis cubic polynomial of Section 6.1 matching pose and velocity at both ends.

    Attributes
    ----------
    duration_s : float
        ``Delta t`` [s].
    coefficients : ndarray, shape (4, 3)
        ``p(t) = c0 + c1 t + c2 t^2 + c3 t^3`` per axis (x, y, phi).
    """

    duration_s: float
    coefficients: np.ndarray
    kind: str = "cubic"

    @classmethod
    def through(cls, pose0, vel0, pose1, vel1, duration_s: float) -> "CubicTrajectory":
        """The cubic of duration ``duration_s`` between two world poses and velocities."""
        p0, v0, p1, v1 = (np.asarray(a, float) for a in (pose0, vel0, pose1, vel1))
        T = float(duration_s)
        if T <= 0:
            return cls(0.0, np.vstack([p0, np.zeros(3), np.zeros(3), np.zeros(3)]))
        d = p1 - p0
        c2 = (3 * d - (2 * v0 + v1) * T) / T**2
        c3 = (-2 * d + (v0 + v1) * T) / T**3
        return cls(T, np.vstack([p0, v0, c2, c3]))

    def sample(self, t) -> Samples:
        """Samples at times ``t`` [s] (clipped to ``[0, duration_s]``)."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        c = self.coefficients
        tt = t[:, None]
        pose = c[0] + c[1] * tt + c[2] * tt**2 + c[3] * tt**3
        vel = c[1] + 2 * c[2] * tt + 3 * c[3] * tt**2
        acc = 2 * c[2] + 6 * c[3] * tt
        return Samples(t, pose, vel, acc)

    def samples(self, n: int = 2001) -> Samples:
        """``n`` evenly spaced samples over the whole motion."""
        return self.sample(np.linspace(0.0, self.duration_s, n))


def minimum_time_cubic(pose0, vel0, pose1, vel1, limits: Limits, grid_points: int = 2001,
                       rel_tol: float = 1e-7) -> CubicTrajectory:
    """Eq. (33): the shortest cubic whose speed and acceleration stay within ``limits``.

    A geometric scan in ``Delta t`` (``1e-3 * 1.05^k`` s, its points below 0.9 of
    :meth:`Limits.shortest_duration_s` skipped without evaluation: none of them can pass) brackets
    the first feasible duration, then bisection narrows the bracket to ``rel_tol``; feasibility is
    evaluated on ``grid_points`` samples.

    Raises
    ------
    ValueError
        When no duration up to 10^4 s is feasible (e.g. a boundary velocity outside the limits).
    """
    p0, v0, p1, v1 = (np.asarray(a, float) for a in (pose0, vel0, pose1, vel1))
    if np.allclose(p0, p1, atol=1e-12) and np.allclose(v0, 0) and np.allclose(v1, 0):
        return CubicTrajectory.through(p0, v0, p1, v1, 0.0)

    def ok(T):
        return limits.ratio(CubicTrajectory.through(p0, v0, p1, v1, T).samples(grid_points)) <= 1.0

    lo, T = 0.0, 1e-3
    floor = min(0.9 * limits.shortest_duration_s(p1 - p0), 1e4)   # no duration below it passes: skip there
    while T * 1.05 <= floor:
        lo, T = T, T * 1.05
    while not ok(T):
        lo, T = T, T * 1.05
        if T > 1e4:
            raise ValueError("no cubic duration up to 1e4 s satisfies the limits; "
                             "are the boundary velocities inside the cones?")
    hi = T
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return CubicTrajectory.through(p0, v0, p1, v1, hi)


@dataclasses.dataclass(frozen=True)
class TrapezoidTrajectory:
    """Straight-line rest-to-rest motion of Section 6.2: parabolic blends and a cruise.

    The path parameter ``s(t)`` [m] accelerates at ``a_max``, cruises at ``v_max`` and brakes
    at ``a_max`` (a triangle when the distance is too short to reach ``v_max``); the heading
    follows the same profile from ``phi0`` to ``phi1``.
    """

    pose0: np.ndarray
    pose1: np.ndarray
    v_max_m_s: float
    a_max_m_s2: float
    kind: str = "trapezoid"

    @property
    def distance_m(self) -> float:
        """Straight-line length [m]."""
        return float(np.hypot(*(np.asarray(self.pose1) - np.asarray(self.pose0))[:2]))

    @property
    def _profile(self):
        D, v, a = self.distance_m, self.v_max_m_s, self.a_max_m_s2
        if D * a >= v * v:
            ta = v / a
            return ta, (D - v * v / a) / v, v
        ta = math.sqrt(D / a)
        return ta, 0.0, a * ta

    @property
    def duration_s(self) -> float:
        """Total duration [s]."""
        ta, tc, _ = self._profile
        return 2 * ta + tc

    @property
    def peak_speed_m_s(self) -> float:
        """Largest speed reached [m/s] (``v_max`` unless the move is a triangle)."""
        return float(self._profile[2])

    @property
    def peak_accel_m_s2(self) -> float:
        """Acceleration of the blends [m/s^2]."""
        return float(self.a_max_m_s2) if self.distance_m > 0 else 0.0

    def sample(self, t) -> Samples:
        """Samples at times ``t`` [s] (clipped to ``[0, duration_s]``)."""
        ta, tc, vp = self._profile
        a, T, D = self.a_max_m_s2, self.duration_s, self.distance_m
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, T)
        s = np.where(t < ta, 0.5 * a * t**2,
                     np.where(t < ta + tc, 0.5 * a * ta**2 + vp * (t - ta),
                              D - 0.5 * a * (T - t) ** 2))
        sd = np.where(t < ta, a * t, np.where(t < ta + tc, vp, a * (T - t)))
        sdd = np.where(t < ta, a, np.where(t < ta + tc, 0.0, -a))
        p0, p1 = np.asarray(self.pose0, float), np.asarray(self.pose1, float)
        delta = p1 - p0
        unit = np.zeros(3)
        if D > 0:
            unit[:2] = delta[:2] / D
            unit[2] = delta[2] / D
        pose = p0 + s[:, None] * unit
        pose[:, 2] = p0[2] + (s / D if D > 0 else 0 * s) * delta[2]
        return Samples(t, pose, sd[:, None] * unit, sdd[:, None] * unit)

    def samples(self, n: int = 2001) -> Samples:
        """``n`` evenly spaced samples over the whole motion."""
        return self.sample(np.linspace(0.0, self.duration_s, n))
