"""Exact first and second derivatives of a transcribed NLP, assembled from one interval's.

The NLP's rows are mostly the outputs of a few functions of one mesh interval, mapped over the
mesh (:class:`MappedCall`: the defects, the interval ends and the limits at the constraint
points), stacked, shifted and scaled linearly; the rest (the links of the interval lengths, the
start, goal and waypoint rows) is small. CasADi differentiates such an MX graph by directional
derivatives through the whole map (19-30 directions on these meshes); expanding the graph to SX
instead makes the derivatives about 8x cheaper to evaluate but costs about 5 ms per interval to
build (1 s on 198 intervals), more than a solve of 30 iterations saves. Here the derivatives are
built the way the NLP is: each mapped function's Jacobian and Lagrangian Hessian blocks are SX
functions of *one* interval, mapped, and a constant sparse matrix (built once with NumPy from the
constant row and input selections) sums their nonzeros into the NLP's Jacobian and the upper
triangle of its Hessian: 4-5x cheaper to evaluate than CasADi's own on 198 intervals, built in
0.04-0.14 s. The result equals CasADi's own derivatives to rounding (tested); it is handed to
IPOPT through ``nlpsol``'s ``jac_g`` and ``hess_lag`` options.

:func:`assembled_derivatives` returns ``{}`` (CasADi's own derivatives are used) when the NLP
is not of that form: a row nonlinear in a mapped output, or a mapped input that is not a
constant selection of the decision variables.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np


@dataclasses.dataclass(frozen=True)
class MappedCall:
    """One mapped per-interval function in an NLP's graph.

    Attributes
    ----------
    base : casadi.Function
        The function of one interval (SX).
    inputs : tuple of casadi.MX
        Its mapped inputs in the NLP's graph, input ``j`` of shape (n_j, count): constant
        selections of the decision variables.
    outputs : tuple of casadi.MX
        The map's outputs in the NLP's graph, output ``o`` of shape (m_o, count).
    """

    base: ca.Function
    inputs: tuple
    outputs: tuple

    @property
    def count(self) -> int:
        """The intervals it is mapped over."""
        return int(self.inputs[0].shape[1])


def _constant(expr: ca.MX, symbols: ca.MX) -> ca.DM | None:
    """``expr`` as a DM when it depends on none of ``symbols``; else None."""
    if ca.depends_on(expr, symbols):
        return None
    return ca.DM(ca.evalf(expr))


def _selections(call: MappedCall, V: ca.MX, free: ca.MX) -> list | None:
    """``S_j = d vec(input_j) / dV`` of each input, constant (DM), or None."""
    out = []
    for inp in call.inputs:
        S = _constant(ca.jacobian(ca.vec(inp), V), free)
        if S is None:
            return None
        out.append(S)
    return out


def assembled_derivatives(nlp: dict, calls: tuple) -> dict:
    """``{"jac_g": Function, "hess_lag": Function}`` of ``nlp`` from per-interval derivatives.

    Parameters
    ----------
    nlp : dict
        ``{"x", "p", "f", "g"}`` (MX) as given to ``nlpsol``.
    calls : tuple of MappedCall
        The mapped functions whose outputs ``g`` is built from.

    Returns
    -------
    dict
        ``nlpsol`` options: ``jac_g`` with the signature ``(x, p) -> (g, jac_g_x)`` and
        ``hess_lag`` with ``(x, p, lam_f, lam_g) -> (triu_hess_gamma_x_x)``; ``{}`` when ``g``
        is not linear, with constant coefficients, in the mapped outputs, or a mapped input is
        not a constant selection of ``x``.
    """
    V, P, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
    if not calls:
        return {}
    outputs = [o for c in calls for o in c.outputs]
    Ys = [ca.MX.sym(f"y{i}", o.sparsity()) for i, o in enumerate(outputs)]
    Yall = ca.vertcat(*[ca.vec(y) for y in Ys])
    free = ca.vertcat(V, ca.vec(P), Yall)
    gY = ca.graph_substitute([g], outputs, Ys)[0]
    A = _constant(ca.jacobian(gY, Yall), free)              # rows per mapped output, constant
    if A is None:
        return {}
    rest = ca.graph_substitute([gY], Ys, [ca.MX.zeros(y.sparsity()) for y in Ys])[0]
    selections = [_selections(c, V, free) for c in calls]
    if any(s is None for s in selections):
        return {}
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.shape[0])
    jac_rest = ca.Function("nlp_rest_jac", [V, P], [ca.jacobian(rest, V)]).expand()(V, P)
    hess_rest = ca.Function("nlp_rest_hess", [V, P, lam_f, lam_g],
                            [ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, rest), V)[0])]).expand()(V, P, lam_f, lam_g)

    # each mapped output's columns in Yall, and its multipliers
    spans, o = [], 0
    for y in Ys:
        spans.append(slice(o, o + y.numel()))
        o += y.numel()
    mu_all = ca.mtimes(A.T, lam_g)

    jac, hess = _Scatter(g.shape[0], V.shape[0]), _Scatter(V.shape[0], V.shape[0], triu=True)
    jac.add_rest(jac_rest)
    hess.add_rest(hess_rest)
    k = 0
    for call, S in zip(calls, selections, strict=True):
        mine = range(k, k + len(call.outputs))
        _add_jacobian(jac, call, S, [A[:, spans[q]] for q in mine])
        _add_hessian(hess, call, S, [ca.reshape(mu_all[spans[q]], Ys[q].shape) for q in mine])
        k += len(call.outputs)
    return {"jac_g": ca.Function("nlp_jac_g", [V, P], [g, jac.assembled()], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("nlp_hess_l", [V, P, lam_f, lam_g], [hess.assembled()],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])}


def _add_jacobian(jac: "_Scatter", call: MappedCall, S: list, A: list) -> None:
    """``call``'s share of the Jacobian: ``A_q diag(d y_q / d x_j) S_j`` for each output ``q``
    (its rows ``A_q`` in ``g``) and input ``j`` (its selection ``S_j``)."""
    xin = call.base.sx_in()
    yout = call.base.call(xin)
    blocks, exprs = [], []
    for q, y in enumerate(yout):
        for j, x in enumerate(xin):
            Jqj = ca.jacobian(y, x)
            if Jqj.nnz() and A[q].nnz() and S[j].nnz():
                blocks.append((A[q], S[j]))
                exprs.append(Jqj)
    for (Aq, Sj), r in zip(blocks, _mapped(xin, exprs, call.count, call.inputs), strict=True):
        jac.add_block(r, call.count, Aq, Sj)


def _add_hessian(hess: "_Scatter", call: MappedCall, S: list, mu: list) -> None:
    """``call``'s share of the Lagrangian Hessian: ``S_j^T diag(d2 (mu . y) / d x_j d x_m) S_m``
    for each pair of inputs ``j <= m`` (``mu``: the multipliers of its outputs, shaped like them)."""
    xin = call.base.sx_in()
    yout = call.base.call(xin)
    mus = [ca.SX.sym(f"mu{q}", y.shape[0]) for q, y in enumerate(yout)]
    lag = sum(ca.dot(m, y) for m, y in zip(mus, yout, strict=True))
    grads = [ca.gradient(lag, x) for x in xin]
    blocks, exprs = [], []
    for j in range(len(xin)):
        for m in range(j, len(xin)):
            Hjm = ca.jacobian(grads[j], xin[m])
            if Hjm.nnz() and S[j].nnz() and S[m].nnz():
                blocks.append((S[j], S[m], j != m))
                exprs.append(Hjm)
    for (Sj, Sm, off), r in zip(blocks, _mapped(xin + mus, exprs, call.count, list(call.inputs) + mu), strict=True):
        hess.add_block(r, call.count, Sj.T, Sm, off)


def _mapped(xin: list, exprs: list, n: int, inputs: list) -> list:
    """The per-interval SX ``exprs`` of ``xin`` mapped over ``n`` intervals and called on
    ``inputs``: one MX per expression, shape (rows, cols * n)."""
    if not exprs:
        return []
    out = ca.Function("interval_derivative", xin, exprs).map(n)(*inputs)
    return [out] if isinstance(out, ca.MX) else list(out)


def _csc(M: ca.DM) -> tuple:
    """``(column pointers, row indices, values)`` of a DM (compressed columns)."""
    sp = M.sparsity()
    return np.asarray(sp.colind(), int), np.asarray(sp.row(), int), np.asarray(M.nonzeros(), float)


def _nonzeros(x: ca.MX) -> ca.MX:
    """The nonzeros of ``x`` (column-major) as a column."""
    return ca.sparsity_cast(x, ca.Sparsity.dense(x.nnz(), 1))


class _Scatter:
    """A sparse matrix whose nonzeros are a constant linear map of MX nonzero vectors.

    Each block ``L B R`` (``B`` an MX whose sparsity is the block-diagonal of the map's copies,
    ``L`` and ``R`` constant) contributes ``L[i, r] B[r, c] R[c, j]`` at ``(i, j)`` for every
    nonzero ``(r, c)`` of ``B``; :meth:`assembled` sums them by one sparse matrix-vector product.
    ``triu``: only the upper triangle of a symmetric matrix (an off-diagonal block pair adds
    ``L B R`` and its transpose).
    """

    def __init__(self, nrow: int, ncol: int, triu: bool = False):
        self.shape, self.triu = (nrow, ncol), triu
        self.rows, self.cols, self.vals, self.srcs, self.sources = [], [], [], [], []
        self.offset = 0

    def _source(self, x: ca.MX) -> int:
        first = self.offset
        self.sources.append(_nonzeros(x))
        self.offset += x.nnz()
        return first

    def _put(self, rows, cols, vals, srcs, mirrored: bool) -> None:
        if self.triu:
            lo, hi = np.minimum(rows, cols), np.maximum(rows, cols)
            if mirrored:     # t + t^T in the upper triangle: both halves land there, the diagonal twice
                vals = np.where(rows == cols, 2.0 * vals, vals)
                rows, cols = lo, hi
            else:            # a symmetric block: its upper half is its share of the upper triangle
                keep = rows <= cols
                rows, cols, vals, srcs = rows[keep], cols[keep], vals[keep], srcs[keep]
        self.rows.append(rows)
        self.cols.append(cols)
        self.vals.append(vals)
        self.srcs.append(srcs)

    def add_rest(self, x: ca.MX) -> None:
        """Nonzeros that are entries of the matrix as they are (``x``: its shape)."""
        first = self._source(x)
        r, c = (np.asarray(v, int) for v in x.sparsity().get_triplet())
        self._put(r, c, np.ones(len(r)), first + np.arange(len(r)), mirrored=False)

    def add_block(self, B: ca.MX, n: int, L: ca.DM, R: ca.DM, mirrored: bool = False) -> None:
        """The block ``L diag(B_1 .. B_n) R``: ``B`` a mapped derivative, the ``n`` copies side by side."""
        first = self._source(B)
        r, c = (np.asarray(v, int) for v in B.sparsity().get_triplet())
        r = r + (c // (B.shape[1] // n)) * B.shape[0]      # the block-diagonal's row
        l_ptr, l_idx, l_val = _csc(L)          # column r of L: the rows it reaches
        r_ptr, r_idx, r_val = _csc(R.T)        # row c of R: the columns it reaches
        la, lc = l_ptr[r], np.diff(l_ptr)[r]
        ra, rc = r_ptr[c], np.diff(r_ptr)[c]
        n_e = lc * rc
        e = np.repeat(np.arange(len(r)), n_e)
        local = np.arange(int(n_e.sum())) - np.repeat(np.cumsum(n_e) - n_e, n_e)
        il, ir = local // rc[e], local % rc[e]
        rows, cols = l_idx[la[e] + il], r_idx[ra[e] + ir]
        self._put(rows, cols, l_val[la[e] + il] * r_val[ra[e] + ir], first + e, mirrored)

    def assembled(self) -> ca.MX:
        """The matrix (MX, its sparsity the union of the contributions)."""
        rows, cols = np.concatenate(self.rows), np.concatenate(self.cols)
        keys, inverse = np.unique(cols * self.shape[0] + rows, return_inverse=True)   # column-major
        srcs, vals = np.concatenate(self.srcs), np.concatenate(self.vals)
        pairs, where = np.unique(srcs * len(keys) + inverse, return_inverse=True)     # M's entries, CCS order
        M = ca.DM(ca.Sparsity.triplet(len(keys), self.offset, (pairs % len(keys)).tolist(),
                                      (pairs // len(keys)).tolist()), np.bincount(where, vals, len(pairs)))
        sp = ca.Sparsity.triplet(self.shape[0], self.shape[1], (keys % self.shape[0]).tolist(),
                                 (keys // self.shape[0]).tolist())
        nz = ca.mtimes(M, ca.vertcat(*self.sources))
        return ca.sparsity_cast(nz, sp)


__all__ = ["MappedCall", "assembled_derivatives"]
