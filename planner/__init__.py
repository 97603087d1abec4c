"""omniplan: time-optimal trajectories for omni-directional robots with N wheels.

Implements Wu, Williams & Lew (2006), "Velocity and Acceleration Cones for Kinematic and
Dynamic Constraints on Omni-Directional Mobile Robots", generalised to any number of wheels at
any angles, and a direct-collocation planner under the coupled motor model.

Build once, solve many: :class:`Planner` owns the compiled NLPs of one robot and constraint set;
:func:`planner.solve.solve` (``from planner.solve import solve``) is a thin wrapper for scripts
(the module keeps its name, so it is not re-exported here under the same name).
"""

__version__ = "0.2.0"

from .baselines import CubicTrajectory, Limits, Samples, TrapezoidTrajectory, minimum_time_cubic
from .check import ConeVerdict, MotionCheck, check_motion
from .cones import LinearCone, RotationInvariantCone, dynamics_cone, no_slip_cone, velocity_cone
from .constraints import CONES, FULL, NO_SLIP_OFF, ConstraintSet, RampModel, constraint_set
from .errors import InfeasibleProblem, ModelError, PlannerError, ProblemFileError
from .field import CircleObstacle, FieldLayout, KeepIn, PointAt, PolygonObstacle, Segment, Waypoint
from .integrate import ZOHIntegrator, ZOHRun, zoh_simulate
from .limits import (
    Constraint,
    FieldLimit,
    GoalState,
    PolygonLimit,
    StartState,
    TractionLimit,
    VoltageLimit,
    WheelSpeedLimit,
    Where,
)
from .model import STATE_NAMES, Robot, Wheel, rotation, to_body, to_world
from .options import SolverOptions
from .pipeline import baseline_motion, cubic_at_limits
from .planner import Planner
from .problem import BoundaryState, Margins, Problem, load_problem, load_robot
from .replanner import Replanner, ReplanResult, ReplanStatus
from .result import ControlPlan, PlanResult, Provenance, SolverStats, Status, Trajectory, Verification
from .simulation import ControllerGains, SimulationResult, SimulationSettings, simulate, simulate_problem
from .solve import relaxation_lower_bound
from .transcription import Collocation
from .verify import Tolerances

__all__ = [
    "Replanner", "ReplanResult", "ReplanStatus", "FieldLayout", "Waypoint", "CircleObstacle", "PolygonObstacle",
    "KeepIn", "Segment", "PointAt", "RampModel",
    "ControllerGains", "SimulationResult", "SimulationSettings", "simulate", "simulate_problem",
    "CONES", "FULL", "NO_SLIP_OFF", "Collocation", "ConstraintSet", "Margins", "PlanResult", "SolverOptions",
    "Status", "Tolerances", "Verification", "constraint_set", "relaxation_lower_bound",
    "BoundaryState", "ConeVerdict", "CubicTrajectory", "InfeasibleProblem", "Limits", "LinearCone",
    "ModelError", "MotionCheck", "PlannerError", "Problem", "ProblemFileError", "Robot",
    "RotationInvariantCone", "Samples", "TrapezoidTrajectory", "baseline_motion", "check_motion",
    "cubic_at_limits", "dynamics_cone", "load_problem", "load_robot", "minimum_time_cubic",
    "no_slip_cone", "rotation", "velocity_cone",
    "Planner", "Wheel", "STATE_NAMES", "to_body", "to_world", "ZOHIntegrator", "ZOHRun", "zoh_simulate",
    "Constraint", "FieldLimit", "GoalState", "PolygonLimit", "StartState", "TractionLimit", "VoltageLimit",
    "WheelSpeedLimit", "Where", "ControlPlan", "Provenance", "SolverStats", "Trajectory",
]
