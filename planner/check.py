"""Checks of motions against the robot's limits, independent of how the motion was made.

* :func:`check_motion` -- Section 3, conditions 1-4: a kinematic motion (a baseline's, or any
  sampled world trajectory) against the three cones, both the rotation-invariant cones the paper
  plans with and the exact polytopes at the motion's actual heading and state.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .baselines import Samples
from .cones import dynamics_cone, no_slip_cone, velocity_cone
from .model import S_MATRIX, Robot, rotation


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
    """Body-frame velocity, its derivative and ``R^T a_world`` along a world motion.

    Returns
    -------
    v_body, dv_body, a_body : ndarray, shape (n, 3)
        ``R^T v_world``; ``d/dt v_body = R^T a_world - phidot S v_body``; ``R^T a_world``.
    """
    Rt = np.transpose(rotation(s.pose[:, 2]), (0, 2, 1))
    v_body = np.einsum("nij,nj->ni", Rt, s.velocity)
    a_body = np.einsum("nij,nj->ni", Rt, s.acceleration)
    dv_body = a_body - s.velocity[:, 2:3] * (v_body @ S_MATRIX.T)
    return v_body, dv_body, a_body


def _verdict(t, invariant_margin, exact_ratio, tol):
    k = int(np.argmin(invariant_margin))
    return ConeVerdict(bool(invariant_margin.min() >= -tol), bool(exact_ratio.max() <= 1.0 + tol),
                       float(invariant_margin.min()), float(1.0 - exact_ratio.max()), float(t[k]))


def check_motion(robot: Robot, s: Samples, tol: float = 1e-9) -> MotionCheck:
    """Section 3's conditions for a sampled world motion, against the three cones.

    The dynamics cone's exact test is the state-dependent one: the voltages that the EOM (20)
    needs for this motion (inverse dynamics at each sample), as a fraction of ``e``.

    Parameters
    ----------
    robot : Robot
    s : Samples
        The motion, densely sampled.
    tol : float
        Tolerance on the margins (dimensionless).
    """
    v_body, dv_body, a_body = body_quantities(robot, s)
    vc, dc, nc = velocity_cone(robot), dynamics_cone(robot), no_slip_cone(robot)
    w = robot.wheel_speeds(v_body)
    wdot = robot.wheel_speeds(dv_body)
    volts = robot.voltages(w, wdot)
    return MotionCheck(
        velocity_cone=_verdict(s.t, vc.invariant.margin(v_body), vc.ratio(v_body), tol),
        dynamics_cone=_verdict(s.t, dc.invariant.margin(dv_body),
                               np.abs(volts).max(axis=1) / robot.voltage_max_V, tol),
        no_slip_cone=_verdict(s.t, nc.invariant.margin(a_body), nc.ratio(a_body), tol),
        peak_speed_m_s=float(s.speed_m_s.max()), peak_accel_m_s2=float(s.accel_m_s2.max()),
    )
