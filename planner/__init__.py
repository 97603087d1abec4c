"""omniplan: time-optimal trajectories for three-wheeled omni-directional robots.

Implements Wu, Williams & Lew (2006), "Velocity and Acceleration Cones for Kinematic and
Dynamic Constraints on Omni-Directional Mobile Robots", and a direct-collocation planner.

The planner's entry point is :func:`planner.solve.solve` (``from planner.solve import solve``);
the module keeps its name, so it is not re-exported here under the same name.
"""

__version__ = "0.1.0"

from .baselines import CubicTrajectory, Limits, Samples, TrapezoidTrajectory, minimum_time_cubic
from .check import ConeVerdict, MotionCheck, check_motion
from .cones import LinearCone, RotationInvariantCone, dynamics_cone, no_slip_cone, velocity_cone
from .constraints import CONES, FULL, NO_SLIP_OFF, ConstraintSet, constraint_set
from .errors import InfeasibleProblem, ModelError, PlannerError, ProblemFileError
from .model import Robot, rotation
from .pipeline import baseline_motion, cubic_at_limits
from .problem import BoundaryState, Margins, Problem, load_problem, load_robot
from .result import PlanResult, Status, Verification
from .simulation import ControllerGains, SimulationResult, SimulationSettings, simulate, simulate_problem
from .solve import SolverOptions, relaxation_lower_bound
from .transcription import Collocation
from .verify import Tolerances

__all__ = [
    "ControllerGains", "SimulationResult", "SimulationSettings", "simulate", "simulate_problem",
    "CONES", "FULL", "NO_SLIP_OFF", "Collocation", "ConstraintSet", "Margins", "PlanResult", "SolverOptions",
    "Status", "Tolerances", "Verification", "constraint_set", "relaxation_lower_bound",
    "BoundaryState", "ConeVerdict", "CubicTrajectory", "InfeasibleProblem", "Limits", "LinearCone",
    "ModelError", "MotionCheck", "PlannerError", "Problem", "ProblemFileError", "Robot",
    "RotationInvariantCone", "Samples", "TrapezoidTrajectory", "baseline_motion", "check_motion",
    "cubic_at_limits", "dynamics_cone", "load_problem", "load_robot", "minimum_time_cubic",
    "no_slip_cone", "rotation", "velocity_cone",
]
