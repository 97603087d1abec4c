"""The wheels' normal loads and traction limits of a :class:`~planner.robot.model.Robot`.

:class:`WheelLoads` holds how the robot's weight is shared by its wheels at rest and how the share
moves with the acceleration (load transfer), and the traction limits ``mu N_i`` that follow. It is
a mixin: it reads the fields and the wheel positions of :class:`planner.robot.model.Robot`, which
inherits it.

Normal loads: the centre of mass is at the body origin, ``com_height_m`` = h above the floor. With
``(a_x, a_y)`` the first two components of ``vdot + omega S v`` (body frame), the loads solve
``sum N_i = m g``, ``sum N_i x_i = -m h a_x``, ``sum N_i y_i = -m h a_y`` (:meth:`Robot.normal_loads_N`):
exactly for three wheels; for more (statically indeterminate: the split depends on the chassis'
compliance) the solution nearest to the equal share ``m g / N`` in the 2-norm. They are affine in the
acceleration, ``N = N_static + K a_xy``; at rest they follow the layout (a wheel nearer the centre of
mass carries more), and for a layout symmetric about both axes they are the equal share. The traction
limit of wheel ``i`` is ``mu N_i`` (eq. 30 with each wheel's own load).
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from planner.robot.state import TWIST


class WheelLoads:
    """Normal loads and traction limits of a robot with the fields of :class:`planner.robot.model.Robot`."""

    # ------------------------------------------------------------ normal loads
    @property
    def normal_load_N(self) -> float:
        """The mean normal load per wheel, ``m g / N`` [N] (each wheel's: :meth:`normal_loads_N`)."""
        return self.mass_kg * self.gravity_m_s2 / self.wheel_count

    @property
    def traction_limit_N(self) -> float:
        """The mean traction limit per wheel, ``mu m g / N`` [N] (eq. 30; the scale of the traction;
        each wheel's at rest: :attr:`traction_limits_N`)."""
        return self.friction * self.normal_load_N

    @cached_property
    def _load_split(self) -> tuple[np.ndarray, np.ndarray]:
        """``(N_static (N,) [N], K (N, 2) [N per m/s^2])``: ``N = N_static + K (a_x, a_y)`` (module docstring)."""
        P = np.vstack([np.ones(self.wheel_count), self.wheel_positions_m.T])       # (3, N)
        Pp = np.linalg.pinv(P)                                                      # least-norm about n0
        n0 = np.full(self.wheel_count, self.normal_load_N)
        mg = self.mass_kg * self.gravity_m_s2
        static = n0 + Pp @ (np.array([mg, 0.0, 0.0]) - P @ n0)
        K = -self.mass_kg * self.com_height_m * Pp[:, 1:3]
        return static, K

    @property
    def static_loads_N(self) -> np.ndarray:
        """Each wheel's normal load at rest (or at constant velocity) [N], shape (N,)."""
        return self._load_split[0].copy()

    @property
    def load_transfer_N_s2_m(self) -> np.ndarray:
        """``K`` (N, 2) [N per m/s^2]: the loads' change per body acceleration ``(a_x, a_y)`` (0 when h = 0)."""
        return self._load_split[1].copy()

    @property
    def has_load_transfer(self) -> bool:
        """The centre of mass is above the floor (``com_height_m > 0``): the loads move with the acceleration."""
        return self.com_height_m > 0

    @property
    def traction_limits_N(self) -> np.ndarray:
        """Each wheel's traction limit at rest, ``mu N_i`` [N], shape (N,)."""
        return self.friction * self._load_split[0]

    def normal_loads_N(self, a_body_xy) -> np.ndarray:
        """Normal loads [N], shape (..., N), at body-frame accelerations ``(a_x, a_y)`` (..., 2) [m/s^2]
        (the first two components of ``vdot + omega S v``; module docstring)."""
        static, K = self._load_split
        return static + np.asarray(a_body_xy, float) @ K.T

    def normal_loads_expr(self, state, state_dot):
        """:meth:`normal_loads_N` as a CasADi expression of a state (6) and its derivative (6) [N]."""
        static, K = self._load_split
        v, vdot = state[TWIST], state_dot[TWIST]
        a = ca.vertcat(vdot[0] - v[2] * v[1], vdot[1] + v[2] * v[0])
        return ca.DM(static) + ca.mtimes(ca.DM(K), a)
