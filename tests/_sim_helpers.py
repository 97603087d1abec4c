"""Shared by the closed-loop and plant tests: robots with four and five wheels built from the
shipped one, and a 'plan' of held voltages for open-loop runs."""

import numpy as np

from planner.motion.baselines import Samples
from planner.robot.model import Wheel


def _four(robot):
    """A four-wheel robot (small-size-league-like layout) with the paper's motors and body."""
    return robot.replace(wheels=tuple(Wheel(a, 0.08) for a in (55, 135, 225, 305)), name="four")


def _five(robot):
    """Five wheels at uneven angles and distances, not all driving tangentially."""
    wheels = (Wheel(10, 0.07), Wheel(80, 0.09, 200), Wheel(150, 0.08), Wheel(215, 0.075, 290), Wheel(290, 0.085))
    return robot.replace(wheels=wheels, name="five")


class _HeldVoltages:
    """A 'plan' that only carries held voltages (its kinematic samples are not used: zero gains)."""

    def __init__(self, times_s, voltages_V):
        self.times_s, self.voltages_V = np.asarray(times_s, float), np.asarray(voltages_V, float)
        self.duration_s = float(self.times_s[-1])

    def sample(self, t):
        t = np.atleast_1d(t)
        z = np.zeros((len(t), 3))
        return Samples(t, z, z, z)
