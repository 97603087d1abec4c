"""Field geometry: clearances and the up-front feasibility checks of a field.

The robot's footprint is a disc of radius ``R`` around its centre, so the centre must stay out of
every obstacle inflated by ``R`` and inside the keep-in polygon shrunk by ``R``. A moving circle is
measured where it stands at each point's time (``t_s``; ``t = 0`` when no times are given). The ways around the
obstacles (visibility graphs) are :mod:`planner.field.visibility`.
"""

from __future__ import annotations

import numpy as np
import shapely

from planner.errors import InfeasibleProblem
from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn

__all__ = ["check_field", "clearance_m", "keep_in_clearance_m", "obstacle_clearance_m"]

_TOL_M = 1e-9


# ----------------------------------------------------------------------------- clearances

def _as_points(points) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    return p.reshape(-1, 2)


def _polygon_signed_distance(points: np.ndarray, vertices) -> np.ndarray:
    """Signed distance [m] from points (n, 2) to a polygon: > 0 outside, < 0 inside, shape (n,)."""
    v = np.asarray(vertices, dtype=float)
    a, b = v, np.roll(v, -1, axis=0)
    ab = b - a
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("nmk,mk->nm", ap, ab) / np.einsum("mk,mk->m", ab, ab), 0.0, 1.0)
    d = np.linalg.norm(ap - t[..., None] * ab[None], axis=2).min(axis=1)
    # crossing-number test (any simple polygon)
    x, y = points[:, 0:1], points[:, 1:2]
    straddle = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[None, :, 0] + (y - a[None, :, 1]) * ab[None, :, 0] / ab[None, :, 1]
    inside = (np.count_nonzero(straddle & (x < x_cross), axis=1) % 2) == 1
    return np.where(inside, -d, d)


def _obstacle_distances(points: np.ndarray, obstacles, t_s=None) -> np.ndarray:
    """Signed distances [m] from points (n, 2) to each raw obstacle, shape (n, n_obstacles); a moving
    circle where it stands at the points' times ``t_s`` (n,) [s] (``None``: at ``t = 0``)."""
    out = np.empty((len(points), len(obstacles)))
    t = np.zeros(len(points)) if t_s is None else np.broadcast_to(np.asarray(t_s, float), (len(points),))
    for j, ob in enumerate(obstacles):
        if isinstance(ob, CircleObstacle):
            c = ob.center_at(t) if ob.moving else np.asarray(ob.center, float)
            out[:, j] = np.hypot(*(points - c).T) - ob.radius_m
        else:
            out[:, j] = _polygon_signed_distance(points, ob.vertices)
    return out


def obstacle_clearance_m(points, obstacles, footprint_radius_m: float, t_s=None) -> np.ndarray:
    """Clearance of the footprint to the nearest obstacle.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Footprint centres [m].
    obstacles : sequence of CircleObstacle or PolygonObstacle
    footprint_radius_m : float
        ``R`` [m].
    t_s : array_like, shape (n,), optional
        The points' times [s from the plan's start], where the moving obstacles are taken
        (default: ``t = 0``).

    Returns
    -------
    ndarray, shape (n,)
        ``min_j dist(point, obstacle_j) - R`` [m], with the distance negative inside an obstacle
        (minus the distance to its boundary); ``+inf`` without obstacles.
    """
    p = _as_points(points)
    if not obstacles:
        return np.full(len(p), np.inf)
    return _obstacle_distances(p, obstacles, t_s).min(axis=1) - footprint_radius_m


def keep_in_clearance_m(points, keep_in: KeepIn | None, footprint_radius_m: float) -> np.ndarray:
    """Clearance of the footprint to the keep-in polygon's boundary.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Footprint centres [m].
    keep_in : KeepIn or None
    footprint_radius_m : float
        ``R`` [m].

    Returns
    -------
    ndarray, shape (n,)
        Inside: distance to the boundary minus ``R``; outside: minus the distance minus ``R`` [m];
        ``+inf`` when ``keep_in`` is ``None``.
    """
    p = _as_points(points)
    if keep_in is None:
        return np.full(len(p), np.inf)
    return -_polygon_signed_distance(p, keep_in.vertices) - footprint_radius_m


def clearance_m(points, layout: FieldLayout, footprint_radius_m: float, t_s=None) -> np.ndarray:
    """Smallest of :func:`obstacle_clearance_m` (at the points' times ``t_s`` [s], default 0) and
    :func:`keep_in_clearance_m`, shape (n,) [m]."""
    return np.minimum(obstacle_clearance_m(points, layout.obstacles, footprint_radius_m, t_s),
                      keep_in_clearance_m(points, layout.keep_in, footprint_radius_m))


# ----------------------------------------------------------------------------- feasibility

def _point_names(count: int, waypoints: int) -> list[str]:
    if count == waypoints + 2:
        return ["start", *(f"waypoints[{i}]" for i in range(waypoints)), "goal"]
    return [f"points_xy[{i}]" for i in range(count)]


def _check_points(points: np.ndarray, names, layout: FieldLayout, r_m: float, name: str) -> None:
    """Raise when a point's footprint overlaps an obstacle or leaves the keep-in region (a moving
    obstacle only at the start, where it stands at ``t = 0``: when it passes a later point is not
    known before the plan)."""
    dist = _obstacle_distances(points, layout.obstacles) - r_m
    moving = [j for j, ob in enumerate(layout.obstacles) if getattr(ob, "moving", False)]
    if moving:
        later = [i for i, where in enumerate(names) if where != "start"]
        dist[np.ix_(later, moving)] = np.inf
    keep = keep_in_clearance_m(points, layout.keep_in, r_m)
    for i, where in enumerate(names):
        j = int(np.argmin(dist[i])) if layout.obstacles else -1
        if j >= 0 and dist[i, j] < -_TOL_M:
            c, tag = float(dist[i, j]), f"obstacles[{j}]"
            what, fix = f"inside {tag} inflated", "away from the obstacle, or move or shrink the obstacle"
        elif keep[i] < -_TOL_M:
            c, tag = float(keep[i]), "keep_in"
            what, fix = "outside the keep-in region shrunk", "inwards, or enlarge keep_in"
        else:
            continue
        raise InfeasibleProblem(
            f"{name}: {where} ({points[i, 0]:.3f}, {points[i, 1]:.3f}) m is {what} by the footprint radius "
            f"{r_m:.3f} m (clearance {c:.3f} m): move it at least {-c:.3f} m {fix}",
            {"where": where, "obstacle": tag, "clearance_m": c, "point": points[i].tolist(),
             "footprint_radius_m": r_m})


def _exact_inflated(obstacles, r_m: float) -> list:
    """The obstacles inflated by ``r_m`` (discs as shapely's inscribed 128-gons)."""
    return [shapely.Point(ob.center).buffer(ob.radius_m + r_m, quad_segs=32) if isinstance(ob, CircleObstacle)
            else shapely.Polygon(ob.vertices).buffer(r_m, quad_segs=32) for ob in obstacles]


def _region(points: np.ndarray, layout: FieldLayout, shrink_m: float):
    """The keep-in shrunk by ``shrink_m`` or, without one, a box well around everything."""
    if layout.keep_in is not None:
        return shapely.Polygon(layout.keep_in.vertices).buffer(-shrink_m, join_style="mitre")
    geoms = [shapely.MultiPoint(points), *_exact_inflated(layout.obstacles, 0.0)]
    x0, y0, x1, y1 = shapely.GeometryCollection(geoms).bounds
    pad = 4.0 * shrink_m + 1.0 + 0.5 * max(x1 - x0, y1 - y0)
    return shapely.box(x0 - pad, y0 - pad, x1 + pad, y1 + pad)


def _check_connected(points: np.ndarray, names, layout: FieldLayout, r_m: float, name: str) -> None:
    """Raise when consecutive points lie in different components of the free space (of the static
    obstacles: the moving ones do not wall anything off for good)."""
    index = [j for j, ob in enumerate(layout.obstacles) if not getattr(ob, "moving", False)]
    layout = layout.without_moving()
    if not layout.obstacles and layout.keep_in is None:
        return
    inflated = _exact_inflated(layout.obstacles, r_m)
    region = _region(points, layout, r_m)
    free = region.difference(shapely.unary_union(inflated)) if inflated else region
    comps = list(getattr(free, "geoms", [free]))
    if not comps:
        return  # every point then failed _check_points already
    pts = shapely.points(points)
    label = [int(np.argmin(shapely.distance(comps, p))) for p in pts]
    for k in range(len(points) - 1):
        if label[k] == label[k + 1]:
            continue
        ca, cb = comps[label[k]], comps[label[k + 1]]
        walls = [j for j, g in enumerate(inflated) if g.distance(ca) < 1e-6 and g.distance(cb) < 1e-6]
        walls = walls or [j for j, g in enumerate(inflated) if g.distance(ca) < 1e-6]
        obs = [f"obstacles[{index[j]}]" for j in walls]
        edge = region.exterior
        keep = layout.keep_in is not None and edge.distance(ca) < 1e-6 and edge.distance(cb) < 1e-6
        parts = obs + (["the keep-in boundary"] if keep or not obs else [])
        what = " and ".join([", ".join(parts[:-1]), parts[-1]] if len(parts) > 1 else parts)
        where = f"segment {k} ({names[k]} -> {names[k + 1]})"
        raise InfeasibleProblem(
            f"{name}: {names[k]} and {names[k + 1]} are not connected: no gap for the footprint "
            f"({r_m:.3f} m) between {what} on any way around; move the obstacles apart (gaps wider "
            f"than {2 * r_m:.3f} m), move or remove one of them, or move the points",
            {"where": where, "obstacle": obs, "keep_in": keep, "footprint_radius_m": r_m})


def check_field(start_xy, goal_xy, layout: FieldLayout, footprint_radius_m: float, name: str = "problem") -> None:
    """Check that the start, the waypoints and the goal are free and connected.

    Parameters
    ----------
    start_xy, goal_xy : array_like, shape (2,)
        Start and goal positions [m].
    layout : FieldLayout
    footprint_radius_m : float
        ``R`` [m].
    name : str
        Prefix of the messages (the problem's name).

    Raises
    ------
    InfeasibleProblem
        When a point's clearance (:func:`clearance_m`) is below ``-1e-9`` m, or when consecutive
        points are in different components of the free space (keep-in shrunk by ``R`` minus the
        obstacles inflated by ``R``). ``details`` has ``"where"`` and ``"obstacle"``.
    """
    points = np.vstack([_as_points(start_xy), _as_points([w.position for w in layout.waypoints]),
                        _as_points(goal_xy)])
    names = _point_names(len(points), len(layout.waypoints))
    _check_points(points, names, layout, footprint_radius_m, name)
    _check_connected(points, names, layout, footprint_radius_m, name)
