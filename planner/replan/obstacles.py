"""The circles a :class:`~planner.replan.replanner.Replanner` update passes (``obstacles=``), read
and checked."""

from __future__ import annotations

from planner.problem.frozen import circle_obstacle
from planner.problem.layout import CircleObstacle
from planner.problem.schema import ObstacleSpec
from planner.problem.yaml_errors import validate_entry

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
        spec = validate_entry("obstacles", i, ObstacleSpec, item,
                              "a dict {circle: {x, y, radius}, velocity: {x, y}} or a CircleObstacle")
        if spec.circle is None:
            raise ValueError(f"obstacles[{i}].polygon: the re-planner's obstacles are circles")
        out.append(circle_obstacle(spec))
    return tuple(out)
