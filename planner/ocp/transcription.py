"""Direct collocation: turning a planning model and a list of constraints into an NLP.

:class:`Collocation` (the *method*) transcribes a :class:`~planner.ocp.models.PlanningModel`
and a tuple of constraint objects (:mod:`planner.ocp.limits`) into a CasADi NLP over ``N``
intervals with ``degree`` collocation points each (Radau, Legendre or Hermite-Simpson), free
final time ``T`` and the control held constant on each interval (zero-order hold).

The transcription knows no particular limit: it walks the list. A row constraint is evaluated
where it says (:class:`~planner.ocp.limits.Where`): at every constraint point of every interval
(the interval's start and its collocation points, and its end when that is not a collocation
point, all under the interval's own control), once per interval on the control, at the start
or at the goal. Box constraints narrow the variable bounds.

Boundary conditions, margins and field bounds enter only through the variable and constraint
bounds (:meth:`NLP.bounds`), so one NLP (owned and cached by a :class:`~planner.solve.compiled.Planner`)
is solved again and again with new boundary conditions.
"""

from __future__ import annotations

import dataclasses
from functools import cached_property

import casadi as ca
import numpy as np

from planner.linsolve.kkt import nlpsol
from planner.ocp.derivatives import MappedCall, assembled_derivatives
from planner.ocp.variables import RowBlock, VariableLayout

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
    phases : tuple of int
        Intervals per phase (segment between waypoints), summing to ``intervals``; ``()``: one
        phase. Each phase has its own duration (its intervals keep the mesh fractions' ratios
        among themselves only), and phase ``k`` starts at mesh point ``phase_starts[k]``.
    """

    intervals: int = 40
    degree: int = 3
    scheme: str = "radau"
    phases: tuple = ()

    def __post_init__(self):
        if self.phases and (sum(self.phases) != self.intervals or min(self.phases) < 1):
            raise ValueError(f"phases {self.phases} must be >= 1 each and sum to intervals = {self.intervals}")
        if self.scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {self.scheme!r}")
        if self.intervals < 1 or self.degree < 1:
            raise ValueError("intervals and degree must be >= 1")
        if self.scheme == "hermite_simpson" and self.degree != 1:
            raise ValueError("hermite_simpson has one midpoint per interval: degree must be 1")

    @property
    def phase_counts(self) -> tuple:
        """Intervals per phase, shape (K,)."""
        return tuple(self.phases) if self.phases else (self.intervals,)

    @property
    def phase_starts(self) -> np.ndarray:
        """Mesh point where each phase starts, and ``N`` at the end: shape (K+1,) int."""
        return np.concatenate([[0], np.cumsum(self.phase_counts)]).astype(int)

    @property
    def phase_of_interval(self) -> np.ndarray:
        """The phase of each interval, shape (N,) int."""
        return np.repeat(np.arange(len(self.phase_counts)), self.phase_counts)

    def with_phases(self, counts) -> "Collocation":
        """The same method on a mesh of ``counts`` intervals per phase."""
        counts = tuple(int(c) for c in counts)
        return dataclasses.replace(self, intervals=sum(counts), phases=counts if len(counts) > 1 else ())

    def in_proportion(self, durations_s) -> "Collocation":
        """One phase per segment, ``intervals`` split in proportion to the segments' ``durations_s`` [s]
        (at least 4 each); the method itself for one segment."""
        durations = np.asarray(durations_s, float)
        if len(durations) <= 1:
            return self
        return self.with_phases(np.maximum(4, np.round(self.intervals * durations / durations.sum())).astype(int))

    def scaled(self, factor: float) -> "Collocation":
        """Every phase's interval count multiplied by ``factor`` (at least 2 per phase)."""
        return self.with_phases([max(2, int(round(c * factor))) for c in self.phase_counts])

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

    def transcribe(self, model, constraints: tuple) -> "NLP":
        """Build the NLP of ``model`` under ``constraints`` on this mesh."""
        return NLP(self, model, tuple(constraints))


def _timed(constraint) -> bool:
    """Whether a constraint's rows depend on the time (:attr:`~planner.ocp.limits.Constraint.uses_time`)."""
    return bool(getattr(constraint, "uses_time", False))


def _rows(constraint, model, x, u, t, theta=None):
    """A constraint's rows at state ``x`` under control ``u``; at time ``t`` [s] when it uses the time;
    with its parameters ``theta`` when it has some."""
    if theta is not None:
        return constraint.expression(model, x, u, t, theta)
    if _timed(constraint):
        return constraint.expression(model, x, u, t)
    return constraint.expression(model, x, u)


class NLP:
    """The transcribed NLP: symbolic problem, layout of variables and constraints, and its solvers.

    Parameters
    ----------
    method : Collocation
    model : PlanningModel
    constraints : tuple of Constraint
        Everything imposed (the model's limits, boundary conditions, field ...).
    """

    def __init__(self, method: Collocation, model, constraints: tuple):
        from planner.ocp.limits import Where

        self.method = method
        self.model = model
        self.constraints = constraints
        N, d = method.intervals, method.degree
        nx, nu = model.nx, model.nu
        xs = ca.DM(model.x_scale)
        us = ca.DM(model.u_scale)

        # one interval, then mapped over the mesh
        Xk = ca.SX.sym("Xk", nx)
        Xc = ca.SX.sym("Xc", nx, d)
        Uk = ca.SX.sym("Uk", nu)
        h = ca.SX.sym("h")
        Xn = ca.SX.sym("Xn", nx)              # the next mesh point (used by Hermite-Simpson)
        t0 = ca.SX.sym("t0")                  # the interval's start time (timed constraints only)
        self._parameters(constraints, N)
        defects, x_end, gpts = self._interval(Xk, Xc, Uk, h, Xn, xs, us)
        u = Uk * us
        rows = [c for c in constraints if c.where in (Where.POINTS, Where.INTERVAL)
                and self._row(c, Xk * xs, u, t0, "sx") is not None]
        timed = any(_timed(c) for c in rows)
        self.layout = VariableLayout(nx, nu, N, d, timed=timed)
        gtimes = [t0 + float(tau) * h for tau in self.method.point_taus()]
        self._gpts = (gpts, gtimes)
        everywhere = [c for c in rows if c.phase is None]
        outs = [ca.vertcat(*defects), x_end / xs]
        for c in everywhere:
            outs.append(ca.vertcat(*[self._row(c, q, u, t, "sx") for q, t in self._points(c, gpts, gtimes)]))
        args = [Xk, Xc, Uk, h, Xn] + ([t0] if timed else []) + ([self._theta["sx"]] if self.parameter_count else [])
        F0 = ca.Function("interval", args, outs)
        F = F0.map(N)

        V = ca.MX.sym("V", self.layout.size)
        alpha = self._p if not self.parameter_count else ca.reshape(self._p[:N], 1, N)   # T * alpha_k: interval k
        p = self.layout.split(V)
        H = p["H"]
        ins = (p["X"][:, :N], p["Xc"], p["U"], H, p["X"][:, 1:]) + ((p["T"],) if timed else ()) + self._theta_in
        res = F(*ins)
        calls = [MappedCall(base=F0, inputs=ins, outputs=tuple(res))]
        starts = method.phase_starts
        boundaries = set(starts.tolist())
        links = [k for k in range(N - 1) if k + 1 not in boundaries]   # within a phase only
        g = [ca.vec(res[0]), ca.vec(res[1] - p["X"][:, 1:])]
        if links:
            nxt = [k + 1 for k in links]
            g.append(ca.vec(H[:, nxt] * alpha[:, links] - H[:, links] * alpha[:, nxt]) * (N / 0.01))
        if timed and N > 1:                   # T_{k+1} = T_k + H_k
            g.append(ca.vec(p["T"][:, 1:] - p["T"][:, :-1] - H[:, :-1]))
        self.blocks: list[RowBlock] = []
        off = sum(int(gk.shape[0]) for gk in g)
        evaluated = [(c, r, len(self._points(c, gpts, gtimes)), (0, N))
                     for c, r in zip(everywhere, res[2:], strict=True)]
        if model.free_start_states:   # the first interval's start is not all given: state-only rows there too
            evaluated += [(c, self._row(c, p["X"][:, 0] * xs, p["U"][:, 0] * us, 0.0, "mx"), 1, None)
                          for c in everywhere if not c.uses_control and c.where is Where.POINTS]
        for c in rows:
            if c.phase is not None:
                self._phase_rows(c, args, u, p, calls, evaluated)
        for c, r, points, span in evaluated:
            per = int(r.shape[0]) // points
            g.append(ca.vec(r))
            self.blocks.append(RowBlock(c, slice(off, off + int(r.numel())), per, span))
            off += int(r.numel())
        for c in constraints:
            node = self._node(c, starts)
            if node is None:
                continue
            e = self._row(c, p["X"][:, node] * xs, p["U"][:, max(node - 1, 0)] * us, ca.sum2(H[:, :node]), "mx")
            if e is not None:
                g.append(e)
                self.blocks.append(RowBlock(c, slice(off, off + int(e.shape[0])), int(e.shape[0])))
                off += int(e.shape[0])
        self.ng = off
        self._nlp = {"x": V, "p": self._p, "f": ca.sum2(H), "g": ca.vertcat(*g)}
        self.calls = tuple(calls)
        self._solvers = {}

    def _parameters(self, constraints: tuple, N: int) -> None:
        """The NLP's parameter vector ``p``: the mesh fractions (``alpha``, 1 x N) alone, or, when
        constraints read numbers given per solve (:attr:`~planner.ocp.limits.Constraint.parameters`:
        obstacles or waypoints that change from update to update), a column ``[alpha (N); theta]`` with
        each such constraint's slice of ``theta``. Such a constraint applies at every point of every
        phase (its rows inside the mapped interval functions) or at one mesh point (the start, a
        waypoint, the goal: its rows read ``theta`` directly)."""
        counts = [(c, int(getattr(c, "parameters", 0))) for c in constraints]
        self.parameter_count = sum(n for _, n in counts)
        self._slices, off = {}, 0
        for c, n in counts:
            if n:
                if c.phase is not None or c.where.name not in ("POINTS", "INTERVAL", "START", "GOAL", "WAYPOINT"):
                    raise ValueError(f"{c!r}: a constraint with parameters applies at every point of every phase "
                                     "or at one mesh point")
                self._slices[c] = slice(off, off + n)
                off += n
        if not self.parameter_count:
            self._p = ca.MX.sym("alpha", 1, N)
            self._theta, self._theta_in = {}, ()
            return
        self._p = ca.MX.sym("p", N + self.parameter_count)
        self._theta = {"sx": ca.SX.sym("theta", self.parameter_count), "mx": self._p[N:]}
        self._theta_in = (self._theta["mx"],)   # the same for every interval (the map broadcasts it)

    def _row(self, c, x, u, t, kind: str):
        """A constraint's rows (:func:`_rows`) with its parameters from the SX (``kind="sx"``, inside
        the per-interval functions) or MX (``"mx"``, at one point) parameter vector."""
        theta = self._theta[kind][self._slices[c]] if c in self._slices else None
        return _rows(c, self.model, x, u, t, theta)

    def parameter_values(self, boundary) -> np.ndarray:
        """``theta`` of one solve: each parameterized constraint's numbers for ``boundary``, shape (P,)."""
        out = np.zeros(self.parameter_count)
        for c, sl in self._slices.items():
            out[sl] = np.asarray(c.parameter_values(boundary), float)
        return out

    def _phase_rows(self, c, args, u, p, calls: list, evaluated: list) -> None:
        """The rows of constraint ``c`` that holds on one phase only: its per-interval function
        mapped over the phase's intervals (appended to ``calls``), and its row blocks (appended to
        ``evaluated`` as ``(constraint, rows, points per interval, (first, stop) or None)``)."""
        starts, d = self.method.phase_starts, self.method.degree
        xs, us = ca.DM(self.model.x_scale), ca.DM(self.model.u_scale)
        if not 0 <= c.phase < len(starts) - 1:
            raise ValueError(f"{c!r}: phase {c.phase} does not exist (the mesh has {len(starts) - 1})")
        a, b = int(starts[c.phase]), int(starts[c.phase + 1])
        points = self._points(c, *self._gpts)
        Fc = ca.Function("phase_rows", args, [ca.vertcat(*[self._row(c, q, u, t, "sx") for q, t in points])])
        ins = (p["X"][:, a:b], p["Xc"][:, a * d:b * d], p["U"][:, a:b], p["H"][:, a:b], p["X"][:, a + 1:b + 1])
        if self.layout.timed:
            ins += (p["T"][:, a:b],)
        ins += self._theta_in
        r = Fc.map(b - a)(*ins)
        calls.append(MappedCall(base=Fc, inputs=ins, outputs=(r,)))
        evaluated.append((c, r, len(points), (a, b)))
        if not c.uses_control and a > 0:   # the phase's first point (the previous phase's end)
            t_a = p["T"][:, a] if self.layout.timed else ca.sum2(p["H"][:, :a])
            evaluated.append((c, self._row(c, p["X"][:, a] * xs, p["U"][:, a] * us, t_a, "mx"), 1, None))

    @staticmethod
    def _node(constraint, starts) -> int | None:
        """The mesh point a node constraint (start, goal, waypoint) applies at; ``None`` for others."""
        from planner.ocp.limits import Where

        if constraint.where is Where.START:
            return 0
        if constraint.where is Where.GOAL:
            return int(starts[-1])
        if constraint.where is Where.WAYPOINT:
            if not 1 <= constraint.waypoint < len(starts) - 1:
                raise ValueError(f"{constraint!r}: waypoint {constraint.waypoint} is not a phase boundary "
                                 f"(the mesh has {len(starts) - 1} phases)")
            return int(starts[constraint.waypoint])
        return None

    @staticmethod
    def _points(constraint, gpts: list, gtimes: list) -> list:
        """``(state, time)`` of the constraint points of one interval a row constraint is evaluated at.

        Every point (``gpts``: the start, the collocation points and the end when it is not one of
        them; ``gtimes``: their times) for a constraint on state and control; without the start for
        a state-only constraint (the start is the previous interval's end, or the given start
        state); one evaluation on the control for :attr:`~planner.ocp.limits.Where.INTERVAL`.
        """
        from planner.ocp.limits import Where

        if constraint.where is Where.INTERVAL:
            return [(None, gtimes[0])]
        pairs = list(zip(gpts, gtimes, strict=True))
        return pairs if constraint.uses_control else pairs[1:]

    def _interval(self, Xk, Xc, Uk, h, Xn, xs, us):
        """Defects (scaled), the interval's end state and its constraint points (physical)."""
        method, model = self.method, self.model
        d = method.degree
        pts = [Xk * xs] + [Xc[:, j] * xs for j in range(d)]
        u = Uk * us
        if method.scheme == "hermite_simpson":
            xk, xm, xn = pts[0], pts[1], Xn * xs
            fk, fm, fn = model.dynamics(xk, u), model.dynamics(xm, u), model.dynamics(xn, u)
            defects = [(xm - 0.5 * (xk + xn) - h / 8 * (fk - fn)) / xs]      # Hermite midpoint
            x_end = xk + h / 6 * (fk + 4 * fm + fn)                        # Simpson's rule
            return defects, x_end, [xk, xm, xn]
        C, D = method.coefficients
        defects = []
        for j in range(1, d + 1):
            xp = sum(C[r, j] * pts[r] for r in range(d + 1))
            defects.append((xp - h * model.dynamics(pts[j], u)) / xs)
        x_end = sum(D[r] * pts[r] for r in range(d + 1))
        return defects, x_end, pts + ([x_end] if method.checks_end_separately else [])

    def solver(self, options: dict, assembled: bool = True, buffered: bool = False) -> ca.Function:
        """The (cached) IPOPT solver for these ``nlpsol`` options (with omniplan's LDLᵀ: a
        :class:`planner.linsolve.kkt.FallbackSolver`, which solves again with MUMPS when it fails).

        ``assembled``: hand IPOPT the derivatives of :attr:`derivatives` (built once per NLP and
        shared by all its solvers) instead of CasADi's own; not with ``expand``, whose SX
        derivatives are as fast. ``buffered``: called through CasADi's buffers, with NumPy results
        (:class:`planner.linsolve.buffered.BufferedFunction`; the re-planner's solvers).
        """
        extra = self.derivatives if assembled and not options.get("expand") else {}
        problem = self.expanded if options.get("expand") else self._nlp
        key = (repr(sorted(options.items())), bool(extra), bool(buffered))
        if key not in self._solvers:
            self._solvers[key] = nlpsol(lambda o: ca.nlpsol("omniplan", "ipopt", problem, {**o, **extra}), options,
                                        buffered=buffered)
        return self._solvers[key]

    @property
    def shapes(self) -> dict:
        """Shapes of the decision vector, the constraint rows and the parameter: ``{"x", "g", "p"}``."""
        return {k: tuple(self._nlp[k].shape) for k in ("x", "g", "p")}

    @cached_property
    def expanded(self) -> dict:
        """The NLP expanded to SX once, with common subexpressions eliminated (CasADi's ``cse``), for
        the solvers with ``expand``: IPOPT's functions are derived from this smaller graph (Table III,
        100 Hermite-Simpson intervals: the constraints 63,358 -> 38,412 SX instructions, their
        Jacobian 139,404 -> 105,179, the same values)."""
        nlp = self._nlp
        F = ca.Function("omniplan_nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]]).expand()
        F = ca.Function("omniplan_nlp_cse", F.sx_in(), F.call(F.sx_in()), {"cse": True})
        x, p = F.sx_in()
        f, g = F(x, p)
        return {"x": x, "p": p, "f": f, "g": g}

    @cached_property
    def derivatives(self) -> dict:
        """The NLP's Jacobian and Lagrangian Hessian assembled from the per-interval functions'
        (:func:`planner.ocp.derivatives.assembled_derivatives`): ``nlpsol`` options, ``{}`` when the
        NLP is not of that form."""
        return assembled_derivatives(self._nlp, self.calls)

    # ------------------------------------------------------------------- bounds
    def bounds(self, boundary, T_bounds=(1e-3, 1e3), alpha=None) -> dict:
        """Variable and constraint bounds of one solve.

        Parameters
        ----------
        boundary : planner.ocp.limits.Boundary
            Boundary states, goal velocity, margins and field of this solve.
        T_bounds : tuple of float
            Bounds on the duration [s].
        alpha : ndarray, shape (N,), optional
            Mesh fractions (sum 1); uniform by default.

        Returns
        -------
        dict with ``lbx``, ``ubx``, ``lbg``, ``ubg``, ``p``
            ``p``: the mesh fractions, followed by the constraints' parameters when there are some
            (:meth:`parameter_values`).
        """
        from planner.ocp.limits import Box

        m, L = self.model, self.layout
        N, d = L.N, L.d
        xs, us = m.x_scale[:, None], m.u_scale[:, None]
        big = (m.x_range * m.x_scale)[:, None]
        box = Box(X_lo=np.tile(-big, (1, N + 1)), X_hi=np.tile(big, (1, N + 1)),
                  Xc_lo=np.tile(-big, (1, d * N)), Xc_hi=np.tile(big, (1, d * N)),
                  U_lo=np.full((m.nu, N), -np.inf), U_hi=np.full((m.nu, N), np.inf),
                  phase_starts=self.method.phase_starts)
        for c in self.constraints:
            c.narrow(m, box, boundary)
        alpha = self.uniform() if alpha is None else np.asarray(alpha, float)
        times = {"T": np.zeros(N)} if L.timed else {}
        lbx = L.join(H=T_bounds[0] * alpha, X=box.X_lo / xs, Xc=box.Xc_lo / xs, U=box.U_lo / us, **times)
        if L.timed:
            times = {"T": np.concatenate([[0.0], np.full(N - 1, float(T_bounds[1]))])}   # T_0 = 0
        ubx = L.join(H=T_bounds[1] * alpha, X=box.X_hi / xs, Xc=box.Xc_hi / xs, U=box.U_hi / us, **times)
        lbg = np.zeros(self.ng)
        ubg = np.zeros(self.ng)
        scales = boundary.interval_scale or {}
        for b in self.blocks:
            lo, hi = b.constraint.bounds(boundary, b.per_evaluation)
            reps = (b.rows.stop - b.rows.start) // b.per_evaluation
            lo, hi = np.tile(lo, reps), np.tile(hi, reps)
            scale = scales.get(b.constraint.scale_key)
            if scale is not None and b.intervals is not None:
                first, stop = b.intervals
                f = np.repeat(np.asarray(scale, float)[first:stop], len(lo) // (stop - first))
                lo, hi = lo * f, hi * f
            lbg[b.rows], ubg[b.rows] = lo, hi
        p = alpha if not self.parameter_count else np.concatenate([alpha, self.parameter_values(boundary)])
        return {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg, "p": p}

    def uniform(self) -> np.ndarray:
        """Uniform mesh fractions, shape (N,)."""
        return np.full(self.layout.N, 1.0 / self.layout.N)

    # --------------------------------------------------------------- guesses
    def node_times(self, T: float, alpha=None):
        """Times of the mesh points (N+1,) and of the collocation points (d*N,) for duration ``T``."""
        alpha = self.uniform() if alpha is None else np.asarray(alpha, float)[:self.layout.N]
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
        alpha = self.uniform() if alpha is None else np.asarray(alpha, float)[:self.layout.N]
        tk, tc = self.node_times(T, alpha)
        tm = 0.5 * (tk[:-1] + tk[1:])
        U = np.clip(control_on(tm) / m.u_scale, -1.0, 1.0)
        times = {"T": tk[:-1]} if self.layout.timed else {}
        return self.layout.join(H=T * alpha, X=(state_at(tk) / m.x_scale).T, Xc=(state_at(tc) / m.x_scale).T,
                                U=U.T, **times)

    def unpack(self, V) -> dict:
        """Physical ``T``, ``X`` (N+1, nx), ``Xc`` (dN, nx), ``U`` (N, nu) from a solution vector."""
        p = self.layout.split(np.asarray(V).ravel())
        m = self.model
        return {"T": float(p["H"].sum()), "H": p["H"].ravel(), "X": p["X"].T * m.x_scale, "Xc": p["Xc"].T * m.x_scale,
                "U": p["U"].T * m.u_scale}
