"""Geometry of an omni-directional robot: frames and wheels.

* Frames (eq. 5-6): :func:`rotation`, :func:`to_world`, :func:`to_body`, :func:`rotation_term`.
* Wheels: :class:`Wheel` (where it touches the floor and which way it pushes), the paper's
  layout :func:`paper_wheels`, the wheel Jacobian :func:`wheel_jacobian` (``r w = J v_body``) and
  :func:`check_wheel_layout` (layouts no robot can drive with).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.errors import ModelError

#: The rotation generator ``S`` with ``dR/dt = R S phidot`` (READING-NOTES).
S_MATRIX = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
#: The paper's wheel layout: contact-point angles [deg] in its numbering (wheel 1 on +x_m).
PAPER_WHEEL_ANGLES_DEG = (0.0, 240.0, 120.0)


def rotation(phi):
    """Rotation matrix ``R(phi)`` of eq. (6), mapping body to world vectors.

    Parameters
    ----------
    phi : float or ndarray, shape (n,)
        Heading [rad].

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
    """
    phi = np.asarray(phi, dtype=float)
    c, s = np.cos(phi), np.sin(phi)
    z, o = np.zeros_like(phi), np.ones_like(phi)
    out = np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)
    return out


def to_world(phi, v_body) -> np.ndarray:
    """World velocity ``R(phi) v_body``, shape (..., 3) (eq. 5)."""
    return np.einsum("...ij,...j->...i", rotation(phi), np.asarray(v_body, float))


def to_body(phi, v_world) -> np.ndarray:
    """Body-frame vector ``R(phi)^T v_world``, shape (..., 3)."""
    return np.einsum("...ji,...j->...i", rotation(phi), np.asarray(v_world, float))


def rotation_term(v_body) -> np.ndarray:
    """``omega S v_body``, shape (..., 3): what turning adds in ``R^T a_world = d/dt v_body + omega S v_body``."""
    v = np.asarray(v_body, float)
    return v[..., 2:3] * (v @ S_MATRIX.T)


@dataclasses.dataclass(frozen=True)
class Wheel:
    """One wheel: where it touches the floor and which way it pushes.

    Parameters
    ----------
    angle_deg : float
        Direction of the contact point from the robot's centre, counter-clockwise from the body
        x axis [deg].
    distance_m : float
        Distance of the contact point from the centre [m].
    drive_deg : float or None
        Direction a positive wheel speed pushes the body [deg, body frame]: the wheel's rolling
        direction; ``None``: ``angle_deg + 90`` (tangential, counter-clockwise).
    roller_deg : float
        Angle from the drive direction to the axis of the rollers touching the floor [deg], in
        ``(-90, 90)``: 0 (default) is an omni wheel, +-45 a mecanum wheel. The ground's force on the
        wheel acts along the roller axis ``a_i`` (at ``drive_deg + roller_deg``); the wheel rolls
        when ``r cos(roller) w_i = a_i . (v + omega x p_i)``.
    """

    angle_deg: float
    distance_m: float
    drive_deg: float | None = None
    roller_deg: float = 0.0

    def __post_init__(self):
        if self.drive_deg is None:
            object.__setattr__(self, "drive_deg", float(self.angle_deg) + 90.0)
        for name in ("angle_deg", "distance_m", "drive_deg", "roller_deg"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ModelError(f"wheel {name} must be a finite number, got {value!r}")
        if self.distance_m <= 0:
            raise ModelError(f"wheel distance_m must be > 0, got {self.distance_m!r}")
        if not -90.0 < self.roller_deg < 90.0:
            raise ModelError(f"wheel roller_deg must be in (-90, 90) deg, got {self.roller_deg!r} "
                             "(at +-90 the rollers turn with the wheel and it cannot drive)")

    @property
    def position_m(self) -> np.ndarray:
        """Contact point ``p_i`` [m], shape (2,), body frame."""
        a = math.radians(self.angle_deg)
        return self.distance_m * np.array([math.cos(a), math.sin(a)])

    @property
    def direction(self) -> np.ndarray:
        """Unit drive direction ``d_i``, shape (2,), body frame."""
        a = math.radians(self.drive_deg)
        return np.array([math.cos(a), math.sin(a)])

    @property
    def force_direction(self) -> np.ndarray:
        """Unit roller axis ``a_i`` (at ``drive_deg + roller_deg``), shape (2,), body frame: the
        direction of the ground's force on the wheel (``d_i`` for an omni wheel)."""
        a = math.radians(self.drive_deg + self.roller_deg)
        return np.array([math.cos(a), math.sin(a)])

    @property
    def roller_cos(self) -> float:
        """``cos(roller_deg)``: the traction along ``a_i`` per unit of the wheel's own force ``(J^T)^-1``."""
        return math.cos(math.radians(self.roller_deg))


def paper_wheels(distance_m: float) -> tuple[Wheel, ...]:
    """The paper's three wheels at 0, 240 and 120 deg (its numbering and signs) at ``distance_m``."""
    return tuple(Wheel(a, float(distance_m)) for a in PAPER_WHEEL_ANGLES_DEG)


def wheel_jacobian(wheels) -> np.ndarray:
    """``J`` (N, 3) of a wheel list, ``r w = J v_body``: row ``i = (a_ix, a_iy, p_ix a_iy - p_iy a_ix) /
    cos(roller_i)`` with ``a_i`` the roller axis (:attr:`Wheel.force_direction`; the drive direction
    ``d_i`` for an omni wheel)."""
    rows = []
    for w in wheels:
        p, a = w.position_m, w.force_direction
        rows.append(np.array([a[0], a[1], p[0] * a[1] - p[1] * a[0]]) / w.roller_cos)
    return np.array(rows, float).reshape(-1, 3)


def check_wheel_layout(wheels) -> None:
    """Reject wheel layouts no robot can drive with.

    Raises
    ------
    ModelError
        Fewer than 3 wheels, two wheels at the same contact point, or a Jacobian of rank < 3
        (some body motion the wheels cannot produce, e.g. all drive directions parallel).
    """
    if len(wheels) < 3:
        raise ModelError(f"a robot needs at least 3 wheels, got {len(wheels)}")
    P = np.array([w.position_m for w in wheels])
    for i in range(len(wheels)):
        for j in range(i):
            if np.hypot(*(P[i] - P[j])) < 1e-9 * max(1.0, float(np.abs(P).max())):
                raise ModelError(f"wheels {j + 1} and {i + 1} sit at the same position "
                                 f"({P[i][0]:.6g}, {P[i][1]:.6g}) m")
    J = wheel_jacobian(wheels)
    # the moment column is in metres: make it dimensionless with the largest wheel distance
    s = np.linalg.svd(J / np.array([1.0, 1.0, float(np.hypot(*P.T).max())]), compute_uv=False)
    if s[-1] < 1e-9 * s[0]:
        raise ModelError(f"the wheels' map to the body velocity has rank {int(np.sum(s > 1e-9 * s[0]))} < 3: "
                         "some body motion cannot be driven (are all drive directions parallel, or all "
                         "through the centre?)")
