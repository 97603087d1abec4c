"""Segment limits: what holds on one segment (phase) of a field plan -- a speed limit, a turn-rate
limit, pointing the body at a point -- and the share of a limit the optimizer plans to
(:data:`SEGMENT_LIMIT_SHARE`). Re-exported by :mod:`planner.ocp.field_limits`.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from planner.ocp.constraint import Constraint
from planner.ocp.field_rows import _StateRows
from planner.robot.model import HEADING, POSITION, TWIST, to_world

__all__ = ["SEGMENT_LIMIT_SHARE", "PointAtLimit", "SpeedLimit", "TurnRateLimit"]


#: fraction of a segment's speed or turn-rate limit the optimizer plans to, so that the motion
#: between its points (checked densely, 0.5 % accepted) keeps the limit; where it does not, the
#: local back-off tightens the intervals that cross it. 0.995 (was 0.975, which cost field_lane
#: 1.4 %: 5.8350 -> 5.7550 s, both verified; 1.0035 of the independent reference's limit, was 1.0175)
SEGMENT_LIMIT_SHARE = 0.995


class SpeedLimit(_StateRows):
    """``|v|^2 / (0.995 v_max)^2 <= 1`` on one segment (the body speed equals the world speed).

    Parameters
    ----------
    phase : int
        The segment.
    max_speed_m_s : float
        [m/s].
    """

    name = "segment_speed"
    ratio_power = 2   # the rows bound the squared speed

    def __init__(self, phase: int, max_speed_m_s: float):
        self.phase = int(phase)
        self.max_speed_m_s = float(max_speed_m_s)

    def ratios(self, robot, sim, phase_times_s=None):
        """The world speed over ``max_speed_m_s`` on this segment's grid points (0 elsewhere)."""
        X = sim.states
        v = to_world(X[:, HEADING], X[:, TWIST])
        return np.where(self.in_phase(sim.t_s, phase_times_s), np.hypot(v[:, 0], v[:, 1]) / self.max_speed_m_s, 0.0)

    def excess_reason(self, ratio, worst_t_s, tol):
        return (f"segment {self.phase} speed {ratio * self.max_speed_m_s:.4g} m/s > {self.max_speed_m_s:g} m/s "
                f"at t = {worst_t_s:.3f} s")

    def expression(self, model, x, u):
        return ca.sumsqr(model.world_velocity_expr(x)[:2]) / (SEGMENT_LIMIT_SHARE * self.max_speed_m_s)**2

    def bounds(self, boundary, m):
        return np.full(m, -np.inf), np.ones(m)


class TurnRateLimit(Constraint):
    """``|omega| <= 0.995 omega_max`` on one segment: bounds on the turn rate at its points.

    Parameters
    ----------
    phase : int
    max_omega_rad_s : float
        [rad/s].
    """

    name = "segment_omega"
    reads_interval_scale = True

    def __init__(self, phase: int, max_omega_rad_s: float):
        self.phase = int(phase)
        self.max_omega_rad_s = float(max_omega_rad_s)

    def ratios(self, robot, sim, phase_times_s=None):
        """The turn rate over ``max_omega_rad_s`` on this segment's grid points (0 elsewhere)."""
        om = np.abs(np.asarray(sim.states, float)[:, TWIST.stop - 1])
        return np.where(self.in_phase(sim.t_s, phase_times_s), om / self.max_omega_rad_s, 0.0)

    def excess_reason(self, ratio, worst_t_s, tol):
        return (f"segment {self.phase} turn rate {ratio * self.max_omega_rad_s:.4g} rad/s > "
                f"{self.max_omega_rad_s:g} rad/s at t = {worst_t_s:.3f} s")

    def narrow(self, model, box, boundary):
        w = SEGMENT_LIMIT_SHARE * self.max_omega_rad_s
        factor = (getattr(boundary, "interval_scale", None) or {}).get(self.name)   # the local back-off
        box.phase_states(TWIST.stop - 1, -w, w, self.phase, factor)


class PointAtLimit(_StateRows):
    """The body x axis within ``tol`` of the direction to a point, on one segment.

    With ``(c, s) = (cos phi, sin phi)`` and ``d = target - p``: ``dot = c d_x + s d_y``,
    ``cross = c d_y - s d_x``; the rows ``cross - tan(tol) dot <= 0`` and
    ``-cross - tan(tol) dot <= 0`` say the angle is at most ``tol`` (and the point is ahead).

    Parameters
    ----------
    phase : int
    target : tuple of 2 float
        [m].
    tolerance_rad : float
        In ``(0, pi/2)``.
    """

    name = "point_at"

    def __init__(self, phase: int, target, tolerance_rad: float):
        self.phase = int(phase)
        self.target = (float(target[0]), float(target[1]))
        self.tolerance_rad = float(tolerance_rad)

    def expression(self, model, x, u):
        c, s = ca.cos(x[HEADING]), ca.sin(x[HEADING])
        d = ca.DM(self.target) - x[POSITION]
        dot = c * d[0] + s * d[1]
        cross = c * d[1] - s * d[0]
        k = math.tan(self.tolerance_rad)
        return ca.vertcat(cross - k * dot, -cross - k * dot)

    def bounds(self, boundary, m):
        return np.full(m, -np.inf), np.zeros(m)
