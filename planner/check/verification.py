"""The record of the independent check of a plan: :class:`Verification`, one :class:`LimitCheck` per limit."""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["LimitCheck", "Verification"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class LimitCheck:
    """One limit measured on the check grid.

    Attributes
    ----------
    ratio : float
        Largest use of the limit on the check grid, as a fraction of the limit itself (before
        planning margins): ``1`` is at the limit.
    worst_t_s : float
        When that largest use occurs [s].
    checked : bool
        The limit was planned and must hold (``ratio <= Tolerances.ratio``); ``False``: a physical
        limit the plan was not asked to respect (the voltages of a ``cones`` plan, the traction
        of a ``no_slip_off`` plan), reported only.
    """

    ratio: float
    worst_t_s: float
    checked: bool = True

    def to_dict(self) -> dict:
        """JSON form: ``{"ratio", "worst_t_s", "checked"}``."""
        return {"ratio": float(self.ratio), "worst_t_s": float(self.worst_t_s), "checked": bool(self.checked)}


def _ratio(limits: dict, name: str) -> float:
    entry = limits.get(name)
    return float(entry.ratio) if entry is not None else 0.0


@dataclasses.dataclass(frozen=True, kw_only=True)
class Verification:
    """Figures of the independent check of a plan (dense re-simulation through the EOM).

    Attributes
    ----------
    verified : bool
        Every checked limit's ratio <= the ratio tolerance, all goal errors within their
        tolerances and the field's checks passed.
    limits : dict of str to LimitCheck
        Every limit the plan was planned under that the check measures (the constraint objects'
        own measure: voltage, traction, wheel speed, slew rate, segment limits, user limits), and
        the robot's three physical limits also when not planned (``checked`` False), keyed by the
        limit's label.
    goal_position_error_m, goal_phi_error_rad, goal_velocity_error_m_s, goal_omega_error_rad_s : float
        Distance of the re-simulated final state from the goal.
    grid_points : int
        Number of samples of the check grid.
    integrator : str
        What re-simulated the plan.
    reasons : tuple of str
        Why ``verified`` is false (empty when true).
    field_violation_m : float
        Largest excursion outside the problem's field bounds [m] (0 inside or without bounds).
    min_clearance_m : float
        Smallest clearance of the footprint from the obstacles and the keep-in region's edge on the
        check grid [m] (negative: overlap); ``inf`` when the problem has neither.
    waypoint_errors_m : tuple of float
        Distance [m] of the re-simulated position from each waypoint at the time it is reached
        (beyond its tolerance; 0 when within).
    """

    verified: bool
    limits: dict
    goal_position_error_m: float
    goal_phi_error_rad: float
    goal_velocity_error_m_s: float
    goal_omega_error_rad_s: float
    grid_points: int
    integrator: str
    reasons: tuple = ()
    field_violation_m: float = 0.0
    min_clearance_m: float = float("inf")
    waypoint_errors_m: tuple = ()

    @property
    def max_voltage_ratio(self) -> float:
        """Largest ``|E_i| / e`` on the check grid (``limits["voltage"].ratio``)."""
        return _ratio(self.limits, "voltage")

    @property
    def max_traction_ratio(self) -> float:
        """Largest ``|T_i| / (mu N_i)`` on the check grid (``limits["traction"].ratio``)."""
        return _ratio(self.limits, "traction")

    @property
    def max_wheel_speed_ratio(self) -> float:
        """Largest ``|w_i| / u`` on the check grid (``limits["wheel_speed"].ratio``)."""
        return _ratio(self.limits, "wheel_speed")

    @property
    def checked_limits(self) -> tuple:
        """Labels of the limits that must hold (planned and measured)."""
        return tuple(k for k, v in self.limits.items() if v.checked)

    def to_dict(self) -> dict:
        """JSON-ready dict (with ``max_*_ratio`` and ``checked_limits`` as before ``limits``)."""
        d = {k: v for k, v in dataclasses.asdict(self).items() if k != "limits"}
        d.update(max_voltage_ratio=self.max_voltage_ratio, max_traction_ratio=self.max_traction_ratio,
                 max_wheel_speed_ratio=self.max_wheel_speed_ratio, checked_limits=list(self.checked_limits))
        d["limits"] = {k: v.to_dict() for k, v in self.limits.items()}
        d["reasons"] = list(self.reasons)
        d["waypoint_errors_m"] = list(self.waypoint_errors_m)
        d["min_clearance_m"] = self.min_clearance_m if np.isfinite(self.min_clearance_m) else None
        return d
