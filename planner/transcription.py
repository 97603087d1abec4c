"""Direct collocation: turning a planning model and boundary conditions into an NLP.

:class:`Collocation` (the *method*) transcribes a :class:`~planner.constraints.PlanningModel`
into a CasADi NLP over ``N`` intervals with ``degree`` collocation points each (Radau or
Legendre), free final time ``T`` and the control held constant on each interval
(zero-order hold). Path limits are imposed at every collocation point, at each interval's
start under that interval's control (the control jumps there) and, for Legendre points, at
each interval's end under that interval's control.

The NLP is built once per (robot, constraint set, mesh, free heading) and cached; boundary
conditions, margins and field bounds enter only through the variable and constraint bounds,
so a re-solve with new boundary conditions reuses the compiled solver.
"""

from __future__ import annotations

import dataclasses
from functools import cached_property

import casadi as ca
import numpy as np

#: Transcription schemes: Radau and Legendre collocation of any degree, and (as an extra)
#: separated Hermite-Simpson (degree 1: the midpoint state is the one collocation variable).
SCHEMES = ("radau", "legendre", "hermite_simpson")


@dataclasses.dataclass(frozen=True)
class Collocation:
    """Direct-collocation transcription.

    Parameters
    ----------
    intervals : int
        Number of mesh intervals ``N`` (uniform, of length ``T/N``).
    degree : int
        Collocation points per interval.
    scheme : str
        ``"radau"`` (the last point is the interval's end), ``"legendre"``, or
        ``"hermite_simpson"`` (degree 1; Simpson quadrature with a Hermite midpoint, the control
        held over the interval, limits at both ends and the midpoint: a smaller NLP).
    """

    intervals: int = 40
    degree: int = 3
    scheme: str = "radau"

    def __post_init__(self):
        if self.scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {self.scheme!r}")
        if self.intervals < 1 or self.degree < 1:
            raise ValueError("intervals and degree must be >= 1")
        if self.scheme == "hermite_simpson" and self.degree != 1:
            raise ValueError("hermite_simpson has one midpoint per interval: degree must be 1")

    @cached_property
    def tau(self) -> np.ndarray:
        """Normalised collocation times in ``[0, 1]``, shape (degree+1,), with ``tau[0] = 0``."""
        if self.scheme == "hermite_simpson":
            return np.array([0.0, 0.5])
        return np.array([0.0] + ca.collocation_points(self.degree, self.scheme))

    @cached_property
    def coefficients(self):
        """``(C, D)``: derivative matrix ``C[r, j] = l_r'(tau_j)`` and end weights ``D[r] = l_r(1)``."""
        tau = self.tau
        d = self.degree
        C = np.zeros((d + 1, d + 1))
        D = np.zeros(d + 1)
        for j in range(d + 1):
            p = np.poly1d([1.0])
            for r in range(d + 1):
                if r != j:
                    p *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
            D[j] = p(1.0)
            dp = np.polyder(p)
            for r in range(d + 1):
                C[j, r] = dp(tau[r])
        return C, D

    @property
    def checks_end_separately(self) -> bool:
        """Whether the interval end is an extra constraint point (Legendre, Hermite-Simpson) or a
        collocation point (Radau)."""
        return self.scheme in ("legendre", "hermite_simpson")

    def point_taus(self) -> np.ndarray:
        """Normalised times of the constraint points of an interval."""
        t = list(self.tau)
        if self.checks_end_separately:
            t.append(1.0)
        return np.array(t)

    def transcribe(self, model, phi_free: bool = False) -> "NLP":
        """Build the NLP of ``model`` on this mesh."""
        return NLP(self, model, phi_free)


class _Layout:
    """Offsets of the decision vector ``V = [H (1 x N), X (nx x N+1), Xc (nx x dN), U (nu x N)]``.

    ``H`` holds the interval lengths [s] (kept equal by constraints, so that no single variable
    couples every interval: the KKT matrix stays banded); matrices are stored column-major.
    """

    def __init__(self, nx, nu, N, d):
        self.nx, self.nu, self.N, self.d = nx, nu, N, d
        self.sizes = {"H": N, "X": nx * (N + 1), "Xc": nx * d * N, "U": nu * N}
        self.shapes = {"H": (1, N), "X": (nx, N + 1), "Xc": (nx, d * N), "U": (nu, N)}
        off = 0
        self.slices = {}
        for k in ("H", "X", "Xc", "U"):
            self.slices[k] = slice(off, off + self.sizes[k])
            off += self.sizes[k]
        self.size = off

    def split(self, V):
        """Symbolic or numeric views ``{name: matrix}`` of ``V``."""
        out = {}
        for k, s in self.slices.items():
            part = V[s]
            out[k] = ca.reshape(part, *self.shapes[k]) if isinstance(V, (ca.MX, ca.SX, ca.DM)) else \
                np.asarray(part).reshape(self.shapes[k], order="F")
        return out

    def join(self, **parts) -> np.ndarray:
        """Numeric ``V`` from ``H`` and the matrices ``X``, ``Xc``, ``U`` (shapes as in :attr:`shapes`)."""
        V = np.zeros(self.size)
        for k, s in self.slices.items():
            V[s] = np.broadcast_to(np.asarray(parts[k], float), self.shapes[k]).ravel(order="F") \
                if np.ndim(parts[k]) == 0 else np.asarray(parts[k], float).reshape(self.shapes[k]).ravel(order="F")
        return V


class NLP:
    """The transcribed NLP: symbolic problem, layout of variables and constraints, and a solver cache."""

    def __init__(self, method: Collocation, model, phi_free: bool):
        self.method = method
        self.model = model
        self.phi_free = phi_free
        N, d = method.intervals, method.degree
        nx, nu = model.nx, model.nu
        self.layout = _Layout(nx, nu, N, d)
        xs = ca.DM(model.x_scale)
        us = ca.DM(model.u_scale)

        # one interval, then mapped over the mesh
        Xk = ca.SX.sym("Xk", nx)
        Xc = ca.SX.sym("Xc", nx, d)
        Uk = ca.SX.sym("Uk", nu)
        h = ca.SX.sym("h")
        Xn = ca.SX.sym("Xn", nx)              # the next mesh point (used by Hermite-Simpson)
        pts = [Xk * xs] + [Xc[:, j] * xs for j in range(d)]
        u = Uk * us
        if method.scheme == "hermite_simpson":
            xk, xm, xn = pts[0], pts[1], Xn * xs
            fk, fm, fn = model.dynamics(xk, u), model.dynamics(xm, u), model.dynamics(xn, u)
            defects = [(xm - 0.5 * (xk + xn) - h / 8 * (fk - fn)) / xs]      # Hermite midpoint
            x_end = xk + h / 6 * (fk + 4 * fm + fn)                        # Simpson's rule
            gpts = [xk, xm, xn]
        else:
            C, D = method.coefficients
            defects = []
            for j in range(1, d + 1):
                xp = sum(C[r, j] * pts[r] for r in range(d + 1))
                defects.append((xp - h * model.dynamics(pts[j], u)) / xs)
            x_end = sum(D[r] * pts[r] for r in range(d + 1))
            gpts = list(pts)
            if method.checks_end_separately:
                gpts.append(x_end)
        g_point = ca.vertcat(*[model.point_constraints(p, u) for p in gpts])
        outs = [ca.vertcat(*defects), x_end / xs, g_point]
        if model.interval_constraints is not None:
            outs.append(model.interval_constraints(u))
        # the interval end is not a decision variable with Legendre points: its velocity rows too
        self.end_velocity_rows = method.scheme == "legendre" and model.velocity_rows is not None
        if self.end_velocity_rows:
            outs.append(model.velocity_rows(x_end, u))
        F = ca.Function("interval", [Xk, Xc, Uk, h, Xn], outs).map(N)

        V = ca.MX.sym("V", self.layout.size)
        alpha = ca.MX.sym("alpha", 1, N)      # mesh: interval k has length T * alpha_k
        p = self.layout.split(V)
        H = p["H"]
        res = F(p["X"][:, :N], p["Xc"], p["U"], H, p["X"][:, 1:])
        self.n_point_rows = model.point_constraints.size1_out(0) * len(gpts)
        g_blocks = {"defect": ca.vec(res[0]), "continuity": ca.vec(res[1] - p["X"][:, 1:]),
                    "mesh": ca.vec(H[:, 1:] * alpha[:, :-1] - H[:, :-1] * alpha[:, 1:]) * (N / 0.01),
                    "point": ca.vec(res[2])}
        if model.interval_constraints is not None:
            g_blocks["interval"] = ca.vec(res[3])
        if self.end_velocity_rows:
            g_blocks["end_velocity"] = ca.vec(res[-1])
        if phi_free:
            g_blocks["goal_velocity"] = model.world_velocity_expr(p["X"][:, N] * xs)
        self.g_slices = {}
        off = 0
        for k, gk in g_blocks.items():
            self.g_slices[k] = slice(off, off + gk.shape[0])
            off += gk.shape[0]
        self.ng = off
        self._nlp = {"x": V, "p": alpha, "f": ca.sum2(H), "g": ca.vertcat(*g_blocks.values())}
        self._solvers = {}

    def solver(self, options: dict) -> ca.Function:
        """The (cached) IPOPT solver for these options."""
        key = repr(sorted(options.items()))
        if key not in self._solvers:
            self._solvers[key] = ca.nlpsol("omniplan", "ipopt", self._nlp, options)
        return self._solvers[key]

    # ------------------------------------------------------------------- bounds
    def bounds(self, x_start, x_goal, margins, field=None, T_bounds=(1e-3, 1e3), v_goal=None, alpha=None):
        """Variable and constraint bounds for boundary states, margins and field bounds.

        Parameters
        ----------
        x_start, x_goal : ndarray, shape (nx,)
            Physical boundary states (the goal's heading and velocity ignored when the heading is free).
        margins : planner.problem.Margins
        field : tuple ((x_min, x_max), (y_min, y_max)) or None
        T_bounds : tuple of float
            Bounds on the duration [s].
        v_goal : ndarray, shape (3,), optional
            Goal world velocity (needed with a free heading).
        alpha : ndarray, shape (N,), optional
            Mesh fractions (sum 1); uniform by default.

        Returns
        -------
        dict with ``lbx``, ``ubx``, ``lbg``, ``ubg``
        """
        m, L = self.model, self.layout
        N = L.N
        xs = m.x_scale
        box = m.state_box * m.box_margins(margins) / xs
        big = np.where(np.isfinite(box), box, np.array([np.inf] * 3 + [2.0] * 3))
        lo_x = np.tile(-big[:, None], (1, N + 1))
        hi_x = np.tile(big[:, None], (1, N + 1))
        lo_c = np.tile(-big[:, None], (1, L.d * N))
        hi_c = np.tile(big[:, None], (1, L.d * N))
        if field is not None:
            for i, (lo, hi) in enumerate(field):
                lo_x[i], hi_x[i], lo_c[i], hi_c[i] = lo, hi, lo, hi
        lo_x[:, 0] = hi_x[:, 0] = np.asarray(x_start) / xs
        goal = np.asarray(x_goal) / xs
        # the goal velocity is a bound unless it depends on a free heading (wheel speeds in the state)
        velocity_bound = not (self.phi_free and not m.world_velocity_in_state)
        fixed = [0, 1] + ([] if self.phi_free else [2]) + ([3, 4, 5] if velocity_bound else [])
        for i in fixed:
            lo_x[i, N] = hi_x[i, N] = goal[i]
        ub_u = np.tile((m.control_bound(margins) / m.u_scale)[:, None], (1, N))
        alpha = self.uniform() if alpha is None else np.asarray(alpha, float)
        lbx = L.join(H=T_bounds[0] * alpha, X=lo_x, Xc=lo_c, U=-ub_u)
        ubx = L.join(H=T_bounds[1] * alpha, X=hi_x, Xc=hi_c, U=ub_u)
        lbg = np.zeros(self.ng)
        ubg = np.zeros(self.ng)
        sp = self.g_slices["point"]
        pmr = m.point_margins(margins)
        if len(pmr):
            pm = np.tile(pmr, self.n_point_rows // len(pmr) * N)
            lbg[sp], ubg[sp] = (-(1.0 - pm) if m.point_two_sided else -np.inf), 1.0 - pm
        if "end_velocity" in self.g_slices:
            se = self.g_slices["end_velocity"]
            lbg[se], ubg[se] = -np.inf, 1.0 - np.tile(m.velocity_margins(margins), N)
        if "interval" in self.g_slices:
            si = self.g_slices["interval"]
            im = np.tile(m.interval_margins(margins), N)
            lbg[si], ubg[si] = -np.inf, 1.0 - im
        if "goal_velocity" in self.g_slices:
            sg = self.g_slices["goal_velocity"]
            lbg[sg] = ubg[sg] = np.asarray(v_goal, float)
        return {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg, "p": alpha}

    def uniform(self) -> np.ndarray:
        """Uniform mesh fractions, shape (N,)."""
        return np.full(self.layout.N, 1.0 / self.layout.N)

    # --------------------------------------------------------------- guesses
    def node_times(self, T: float, alpha=None):
        """Times of the mesh points (N+1,) and of the collocation points (d*N,) for duration ``T``."""
        alpha = self.uniform() if alpha is None else np.asarray(alpha, float)
        h = T * alpha
        tk = np.concatenate([[0.0], np.cumsum(h)])
        tc = (tk[:-1, None] + self.method.tau[None, 1:] * h[:, None]).ravel()
        return tk, tc

    def guess(self, T: float, state_at, control_on, alpha=None) -> np.ndarray:
        """Initial guess from functions of time.

        Parameters
        ----------
        T : float
            Duration guess [s].
        state_at : callable
            ``t (n,) -> states (n, nx)`` physical.
        control_on : callable
            ``t_mid (N,) -> controls (N, nu)`` physical, evaluated at interval midpoints.
        alpha : ndarray, shape (N,), optional
            Mesh fractions.
        """
        m = self.model
        alpha = self.uniform() if alpha is None else np.asarray(alpha, float)
        tk, tc = self.node_times(T, alpha)
        tm = 0.5 * (tk[:-1] + tk[1:])
        U = np.clip(control_on(tm) / m.u_scale, -1.0, 1.0)
        return self.layout.join(H=T * alpha, X=(state_at(tk) / m.x_scale).T, Xc=(state_at(tc) / m.x_scale).T,
                                U=U.T)

    def unpack(self, V) -> dict:
        """Physical ``T``, ``X`` (N+1, nx), ``Xc`` (dN, nx), ``U`` (N, nu) from a solution vector."""
        p = self.layout.split(np.asarray(V).ravel())
        m = self.model
        return {"T": float(p["H"].sum()), "H": p["H"].ravel(), "X": p["X"].T * m.x_scale, "Xc": p["Xc"].T * m.x_scale,
                "U": p["U"].T * m.u_scale}
