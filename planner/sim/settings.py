"""How a closed-loop run is set up (:class:`SimulationSettings`) and what goes wrong (:class:`SimulationError`).

The lowest layer of the simulator: every other ``sim_*`` module may import it, it imports none of them.
"""

from __future__ import annotations

import dataclasses
import math

from planner.errors import PlannerError


class SimulationError(PlannerError):
    """A simulation cannot be set up (bad reference, settings or controller section) or diverged."""

    exit_code = 2


@dataclasses.dataclass(frozen=True)
class SimulationSettings:
    """How to simulate (all defaults: the ideal machine vision of the paper's simulation).

    Attributes
    ----------
    rate_hz : float
        Control (and integration) rate [Hz]; the controller holds its voltages for ``1/rate_hz``.
    substeps : int
        Plant integration steps per control period.
    settle_s : float
        Time simulated after the reference ends [s]; the reference then goes on at its final
        velocity (a rest-to-rest motion holds its final pose).
    slip : bool
        Model wheel slip (``False``: every wheel rolls, whatever traction that needs).
    kinetic_friction : float or None
        ``mu_k`` [-] of a slipping wheel; ``None``: the robot's ``mu``.
    pose_delay_s : float
        Delay of the pose feedback [s] (rounded to whole control periods).
    pose_noise_std : tuple of 3 float
        Standard deviation of white noise on the measured ``x [m], y [m], phi [rad]``.
    seed : int
        Seed of the noise generator.
    """

    rate_hz: float = 1000.0
    substeps: int = 1
    settle_s: float = 0.5
    slip: bool = True
    kinetic_friction: float | None = None
    pose_delay_s: float = 0.0
    pose_noise_std: tuple = (0.0, 0.0, 0.0)
    seed: int = 0

    def __post_init__(self):
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise SimulationError(f"rate_hz must be > 0, got {self.rate_hz}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise SimulationError(f"substeps must be an integer >= 1, got {self.substeps}")
        if not (self.settle_s >= 0 and self.pose_delay_s >= 0):
            raise SimulationError("settle_s and pose_delay_s must be >= 0")
        if self.kinetic_friction is not None and not self.kinetic_friction >= 0:
            raise SimulationError(f"kinetic_friction must be >= 0, got {self.kinetic_friction}")
        if len(self.pose_noise_std) != 3 or not all(s >= 0 for s in self.pose_noise_std):
            raise SimulationError("pose_noise_std needs three values >= 0 (x [m], y [m], phi [rad])")

    @property
    def dt_s(self) -> float:
        """Control period ``1/rate_hz`` [s]."""
        return 1.0 / self.rate_hz
