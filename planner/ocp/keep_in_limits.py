"""The keep-in region: the footprint stays inside a convex polygon (bounds for an axis-aligned
rectangle, a row per edge otherwise). Re-exported by :mod:`planner.ocp.field_limits`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from planner.ocp.field_rows import _ccw, _StateRows, _tuple2
from planner.robot.model import POSITION

__all__ = ["KeepInLimit"]


class KeepInLimit(_StateRows):
    """The footprint stays inside a convex polygon: ``n_i . p <= b_i - R`` for every edge.

    Rows are the signed distances (unit outward normals ``n_i``) [m]. An axis-aligned rectangle
    needs no rows: it becomes bounds on the positions of every mesh and collocation point
    (:meth:`narrow`), the same constraint at the same points, which IPOPT handles without slacks
    or Jacobian rows.

    Parameters
    ----------
    vertices : sequence of (x, y)
        The keep-in polygon [m], in order.
    footprint_radius_m : float
        ``R`` [m].
    """

    name = "keep_in"

    def __init__(self, vertices, footprint_radius_m: float):
        self.vertices = _tuple2(_ccw(vertices))
        self.footprint_radius_m = float(footprint_radius_m)

    @property
    def rectangle(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """``((x_min, x_max), (y_min, y_max))`` [m] of the polygon when it is an axis-aligned
        rectangle (every edge horizontal or vertical), else ``None``."""
        v = np.asarray(self.vertices)
        e = np.roll(v, -1, axis=0) - v
        if len(v) != 4 or not np.all((e[:, 0] == 0) ^ (e[:, 1] == 0)):
            return None
        return (float(v[:, 0].min()), float(v[:, 0].max())), (float(v[:, 1].min()), float(v[:, 1].max()))

    def halfplanes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(n (m, 2), b (m,))``: unit outward normals and offsets, inside is ``n p <= b``."""
        v = np.asarray(self.vertices)
        e = np.roll(v, -1, axis=0) - v
        n = np.column_stack([e[:, 1], -e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]
        return n, np.einsum("ij,ij->i", n, v)

    def expression(self, model, x, u):
        if self.rectangle is not None:
            return None
        n, _ = self.halfplanes()
        return ca.mtimes(ca.DM(n), x[POSITION])

    def bounds(self, boundary, m):
        _, b = self.halfplanes()
        return np.full(m, -np.inf), b - self.footprint_radius_m

    def narrow(self, model, box, boundary):
        rect, R = self.rectangle, self.footprint_radius_m
        if rect is None:
            return
        for i, (lo, hi) in zip(range(POSITION.start, POSITION.stop), rect, strict=True):
            box.states(i, lo + R, hi - R)
