"""The Velocity Cone and the two Acceleration Cones (Sections 4-5).

Each cone is the image of a cube of actuator (or friction) limits under a linear map::

    x = G c + offset,   |c_i| <= 1

and gives one canonical linear form ``A x <= b`` (:meth:`LinearCone.inequalities`) that the
planner imposes and the checker evaluates, from the same code.

* :func:`velocity_cone` -- over the body-frame velocity ``v_body = (xdot_m, ydot_m, phidot)``
  [m/s, m/s, rad/s] of (4), from ``|w_i| <= u``.
* :func:`dynamics_cone` -- over ``d/dt v_body`` [m/s^2, m/s^2, rad/s^2], from ``|E_i| <= e``
  through (26)-(28); at zero speed by default, or at a given state (back-EMF and ``k4``).
* :func:`no_slip_cone` -- over ``R^T a_world`` [m/s^2, m/s^2, rad/s^2], from
  ``|T_i| <= mu m g / 3`` through (8).

The paper plans with the *rotation-invariant* cone inside each polytope (the largest set
left unchanged when the polytope turns with the robot): ``|v| / D' + |phidot| / P' <= 1``,
:class:`RotationInvariantCone`; for a linear planner it is written as an inscribed polygon
(:meth:`RotationInvariantCone.polygon`).
"""

from __future__ import annotations

import dataclasses
import itertools
from functools import cached_property

import numpy as np

from .model import Robot

CUBE_VERTICES = np.array(list(itertools.product([-1.0, 1.0], repeat=3)))


def _margin(A, b, x):
    x = np.asarray(x, float)
    return 1.0 - np.max((x @ A.T) / b, axis=-1)


@dataclasses.dataclass(frozen=True)
class RotationInvariantCone:
    """The double cone ``|x_xy| / radius + |x_z| / apex <= 1``.

    Parameters
    ----------
    radius : float
        ``D'``: the largest translational magnitude at zero rotation [m/s or m/s^2].
    apex : float
        ``P'``: the largest rotational magnitude at zero translation [rad/s or rad/s^2].
    """

    radius: float
    apex: float

    def limit(self, rotational):
        """Largest translational magnitude at the given rotational component(s); ``< 0`` outside."""
        return self.radius * (1.0 - np.abs(np.asarray(rotational, float)) / self.apex)

    def margin(self, x):
        """Signed dimensionless margin ``1 - (|x_xy|/D' + |x_z|/P')``, shape (...,); negative outside."""
        x = np.asarray(x, float)
        return 1.0 - (np.hypot(x[..., 0], x[..., 1]) / self.radius + np.abs(x[..., 2]) / self.apex)

    def contains(self, x, tol: float = 0.0):
        """Membership test, shape (...,): margin >= -tol."""
        return self.margin(x) >= -tol

    def polygon(self, facets: int = 16):
        """Inscribed polyhedral approximation ``A x <= b`` with ``2 * facets`` rows.

        At every level of ``x_z`` the cross-section is a regular ``facets``-gon whose vertices
        lie on the cone's circle, so the polygon is inside the cone (conservative).

        Parameters
        ----------
        facets : int
            Number of polygon sides (>= 3).

        Returns
        -------
        A : ndarray, shape (2*facets, 3)
        b : ndarray, shape (2*facets,)
        """
        if facets < 3:
            raise ValueError(f"facets must be >= 3, got {facets}")
        theta = 2.0 * np.pi * np.arange(facets) / facets
        c = np.cos(np.pi / facets)
        rows = []
        for sign in (1.0, -1.0):
            rows.append(np.column_stack([np.cos(theta), np.sin(theta),
                                         np.full(facets, sign * c * self.radius / self.apex)]))
        return np.vstack(rows), np.full(2 * facets, c * self.radius)


@dataclasses.dataclass(frozen=True)
class LinearCone:
    """A polytope ``{G c + offset : |c_i| <= 1}`` in a 3-D velocity or acceleration space.

    Parameters
    ----------
    name : str
        ``"velocity"``, ``"dynamics"`` or ``"no_slip"``.
    G : ndarray, shape (3, 3)
        The linear map from the unit cube (invertible).
    offset : ndarray, shape (3,)
        Image of the cube's centre (non-zero for the dynamics cone at a moving state).
    space : str
        What ``x`` is, with units.
    cube : str
        What the cube's coordinates are, with the unit of one cube half-width.
    """

    name: str
    G: np.ndarray
    offset: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    space: str = ""
    cube: str = ""

    @cached_property
    def _G_inv(self):
        return np.linalg.inv(self.G)

    def inequalities(self):
        """The canonical linear form ``A x <= b``.

        Returns
        -------
        A : ndarray, shape (6, 3)
        b : ndarray, shape (6,)
            Rows 0-2 bound ``c_i <= 1`` and rows 3-5 bound ``-c_i <= 1``.
        """
        Gi = self._G_inv
        shift = Gi @ self.offset
        return np.vstack([Gi, -Gi]), np.concatenate([1.0 + shift, 1.0 - shift])

    def two_sided(self):
        """The same set as ``lo <= M x <= hi`` (the cube's rows paired: half the rows of ``A x <= b``).

        Returns
        -------
        M : ndarray, shape (3, 3)
            Rows 0-2 of ``A``.
        lo, hi : ndarray, shape (3,)
            ``-b[3:6]`` and ``b[0:3]``.
        """
        A, b = self.inequalities()
        assert np.allclose(A[3:], -A[:3])
        return A[:3], -b[3:], b[:3]

    @property
    def A(self) -> np.ndarray:
        """``A`` of :meth:`inequalities`, shape (6, 3)."""
        return self.inequalities()[0]

    @property
    def b(self) -> np.ndarray:
        """``b`` of :meth:`inequalities`, shape (6,)."""
        return self.inequalities()[1]

    def cube_coordinates(self, x):
        """The cube point ``c`` whose image is ``x``, shape (..., 3) (e.g. wheel speed / u)."""
        return (np.asarray(x, float) - self.offset) @ self._G_inv.T

    def margin(self, x):
        """Signed dimensionless margin ``1 - max_i(a_i . x / b_i)``, shape (...,); negative outside.

        Requires ``b > 0`` (the origin inside), true for every cone built here at rest.
        """
        A, b = self.inequalities()
        return _margin(A, b, x)

    def ratio(self, x):
        """``max_i |c_i|``, shape (...,): the largest actuator use as a fraction of its limit."""
        return np.max(np.abs(self.cube_coordinates(x)), axis=-1)

    def contains(self, x, tol: float = 0.0):
        """Membership test, shape (...,): every ``|c_i| <= 1 + tol``."""
        return self.ratio(x) <= 1.0 + tol

    @property
    def vertices(self) -> np.ndarray:
        """The 8 vertices, shape (8, 3): images of the cube's vertices (order of ``CUBE_VERTICES``)."""
        return CUBE_VERTICES @ self.G.T + self.offset

    def scaled(self, factor: float) -> "LinearCone":
        """The cone of a cube shrunk to ``factor`` of its half-width (planning margins)."""
        return dataclasses.replace(self, G=self.G * factor)

    def _ray(self, direction):
        A, b = self.inequalities()
        d = np.asarray(direction, float)
        s = A @ d
        return float(np.min(b[s > 0] / s[s > 0])) * d

    @property
    def D_prime(self) -> np.ndarray:
        """Point ``D'``: the boundary along +y_m at zero rotation, shape (3,)."""
        return self._ray([0.0, 1.0, 0.0])

    @property
    def P_prime(self) -> np.ndarray:
        """Point ``P'``: the boundary along the rotational axis, shape (3,)."""
        return self._ray([0.0, 0.0, 1.0])

    @property
    def translational_max(self) -> float:
        """``|D'|``: the rotation-invariant translational limit at zero rotation."""
        return float(self.D_prime[1])

    @property
    def rotational_max(self) -> float:
        """``|P'|``: the rotational limit at zero translation."""
        return float(self.P_prime[2])

    def limit_line(self) -> dict:
        """The line ``P'D'`` of (25)/(29): ``rot + slope * trans = intercept``.

        Returns
        -------
        dict
            ``slope`` (``m_v`` or ``m_a``) [rad/m] and ``intercept`` (``n_v``/``n_a``).
        """
        p, d = self.rotational_max, self.translational_max
        return {"slope": p / d, "intercept": p}

    @property
    def invariant(self) -> RotationInvariantCone:
        """The rotation-invariant cone with apex ``P'`` and base radius ``D'``."""
        return RotationInvariantCone(self.translational_max, self.rotational_max)

    def inradius_at(self, rotational) -> np.ndarray:
        """Exact inradius of the polytope's cross-section at the given rotational value(s)."""
        A, b = self.inequalities()
        z = np.atleast_1d(np.asarray(rotational, float))
        norms = np.hypot(A[:, 0], A[:, 1])
        radii = (b[None, :] - z[:, None] * A[None, :, 2]) / norms[None, :]
        return radii.min(axis=1)


def velocity_cone(robot: Robot, wheel_speed_max_rad_s: float | None = None) -> LinearCone:
    """Velocity Cone (Section 4) over the body-frame velocity, from ``|w_i| <= u``.

    Parameters
    ----------
    robot : Robot
    wheel_speed_max_rad_s : float, optional
        ``u``; defaults to :attr:`Robot.wheel_speed_limit_rad_s`.
    """
    u = robot.wheel_speed_limit_rad_s if wheel_speed_max_rad_s is None else wheel_speed_max_rad_s
    return LinearCone("velocity", robot.wheel_to_body * u,
                      space="v_body (xdot_m [m/s], ydot_m [m/s], phidot [rad/s])",
                      cube=f"wheel speed w_i / u, u = {u:.6g} rad/s")


def dynamics_cone(robot: Robot, wheel_speeds_rad_s=None) -> LinearCone:
    """Dynamics Acceleration Cone (5.1-5.2) over ``d/dt v_body``, from ``|E_i| <= e``.

    Parameters
    ----------
    robot : Robot
    wheel_speeds_rad_s : array_like, shape (3,), optional
        The state's wheel speeds; zero (the paper's cone, eq. 26-28) when omitted. At a moving
        state the back-EMF, damping and ``k4`` terms shift the cone (``offset``).
    """
    n, g = robot.gear_ratio, robot.k_lr * robot.torque_constant_N_m_A
    M_inv = np.linalg.inv(robot.motor_mass_matrix)
    G = robot.wheel_to_body @ M_inv * (g * robot.voltage_max_V / n)
    offset = np.zeros(3)
    if wheel_speeds_rad_s is not None:
        w = np.asarray(wheel_speeds_rad_s, float)
        offset = robot.wheel_to_body @ robot.wheel_accel(w, np.zeros(3))
    return LinearCone("dynamics", G, offset,
                      space="d/dt v_body (m/s^2, m/s^2, rad/s^2)",
                      cube=f"voltage E_i / e, e = {robot.voltage_max_V:.6g} V")


def no_slip_cone(robot: Robot) -> LinearCone:
    """No-Slip Acceleration Cone (5.3-5.4) over ``R^T a_world``, from ``|T_i| <= mu m g / 3``."""
    G = np.linalg.inv(robot.mass_matrix) @ robot.B * robot.traction_limit_N
    return LinearCone("no_slip", G,
                      space="R^T a_world (m/s^2, m/s^2, rad/s^2)",
                      cube=f"traction T_i / (mu m g/3), limit = {robot.traction_limit_N:.6g} N")
