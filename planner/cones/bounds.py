"""Closed-form minimum times used as references and lower bounds."""

from __future__ import annotations

import math

import numpy as np


def bang_coast_bang_time(distance_m: float, u0: float, u1: float, v_max: float, a_max: float) -> float:
    """Minimum time [s] of a 1-D double integrator ``|v| <= v_max``, ``|a| <= a_max``.

    From position 0 at speed ``u0`` to ``distance_m`` at speed ``u1`` (``|u0|, |u1| <= v_max``):
    bang-bang, or bang-coast-bang when the speed limit is reached, accelerating first or
    decelerating first, whichever is faster.

    Raises
    ------
    ValueError
        If a boundary speed exceeds ``v_max`` or a limit is not positive.
    """
    D, A, V = float(distance_m), float(a_max), float(v_max)
    if A <= 0 or V <= 0:
        raise ValueError("limits must be positive")
    if abs(u0) > V * (1 + 1e-12) or abs(u1) > V * (1 + 1e-12):
        raise ValueError("boundary speeds exceed v_max")
    best = math.inf
    # accelerate first, to a peak vp >= max(u0, u1)
    lo = max(u0, u1)
    d_lo = (2 * lo * lo - u0 * u0 - u1 * u1) / (2 * A)
    if d_lo <= D + 1e-15:
        d_V = (2 * V * V - u0 * u0 - u1 * u1) / (2 * A)
        if d_V <= D:
            best = min(best, (V - u0) / A + (V - u1) / A + (D - d_V) / V)
        else:
            vp = math.sqrt(max((2 * A * D + u0 * u0 + u1 * u1) / 2, 0.0))
            best = min(best, (vp - u0) / A + (vp - u1) / A)
    # decelerate first, to a trough vm <= min(u0, u1)
    hi = min(u0, u1)
    d_hi = (u0 * u0 + u1 * u1 - 2 * hi * hi) / (2 * A)
    if D <= d_hi + 1e-15:
        d_mV = (u0 * u0 + u1 * u1 - 2 * V * V) / (2 * A)
        if D <= d_mV:
            best = min(best, (u0 + V) / A + (u1 + V) / A + (d_mV - D) / V)
        else:
            vm2 = (u0 * u0 + u1 * u1 - 2 * A * D) / 2
            for vm in (math.sqrt(max(vm2, 0.0)), -math.sqrt(max(vm2, 0.0))):
                if vm <= hi + 1e-12 and vm >= -V - 1e-12:
                    best = min(best, (u0 - vm) / A + (u1 - vm) / A)
    return best


def point_mass_lower_bound(p0, v0, p1, v1, v_max: float, a_max: float) -> float:
    """Lower bound [s] on the duration of any motion with ``|v| <= v_max``, ``|a| <= a_max``.

    The larger of (a) the 1-D bang-coast-bang time of the motion projected on the displacement
    direction (a relaxation: the projection obeys the same limits) and (b) ``|v1 - v0| / a_max``.

    Parameters
    ----------
    p0, p1 : array_like, shape (2,)
        Start and goal positions [m].
    v0, v1 : array_like, shape (2,)
        Start and goal velocities [m/s].
    v_max, a_max : float
        Translational speed [m/s] and acceleration [m/s^2] limits.
    """
    p0, v0, p1, v1 = (np.asarray(a, float) for a in (p0, v0, p1, v1))
    d = p1 - p0
    D = float(np.hypot(*d))
    bound = float(np.hypot(*(v1 - v0))) / a_max
    if D > 0:
        e = d / D
        bound = max(bound, bang_coast_bang_time(D, float(v0 @ e), float(v1 @ e), v_max, a_max))
    return bound
