"""Checks of motions against the robot's limits, independent of how the motion was made.

* :func:`check_motion` -- Section 3, conditions 1-4: a kinematic motion (a baseline's, or any
  sampled world trajectory) against the three cones, both the rotation-invariant cones the paper
  plans with and the exact polytopes at the motion's actual heading and state.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.cones.cones import dynamics_cone, no_slip_cone, velocity_cone
from planner.motion.baselines import Samples
from planner.robot.model import Robot


@dataclasses.dataclass(frozen=True)
class ConeVerdict:
    """How a motion sits in one cone.

    Attributes
    ----------
    inside : bool
        Inside the rotation-invariant cone at every sample (the paper's planning view).
    inside_exact : bool
        Inside the exact polytope (at the motion's heading and state) at every sample.
    margin : float
        Smallest signed margin of the rotation-invariant cone (negative: outside).
    margin_exact : float
        Smallest ``1 - ratio`` of the exact polytope, where ``ratio`` is the largest actuator
        (wheel speed, voltage or traction) use as a fraction of its limit.
    worst_t_s : float
        Time [s] of the smallest rotation-invariant margin.
    """

    inside: bool
    inside_exact: bool
    margin: float
    margin_exact: float
    worst_t_s: float

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {k: (bool(v) if isinstance(v, (bool, np.bool_)) else float(v))
                for k, v in dataclasses.asdict(self).items()}


@dataclasses.dataclass(frozen=True)
class MotionCheck:
    """The verdict of :func:`check_motion` on the three cones."""

    velocity_cone: ConeVerdict
    dynamics_cone: ConeVerdict
    no_slip_cone: ConeVerdict
    peak_speed_m_s: float
    peak_accel_m_s2: float

    @property
    def feasible(self) -> bool:
        """Inside all three rotation-invariant cones (the paper's criterion)."""
        return self.velocity_cone.inside and self.dynamics_cone.inside and self.no_slip_cone.inside

    def to_dict(self) -> dict:
        """JSON-ready dict with ``feasible``, peaks and one entry per cone."""
        return {"feasible": self.feasible, "peak_speed_m_s": self.peak_speed_m_s,
                "peak_accel_m_s2": self.peak_accel_m_s2,
                "velocity_cone": self.velocity_cone.to_dict(),
                "dynamics_cone": self.dynamics_cone.to_dict(),
                "no_slip_cone": self.no_slip_cone.to_dict()}


def body_quantities(robot: Robot, s: Samples):
    """Body-frame velocity, its derivative and ``R^T a_world`` along a world motion
    (:meth:`planner.motion.baselines.Samples.in_body_frame`; ``robot`` is not needed and kept for callers)."""
    return s.in_body_frame()


def _verdict(t, invariant_margin, exact_ratio, tol):
    k = int(np.argmin(invariant_margin))
    return ConeVerdict(bool(invariant_margin.min() >= -tol), bool(exact_ratio.max() <= 1.0 + tol),
                       float(invariant_margin.min()), float(1.0 - exact_ratio.max()), float(t[k]))


def check_motion(robot: Robot, s: Samples, tol: float = 1e-9) -> MotionCheck:
    """Section 3's conditions for a sampled world motion, against the three cones.

    The exact tests: the velocity cone's ratio ``max |w_i| / u``; the dynamics cone's is
    state-dependent, the voltages the EOM needs for this motion (:meth:`Robot.voltages`, the
    inverse dynamics at each sample; least-norm traction when N > 3) as a fraction of ``e``; the
    no-slip cone's is its ratio, the least ``max |T_i| / (mu m g / N)`` that gives ``R^T a_world``.

    Parameters
    ----------
    robot : Robot
    s : Samples
        The motion, densely sampled (n samples).
    tol : float
        Tolerance on the margins (dimensionless).

    Returns
    -------
    MotionCheck
    """
    v_body, dv_body, a_body = body_quantities(robot, s)
    vc, dc, nc = velocity_cone(robot), dynamics_cone(robot), no_slip_cone(robot)
    volts = robot.voltages(v_body, dv_body)
    return MotionCheck(
        velocity_cone=_verdict(s.t, vc.invariant.margin(v_body), vc.ratio(v_body), tol),
        dynamics_cone=_verdict(s.t, dc.invariant.margin(dv_body),
                               np.abs(volts).max(axis=1) / robot.voltage_max_V, tol),
        no_slip_cone=_verdict(s.t, nc.invariant.margin(a_body), nc.ratio(a_body), tol),
        peak_speed_m_s=float(s.speed_m_s.max()), peak_accel_m_s2=float(s.accel_m_s2.max()),
    )
