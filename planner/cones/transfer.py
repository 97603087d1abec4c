"""The No-Slip Acceleration Cone with load transfer: a polytope, not centrally symmetric.

With the centre of mass ``h`` above the floor each wheel's normal load moves with the body
acceleration, ``N = N_static + K a_xy`` (:meth:`Robot.normal_loads_N
<planner.robot.model.Robot.normal_loads_N>`), so at zero speed the accelerations some traction gives,

``{a : M a = J^T diag(cos roller) T, |T_i| <= mu (N_static,i + K_i a_xy)}``,

are still a polytope (every condition is linear in ``(a, T)``), but forward and backward no longer
mirror each other. ``a`` is the image of the traction ``T`` (``a = M^-1 J^T C T``), so the set is the
image of the polytope ``{T : |T_i| <= mu (N_static,i + K_i (L T)_xy)}`` in traction space: its
vertices are enumerated there (every choice of N active bounds, N <= 6), mapped to ``a`` and wrapped
in their convex hull (:class:`TransferCone`).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
from scipy.spatial import ConvexHull

from planner.robot.model import Robot


@dataclasses.dataclass(frozen=True)
class TransferCone:
    """A bounded polytope ``{a : A a <= b}`` in ``R^T a_world`` (m/s^2, m/s^2, rad/s^2) around the origin.

    Attributes
    ----------
    A : ndarray, shape (k, 3)
    b : ndarray, shape (k,)
        ``b > 0`` (the origin is inside).
    vertices : ndarray, shape (v, 3)
    """

    A: np.ndarray
    b: np.ndarray
    vertices: np.ndarray

    def ratio(self, a) -> np.ndarray:
        """The gauge ``max_k A_k a / b_k``, shape (...,): the least ``t`` with ``a`` in ``t`` times the set."""
        a = np.asarray(a, float)
        return np.max(a @ self.A.T / self.b, axis=-1)

    def contains(self, a, tol: float = 0.0) -> np.ndarray:
        """Membership, shape (...,)."""
        return self.ratio(a) <= 1.0 + tol

    def ray(self, direction) -> np.ndarray:
        """The boundary point along ``direction`` (3,) from the origin."""
        d = np.asarray(direction, float)
        return d / float(self.ratio(d))

    @property
    def translational_max(self) -> float:
        """``D'``: the largest translational acceleration reachable in every direction at zero rotation [m/s^2]."""
        xy = np.hypot(self.A[:, 0], self.A[:, 1])
        ok = xy > 1e-12 * np.abs(self.A).max()
        return float(np.min(self.b[ok] / xy[ok]))

    @property
    def rotational_max(self) -> float:
        """``P'``: the smaller of the largest pure angular accelerations either way [rad/s^2]."""
        return float(min(1.0 / self.ratio([0.0, 0.0, 1.0]), 1.0 / self.ratio([0.0, 0.0, -1.0])))

    def forward_backward_m_s2(self) -> tuple[float, float]:
        """The largest accelerations straight ahead and straight back (body x) [m/s^2]."""
        return 1.0 / float(self.ratio([1.0, 0.0, 0.0])), 1.0 / float(self.ratio([-1.0, 0.0, 0.0]))


def no_slip_transfer_cone(robot: Robot) -> TransferCone:
    """The No-Slip Acceleration Cone of a robot with load transfer, at zero speed (module docstring).

    Without load transfer it is the zonotope of :func:`planner.cones.cones.no_slip_cone` (the same set).

    Returns
    -------
    TransferCone
    """
    N = robot.wheel_count
    L = np.linalg.solve(robot.mass_matrix, robot.J.T * robot.roller_cos)       # a = L T, (3, N)
    static, K = robot.static_loads_N, robot.load_transfer_N_s2_m
    mu = robot.friction
    # |T_i| <= mu (static_i + K_i L_xy T):  +-e_i T - mu K_i L_xy T <= mu static_i
    KL = mu * K @ L[:2]                                                         # (N, N)
    G = np.vstack([np.eye(N) - KL, -np.eye(N) - KL])
    h = np.concatenate([mu * static, mu * static])
    points = []
    for rows in itertools.combinations(range(2 * N), N):
        M = G[list(rows)]
        if abs(np.linalg.det(M)) < 1e-12 * np.abs(M).max() ** N:
            continue
        T = np.linalg.solve(M, h[list(rows)])
        if np.all(G @ T <= h * (1 + 1e-9) + 1e-12):
            points.append(L @ T)
    P = np.array(points)
    scale = np.abs(P).max(axis=0)
    hull = ConvexHull(P / scale)
    eq = hull.equations                          # n . (a / scale) + c <= 0
    A = eq[:, :3] / scale
    b = -eq[:, 3]
    keep = np.unique(np.round(np.column_stack([A / b[:, None]]) * scale, 10), axis=0, return_index=True)[1]
    A, b = A[np.sort(keep)], b[np.sort(keep)]
    return TransferCone(A=A / b[:, None], b=np.ones(len(b)), vertices=P[hull.vertices])


__all__ = ["TransferCone", "no_slip_transfer_cone"]
