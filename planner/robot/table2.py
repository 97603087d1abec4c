"""Table II of the paper: the coefficients k1..k4 of the EOM (13)-(20) at the motor shafts.

They describe the paper's symmetric three-wheel layout (at any size), where the motor-shaft mass
matrix has the pattern ``k1 I + k2 (ones - I)``; :class:`PaperCoefficients` gives them to
:class:`planner.robot.model.Robot`, which raises :class:`~planner.errors.ModelError` for other layouts.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from planner.errors import ModelError
from planner.robot.geometry import S_MATRIX

#: Sign pattern of the ``k4`` term in (13) and (20) (three-wheel robots).
K4_PATTERN = np.array([[0.0, 1.0, -1.0], [-1.0, 0.0, 1.0], [1.0, -1.0, 0.0]])
#: Sign pattern of the ``k2`` term in (13) and (20) (three-wheel robots).
K2_PATTERN = np.ones((3, 3)) - np.eye(3)


class PaperCoefficients:
    """k1..k4 of Table II for a robot with ``B``, ``mass_matrix``, ``k3`` and the drive-train fields."""

    @property
    def has_paper_coefficients(self) -> bool:
        """Whether Table II's k1..k4 describe this robot: three wheels whose motor-shaft mass matrix has
        the pattern ``k1 I + k2 (ones - I)`` of (13) (the paper's symmetric layout, at any size)."""
        if self.wheel_count != 3:
            return False
        M = self._motor_shaft_matrices()["M_m"]
        return bool(np.allclose(M, M[0, 0] * np.eye(3) + M[0, 1] * K2_PATTERN, rtol=1e-9, atol=0.0))

    def _motor_shaft_matrices(self) -> dict:
        n, r = self.gear_ratio, self.wheel_radius_m
        Binv = np.linalg.inv(self.B)
        own = self.motor_inertia_kg_m2 + self.wheel_inertia_kg_m2 / n**2
        return {"M_m": own * np.eye(3) + (r**2 / n**2) * Binv @ self.mass_matrix @ Binv.T,
                "K4": (r**2 / n**2) * Binv @ self.mass_matrix @ S_MATRIX @ Binv.T}

    @cached_property
    def _motor_shaft(self) -> dict:
        if not self.has_paper_coefficients:
            raise ModelError("k1..k4 (Table II) describe three wheels in the paper's symmetric layout; this robot "
                             f"has {self.wheel_count} wheels" + (" in another layout" if self.wheel_count == 3 else ""))
        return self._motor_shaft_matrices()

    @property
    def motor_mass_matrix(self) -> np.ndarray:
        """Mass matrix at the motor shafts ``M_m`` [kg m^2], shape (3, 3) (k1 diag, k2 off); N = 3 only."""
        return self._motor_shaft["M_m"]

    @property
    def k4_matrix(self) -> np.ndarray:
        """Rotation coupling ``K4 = (r^2/n^2) B^-1 M S B^-T`` [kg m^2], shape (3, 3); N = 3 only."""
        return self._motor_shaft["K4"]

    @property
    def k1(self) -> float:
        """``k1`` of (14) [kg m^2] (three wheels)."""
        return float(self.motor_mass_matrix[0, 0])

    @property
    def k2(self) -> float:
        """``k2`` of (15) [kg m^2] (three wheels)."""
        return float(self.motor_mass_matrix[0, 1])

    @property
    def k4(self) -> float:
        """``k4`` of (17) [kg m^2]; the K4 matrix is ``k4 * K4_PATTERN`` (three wheels)."""
        return float(self.k4_matrix[0, 1])

    def coefficients(self) -> dict:
        """Table II: k1..k4 and their values scaled by ``1/(k_lr k_M)`` (k3 scaled plus k_E).

        Returns
        -------
        dict
            ``k1``, ``k2``, ``k4`` [kg m^2], ``k3`` [N m s]; ``k1_scaled``, ``k2_scaled``,
            ``k4_scaled`` [V s^2/rad], ``k3_scaled`` [V s/rad].

        Raises
        ------
        ModelError
            For a robot without exactly three wheels (the coefficients are the paper's).
        """
        g = self.k_lr * self.torque_constant_N_m_A
        return {
            "k1": self.k1, "k2": self.k2, "k3": self.k3, "k4": self.k4,
            "k1_scaled": self.k1 / g, "k2_scaled": self.k2 / g,
            "k3_scaled": self.k3 / g + self.back_emf_V_s_rad, "k4_scaled": self.k4 / g,
        }
