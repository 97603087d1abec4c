"""The verdict on a re-simulated plan: every planned limit measured, the goal reached, the field kept.

:func:`verify` loops over the plan's constraint objects: each limit that can measure itself on a
re-simulation (``Constraint.ratios``, :mod:`planner.ocp.limits`) is measured on the dense grid and
must stay within :attr:`Tolerances.ratio` of its limit; the robot's three physical limits
(:data:`planner.check.measures.PHYSICAL`) are reported for every plan, also when they were not
planned. This module imports no optimizer: the constraint objects are passed in.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.check.measures import PHYSICAL
from planner.check.verification import LimitCheck, Verification
from planner.robot.model import HEADING, POSITION, TWIST, Robot, to_world

__all__ = ["Tolerances", "measured_limits", "verify"]


@dataclasses.dataclass(frozen=True)
class Tolerances:
    """Acceptance thresholds of the verification.

    Attributes
    ----------
    ratio : float
        Largest accepted limit use (1.005: 0.5 % over a limit between grid points).
    position_m, phi_rad, velocity_m_s, omega_rad_s : float
        Largest accepted goal errors of the re-simulated final state (and waypoint errors beyond
        a waypoint's own tolerance; ``phi_rad`` also bounds a point-at excess).
    clearance_m : float
        Largest accepted overlap of the footprint with an obstacle or the keep-in region's edge
        between grid points [m].
    time_s : float
        Largest accepted arrival outside a waypoint's or the goal's time window [s].
    """

    ratio: float = 1.005
    clearance_m: float = 1e-3
    time_s: float = 1e-6
    position_m: float = 2e-3
    phi_rad: float = 5e-3
    velocity_m_s: float = 5e-3
    omega_rad_s: float = 5e-2


class _Physical:
    """A physical limit given by name (``"voltage"``, ``"traction"``, ``"wheel_speed"``)."""

    def __init__(self, name: str):
        if name not in PHYSICAL:
            raise ValueError(f"unknown limit {name!r}; the physical limits are {', '.join(PHYSICAL)}")
        self.name = self.label = name

    def ratios(self, robot, sim, phase_times_s=None):
        return PHYSICAL[self.name](robot, sim)

    def excess_reason(self, ratio, worst_t_s, tol):
        return f"{self.label} ratio {ratio:.4f} > {tol}"


def measured_limits(limits) -> list:
    """The limits of ``limits`` (constraint objects or physical names) that measure themselves."""
    out = []
    for c in limits:
        c = _Physical(c) if isinstance(c, str) else c
        if callable(getattr(c, "ratios", None)):
            out.append(c)
    return out


def _limit_entries(robot, sim, limits, tol, phase_times_s) -> tuple[dict, list]:
    """``({label: LimitCheck}, reasons)``: the measured limits, then the physical ones not planned."""
    t = np.asarray(sim.t_s, float)
    entries, reasons = {}, []

    def entry(r, checked):
        if r is None or not len(t):
            return None if r is None else LimitCheck(ratio=0.0, worst_t_s=0.0, checked=checked)
        i = int(np.argmax(r))
        return LimitCheck(ratio=float(r[i]), worst_t_s=float(t[i]), checked=checked)

    for c in measured_limits(limits):
        e = entry(c.ratios(robot, sim, phase_times_s), True)
        if e is None:
            continue
        if c.label in entries:   # the same label twice: the worse counts
            e = max(e, entries[c.label], key=lambda x: x.ratio)
        entries[c.label] = e
    for c in measured_limits(limits):
        e = entries.get(c.label)
        if e is not None and e.ratio > tol.ratio and not any(r.startswith(f"{c.label} ") for r in reasons):
            reasons.append(c.excess_reason(e.ratio, e.worst_t_s, tol.ratio))
    physical = {name: entries.get(name) or entry(fn(robot, sim), False) for name, fn in PHYSICAL.items()}
    return {**physical, **{k: v for k, v in entries.items() if k not in physical}}, reasons


def verify(robot: Robot, sim, goal_pose, goal_velocity, phi_free: bool, limits, tol: Tolerances = Tolerances(),
           integrator: str = "", field=None, phase_times_s=None) -> Verification:
    """The verdict on a re-simulated plan.

    Parameters
    ----------
    robot : Robot
    sim : Resimulation
    goal_pose : array_like, shape (3,)
        Goal ``(x, y, phi)``; ``phi`` ignored when ``phi_free``.
    goal_velocity : array_like, shape (3,)
        Goal world velocity.
    limits : iterable of Constraint or str
        The plan's constraints (those with a ``ratios`` method are measured and must hold), or the
        names of physical limits (``"voltage"``, ``"traction"``, ``"wheel_speed"``).
    field : tuple ((x_min, x_max), (y_min, y_max)), optional
        Field bounds [m]; the largest excursion outside must stay within ``tol.position_m``.
    phase_times_s : array_like, shape (K+1,), optional
        Segment start times and the duration [s], for limits that apply on one segment.
    """
    entries, limit_reasons = _limit_entries(robot, sim, limits, tol, phase_times_s)
    xf = sim.states[-1]
    v_end = to_world(xf[HEADING], xf[TWIST])
    gp = np.asarray(goal_pose, float)
    gv = np.asarray(goal_velocity, float)
    e_pos = float(np.hypot(*(xf[POSITION] - gp[POSITION])))
    e_phi = 0.0 if phi_free else float(abs(xf[HEADING] - gp[HEADING]))
    e_vel = float(np.hypot(*(v_end[:2] - gv[:2])))       # translational part of the world velocity
    e_om = float(abs(v_end[2] - gv[2]))
    field_violation = 0.0
    if field is not None and len(sim.t_s):
        for i, (lo, hi) in zip(range(POSITION.start, POSITION.stop), field, strict=True):
            field_violation = max(field_violation, float(np.max(lo - sim.states[:, i])),
                                  float(np.max(sim.states[:, i] - hi)))
    reasons = []
    if field_violation > tol.position_m:
        reasons.append(f"leaves the field by {field_violation:.3g} m")
    reasons += limit_reasons
    for name, e, lim, unit in (("position", e_pos, tol.position_m, "m"), ("heading", e_phi, tol.phi_rad, "rad"),
                               ("velocity", e_vel, tol.velocity_m_s, "m/s"),
                               ("angular velocity", e_om, tol.omega_rad_s, "rad/s")):
        if not e <= lim:
            reasons.append(f"goal {name} error {e:.3g} {unit} > {lim:g} {unit}")
    return Verification(verified=not reasons, limits=entries, goal_position_error_m=e_pos, goal_phi_error_rad=e_phi,
                        goal_velocity_error_m_s=e_vel, goal_omega_error_rad_s=e_om, grid_points=len(sim.t_s),
                        integrator=integrator, reasons=tuple(reasons), field_violation_m=max(field_violation, 0.0))
