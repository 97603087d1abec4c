"""Planning on a field: clearance geometry, visibility graphs, the guesses that go around obstacles.

The field's data (obstacles, waypoints, keep-in region, segments) is part of a problem:
:mod:`planner.problem.layout`; its names are also here (``from planner.field import
CircleObstacle`` works as before).
"""

from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn, PointAt, PolygonObstacle, Segment, Waypoint

__all__ = ["CircleObstacle", "FieldLayout", "KeepIn", "PointAt", "PolygonObstacle", "Segment", "Waypoint"]
