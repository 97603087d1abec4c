"""The planner's initial guess on a real field: a smooth kinematic motion along a polyline.

The path is the cubic spline (:class:`scipy.interpolate.CubicSpline`, C2) through *all* the
polyline's vertices over the chord-length parameter ``u`` [m]; its end tangents are clamped to the
directions of the start and goal velocities when those are non-zero (natural ends otherwise).

Time law (per segment between consecutive given points, in ``u``): a trapezoid whose ramps are
smoothsteps, ``udot = v0 + (vp - v0) h(tau / T)`` with ``h(x) = 3x^2 - 2x^3``; a ramp lasts
``T = 1.5 |vp - v0| / a`` so that its peak ``|uddot|`` is the given acceleration ``a`` (its mean
is ``a / 1.5``) and ``uddot = 0`` at its ends, which makes ``u(t)`` and the pose C2 in time. The
segment ramps from its start speed to the plateau speed ``vp``, cruises, and ramps to its end
speed; ``vp`` is the cruise speed when the segment is long enough, else the largest (or smallest,
when the end speeds exceed the cruise speed) speed that fits. When the segment is too short to
change from its start to its end speed at ``a``, it is one ramp over the whole segment (its peak
acceleration then exceeds ``a``). Speeds are converted between world and ``u`` with ``|dxy/du|``
(at the given points; the cruise speed with the segment's largest ``|dxy/du|``, so that the world
speed stays at most the cruise speed), so the curvature's normal acceleration is not limited.
A zero-length segment (two equal given points) is a stop of :data:`MIN_PHASE_S`.

Heading: the known headings (start, waypoints with ``phi_rad``, goal) are unwrapped to take the
short way and joined by quintic smoothsteps in time (zero turn rate and turn acceleration at
each known heading); a free start takes the first known heading (0 when none), a free goal the
last one; a ``stop`` waypoint with a free heading gets the heading interpolated linearly in time
between its known neighbours, and zero turn rate there.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.interpolate import CubicSpline

from planner.field.visibility import Polyline
from planner.motion.baselines import Samples

__all__ = ["MIN_PHASE_S", "PathMotion", "SpeedProfile"]

MIN_PHASE_S = 0.1
"""Duration [s] of a zero-length segment (a stop at a point)."""
_RAMP = 1.5  # peak / mean acceleration of the smoothstep ramp


@dataclasses.dataclass(frozen=True, kw_only=True)
class SpeedProfile:
    """Time law ``u(tau)`` of one segment: smoothstep ramp, plateau, smoothstep ramp.

    Attributes
    ----------
    length : float
        Length of the segment in the path parameter ``u`` [m].
    v0, vp, v1 : float
        Start, plateau and end speeds ``du/dt`` [m/s].
    t1, tp, t2 : float
        Durations of the first ramp, the plateau and the second ramp [s].
    """

    length: float
    v0: float
    vp: float
    v1: float
    t1: float
    tp: float
    t2: float

    @property
    def duration_s(self) -> float:
        """``t1 + tp + t2`` [s]."""
        return self.t1 + self.tp + self.t2

    @classmethod
    def fit(cls, length: float, v0: float, v1: float, cruise: float, accel: float) -> "SpeedProfile":
        """The profile over ``length`` [m] from ``v0`` to ``v1`` [m/s] (see the module's docstring)."""
        if length <= 1e-12:
            return cls(length=0.0, v0=0.0, vp=0.0, v1=0.0, t1=0.0, tp=MIN_PHASE_S, t2=0.0)
        a_mean = accel / _RAMP

        def ramps(v):
            return (abs(v * v - v0 * v0) + abs(v * v - v1 * v1)) / (2.0 * a_mean)

        lo, hi = min(v0, v1), max(v0, v1)
        if ramps(cruise) <= length:
            vp = cruise
        elif (hi * hi - lo * lo) / (2.0 * a_mean) > length:
            return cls(length=length, v0=v0, vp=v1, v1=v1, t1=2.0 * length / (v0 + v1), tp=0.0, t2=0.0)
        elif cruise > hi:
            vp = math.sqrt((2.0 * a_mean * length + v0 * v0 + v1 * v1) / 2.0)
        else:
            vp = math.sqrt(max((v0 * v0 + v1 * v1 - 2.0 * a_mean * length) / 2.0, 0.0))
        tp = max(length - ramps(vp), 0.0) / vp if vp > 0 else 0.0
        return cls(length=length, v0=v0, vp=vp, v1=v1, t1=_RAMP * abs(vp - v0) / accel, tp=tp,
                   t2=_RAMP * abs(vp - v1) / accel)

    def evaluate(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``u - u_start``, ``du/dt`` and ``d2u/dt2`` at times ``tau`` (n,) [s] from the segment's start."""
        tau = np.clip(tau, 0.0, self.duration_s)
        d1 = 0.5 * (self.v0 + self.vp) * self.t1
        first = _ramp(tau, self.v0, self.vp, self.t1)
        tau3 = tau - self.t1 - self.tp
        third = _ramp(tau3, self.vp, self.v1, self.t2)
        u = np.where(tau < self.t1, first[0],
                     np.where(tau3 <= 0.0, d1 + self.vp * (tau - self.t1), d1 + self.vp * self.tp + third[0]))
        du = np.where(tau < self.t1, first[1], np.where(tau3 <= 0.0, self.vp, third[1]))
        ddu = np.where(tau < self.t1, first[2], np.where(tau3 <= 0.0, 0.0, third[2]))
        return u, du, ddu


def _ramp(tau: np.ndarray, v0: float, v1: float, duration: float):
    """Distance, speed and acceleration of the smoothstep ramp ``v0 -> v1`` over ``duration``."""
    if duration <= 0.0:
        z = np.zeros_like(tau)
        return z, z + v0, z
    x = np.clip(tau / duration, 0.0, 1.0)
    dv = v1 - v0
    return (v0 * x * duration + dv * duration * (x ** 3 - 0.5 * x ** 4),
            v0 + dv * (3 * x ** 2 - 2 * x ** 3), dv * (6 * x - 6 * x ** 2) / duration)


def _smooth_headings(t: np.ndarray, knots_t: np.ndarray, knots_phi: np.ndarray):
    """Quintic-smoothstep interpolation of headings: phi, phidot, phiddot at ``t`` (n,)."""
    i = np.clip(np.searchsorted(knots_t, t, side="right") - 1, 0, len(knots_t) - 2)
    dt = knots_t[i + 1] - knots_t[i]
    x = np.clip((t - knots_t[i]) / dt, 0.0, 1.0)
    dphi = knots_phi[i + 1] - knots_phi[i]
    h = x ** 3 * (10 - 15 * x + 6 * x ** 2)
    dh = 30 * x ** 2 * (1 - x) ** 2
    ddh = 60 * x * (1 - x) * (1 - 2 * x)
    return knots_phi[i] + dphi * h, dphi * dh / dt, dphi * ddh / dt ** 2


def _heading_knots(phase_times: tuple, phi_start, phi_goal, waypoints) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and unwrapped values [rad] of the known headings, start and goal included."""
    known = [(phase_times[k + 1], w.phi_rad) for k, w in enumerate(waypoints) if w.phi_rad is not None]
    first = phi_start if phi_start is not None else (known[0][1] if known else (phi_goal or 0.0))
    knots = [(phase_times[0], first), *known]
    knots.append((phase_times[-1], phi_goal if phi_goal is not None else knots[-1][1]))
    values = [float(knots[0][1])]
    for _, phi in knots[1:]:
        values.append(values[-1] + math.remainder(float(phi) - values[-1], 2.0 * math.pi))
    times = np.array([k[0] for k in knots], float)
    # a stop with a free heading: a knot on the straight line between its neighbours (zero turn rate)
    stops = [phase_times[k + 1] for k, w in enumerate(waypoints) if w.stop and w.phi_rad is None]
    all_t = np.concatenate([times, stops])
    order = np.argsort(all_t, kind="stable")
    return all_t[order], np.concatenate([values, np.interp(stops, times, values)])[order]


def _spline_through(points: np.ndarray, v_start: np.ndarray, v_goal: np.ndarray):
    """Spline over chord length through the distinct vertices; knot ``u`` of every vertex (m,)."""
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    u_all = np.concatenate([[0.0], np.cumsum(step)])
    keep = np.concatenate([[True], step > 1e-12])
    if keep.sum() < 2:
        return None, u_all

    def end(v):
        n = float(np.linalg.norm(v))
        return (1, np.asarray(v, float) / n) if n > 0 else (2, np.zeros(2))

    return CubicSpline(u_all[keep], points[keep], bc_type=(end(v_start), end(v_goal))), u_all


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class PathMotion:
    """A smooth kinematic motion along a polyline, one phase per segment.

    Attributes
    ----------
    polyline : Polyline
    duration_s : float
        Total duration [s].
    phase_durations_s : tuple of float
        Duration of each segment [s] (> 0), one per segment between consecutive given points.
    phase_times_s : tuple of float
        ``(0, cumulative durations...)`` [s], length segments + 1: the times of the given points.
    spline : CubicSpline or None
        Position [m] against the chord-length parameter ``u`` [m] (``None``: all points equal).
    knots_u : ndarray, shape (segments + 1,)
        ``u`` [m] at the given points.
    profiles : tuple of SpeedProfile
        The time law ``u(t)`` of each segment.
    heading_knots : tuple of ndarray
        Times [s] and unwrapped values [rad] of the known headings.
    """

    polyline: Polyline
    duration_s: float
    phase_durations_s: tuple
    phase_times_s: tuple
    spline: CubicSpline | None
    knots_u: np.ndarray
    profiles: tuple
    heading_knots: tuple

    @classmethod
    def build(cls, polyline: Polyline, *, v_start, v_goal, phi_start: float | None, phi_goal: float | None,
              waypoints: tuple = (), cruise_speed_m_s: float, accel_m_s2: float) -> "PathMotion":
        """Fit the time law and the headings along ``polyline``.

        Parameters
        ----------
        polyline : Polyline
            From :func:`planner.field.visibility.candidate_paths`.
        v_start, v_goal : array_like, shape (2,)
            World velocities at the start and the goal [m/s]; their norms are the end speeds.
        phi_start, phi_goal : float or None
            Headings [rad]; ``None``: free (see the module's docstring).
        waypoints : tuple of Waypoint
            The polyline's intermediate given points, in order: a waypoint with ``stop`` or a
            fixed velocity is passed at that speed (its direction follows the path), the others at
            the cruise speed; ``phi_rad`` gives a known heading.
        cruise_speed_m_s, accel_m_s2 : float
            Plateau speed [m/s] and peak tangential acceleration [m/s^2] (> 0).

        Returns
        -------
        PathMotion
        """
        idx = np.asarray(polyline.point_indices)
        if len(waypoints) != len(idx) - 2:
            raise ValueError(f"{len(waypoints)} waypoints for a polyline through {len(idx)} points")
        if cruise_speed_m_s <= 0 or accel_m_s2 <= 0:
            raise ValueError("cruise_speed_m_s and accel_m_s2 must be > 0")
        v_start, v_goal = np.asarray(v_start, float), np.asarray(v_goal, float)
        spline, u_all = _spline_through(np.asarray(polyline.points, float), v_start, v_goal)
        knots_u = u_all[idx]
        speeds = [float(np.linalg.norm(v_start))]
        for w in waypoints:
            vw = w.velocity_world
            speeds.append(cruise_speed_m_s if vw is None else float(math.hypot(*vw)))
        speeds.append(float(np.linalg.norm(v_goal)))
        lengths = np.diff(knots_u)
        speeds = np.array(speeds)
        zero = np.concatenate([[False], lengths <= 1e-12]) | np.concatenate([lengths <= 1e-12, [False]])
        speeds[zero] = 0.0
        scale = _tangent_norms(spline, knots_u)
        profiles = tuple(SpeedProfile.fit(
            float(lengths[k]), speeds[k] / scale[k], speeds[k + 1] / scale[k + 1],
            cruise_speed_m_s / _largest_tangent(spline, knots_u[k], knots_u[k + 1]), accel_m_s2)
            for k in range(len(lengths)))
        durations = tuple(float(p.duration_s) for p in profiles)
        times = tuple(float(t) for t in np.concatenate([[0.0], np.cumsum(durations)]))
        return cls(polyline=polyline, duration_s=times[-1], phase_durations_s=durations, phase_times_s=times,
                   spline=spline, knots_u=knots_u, profiles=profiles,
                   heading_knots=_heading_knots(times, phi_start, phi_goal, waypoints))

    def sample(self, t) -> Samples:
        """World pose, velocity and acceleration at times ``t``.

        Parameters
        ----------
        t : array_like, shape (n,) or scalar
            Times [s], clipped to ``[0, duration_s]``.

        Returns
        -------
        Samples
            With ``t`` the clipped times, shape (n,).
        """
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        times = np.asarray(self.phase_times_s)
        seg = np.clip(np.searchsorted(times[1:-1], t, side="right"), 0, len(self.profiles) - 1)
        u, du, ddu = np.zeros_like(t), np.zeros_like(t), np.zeros_like(t)
        for k, prof in enumerate(self.profiles):
            m = seg == k
            if np.any(m):
                uk, duk, dduk = prof.evaluate(t[m] - times[k])
                u[m], du[m], ddu[m] = self.knots_u[k] + uk, duk, dduk
        u = np.where(t >= self.duration_s, self.knots_u[-1], np.clip(u, 0.0, self.knots_u[-1]))
        pose, vel, acc = np.zeros((len(t), 3)), np.zeros((len(t), 3)), np.zeros((len(t), 3))
        if self.spline is None:
            pose[:, :2] = self.polyline.points[0]
        else:
            g1, g2 = self.spline(u, 1), self.spline(u, 2)
            pose[:, :2] = self.spline(u)
            vel[:, :2] = g1 * du[:, None]
            acc[:, :2] = g2 * du[:, None] ** 2 + g1 * ddu[:, None]
        pose[:, 2], vel[:, 2], acc[:, 2] = _smooth_headings(t, *self.heading_knots)
        return Samples(t, pose, vel, acc)


def _tangent_norms(spline, u: np.ndarray) -> np.ndarray:
    """``|dxy/du|`` at ``u`` (1 without a spline), guarded away from 0."""
    if spline is None:
        return np.ones(len(u))
    return np.maximum(np.linalg.norm(spline(u, 1), axis=1), 1e-6)


def _largest_tangent(spline, u0: float, u1: float) -> float:
    """Largest ``|dxy/du|`` over ``[u0, u1]`` (sampled, 64 points)."""
    return float(_tangent_norms(spline, np.linspace(u0, u1, 64)).max())
