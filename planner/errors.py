"""The exception family of omniplan.

Every failure the library reports is one of these; nothing returns ``None`` or a
status string in place of a result.

Exit codes used by the CLI (:mod:`planner.cli.main`):

* 0 -- success
* 1 -- internal error (a bug: please report it)
* 2 -- bad input (:class:`ProblemFileError`, :class:`ModelError`, bad arguments)
* 3 -- no feasible / no verified motion (:class:`InfeasibleProblem`)
"""

from __future__ import annotations


class PlannerError(Exception):
    """Base class of every error omniplan raises on purpose."""

    exit_code = 1


class ModelError(PlannerError):
    """A robot description is physically meaningless or inconsistent."""

    exit_code = 2


class ProblemFileError(PlannerError):
    """A YAML file (robot or problem) cannot be read or does not validate.

    Parameters
    ----------
    path : str
        The file the error is in.
    field : str
        Dotted key path of the offending field (``"start.speed"``), or ``""``
        when the error concerns the whole file.
    reason : str
        What was expected and what was found.
    """

    exit_code = 2

    def __init__(self, path: str, field: str, reason: str):
        self.path = str(path)
        self.field = field
        self.reason = reason
        where = f"{self.path}: {field}: " if field else f"{self.path}: "
        super().__init__(where + reason)


class InfeasibleProblem(PlannerError):
    """No motion satisfying the robot's limits was found or can exist.

    Parameters
    ----------
    message : str
        What is infeasible and, where known, what to change.
    details : dict, optional
        Machine-readable figures (margins, solver status, best violation).
    """

    exit_code = 3

    def __init__(self, message: str, details: dict | None = None):
        super().__init__(message)
        self.details = dict(details or {})
