"""Independent verification of a plan: dense re-simulation of its controls.

Nothing the planner returns is called feasible before this check. For a dynamic plan
(``full``, ``no_slip_off``) the held voltages are integrated from the start state through
the EOM with the one ZOH integrator (:mod:`planner.robot.integrate`: scipy DOP853 or CVODES,
rtol = atol = 1e-10), interval by interval, on a grid at least 10x finer than the collocation
points, each interval sampled at both of its ends under its own control. For a ``cones`` plan the held accelerations are
integrated exactly (they are piecewise constant). On that grid the check evaluates the
voltage, traction and wheel-speed ratios to the robot's limits (before planning margins)
and the final state's distance from the goal.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.motion.baselines import Samples
from planner.motion.membership import body_quantities
from planner.robot.integrate import INTEGRATORS, ZOHIntegrator
from planner.robot.model import HEADING, POSE, TWIST, Robot, to_world

__all__ = ["INTEGRATORS", "Resimulation", "resimulate_accelerations", "resimulate_ramps", "resimulate_voltages"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class Resimulation:
    """The dense re-simulated trajectory of a plan (arrays on the check grid, n points).

    Attributes
    ----------
    t_s : ndarray, shape (n,)
    states : ndarray, shape (n, 6)
        ``(x, y, phi, vx_body, vy_body, omega)``.
    controls : ndarray, shape (n, nu)
        The plan's own control in force (voltages or world accelerations).
    accelerations : ndarray, shape (n, 3)
        World accelerations [m/s^2, m/s^2, rad/s^2].
    wheel_speeds_rad_s, traction_N, voltages_V : ndarray, shape (n, N)
    """

    t_s: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    accelerations: np.ndarray
    wheel_speeds_rad_s: np.ndarray
    traction_N: np.ndarray
    voltages_V: np.ndarray


def resimulate_voltages(robot: Robot, x0, times_s, voltages_V, points_per_interval: int,
                        integrator: ZOHIntegrator | str = "scipy") -> Resimulation:
    """Integrate held voltages through the EOM; sample each interval at both ends under its own control.

    Parameters
    ----------
    robot : Robot
    x0 : array_like, shape (6,)
        Start state (pose + body velocity).
    times_s : array_like, shape (K+1,)
    voltages_V : array_like, shape (K, N)
    points_per_interval : int
    integrator : ZOHIntegrator or str
        An integrator of ``robot.dynamics`` or a backend name (``"scipy"``, ``"cvodes"``).
    """
    if isinstance(integrator, str):
        integrator = robot.integrator(integrator)
    run = integrator.run(x0, times_s, voltages_V, points_per_interval=points_per_interval)
    return _through_eom(robot, run.t_s, run.states, run.controls, run.controls)


def _through_eom(robot: Robot, t_s, X, E, controls) -> Resimulation:
    """The record of re-simulated states ``X`` (n, 6) under voltages ``E`` (n, N): accelerations,
    wheel speeds and traction from the one EOM."""
    xdot, T = robot.f_and_traction(X, E)
    a_body = robot.body_acceleration(X[:, TWIST], xdot[:, TWIST])
    return Resimulation(t_s=t_s, states=X, controls=controls, accelerations=to_world(X[:, HEADING], a_body),
                        wheel_speeds_rad_s=robot.wheel_speeds(X[:, TWIST]), traction_N=T, voltages_V=E)


def resimulate_ramps(robot: Robot, x0, times_s, slew_V_s, points_per_interval: int,
                     integrator: ZOHIntegrator) -> Resimulation:
    """Integrate ramped voltages: the state ``(pose, body velocity, E)`` under slew rates held per interval.

    Parameters
    ----------
    robot : Robot
    x0 : array_like, shape (6 + N,)
        Start state and the start voltages [V].
    times_s : array_like, shape (K+1,)
    slew_V_s : array_like, shape (K, N)
        Voltage slew rates [V/s] held per interval.
    points_per_interval : int
    integrator : ZOHIntegrator
        Of the ramp model's augmented dynamics (:meth:`planner.ocp.models.RampModel.integrator`).
    """
    run = integrator.run(x0, times_s, slew_V_s, points_per_interval=points_per_interval)
    n = robot.wheel_count
    return _through_eom(robot, run.t_s, run.states[:, :-n], run.states[:, -n:], run.controls)


def resimulate_accelerations(robot: Robot, x0, times_s, accel, points_per_interval: int) -> Resimulation:
    """Exact integration of held world accelerations (the ``cones`` model).

    ``x0`` is ``(x, y, phi, xdot, ydot, phidot)`` (world velocity); the returned states hold the
    body velocity, and the traction and voltages are those the EOM needs (the one inverse dynamics).
    """
    p, v = np.asarray(x0[POSE], float), np.asarray(x0[TWIST], float)
    ts, P, Vv, A = [], [], [], []
    for k, a in enumerate(np.asarray(accel, float)):
        t0, t1 = times_s[k], times_s[k + 1]
        te = np.linspace(t0, t1, points_per_interval)
        s = (te - t0)[:, None]
        ts.append(te)
        P.append(p + v * s + 0.5 * a * s**2)
        Vv.append(v + a * s)
        A.append(np.repeat(a[None], len(te), 0))
        p, v = P[-1][-1], Vv[-1][-1]
    samples = Samples(np.concatenate(ts), np.concatenate(P), np.concatenate(Vv), np.concatenate(A))
    v_body, dv_body, _ = body_quantities(robot, samples)
    T, E = robot.inverse_dynamics(v_body, dv_body)
    return Resimulation(t_s=samples.t, states=np.column_stack([samples.pose, v_body]),
                        controls=samples.acceleration, accelerations=samples.acceleration,
                        wheel_speeds_rad_s=robot.wheel_speeds(v_body), traction_N=T, voltages_V=E)
