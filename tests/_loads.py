"""Normal loads written from scratch for the tests: ``sum N_i = m g``, ``sum N_i x_i = -m h a_x``,
``sum N_i y_i = -m h a_y``; for three wheels the 3 x 3 system itself, for more the loads nearest the
equal share in the 2-norm, from the KKT system of that least-squares problem (no pseudo-inverse)."""

import numpy as np


def loads(robot, a_xy=(0.0, 0.0), com_height_m=None) -> np.ndarray:
    """Each wheel's normal load [N], shape (N,), at body acceleration ``a_xy`` [m/s^2]."""
    h = robot.com_height_m if com_height_m is None else com_height_m
    N, m, g = robot.wheel_count, robot.mass_kg, robot.gravity_m_s2
    P = np.array([[1.0] * N, [w.position_m[0] for w in robot.wheels], [w.position_m[1] for w in robot.wheels]])
    b = np.array([m * g, -m * h * a_xy[0], -m * h * a_xy[1]])
    if N == 3:
        return np.linalg.solve(P, b)
    n0 = np.full(N, m * g / N)
    K = np.block([[np.eye(N), P.T], [P, np.zeros((3, 3))]])
    return np.linalg.solve(K, np.concatenate([n0, b]))[:N]


def traction_caps(robot, a_xy=(0.0, 0.0)) -> np.ndarray:
    """``mu N_i`` [N], shape (N,)."""
    return robot.friction * loads(robot, a_xy)
