"""The independent check of a plan: dense re-simulation through the EOM (:mod:`~planner.check.resimulate`),
the limits measured on it (:mod:`~planner.check.measures`), the field's distances
(:mod:`~planner.check.field`) and the verdict (:mod:`~planner.check.verdict`). It imports no optimizer.

Cone membership of a kinematic motion (``check_motion``, formerly ``planner.check``) is
:mod:`planner.motion.membership`; its old names here warn and forward for one release.
"""

import importlib
import warnings

_MEMBERSHIP = ("ConeVerdict", "MotionCheck", "body_quantities", "check_motion")


def __getattr__(name):
    if name in _MEMBERSHIP:
        warnings.warn(f"planner.check.{name} moved to planner.motion.membership.{name}", DeprecationWarning,
                      stacklevel=2)
        return getattr(importlib.import_module("planner.motion.membership"), name)
    raise AttributeError(f"module 'planner.check' has no attribute {name!r}")
