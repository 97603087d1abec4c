"""The three cones of a robot as polytopes: Velocity, Dynamics Acceleration and No-Slip Acceleration."""

from planner.cones.cones import (
    LinearCone,
    RotationInvariantCone,
    dynamics_cone,
    no_slip_cone,
    velocity_cone,
)

__all__ = ["LinearCone", "RotationInvariantCone", "dynamics_cone", "no_slip_cone", "velocity_cone"]
