"""The field part of the independent check: clearance, waypoints and segment limits, densely.

Run on the dense re-simulation of a plan's controls (:mod:`planner.check.resimulate`), never on the
optimizer's own points: the footprint's exact signed clearance from every obstacle (a moving one
where it stands at each grid point's time) and the keep-in region's edge
(:func:`planner.field.geometry.clearance_m`) at every grid point, the re-simulated state at each
waypoint's time against the waypoint, each waypoint's and the goal's time against its window,
and each segment's point-at limit on the grid points of that segment. A segment's speed and
turn-rate limits are limits like the robot's own: they measure themselves
(:mod:`planner.ocp.field_limits`) in the verdict.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.check.verification import Verification
from planner.robot.model import HEADING, POSITION, TWIST, to_world

__all__ = ["check_field", "segment_masks"]


def _wrap(a):
    return (np.asarray(a, float) + np.pi) % (2 * np.pi) - np.pi


def segment_masks(t_s, phase_times_s) -> list:
    """Boolean masks of the grid points of each segment (both ends included)."""
    t = np.asarray(t_s, float)
    eps = 1e-12 * max(1.0, float(phase_times_s[-1]))
    return [(t >= a - eps) & (t <= b + eps) for a, b in zip(phase_times_s[:-1], phase_times_s[1:], strict=True)]


def _state_at(sim, t: float) -> np.ndarray:
    """The grid state nearest to ``t`` (a waypoint's time is a mesh time, sampled exactly)."""
    return sim.states[int(np.argmin(np.abs(sim.t_s - t)))]


def _waypoint_reasons(layout, sim, phase_times_s, tol) -> tuple[list, list]:
    errors, reasons = [], []
    for k, w in enumerate(layout.waypoints):
        x = _state_at(sim, float(phase_times_s[k + 1]))
        e = max(0.0, float(np.hypot(*(x[POSITION] - np.array(w.position)))) - w.tolerance_m)
        errors.append(e)
        name = f"waypoint {k + 1}"
        t_k = float(phase_times_s[k + 1])
        if not w.window.contains(t_k, tol.time_s):
            reasons.append(f"{name} reached at t = {t_k:.4f} s, outside its time window {w.window.describe()}")
        if e > tol.position_m:
            reasons.append(f"{name} missed by {e:.3g} m (beyond its tolerance {w.tolerance_m:g} m)")
        if w.phi_rad is not None and abs(float(_wrap(x[HEADING] - w.phi_rad))) > tol.phi_rad:
            reasons.append(f"{name} heading off by {abs(float(_wrap(x[HEADING] - w.phi_rad))):.3g} rad")
        v = to_world(x[HEADING], x[TWIST])
        if w.velocity_world is not None:
            ev = float(np.hypot(*(v[:2] - np.array(w.velocity_world))))
            if ev > tol.velocity_m_s:
                reasons.append(f"{name} velocity off by {ev:.3g} m/s")
        if w.stop and abs(float(v[2])) > tol.omega_rad_s:
            reasons.append(f"{name} is a stop but turns at {float(v[2]):.3g} rad/s")
    return errors, reasons


def _segment_reasons(layout, sim, phase_times_s, tol) -> list:
    reasons = []
    masks = segment_masks(sim.t_s, phase_times_s)
    X = sim.states
    for seg in layout.segments:
        m = masks[seg.index]
        if not m.any():
            continue
        if seg.point_at is not None:
            pa = seg.point_at
            d = np.array([pa.x_m, pa.y_m]) - X[m][:, POSITION]
            off = np.abs(_wrap(np.arctan2(d[:, 1], d[:, 0]) - X[m, HEADING]))
            off = off[np.hypot(d[:, 0], d[:, 1]) > 1e-6]
            worst = float(off.max()) if len(off) else 0.0
            if worst > pa.tolerance_rad + tol.phi_rad:
                reasons.append(f"segment {seg.index} points {math.degrees(worst):.2f} deg away from "
                               f"({pa.x_m:g}, {pa.y_m:g}), tolerance {math.degrees(pa.tolerance_rad):g} deg")
    return reasons


def check_field(check: Verification, sim, problem, phase_times_s, tol) -> Verification:
    """``check`` with the field's checks added (unchanged for a problem without a field).

    Parameters
    ----------
    check : Verification
        The verdict on the robot's limits and the goal.
    sim : Resimulation
        The dense re-simulation.
    problem : Problem
        Its ``field_layout`` and robot (footprint radius).
    phase_times_s : array_like, shape (K+1,)
        When each segment starts, and the duration [s].
    tol : Tolerances

    Returns
    -------
    Verification
        With ``min_clearance_m``, ``waypoint_errors_m`` and the reasons of any failure.
    """
    layout = problem.field_layout
    if layout.empty or not len(sim.t_s):
        return check
    from planner.field.geometry import clearance_m  # shapely only for field problems

    reasons = list(check.reasons)
    c = clearance_m(sim.states[:, POSITION], layout, problem.robot.footprint_radius_m, t_s=sim.t_s)
    c_min = float(np.min(c)) if len(c) else math.inf
    if c_min < -tol.clearance_m:
        i = int(np.argmin(c))
        reasons.append(f"the footprint overlaps an obstacle or the keep-in edge by {-1000 * c_min:.2f} mm "
                       f"at t = {sim.t_s[i]:.3f} s ({sim.states[i, 0]:.3f}, {sim.states[i, 1]:.3f})")
    errors, more = _waypoint_reasons(layout, sim, phase_times_s, tol)
    t_goal = float(phase_times_s[-1])
    if not layout.goal_window.contains(t_goal, tol.time_s):
        more.append(f"goal reached at t = {t_goal:.4f} s, outside its time window {layout.goal_window.describe()}")
    reasons += more + _segment_reasons(layout, sim, phase_times_s, tol)
    return dataclasses.replace(check, verified=not reasons, reasons=tuple(reasons), min_clearance_m=c_min,
                               waypoint_errors_m=tuple(errors))
