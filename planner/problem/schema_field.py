"""The schema of a problem file's real field (``problems/*.yaml``): waypoints and their time windows,
obstacles (circles, moving circles, convex polygons), the keep-in polygon and the limits per segment
(re-exported by :mod:`planner.problem.schema`)."""

from __future__ import annotations

import math

from pydantic import Field, model_validator

from planner.problem.schema_strict import Bool, Int, Num, _Strict
from planner.problem.yaml_errors import KeyPathError

__all__ = ["CircleSpec", "KeepInSpec", "ObstacleSpec", "PointAtSpec", "SegmentSpec", "VectorSpec", "WaypointSpec"]


# ------------------------------------------------------------- problem file: the real field


def _window_ordered(spec) -> None:
    """A time window's ends in order (equal: the time is fixed)."""
    lo, hi = spec.not_before_s, spec.not_after_s
    if lo is not None and hi is not None and lo > hi:
        raise KeyPathError("not_before_s", f"not_before_s = {lo} s is after not_after_s = {hi} s; the window "
                                           "[not_before_s, not_after_s] must not be empty (equal values fix the time)")


class WaypointSpec(_Strict):
    """One item of ``waypoints:``: a point passed (or stopped at) between start and goal, in order."""

    x: Num = Field(description="the x coordinate [m, world frame]")
    y: Num = Field(description="the y coordinate [m, world frame]")
    phi: Num | None = Field(None, description="the heading of the body x axis there [rad] (default: free)")
    phi_deg: Num | None = Field(None, description="the heading of the body x axis there [deg] (default: free)")
    stop: Bool = Field(False, description="whether to arrive at rest: zero velocity [m/s] and zero turn rate "
                                          "[rad/s]")
    speed: Num | None = Field(None, ge=0, description=(
        "the translational speed there [m/s] (default: free); a nonzero speed needs heading or heading_deg; "
        "speed 0 fixes the velocity to zero but, unlike stop, leaves the turn rate free"))
    heading: Num | None = Field(None, description="the velocity's direction there [rad, world frame] (needs speed)")
    heading_deg: Num | None = Field(None, description="the velocity's direction there [deg, world frame] "
                                                      "(needs speed)")
    tolerance: Num = Field(0.0, ge=0, description="the largest allowed distance from (x, y) [m]; 0: exactly")
    not_before_s: Num | None = Field(None, ge=0, description="the earliest arrival there [s from the start]")
    not_after_s: Num | None = Field(None, ge=0, description="the latest arrival there [s from the start]")

    @model_validator(mode="after")
    def _consistent(self):
        _window_ordered(self)
        if self.phi is not None and self.phi_deg is not None:
            raise KeyPathError("phi_deg", "give phi or phi_deg, not both")
        if self.heading is not None and self.heading_deg is not None:
            raise KeyPathError("heading_deg", "give heading or heading_deg, not both")
        heading_key = "heading" if self.heading is not None else "heading_deg" if self.heading_deg is not None else None
        if heading_key and self.speed is None:
            raise KeyPathError(heading_key, "heading given without speed; add speed [m/s] (the heading is the "
                                            "direction of the velocity) or remove the heading")
        if self.stop and self.speed:
            raise KeyPathError("speed", f"stop: true means at rest, but speed is {self.speed} m/s; remove "
                                        "the speed or the stop")
        if self.speed and heading_key is None:
            raise KeyPathError("speed", f"speed {self.speed} m/s given without heading; add heading [rad] or "
                                        "heading_deg (the direction of the velocity), or remove the speed")
        return self


def _polygon_problem(vertices) -> str | None:
    """Why ``vertices`` is not a strictly convex simple polygon with 3 or more vertices, or ``None``."""
    n = len(vertices)
    if n < 3:
        return f"a polygon needs at least 3 vertices [[x, y], ...] [m], got {n}"
    if n > 3 and tuple(vertices[0]) == tuple(vertices[-1]):
        return "the last vertex repeats the first; list each vertex once (the polygon is closed implicitly)"
    edges = [(vertices[(i + 1) % n][0] - vertices[i][0], vertices[(i + 1) % n][1] - vertices[i][1])
             for i in range(n)]
    for i, e in enumerate(edges):
        if e == (0.0, 0.0):
            return f"vertices [{i}] and [{(i + 1) % n}] are the same point {list(vertices[i])}; list each vertex once"
    scale = max(math.hypot(*e) for e in edges)
    (x0, y0), (ex, ey) = vertices[0], edges[0]
    if all(abs(ex * (y - y0) - ey * (x - x0)) <= 1e-9 * scale * scale for x, y in vertices):
        return "zero area (the vertices lie on one line); a polygon needs an interior"
    turns, signs = [], set()
    for i in range(n):
        (ax, ay), (bx, by) = edges[i - 1], edges[i]  # the edges into and out of vertex i
        cross, dot = ax * by - ay * bx, ax * bx + ay * by
        if abs(cross) <= 1e-9 * scale * scale:
            return (f"vertex [{i}] {list(vertices[i])} is collinear with its neighbours (not a corner); "
                    "remove it or move it off the line")
        signs.add(cross > 0)
        turns.append(math.atan2(cross, dot))
    if len(signs) > 1:
        return ("not convex (it turns both ways); split it into convex polygons, or list the vertices in order "
                "around the boundary")
    if abs(abs(sum(turns)) - 2.0 * math.pi) > 1e-6:
        return "self-intersecting (its edges cross); list the vertices in order around the boundary"
    return None


Polygon = list[tuple[Num, Num]]
_POLYGON = "a convex polygon [[x, y], ...] [m, world frame]: 3 or more vertices in order (either way round)"


class CircleSpec(_Strict):
    """``circle:`` of an obstacle: a disc."""

    x: Num = Field(description="the centre's x coordinate [m, world frame]")
    y: Num = Field(description="the centre's y coordinate [m, world frame]")
    radius: Num = Field(gt=0, description="the radius [m]")


class VectorSpec(_Strict):
    """``velocity:`` / ``acceleration:`` of a moving obstacle: world-frame components."""

    x: Num = Field(description="the x component [m/s or m/s^2, world frame]")
    y: Num = Field(description="the y component [m/s or m/s^2, world frame]")


class ObstacleSpec(_Strict):
    """One item of ``obstacles:``: a keep-out region (the robot's footprint stays out of it); a circle
    may move: ``velocity`` (and ``acceleration``) from its position at the plan's start, standing
    still after ``until_s``."""

    circle: CircleSpec | None = Field(None, description="a disc {x, y, radius} [m] (its position at t = 0)")
    polygon: Polygon | None = Field(None, description=_POLYGON)
    velocity: VectorSpec | None = Field(None, description="a circle's velocity {x, y} at t = 0 [m/s, world frame]")
    acceleration: VectorSpec | None = Field(None, description="a circle's constant acceleration {x, y} [m/s^2, "
                                                              "world frame] (needs velocity)")
    until_s: Num | None = Field(None, ge=0, description="the time [s from the plan's start] after which the "
                                                        "circle stands still (needs velocity)")

    @model_validator(mode="after")
    def _one_shape(self):
        if self.circle is not None and self.polygon is not None:
            raise KeyPathError("polygon", "give circle or polygon, not both (one obstacle per item)")
        if self.circle is None and self.polygon is None:
            raise KeyPathError((), "an obstacle needs exactly one of circle: {x, y, radius} or polygon: "
                                   "[[x, y], ...] [m]")
        if self.polygon is not None and (why := _polygon_problem(self.polygon)):
            raise KeyPathError("polygon", why)
        for key in ("velocity", "acceleration", "until_s"):
            if getattr(self, key) is not None and self.polygon is not None:
                raise KeyPathError(key, "only a circle may move; give the moving obstacle as circle: {x, y, radius}")
            if key != "velocity" and getattr(self, key) is not None and self.velocity is None:
                raise KeyPathError(key, f"{key} given without velocity; add velocity: {{x, y}} [m/s] (its "
                                        "velocity at t = 0, may be {x: 0, y: 0}) or remove it")
        return self


class KeepInSpec(_Strict):
    """``keep_in:``: a convex region the robot's whole footprint stays inside (generalises ``field:``)."""

    polygon: Polygon = Field(description=_POLYGON)

    @model_validator(mode="after")
    def _convex(self):
        if why := _polygon_problem(self.polygon):
            raise KeyPathError("polygon", why)
        return self


class PointAtSpec(_Strict):
    """``point_at:`` of a segment: the body x axis faces a point throughout the segment."""

    x: Num = Field(description="the point's x coordinate [m, world frame]")
    y: Num = Field(description="the point's y coordinate [m, world frame]")
    tolerance_deg: Num = Field(gt=0, lt=90, description="the largest angle between the body x axis and the "
                                                        "direction to the point [deg]")


class SegmentSpec(_Strict):
    """One item of ``segments:``: limits on one segment (0: start to the first waypoint, ..., last: to the goal)."""

    index: Int = Field(ge=0, description="the segment: 0 runs from the start to waypoints[0], k from "
                                         "waypoints[k-1] to waypoints[k], len(waypoints) to the goal")
    max_speed: Num | None = Field(None, gt=0, description="the translational speed limit on the segment [m/s]")
    max_omega: Num | None = Field(None, gt=0, description="the turn-rate limit |omega| on the segment [rad/s]")
    point_at: PointAtSpec | None = Field(None, description="a point {x, y} [m] the body x axis faces, within "
                                                           "tolerance_deg [deg]")

    @model_validator(mode="after")
    def _something(self):
        if self.max_speed is None and self.max_omega is None and self.point_at is None:
            raise KeyPathError((), f"segment {self.index} has no limit; give max_speed [m/s], max_omega [rad/s] "
                                   "or point_at, or remove the entry")
        return self
