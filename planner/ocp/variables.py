"""The decision vector of a transcribed NLP and where its constraints' rows sit.

:class:`VariableLayout` gives the offsets of the interval lengths, states, collocation states,
controls (and interval start times, when a constraint depends on the time) in the NLP's ``V``;
:class:`RowBlock` where one constraint's rows sit in its ``g``.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

__all__ = ["RowBlock", "VariableLayout"]


class VariableLayout:
    """Offsets of the decision vector ``V = [H (1 x N), X (nx x N+1), Xc (nx x dN), U (nu x N)]``,
    and ``T (1 x N)`` at its end when a constraint depends on the time.

    ``H`` holds the interval lengths [s] (kept equal by constraints, so that no single variable
    couples every interval: the KKT matrix stays banded); ``T`` the intervals' start times [s]
    (``T_0 = 0``, ``T_{k+1} = T_k + H_k`` by linear rows: the time at a point is then a function of
    its own interval's variables, not a sum over the mesh); matrices are stored column-major.
    """

    def __init__(self, nx, nu, N, d, timed: bool = False):
        self.nx, self.nu, self.N, self.d = nx, nu, N, d
        self.sizes = {"H": N, "X": nx * (N + 1), "Xc": nx * d * N, "U": nu * N}
        self.shapes = {"H": (1, N), "X": (nx, N + 1), "Xc": (nx, d * N), "U": (nu, N)}
        if timed:
            self.sizes["T"], self.shapes["T"] = N, (1, N)
        off = 0
        self.slices = {}
        for k in self.sizes:
            self.slices[k] = slice(off, off + self.sizes[k])
            off += self.sizes[k]
        self.size = off

    @property
    def timed(self) -> bool:
        """Whether ``V`` holds the intervals' start times ``T``."""
        return "T" in self.sizes

    def split(self, V):
        """Symbolic or numeric views ``{name: matrix}`` of ``V``."""
        out = {}
        for k, s in self.slices.items():
            part = V[s]
            out[k] = ca.reshape(part, *self.shapes[k]) if isinstance(V, (ca.MX, ca.SX, ca.DM)) else \
                np.asarray(part).reshape(self.shapes[k], order="F")
        return out

    def join(self, **parts) -> np.ndarray:
        """Numeric ``V`` from ``H`` and the matrices ``X``, ``Xc``, ``U`` (and ``T`` when timed; shapes
        as in :attr:`shapes`)."""
        V = np.zeros(self.size)
        for k, s in self.slices.items():
            V[s] = np.broadcast_to(np.asarray(parts[k], float), self.shapes[k]).ravel(order="F") \
                if np.ndim(parts[k]) == 0 else np.asarray(parts[k], float).reshape(self.shapes[k]).ravel(order="F")
        return V


@dataclasses.dataclass(frozen=True)
class RowBlock:
    """Where one constraint's rows sit in the NLP's ``g``.

    Attributes
    ----------
    constraint : Constraint
    rows : slice
        Its rows in ``g``.
    per_evaluation : int
        Rows of one evaluation (one state and control).
    intervals : tuple of int or None
        ``(first, stop)``: the mesh intervals its rows cover, in order and the same number of rows
        each; ``None`` for rows at one point (a node, a phase's first point).
    """

    constraint: object
    rows: slice
    per_evaluation: int
    intervals: tuple | None = None
