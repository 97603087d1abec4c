"""Problems and robots as plain data: the YAML schema, its reading with errors that name the key,
and the frozen :class:`Problem` (``from planner.problem import load_problem`` works as before)."""

from planner.problem.frozen import (
    Baseline,
    BoundaryState,
    Margins,
    PlannerSettings,
    Problem,
    Reference,
    goal_pose_array,
    load_problem,
    load_robot,
    load_robot_file,
    problem_paths,
    robot_from_spec,
)

__all__ = ["Baseline", "BoundaryState", "Margins", "PlannerSettings", "Problem", "Reference", "goal_pose_array",
           "load_problem", "load_robot", "load_robot_file", "problem_paths", "robot_from_spec"]
