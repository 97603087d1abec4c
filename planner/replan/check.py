"""The re-planner's check: one compiled CVODES sweep over the whole mesh.

:func:`planner.check.resimulate.resimulate_voltages` calls CVODES once per interval from Python (about
0.45 ms each: 45 ms for 100 intervals whatever the grid). :class:`MeshCheck` compiles, for one
mesh size, the interval step (CVODES over a normalised interval, the control and the interval
length as parameters) rolled over the ``K`` intervals with ``mapaccum``: one call, the same
integrator and tolerances (``rtol = atol = 1e-10``), the same grid layout (each interval sampled
at both ends under its own control), the same verdict (:func:`planner.check.verdict.verify`).
"""

from __future__ import annotations

import copy
import os
import tempfile

import casadi as ca
import numpy as np

from planner.check.resimulate import Resimulation
from planner.robot.model import HEADING, TWIST, to_world

#: What re-simulates a re-planned motion (for reports).
DESCRIPTION = "CasADi CVODES (BDF), rtol=atol=1e-10, one compiled sweep"


class MeshCheck:
    """Dense re-simulation of ``K`` held controls through the EOM in one CasADi call.

    The controls are the robot's voltages (held per interval), or with ``ramp`` the voltage slew
    rates of the ramp model (:class:`~planner.ocp.models.RampModel`: state ``(pose, body velocity,
    E)``, each voltage ramping linearly across an interval).

    Parameters
    ----------
    robot : Robot
    intervals : int
        Number of held controls ``K`` (the mesh size).
    points_per_interval : int
        Grid points per interval, both ends included (>= 2).
    rtol, atol : float
        CVODES tolerances.
    backend : str
        ``"cvodes"`` (BDF, variable step) or ``"rk4"`` (classical Runge-Kutta, ``rk_steps`` fixed steps
        between grid points).
    rk_steps : int
        RK4 steps per grid spacing (default 4: on a 100-interval Table III plan, 5 points per interval,
        the states within 6.6e-8 of CVODES at rtol = atol = 1e-10 and the traction within 5.4e-8 N,
        1.5 ms per check; 8 steps: 9.1e-9, 2.3 ms; 2 steps: 1.1e-6, 1.1 ms).
    jit : bool
        ``rk4``: compile the interval step to machine code with the system's C compiler (CasADi's
        ``jit``, ``-O2``; about 0.8 s once): the same numbers, 2.5 ms -> 0.31 ms per 100-interval
        sweep (measured). Without a working compiler the step stays CasADi's virtual machine.
    ramp : bool
        The controls are slew rates [V/s] and the state carries the voltages (the ramp model's
        ``dynamics``).
    """

    def __init__(self, robot, intervals: int, points_per_interval: int, rtol: float = 1e-10, atol: float = 1e-10,
                 backend: str = "cvodes", rk_steps: int = 4, jit: bool = False, ramp: bool = False):
        if points_per_interval < 2:
            raise ValueError("points_per_interval must be >= 2")
        self.robot = robot
        self.intervals = int(intervals)
        self.ppi = int(points_per_interval)
        self.ramp = bool(ramp)
        f = _ramp_dynamics(robot) if self.ramp else robot.dynamics
        nx, nu = f.size1_in(0), f.size1_in(1)
        self.nx, self.nu = nx, nu
        x = ca.SX.sym("x", nx)
        p = ca.SX.sym("p", nu + 1)
        taus = np.linspace(0.0, 1.0, self.ppi)[1:].tolist()
        if backend == "cvodes":
            cv = ca.integrator("replan_check", "cvodes", {"x": x, "p": p, "ode": p[nu] * f(x, p[:nu])}, 0.0, taus,
                               {"abstol": float(atol), "reltol": float(rtol)})
            xm, pm = ca.MX.sym("x", nx), ca.MX.sym("p", nu + 1)
            X = ca.horzcat(xm, cv(x0=xm, p=pm)["xf"])
            args = (xm, pm)
        elif backend == "rk4":
            X = _rk4_grid(f, x, p, self.ppi - 1, int(rk_steps))
            args = (x, p)
        else:
            raise ValueError(f"backend must be 'cvodes' or 'rk4', got {backend!r}")
        u = ca.repmat(args[1][:nu], 1, self.ppi)
        n6 = TWIST.stop
        volts = X[n6:, :] if self.ramp else u     # the voltages in force at each grid point
        step = ca.Function("step", list(args), [X[:, -1], X, f.map(self.ppi)(X, u),
                                                 robot.traction_function.map(self.ppi)(X[:n6, :], volts)])
        self.backend = backend
        self.description = (DESCRIPTION if backend == "cvodes" else
                            f"RK4, {int(rk_steps)} fixed steps per grid spacing, one compiled sweep")
        self.jit = False
        if jit and backend == "rk4":
            step, self.jit = compiled(step)
        self._step = step
        self._sweep = step.mapaccum("sweep", self.intervals)

    def with_intervals(self, intervals: int) -> "MeshCheck":
        """The same check (integrator, grid per interval, compiled step) for ``intervals`` held controls."""
        other = copy.copy(self)
        other.intervals = int(intervals)
        other._sweep = self._step.mapaccum("sweep", other.intervals)
        return other

    def run(self, x0, times_s, voltages_V) -> Resimulation:
        """Re-simulate from ``x0``.

        Parameters
        ----------
        x0 : array_like, shape (6,), or (6 + N,) with ``ramp``
            Start state (pose, body velocity; with ``ramp`` the start voltages [V] too).
        times_s : array_like, shape (K+1,)
            Switching times [s].
        voltages_V : array_like, shape (K, N)
            Held voltages [V], or with ``ramp`` the held slew rates [V/s].

        Returns
        -------
        Resimulation
            On ``K * points_per_interval`` points (its ``states`` the robot's 6; ``voltages_V`` the
            voltages in force, ramped with ``ramp``; ``controls`` the held controls).
        """
        times_s = np.asarray(times_s, float)
        U = np.asarray(voltages_V, float).reshape(self.intervals, self.nu)
        P = np.vstack([U.T, np.diff(times_s)[None]])
        _, X, xdot, T = (np.asarray(r).T for r in self._sweep(np.asarray(x0, float), P))
        tau = np.linspace(0.0, 1.0, self.ppi)
        t = (times_s[:-1, None] + tau[None] * np.diff(times_s)[:, None]).ravel()
        Ug = np.repeat(U, self.ppi, axis=0)
        robot = self.robot
        n6 = TWIST.stop
        E = X[:, n6:] if self.ramp else Ug
        X = X[:, :n6]
        a_body = robot.body_acceleration(X[:, TWIST], xdot[:, TWIST])
        return Resimulation(t_s=t, states=X, controls=Ug, accelerations=to_world(X[:, HEADING], a_body),
                            wheel_speeds_rad_s=robot.wheel_speeds(X[:, TWIST]), traction_N=T, voltages_V=E)


def _ramp_dynamics(robot) -> ca.Function:
    """The ramp model's dynamics ``d/dt (state, E) = (f(state, E), s)`` under slew rates ``s`` [V/s]
    (:class:`~planner.ocp.models.RampModel`'s own)."""
    from planner.ocp.models import FULL, RampModel

    return RampModel(robot, FULL).dynamics


def compiled(fn: ca.Function) -> tuple[ca.Function, bool]:
    """``(fn compiled to machine code, True)`` by the system's C compiler (CasADi's ``jit``, ``-O2``), or
    ``(fn, False)`` when that fails (no compiler): the same function either way."""
    directory = os.path.join(tempfile.gettempdir(), "")   # its C file there, not in the working directory
    try:
        out = ca.Function(f"{fn.name()}_jit", fn.sx_in(), fn.call(fn.sx_in(), True),
                          {"jit": True, "compiler": "shell",
                           "jit_options": {"flags": ["-O2"], "verbose": False, "directory": directory}})
        out(*[ca.DM.zeros(fn.sparsity_in(i)) for i in range(fn.n_in())])
        return out, True
    except (RuntimeError, NotImplementedError):
        return fn, False


def rk4(f, x, u, dt, steps: int):
    """``steps`` classical RK4 steps of ``dx/dt = f(x, u)`` of length ``dt`` each (SX or MX)."""
    for _ in range(steps):
        k1 = f(x, u)
        k2 = f(x + dt / 2 * k1, u)
        k3 = f(x + dt / 2 * k2, u)
        k4 = f(x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def _rk4_grid(f, x, p, spacings: int, steps: int):
    """States (nx, spacings+1) on one interval's grid, start included: classical RK4 in SX."""
    nu = p.shape[0] - 1
    u, dt = p[:nu], p[nu] / (spacings * steps)
    xs = [x]
    for _ in range(spacings):
        xs.append(rk4(f, xs[-1], u, dt, steps))
    return ca.horzcat(*xs)


__all__ = ["DESCRIPTION", "MeshCheck", "compiled", "rk4"]
