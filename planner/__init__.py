"""omniplan: time-optimal trajectories for omni-directional robots with N wheels.

Implements Wu, Williams & Lew (2006), "Velocity and Acceleration Cones for Kinematic and
Dynamic Constraints on Omni-Directional Mobile Robots", generalised to any number of wheels at
any angles, and a direct-collocation planner under the coupled motor model.

Build once, solve many: :class:`Planner` owns the compiled NLPs of one robot and constraint set;
:func:`planner.solve.solve` (``from planner.solve import solve``) is a thin wrapper for scripts
(``planner.solve`` is the sub-package, so the function is not re-exported here under its name).

The package is split into sub-packages whose imports run one way (``cli`` -> ``plots`` -> ``runs``
-> ``io`` -> ``sim`` -> ``replan`` -> ``solve`` -> ``ocp`` -> ``linsolve`` -> ``result`` -> ``check``
-> ``field`` -> ``problem`` -> ``motion`` -> ``cones`` -> ``robot`` -> ``errors``; checked by
import-linter). The module paths of the flat layout still import, with a warning, for one release
(:mod:`planner._moved`).
"""

__version__ = "0.2.0"

from planner import _moved
from planner.check.verdict import Tolerances
from planner.check.verification import LimitCheck, Verification
from planner.cones.cones import LinearCone, RotationInvariantCone, dynamics_cone, no_slip_cone, velocity_cone
from planner.errors import InfeasibleProblem, ModelError, PlannerError, ProblemFileError
from planner.field.problem_baseline import baseline_motion, cubic_at_limits
from planner.motion.baselines import CubicTrajectory, Limits, Samples, TrapezoidTrajectory, minimum_time_cubic
from planner.motion.membership import ConeVerdict, MotionCheck, check_motion
from planner.ocp.limits import (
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
from planner.ocp.models import CONES, FULL, NO_SLIP_OFF, ConstraintSet, RampModel, constraint_set
from planner.ocp.transcription import Collocation
from planner.problem.frozen import BoundaryState, Margins, Problem, load_problem, load_robot
from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn, PointAt, PolygonObstacle, Segment, Waypoint
from planner.replan.replanner import Replanner, ReplanResult, ReplanStatus
from planner.result import ControlPlan, PlanResult, Provenance, SolverStats, Status, Trajectory
from planner.robot.integrate import ZOHIntegrator, ZOHRun, zoh_simulate
from planner.robot.model import STATE_NAMES, Robot, Wheel, rotation, to_body, to_world
from planner.sim import ControllerGains, SimulationResult, SimulationSettings, simulate, simulate_problem
from planner.solve.api import relaxation_lower_bound
from planner.solve.compiled import Planner
from planner.solve.options import SolverOptions

_moved.install()

__all__ = [
    "LimitCheck",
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
