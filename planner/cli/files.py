"""The files the commands take: a problem file where a problem is expected, a robot file where a robot is.

A robot description given to a problem command (or a problem file given where a robot is
expected and cannot be used) fails with one :class:`~planner.errors.ProblemFileError` naming the
file, what kind of file it is, what the command expected and which command takes it -- instead of
the schema's list of unknown keys. ``omniplan cones`` accepts a problem file too: it reports the
cones of the problem's robot (:func:`load_robot_or_problem_robot`).
"""

from __future__ import annotations

from pathlib import Path

from planner.errors import ProblemFileError

#: What each kind of file holds (for messages).
_HOLDS = {"robot": "a robot description (models/*.yaml: body, wheel, motor, ground)",
          "problem": "a problem file (problems/*.yaml: robot, and start and goal or a tracking reference)"}


def _top_keys(model) -> set[str]:
    return {f.alias or name for name, f in model.model_fields.items()}


def file_kind(path) -> str | None:
    """``"robot"``, ``"problem"`` or ``None`` (unreadable, not a mapping, or neither): which schema's
    top-level keys the file's mapping shares more of."""
    from planner.problem.schema import ProblemFile, RobotFile
    from planner.problem.yaml_read import read_yaml

    try:
        data = read_yaml(path)
    except ProblemFileError:
        return None
    if not isinstance(data, dict):
        return None
    robot_keys, problem_keys = _top_keys(RobotFile), _top_keys(ProblemFile)
    keys = {str(k) for k in data}
    robot, problem = len(keys & (robot_keys - problem_keys)), len(keys & (problem_keys - robot_keys))
    if robot > problem:
        return "robot"
    if problem > robot:
        return "problem"
    return None


def wrong_kind(path, found: str, command: str) -> ProblemFileError:
    """The error of a ``found`` file (``"robot"`` / ``"problem"``) given to ``omniplan COMMAND``."""
    expected = "problem" if found == "robot" else "robot"
    takes = (f"`omniplan cones {path}` takes it (a problem file names it under robot:)"
             if found == "robot" else
             f"`omniplan check|solve|simulate {path}` take it")
    return ProblemFileError(str(path), "", f"is {_HOLDS[found]}, not {_HOLDS[expected]}: "
                                           f"omniplan {command} expects a {expected} file; {takes}")


def load_problem_file(path, command: str):
    """:func:`planner.problem.frozen.load_problem`, with a clear error for a robot file.

    Raises
    ------
    ProblemFileError
        The file does not validate (as ``load_problem``), or it is a robot description
        (:func:`wrong_kind`).
    """
    from planner.problem.frozen import load_problem

    try:
        return load_problem(path)
    except ProblemFileError as exc:
        if Path(exc.path) == Path(path) and file_kind(path) == "robot":
            raise wrong_kind(path, "robot", command) from None
        raise


def load_robot_or_problem_robot(path, command: str = "cones"):
    """The robot of a robot file, or of the problem a problem file describes.

    Returns
    -------
    robot : planner.robot.model.Robot
    problem : planner.problem.frozen.Problem or None
        The problem when ``path`` is a problem file.

    Raises
    ------
    ProblemFileError
        The robot file does not validate, or the problem file (or its robot file) does not.
    """
    from planner.problem.frozen import load_problem, load_robot

    try:
        return load_robot(path), None
    except ProblemFileError as exc:
        if Path(exc.path) != Path(path) or file_kind(path) != "problem":
            raise
    problem = load_problem(path)
    return problem.robot, problem


def robot_file_path(path, option: str = "--robot") -> str:
    """The robot file of ``--robot PATH``: the file itself, or the robot a problem file names.

    Raises
    ------
    ProblemFileError
        A file that is neither a robot file nor a problem file (as :func:`load_robot_or_problem_robot`).
    """
    _, problem = load_robot_or_problem_robot(path, option)
    return str(path) if problem is None else problem.robot_path


__all__ = ["file_kind", "load_problem_file", "load_robot_or_problem_robot", "robot_file_path", "wrong_kind"]
