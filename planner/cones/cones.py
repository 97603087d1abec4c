"""The Velocity Cone and the two Acceleration Cones (Sections 4-5), for robots with N >= 3 wheels.

Each cone is a centrally symmetric polytope in a 3-D velocity or acceleration space, written as
``|rows (x - offset)| <= 1`` with one row per pair of opposite facets (:class:`LinearCone`):

* :func:`velocity_cone` -- over the body-frame velocity ``v_body = (vx_body, vy_body, omega)``
  [m/s, m/s, rad/s]: ``{v : |J v| <= r u}``, one row ``J_i / (r u)`` per wheel (2N facets).
* :func:`no_slip_cone` -- over ``R^T a_world`` [m/s^2, m/s^2, rad/s^2]: the accelerations some
  traction within ``|T_i| <= mu m g / N`` produces through ``M a = J^T T`` (eq. 8), the zonotope
  ``M^-1 J^T * box``.
* :func:`dynamics_cone` -- over ``d/dt v_body`` [m/s^2, m/s^2, rad/s^2]: the image of the voltage box
  ``|E_i| <= e`` through the EOM (eq. 26-28 for three wheels), at zero speed by default; at a
  given body velocity the back-EMF, damping and rotation terms shift it (``offset``).

A zonotope ``{G c + offset : |c_i| <= 1}`` (G of shape (3, N)) has one pair of facets per plane
spanned by two of its generators ``g_i, g_j``: normal ``n = g_i x g_j``, support
``h(n) = sum_k |n . g_k|``; the row is ``n / h(n)`` (:func:`zonotope_rows`). For three wheels the
zonotopes are parallelepipeds and the rows are those of ``G^-1``.

With this scaling ``max_k |rows_k (x - offset)|`` is the polytope's gauge: the largest actuator
use as a fraction of its limit, least over the commands that give ``x`` (:meth:`LinearCone.ratio`).

The paper plans with the *rotation-invariant* cone inside each polytope (the largest set left
unchanged when the polytope turns with the robot): ``|v| / D' + |phidot| / P' <= 1``,
:class:`RotationInvariantCone`, with ``D'`` the inradius of the zero-rotation section and ``P'``
the largest pure rotation; for a linear planner it is written as an inscribed polygon
(:meth:`RotationInvariantCone.polygon`).
"""

from __future__ import annotations

import dataclasses
from functools import cached_property

import numpy as np

from planner.cones.polytope import CUBE_VERTICES, TOL, polygon_vertices, symmetric_polytope, zonotope_rows
from planner.robot.model import STATE_DIM, TWIST, Robot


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


@dataclasses.dataclass(frozen=True, eq=False)
class LinearCone:
    """A centrally symmetric polytope ``{x : |rows (x - offset)| <= 1}`` in a 3-D space.

    Parameters
    ----------
    name : str
        ``"velocity"``, ``"dynamics"`` or ``"no_slip"``.
    rows : ndarray, shape (h, 3)
        One row per pair of opposite facets, scaled so that ``max_k |rows_k (x - offset)|`` is
        the polytope's gauge (:meth:`ratio`). ``A`` of :meth:`inequalities` is ``[rows; -rows]``.
    offset : ndarray, shape (3,)
        The centre (non-zero for the dynamics cone at a moving state).
    G : ndarray, shape (3, N), or None
        The map from the unit actuator box when the polytope is its image (always for the
        acceleration cones; for the velocity cone only when it is invertible, N = 3).
    space : str
        What ``x`` is, with units.
    cube : str
        What the box coordinates are, with the unit of one half-width.
    actuator_limit : float
        The limit of one actuator: ``u`` [rad/s], ``e`` [V] or ``mu m g / N`` [N].
    """

    name: str
    rows: np.ndarray
    offset: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    G: np.ndarray | None = None
    space: str = ""
    cube: str = ""
    actuator_limit: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "rows", np.asarray(self.rows, float).reshape(-1, 3))
        object.__setattr__(self, "offset", np.asarray(self.offset, float).reshape(3))
        if self.G is not None:
            object.__setattr__(self, "G", np.asarray(self.G, float).reshape(3, -1))

    @classmethod
    def from_generators(cls, name: str, G, offset=None, **kw) -> "LinearCone":
        """The zonotope ``{G c + offset : |c_i| <= 1}``, ``G`` of shape (3, N) and rank 3."""
        return cls(name, zonotope_rows(G), np.zeros(3) if offset is None else offset, G, **kw)

    # ------------------------------------------------------------------ H-representation
    def inequalities(self):
        """The canonical linear form ``A x <= b``.

        Returns
        -------
        A : ndarray, shape (2h, 3)
            ``[rows; -rows]``: row ``k`` and row ``k + h`` are opposite facets.
        b : ndarray, shape (2h,)
            ``1 + rows . offset`` and ``1 - rows . offset``.
        """
        shift = self.rows @ self.offset
        return np.vstack([self.rows, -self.rows]), np.concatenate([1.0 + shift, 1.0 - shift])

    def two_sided(self):
        """The same set as ``lo <= M x <= hi``, M (h, 3), lo and hi (h,): half the rows of ``A x <= b``."""
        shift = self.rows @ self.offset
        return self.rows.copy(), shift - 1.0, shift + 1.0

    @property
    def A(self) -> np.ndarray:
        """``A`` of :meth:`inequalities`, shape (2h, 3)."""
        return self.inequalities()[0]

    @property
    def b(self) -> np.ndarray:
        """``b`` of :meth:`inequalities`, shape (2h,)."""
        return self.inequalities()[1]

    # ----------------------------------------------------------------- membership
    def cube_coordinates(self, x):
        """Actuator commands as fractions of their limit that give ``x``, shape (..., N).

        The velocity cone: the wheel speeds over ``u`` (exact, any N). An acceleration cone: the
        box point ``G^-1 (x - offset)`` for N = 3, else the least-2-norm one (its largest entry
        can exceed :meth:`ratio`, the least largest entry).
        """
        d = np.asarray(x, float) - self.offset
        if self.G is None:
            return d @ self.rows.T
        return d @ np.linalg.pinv(self.G).T

    def margin(self, x):
        """Signed dimensionless margin ``1 - max_i(a_i . x / b_i)``, shape (...,); negative outside.

        Requires ``b > 0`` (the origin inside), true for every cone built here at rest.
        """
        A, b = self.inequalities()
        return _margin(A, b, x)

    def ratio(self, x):
        """The gauge ``max_k |rows_k (x - offset)|``, shape (...,).

        The largest actuator use as a fraction of its limit: ``max |w_i| / u`` for the velocity
        cone; for the acceleration cones the least ``max |c_i|`` over the box points ``c`` with
        ``G c = x - offset`` (for no_slip the least ``max |T_i| / (mu m g / N)`` that produces
        the acceleration). 1 on the boundary.
        """
        d = np.asarray(x, float) - self.offset
        return np.max(np.abs(d @ self.rows.T), axis=-1)

    def contains(self, x, tol: float = 0.0):
        """Membership test, shape (...,): :meth:`ratio` ``<= 1 + tol``."""
        return self.ratio(x) <= 1.0 + tol

    def scaled(self, factor: float) -> "LinearCone":
        """The cone of actuator limits shrunk to ``factor`` of their value (planning margins)."""
        return dataclasses.replace(self, rows=self.rows / factor,
                                   G=None if self.G is None else self.G * factor,
                                   actuator_limit=self.actuator_limit * factor)

    # ----------------------------------------------------------------- V-representation
    @cached_property
    def _vertices_and_faces(self):
        parallelepiped = self.G is not None and self.G.shape[1] == 3
        return symmetric_polytope(self.rows, self.G if parallelepiped else None)

    @property
    def vertices(self) -> np.ndarray:
        """The vertices, shape (k, 3). For three wheels the images of :data:`CUBE_VERTICES`, in that order."""
        return self._vertices_and_faces[0] + self.offset

    @property
    def faces(self) -> tuple:
        """Each facet's vertex indices (int arrays) in cyclic order, counter-clockwise seen from
        outside; one per row of ``A`` (:meth:`inequalities`), in that order."""
        return self._vertices_and_faces[1]

    # ------------------------------------------------------------ the paper's points
    def ray(self, direction) -> np.ndarray:
        """The boundary point ``t d`` (largest ``t >= 0``) along ``direction`` (3,) from the origin, shape (3,).

        Requires the origin inside.
        """
        A, b = self.inequalities()
        d = np.asarray(direction, float)
        s = A @ d
        pos = s > TOL * np.abs(A).max() * np.abs(d).max()
        return float(np.min(b[pos] / s[pos])) * d

    @cached_property
    def _section_rows(self):
        A, b = self.inequalities()
        nxy = np.hypot(A[:, 0], A[:, 1])
        ok = nxy > TOL * np.abs(A).max()
        return A[ok], b[ok], nxy[ok]

    @property
    def D_prime(self) -> np.ndarray:
        """Point ``D'``, shape (3,): the nearest boundary point to the origin in the zero-rotation section.

        Its distance is the section's inradius about the origin; among equally near facets the one
        whose normal is closest to ``+y_m`` (the paper's ``(0, 1.18, 0)``).
        """
        A, b, nxy = self._section_rows
        radius = b / nxy
        near = np.flatnonzero(radius <= radius.min() + TOL * max(abs(radius.min()), 1e-300))
        k = near[np.argmax(A[near, 1] / nxy[near])]
        return np.array([A[k, 0], A[k, 1], 0.0]) * (radius[k] / nxy[k])

    @property
    def P_prime(self) -> np.ndarray:
        """Point ``P'``: the boundary along the rotational axis, shape (3,)."""
        return self.ray([0.0, 0.0, 1.0])

    @property
    def translational_max(self) -> float:
        """``|D'|``: the inradius of the zero-rotation section (the rotation-invariant limit)."""
        A, b, nxy = self._section_rows
        return float(np.min(b / nxy))

    @property
    def rotational_max(self) -> float:
        """``|P'|``: the rotational limit at zero translation."""
        return float(self.P_prime[2])

    @cached_property
    def best_translation_point(self) -> np.ndarray:
        """The zero-rotation translation of largest magnitude, shape (3,) (a vertex of the section)."""
        A, b, _ = self._section_rows
        P = polygon_vertices(A[:, :2], b)
        norms = np.hypot(P[:, 0], P[:, 1])
        near = np.flatnonzero(norms >= norms.max() * (1.0 - TOL))
        k = near[np.argmax(P[near, 1] / norms[near])]
        return np.array([P[k, 0], P[k, 1], 0.0])

    @property
    def best_translation(self) -> float:
        """The largest translation at zero rotation over all directions (``v_best`` / ``a_best``)."""
        return float(np.hypot(*self.best_translation_point[:2]))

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
        """Inradius about the axis of the polytope's cross-section at the given rotational value(s), shape (n,)."""
        A, b, nxy = self._section_rows
        z = np.atleast_1d(np.asarray(rotational, float))
        return ((b[None, :] - z[:, None] * A[None, :, 2]) / nxy[None, :]).min(axis=1)


# ---------------------------------------------------------------------- polytope geometry


# ------------------------------------------------------------------------------ the cones


def velocity_cone(robot: Robot, wheel_speed_max_rad_s: float | None = None) -> LinearCone:
    """Velocity Cone (Section 4) over the body-frame velocity: ``{v : |J v| <= r u}`` (2N facets).

    Parameters
    ----------
    robot : Robot
    wheel_speed_max_rad_s : float, optional
        ``u`` [rad/s]; defaults to :attr:`Robot.wheel_speed_limit_rad_s`.

    Returns
    -------
    LinearCone
        Row ``i`` is ``J_i / (r u)`` (wheel ``i``'s speed over ``u``); ``G = r J^-1 u`` for three wheels.
    """
    u = robot.wheel_speed_limit_rad_s if wheel_speed_max_rad_s is None else float(wheel_speed_max_rad_s)
    G = robot.wheel_radius_m * u * np.linalg.inv(robot.J) if robot.wheel_count == 3 else None
    return LinearCone("velocity", robot.body_to_wheel / u, np.zeros(3), G,
                      space="v_body (vx_body [m/s], vy_body [m/s], omega [rad/s])",
                      cube=f"wheel speed w_i / u, u = {u:.6g} rad/s", actuator_limit=u)


def dynamics_cone(robot: Robot, v_body=None) -> LinearCone:
    """Dynamics Acceleration Cone (5.1-5.2) over ``d/dt v_body``: the image of the voltages the motors
    can be given, ``|E_i| <= e`` (eq. 26-28 for three wheels), and, with a current-limited driver
    (``robot.current_max_A``), ``|E_i - k_E n w_i| <= R current_max`` as well.

    The map and the offset come from :meth:`Robot.f` (affine in ``E``): the zero-speed response to
    each voltage (the same at every ``v``) times the half-width of that wheel's voltage interval, and
    ``offset = f(v, E_centre)``. Without a current limit the interval is ``[-e, e]`` at every speed.

    Parameters
    ----------
    robot : Robot
    v_body : array_like, shape (3,), optional
        The state's body velocity [m/s, m/s, rad/s]; zero (the paper's cone, eq. 26-28) when
        omitted. At a moving state the back-EMF, damping and rotation terms shift the cone, and a
        current limit moves each wheel's voltage interval with its back-EMF.

    Returns
    -------
    LinearCone
        The zonotope with ``G`` of shape (3, N) [m/s^2, m/s^2, rad/s^2 per unit of the box coordinate].

    Raises
    ------
    ValueError
        When some wheel's voltage interval is empty (a wheel faster than the current limit lets
        the driver hold, beyond ``e`` of back-EMF).
    """
    N, e = robot.wheel_count, robot.voltage_max_V
    state = np.zeros(STATE_DIM)
    if v_body is not None:
        state[TWIST] = np.asarray(v_body, float).reshape(3)
    lo, hi = np.full(N, -e), np.full(N, e)
    cube = f"voltage E_i / e, e = {e:.6g} V"
    if robot.current_max_A is not None:
        emf = robot.back_emf_V_s_rad * robot.gear_ratio * robot.wheel_speeds(state[TWIST])
        room = robot.resistance_ohm * robot.current_max_A
        lo, hi = np.maximum(lo, emf - room), np.minimum(hi, emf + room)
        if np.any(hi <= lo):
            raise ValueError(f"no voltage keeps the current within {robot.current_max_A:g} A at v_body = "
                             f"{state[TWIST].tolist()}")
        cube = (f"voltage within |E_i| <= e = {e:.6g} V and |E_i - k_E n w_i| <= R I_max = {room:.6g} V, "
                "as a fraction of each wheel's half-width about its centre")
    half, centre = 0.5 * (hi - lo), 0.5 * (hi + lo)
    G = np.asarray(robot.f(np.zeros(STATE_DIM), np.diag(half)), float)[:, TWIST].T
    return LinearCone.from_generators(
        "dynamics", G, np.asarray(robot.f(state, centre), float)[TWIST],
        space="d/dt v_body (m/s^2, m/s^2, rad/s^2)", cube=cube, actuator_limit=float(half.max()))


def no_slip_cone(robot: Robot) -> LinearCone:
    """No-Slip Acceleration Cone (5.3-5.4) over ``R^T a_world``: ``{a : M a = J^T (cos(roller) T),
    |T_i| <= mu N_i}`` with the static loads ``N_i`` (``m g / N`` each for a symmetric layout;
    ``cos(roller) = 1`` for omni wheels).

    Returns
    -------
    LinearCone
        The zonotope with ``G = M^-1 J^T diag(cos(roller) mu N_i)``, shape (3, N).
    """
    lim = robot.traction_limit_N
    G = np.linalg.inv(robot.mass_matrix) @ robot.J.T * (robot.traction_limits_N * robot.roller_cos)
    return LinearCone.from_generators(
        "no_slip", G, space="R^T a_world (m/s^2, m/s^2, rad/s^2)",
        cube=f"traction T_i / (mu N_i), mean limit mu m g/N = {lim:.6g} N", actuator_limit=lim)


__all__ = ["CUBE_VERTICES", "LinearCone", "RotationInvariantCone", "dynamics_cone", "no_slip_cone", "velocity_cone",
           "zonotope_rows"]
