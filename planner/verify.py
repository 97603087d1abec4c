"""Independent verification of a plan: dense re-simulation of its controls.

Nothing the planner returns is called feasible before this check. For a dynamic plan
(``full``, ``no_slip_off``) the held voltages are integrated from the start state through
the EOM with ``scipy.integrate.solve_ivp`` (DOP853, rtol = atol = 1e-10), interval by
interval, on a grid at least 10x finer than the collocation points, each interval sampled
at both of its ends under its own control. For a ``cones`` plan the held accelerations are
integrated exactly (they are piecewise constant). On that grid the check evaluates the
voltage, traction and wheel-speed ratios to the robot's limits (before planning margins)
and the final state's distance from the goal.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.integrate import solve_ivp

from .baselines import Samples
from .check import body_quantities
from .model import S_MATRIX, Robot, rotation
from .result import Verification


@dataclasses.dataclass(frozen=True)
class Tolerances:
    """Acceptance thresholds of the verification.

    Attributes
    ----------
    ratio : float
        Largest accepted limit use (1.005: 0.5 % over a limit between grid points).
    position_m, phi_rad, velocity_m_s, omega_rad_s : float
        Largest accepted goal errors of the re-simulated final state.
    """

    ratio: float = 1.005
    position_m: float = 2e-3
    phi_rad: float = 5e-3
    velocity_m_s: float = 5e-3
    omega_rad_s: float = 5e-2


@dataclasses.dataclass(frozen=True)
class Resimulation:
    """The dense re-simulated trajectory of a plan (arrays on the check grid)."""

    t_s: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    accelerations: np.ndarray
    traction_N: np.ndarray
    voltages_V: np.ndarray


def _rhs(robot: Robot):
    W2B = robot.wheel_to_body

    def f(t, x, E):
        w = x[3:]
        vb = W2B @ w
        c, s = np.cos(x[2]), np.sin(x[2])
        return np.concatenate([[c * vb[0] - s * vb[1], s * vb[0] + c * vb[1], vb[2]],
                               robot.wheel_accel(w, E)])

    return f


INTEGRATORS = {
    "scipy": "scipy solve_ivp DOP853, rtol=atol=1e-10",
    "cvodes": "CasADi CVODES (BDF), rtol=atol=1e-10",
}
_CVODES: dict = {}


def _cvodes(robot: Robot, points: int):
    """A CVODES integrator of the EOM over a normalised interval, ``p = (E, h)`` (cached)."""
    key = (robot, points)
    if key not in _CVODES:
        import casadi as ca

        x = ca.SX.sym("x", 6)
        p = ca.SX.sym("p", 4)
        _CVODES[key] = ca.integrator("check", "cvodes", {"x": x, "p": p, "ode": p[3] * robot.dynamics(x, p[:3])},
                                     0.0, list(np.linspace(0.0, 1.0, points)), {"abstol": 1e-10, "reltol": 1e-10})
    return _CVODES[key]


def resimulate_voltages(robot: Robot, x0, times_s, voltages_V, points_per_interval: int,
                        integrator: str = "scipy") -> Resimulation:
    """Integrate held voltages through the EOM; sample each interval at both ends under its own control.

    Parameters
    ----------
    integrator : str
        ``"scipy"`` (``solve_ivp`` DOP853, the default) or ``"cvodes"`` (CasADi's CVODES, ~5x faster:
        for re-planning loops). Both at rtol = atol = 1e-10.
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {sorted(INTEGRATORS)}, got {integrator!r}")
    f = _rhs(robot)
    F = _cvodes(robot, points_per_interval) if integrator == "cvodes" else None
    x = np.asarray(x0, float)
    ts, xs, us = [], [], []
    for k, E in enumerate(np.asarray(voltages_V, float)):
        t0, t1 = times_s[k], times_s[k + 1]
        te = np.linspace(t0, t1, points_per_interval)
        if t1 > t0 and F is not None:
            X = np.asarray(F(x0=x, p=np.concatenate([E, [t1 - t0]]))["xf"]).T
        elif t1 > t0:
            sol = solve_ivp(f, (t0, t1), x, method="DOP853", t_eval=te, rtol=1e-10, atol=1e-10, args=(E,))
            if not sol.success:
                raise RuntimeError(f"re-simulation failed on interval {k}: {sol.message}")
            X = sol.y.T
        else:
            X = np.repeat(x[None], len(te), 0)
        x = X[-1]
        ts.append(te)
        xs.append(X)
        us.append(np.repeat(E[None], len(te), 0))
    t, X, U = np.concatenate(ts), np.concatenate(xs), np.concatenate(us)
    w = X[:, 3:]
    wdot = robot.wheel_accel(w, U)
    vb, dvb = robot.body_velocity(w), robot.body_velocity(wdot)
    T = robot.traction(vb, dvb)
    a_body = dvb + vb[:, 2:3] * (vb @ S_MATRIX.T)
    acc = np.einsum("nij,nj->ni", rotation(X[:, 2]), a_body)
    return Resimulation(t, X, U, acc, T, U)


def resimulate_accelerations(robot: Robot, x0, times_s, accel, points_per_interval: int) -> Resimulation:
    """Exact integration of held world accelerations (the ``cones`` model).

    ``x0`` is ``(x, y, phi, xdot, ydot, phidot)``; the returned states are converted to
    ``(x, y, phi, w1, w2, w3)`` and the voltages are those the EOM needs (inverse dynamics).
    """
    p, v = np.asarray(x0[:3], float), np.asarray(x0[3:], float)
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
    w = robot.wheel_speeds(v_body)
    E = robot.voltages(w, robot.wheel_speeds(dv_body))
    T = robot.traction(v_body, dv_body)
    return Resimulation(samples.t, np.column_stack([samples.pose, w]), samples.acceleration,
                        samples.acceleration, T, E)


def verify(robot: Robot, sim: Resimulation, goal_pose, goal_velocity, phi_free: bool,
           checked_limits: tuple, tol: Tolerances = Tolerances(), integrator: str = "",
           field=None) -> Verification:
    """The verdict on a re-simulated plan.

    Parameters
    ----------
    robot : Robot
    sim : Resimulation
    goal_pose : array_like, shape (3,)
        Goal ``(x, y, phi)``; ``phi`` ignored when ``phi_free``.
    goal_velocity : array_like, shape (3,)
        Goal world velocity.
    checked_limits : tuple of str
        Limits that must hold (``voltage``, ``traction``, ``wheel_speed``); all are reported.
    field : tuple ((x_min, x_max), (y_min, y_max)), optional
        Field bounds [m]; the largest excursion outside must stay within ``tol.position_m``.
    """
    rv = float(np.abs(sim.voltages_V).max() / robot.voltage_max_V) if len(sim.t_s) else 0.0
    rt = float(np.abs(sim.traction_N).max() / robot.traction_limit_N) if len(sim.t_s) else 0.0
    rw = float(np.abs(sim.states[:, 3:]).max() / robot.wheel_speed_limit_rad_s) if len(sim.t_s) else 0.0
    xf = sim.states[-1]
    v_end = robot.world_velocity(xf[2], xf[3:])
    gp = np.asarray(goal_pose, float)
    gv = np.asarray(goal_velocity, float)
    e_pos = float(np.hypot(*(xf[:2] - gp[:2])))
    e_phi = 0.0 if phi_free else float(abs(xf[2] - gp[2]))
    e_vel = float(np.hypot(*(v_end[:2] - gv[:2])))
    e_om = float(abs(v_end[2] - gv[2]))
    field_violation = 0.0
    if field is not None and len(sim.t_s):
        for i, (lo, hi) in enumerate(field):
            field_violation = max(field_violation, float(np.max(lo - sim.states[:, i])),
                                  float(np.max(sim.states[:, i] - hi)))
    reasons = []
    if field_violation > tol.position_m:
        reasons.append(f"leaves the field by {field_violation:.3g} m")
    for name, r in (("voltage", rv), ("traction", rt), ("wheel_speed", rw)):
        if name in checked_limits and r > tol.ratio:
            reasons.append(f"{name} ratio {r:.4f} > {tol.ratio}")
    for name, e, lim, unit in (("position", e_pos, tol.position_m, "m"), ("heading", e_phi, tol.phi_rad, "rad"),
                               ("velocity", e_vel, tol.velocity_m_s, "m/s"),
                               ("angular velocity", e_om, tol.omega_rad_s, "rad/s")):
        if not e <= lim:
            reasons.append(f"goal {name} error {e:.3g} {unit} > {lim:g} {unit}")
    return Verification(not reasons, rv, rt, rw, e_pos, e_phi, e_vel, e_om, len(sim.t_s), integrator,
                        tuple(checked_limits), tuple(reasons), max(field_violation, 0.0))
