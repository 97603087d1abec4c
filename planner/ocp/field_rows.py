"""Shared pieces of the field's constraints: the state-only row base class and the polygon helpers.

:class:`_StateRows` (a row ``g(x) >= 1`` or ``<= hi`` on the state alone, at every constraint point)
is the base of the obstacle, keep-in and segment rows; :func:`_tuple2` and :func:`_ccw` normalise a
polygon's vertices (the obstacle polygons and the keep-in region).
"""

from __future__ import annotations

import numpy as np

from planner.ocp.constraint import Constraint


def _tuple2(points) -> tuple:
    return tuple((float(x), float(y)) for x, y in np.asarray(points, float).reshape(-1, 2))


def _ccw(vertices) -> np.ndarray:
    """Vertices (m, 2) in counter-clockwise order."""
    v = np.asarray(vertices, float)
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    return v if area > 0 else v[::-1]


class _StateRows(Constraint):
    """A state-only row constraint ``g(x) >= 1`` (or ``<= hi``) at every constraint point."""

    uses_control = False
    two_sided = False

    def bounds(self, boundary, m):
        return np.ones(m), np.full(m, np.inf)
