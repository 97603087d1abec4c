"""The circles a :class:`~planner.replan.replanner.Replanner` update passes (``obstacles=``), read
and checked."""

from __future__ import annotations

from collections.abc import Mapping

from planner.errors import ProblemFileError
from planner.problem.frozen import circle_obstacle
from planner.problem.layout import CircleObstacle
from planner.problem.schema import ObstacleSpec
from planner.problem.yaml_errors import validate

__all__ = ["circle_obstacles"]


def circle_obstacles(items, max_obstacles: int) -> tuple:
    """The circles of an :meth:`Replanner.update`'s ``obstacles``: :class:`CircleObstacle` objects or
    the problem file's dicts (``{circle: {x, y, radius}, velocity: {x, y}, ...}``).

    Raises
    ------
    ValueError
        More than ``max_obstacles``, a polygon, or a bad entry: naming ``obstacles[i]`` and the key.
    """
    items = list(items)
    if len(items) > max_obstacles:
        raise ValueError(f"obstacles: {len(items)} given, but the re-planner has places for {max_obstacles} "
                         "(Replanner(..., max_obstacles=K), fixed when it is built)")
    out = []
    for i, item in enumerate(items):
        if isinstance(item, CircleObstacle):
            out.append(item)
            continue
        if not isinstance(item, Mapping):
            raise ValueError(f"obstacles[{i}]: expected a dict {{circle: {{x, y, radius}}, velocity: {{x, y}}}} or "
                             f"a CircleObstacle, got {type(item).__name__}")
        try:
            spec = validate(f"obstacles[{i}]", ObstacleSpec, dict(item))
        except ProblemFileError as exc:
            raise ValueError(f"obstacles[{i}].{exc.field}: {exc.reason}" if exc.field else
                             f"obstacles[{i}]: {exc.reason}") from None
        if spec.circle is None:
            raise ValueError(f"obstacles[{i}].polygon: the re-planner's obstacles are circles")
        out.append(circle_obstacle(spec))
    return tuple(out)
