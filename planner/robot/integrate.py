"""The one zero-order-hold integrator: a dynamics function under piecewise-constant controls.

Used by :meth:`planner.robot.model.Robot.simulate`, the verification of every plan
(:mod:`planner.check.resimulate`) and the CLI alike. Two backends, both at ``rtol = atol = 1e-10`` by
default:

* ``"cvodes"`` -- CasADi's CVODES (BDF), the default of the check: several times faster for
  long plans;
* ``"scipy"`` -- ``scipy.integrate.solve_ivp`` with DOP853 (explicit Runge-Kutta 8(5,3)),
  imported when first used.

The two are independent implementations: they are tested against each other.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

#: Backends of :class:`ZOHIntegrator`, with what the verification reports.
INTEGRATORS = {
    "scipy": "scipy solve_ivp DOP853, rtol=atol=1e-10",
    "cvodes": "CasADi CVODES (BDF), rtol=atol=1e-10",
}


@dataclasses.dataclass(frozen=True)
class ZOHRun:
    """Samples of a zero-order-hold integration.

    Attributes
    ----------
    t_s : ndarray, shape (n,)
        Sample times [s] (an interval's end and the next one's start appear both, at the same time).
    states : ndarray, shape (n, nx)
    controls : ndarray, shape (n, nu)
        The control in force at each sample (the interval's own at a switch).
    """

    t_s: np.ndarray
    states: np.ndarray
    controls: np.ndarray


class ZOHIntegrator:
    """Integrates ``xdot = f(x, u)`` with ``u`` held on each interval.

    Parameters
    ----------
    dynamics : casadi.Function
        ``f(x[nx], u[nu]) -> xdot[nx]``.
    backend : str
        ``"scipy"`` or ``"cvodes"`` (:data:`INTEGRATORS`).
    rtol, atol : float
        Tolerances of the backend.
    rhs : callable, optional
        ``rhs(x, u) -> xdot`` (NumPy) evaluating the same function as ``dynamics`` for the scipy
        backend, which calls it once per step stage (a CasADi call costs ~100 us there).
    """

    def __init__(self, dynamics: ca.Function, backend: str = "scipy", rtol: float = 1e-10, atol: float = 1e-10,
                 rhs=None):
        if backend not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {sorted(INTEGRATORS)}, got {backend!r}")
        self.dynamics = dynamics
        self.backend = backend
        self.rtol, self.atol = float(rtol), float(atol)
        self.rhs = rhs
        self.nx = dynamics.size1_in(0)
        self.nu = dynamics.size1_in(1)
        self._cvodes: dict = {}
        self._sweeps: dict = {}

    @property
    def description(self) -> str:
        """What integrates (for reports)."""
        return INTEGRATORS[self.backend] if (self.rtol, self.atol) == (1e-10, 1e-10) else \
            f"{INTEGRATORS[self.backend].split(',')[0]}, rtol={self.rtol:g}, atol={self.atol:g}"

    def _cvodes_on(self, taus: tuple) -> ca.Function:
        """CVODES over a normalised interval ``[0, 1]`` with output times ``taus``, ``p = (u, h)``."""
        if taus not in self._cvodes:
            x = ca.SX.sym("x", self.nx)
            p = ca.SX.sym("p", self.nu + 1)
            ode = p[self.nu] * self.dynamics(x, p[: self.nu])
            self._cvodes[taus] = ca.integrator("zoh", "cvodes", {"x": x, "p": p, "ode": ode}, 0.0, list(taus),
                                               {"abstol": self.atol, "reltol": self.rtol})
        return self._cvodes[taus]

    def _sweep(self, points: int, intervals: int) -> ca.Function:
        """CVODES over ``intervals`` consecutive normalised intervals in one call (a ``mapaccum`` of
        :meth:`_cvodes_on` on ``points`` equally spaced points): ``(x0, P[nu+1, K]) -> (ends[nx, K], X)``,
        ``ends`` each interval's end state, ``X`` its states after the start, stacked per interval."""
        key = (points, intervals)
        if key not in self._sweeps:
            one = self._cvodes_on(tuple(np.linspace(0.0, 1.0, points)[1:].tolist()))
            x = ca.MX.sym("x", self.nx)
            p = ca.MX.sym("p", self.nu + 1)
            xf = one(x0=x, p=p)["xf"]
            step = ca.Function("zoh_step", [x, p], [xf[:, -1], ca.vec(xf)])
            self._sweeps[key] = step.mapaccum("zoh_sweep", intervals)
        return self._sweeps[key]

    def _run_grid(self, x0, times_s, U, points: int) -> ZOHRun:
        """:meth:`run` on ``points`` equally spaced points per interval, all intervals in one CVODES call."""
        K = len(U)
        H = np.diff(times_s)
        P = np.ascontiguousarray(np.column_stack([U, H]), float)      # column-major (nu + 1, K)
        ends, inner = np.empty((K, self.nx)), np.empty((K, points - 1, self.nx))
        buf, run = self._sweep(points, K).buffer()                   # NumPy memory in and out, no copies
        buf.set_arg(0, memoryview(np.ascontiguousarray(x0, float)))
        buf.set_arg(1, memoryview(P))
        buf.set_res(0, memoryview(ends))
        buf.set_res(1, memoryview(inner))
        run()
        starts = np.vstack([x0[None], ends[:-1]])
        X = np.concatenate([starts[:, None], inner], axis=1).reshape(-1, self.nx)
        t = times_s[:-1, None] + H[:, None] * np.linspace(0.0, 1.0, points)[None]
        t[:, -1] = times_s[1:]
        return ZOHRun(t.ravel(), X, np.repeat(U, points, axis=0))

    def _interval(self, x, u, t0, t1, te, k):
        """States at times ``te`` (sorted, in ``[t0, t1]``, ending at ``t1``) from ``x`` at ``t0``."""
        if self.backend == "cvodes":
            taus = tuple(np.round((te - t0) / (t1 - t0), 15).tolist())
            if taus[0] == 0.0:  # CVODES output grids start after the initial time
                rest = self._cvodes_on(taus[1:])(x0=x, p=np.append(u, t1 - t0))["xf"] if len(taus) > 1 else None
                return np.vstack([x[None]] + ([np.asarray(rest).T] if rest is not None else []))
            return np.asarray(self._cvodes_on(taus)(x0=x, p=np.append(u, t1 - t0))["xf"]).T
        from scipy.integrate import solve_ivp  # only for this backend (0.4 s to import)

        f = self.dynamics
        if self.rhs is not None:
            def rhs(t, y, fn=self.rhs):
                return fn(y, u)
        else:
            def rhs(t, y):
                return np.asarray(f(y, u)).ravel()

        sol = solve_ivp(rhs, (t0, t1), x, method="DOP853", t_eval=te, rtol=self.rtol, atol=self.atol)
        if not sol.success:
            raise RuntimeError(f"integration failed on interval {k}: {sol.message}")
        return sol.y.T

    def run(self, x0, times_s, controls, points_per_interval: int | None = None, t_eval=None) -> ZOHRun:
        """Integrate from ``x0`` with control ``k`` held on ``[times_s[k], times_s[k+1])``.

        Parameters
        ----------
        x0 : array_like, shape (nx,)
        times_s : array_like, shape (K+1,)
            Control switching times [s].
        controls : array_like, shape (K, nu)
        points_per_interval : int, optional
            Sample each interval at this many equally spaced points, both ends included (each
            end under the interval's own control): the check grid.
        t_eval : array_like, optional
            Or sample at these sorted times inside ``[times_s[0], times_s[-1]]``.
        """
        times_s = np.asarray(times_s, float)
        U = np.asarray(controls, float).reshape(-1, self.nu)
        if points_per_interval is None and t_eval is None:
            t_eval = times_s
        t_eval = None if t_eval is None else np.asarray(t_eval, float)
        x = np.asarray(x0, float).copy()
        if (self.backend == "cvodes" and points_per_interval is not None and points_per_interval >= 2
                and len(U) and np.all(np.diff(times_s) > 0)):
            return self._run_grid(x, times_s, U, int(points_per_interval))
        ts, xs, us = [], [], []
        for k in range(len(U)):
            t0, t1 = times_s[k], times_s[k + 1]
            if points_per_interval is not None:
                te = np.linspace(t0, t1, points_per_interval)
                keep = len(te)
            else:
                last = k == len(U) - 1
                te = t_eval[(t_eval >= t0) & ((t_eval < t1) | (last & (t_eval <= t1)))]
                keep = len(te)
                te = np.append(te[te < t1], t1) if t1 > t0 else te
            if t1 > t0:
                X = self._interval(x, U[k], t0, t1, te, k)
                x = X[-1]
                X = X[:keep]
            else:
                X = np.repeat(x[None], keep, 0)
            ts.append(te[:keep])
            xs.append(X.reshape(-1, self.nx))
            us.append(np.repeat(U[k][None], keep, 0))
        if not ts:
            return ZOHRun(np.zeros(0), np.zeros((0, self.nx)), np.zeros((0, self.nu)))
        return ZOHRun(np.concatenate(ts), np.concatenate(xs), np.concatenate(us))


def zoh_simulate(dynamics: ca.Function, x0, times_s, controls, points_per_interval: int | None = None,
                 t_eval=None, integrator: str = "scipy", rtol: float = 1e-10, atol: float = 1e-10) -> ZOHRun:
    """One-shot :meth:`ZOHIntegrator.run` (builds the integrator; keep a :class:`ZOHIntegrator` to reuse it)."""
    return ZOHIntegrator(dynamics, integrator, rtol, atol).run(x0, times_s, controls, points_per_interval, t_eval)
