"""Candidate paths around the obstacles of a field: visibility graphs over the inflated obstacles.

The robot's footprint is a disc of radius ``R``; see :mod:`planner.field.geometry` for the clearances.

Design choices of :func:`candidate_paths`:

* **Circle approximation.** An inflated disc is replaced by the regular :data:`CIRCLE_SIDES`-gon
  *circumscribed* about it (vertices at ``r / cos(pi / N)``), and an inflated convex polygon by the
  Minkowski sum of the polygon with that N-gon (convex hull of the pairwise vertex sums). Both
  contain the exact inflated shape, so a polyline that avoids their interiors is collision-free.
* **Safety clearance.** Obstacles are inflated by ``R + c`` and the keep-in shrunk by ``R + c``
  with ``c = DEFAULT_SAFETY_CLEARANCE_M`` (0.02 m) unless given. Near a given point whose own
  clearance is below ``c`` the margin of that obstacle is lowered to the point's clearance, and
  the polygon is cut by the supporting half-plane facing the point, so that the point is never
  inside it. When no path exists with ``c``, the search is repeated with ``c = 0``.
* **Ways around.** For each segment (between consecutive given points) the obstacles whose
  inflated polygon is within ``R`` of the straight segment (at most :data:`MAX_SIDE_OBSTACLES`,
  nearest first: at most 16 combinations) get each side assignment in turn; a side is forbidden by
  a barrier ray from the obstacle's centre, perpendicular to the segment, that no visibility edge
  may cross. The shortest path of each assignment is kept when its *sides* signature (the sign of
  the angle it sweeps around every obstacle's centre) is new. Segments are then combined by the
  smallest total length (best-first over the per-segment lists).
"""

from __future__ import annotations

import dataclasses
import heapq
import math

import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from planner.errors import InfeasibleProblem
from planner.field.geometry import (
    _TOL_M,
    _as_points,
    _check_connected,
    _check_points,
    _obstacle_distances,
    _point_names,
    _region,
    keep_in_clearance_m,
)
from planner.problem.layout import CircleObstacle, FieldLayout

__all__ = ["CIRCLE_SIDES", "DEFAULT_SAFETY_CLEARANCE_M", "MAX_SIDE_OBSTACLES", "Polyline", "candidate_paths"]

CIRCLE_SIDES = 16
"""Sides of the polygon circumscribed about an inflated disc in :func:`candidate_paths`."""
DEFAULT_SAFETY_CLEARANCE_M = 0.02
"""Extra clearance [m] beyond the footprint radius used by :func:`candidate_paths`."""
MAX_SIDE_OBSTACLES = 4
"""Obstacles per segment whose side is enumerated (2**4 = 16 combinations at most)."""

@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class Polyline:
    """A collision-free polyline through the given points, in order.

    Attributes
    ----------
    points : ndarray, shape (m, 2)
        Vertices [m, world frame].
    point_indices : tuple of int
        ``points[point_indices[k]]`` is the k-th given point (start, waypoints..., goal).
    length_m : float
        Total length [m].
    sides : tuple of tuple of int
        Per segment, per obstacle: ``+1`` when the obstacle is on the path's left, ``-1`` on its
        right (sign of the angle swept around the obstacle's centre). Two polylines with equal
        ``sides`` go the same way round.
    """

    points: np.ndarray
    point_indices: tuple
    length_m: float
    sides: tuple




# ----------------------------------------------------------------------------- candidate paths

def _ngon(radius_m: float, sides: int) -> np.ndarray:
    """Vertices of the regular polygon circumscribed about a disc of radius ``radius_m``, (sides, 2)."""
    ang = (np.arange(sides) + 0.5) * (2.0 * math.pi / sides)
    return radius_m / math.cos(math.pi / sides) * np.column_stack([np.cos(ang), np.sin(ang)])


def _nearest_raw(p: np.ndarray, ob) -> tuple[np.ndarray, np.ndarray]:
    """Nearest point of the raw obstacle to ``p`` (outside it) and the outward unit normal there."""
    if isinstance(ob, CircleObstacle):
        c = np.asarray(ob.center, float)
        n = (p - c) / max(np.linalg.norm(p - c), 1e-300)
        return c + ob.radius_m * n, n
    v = np.asarray(ob.vertices, float)
    a, ab = v, np.roll(v, -1, axis=0) - v
    t = np.clip(np.einsum("mk,mk->m", p - a, ab) / np.einsum("mk,mk->m", ab, ab), 0.0, 1.0)
    q = a + t[:, None] * ab
    i = int(np.argmin(np.linalg.norm(p - q, axis=1)))
    return q[i], (p - q[i]) / max(np.linalg.norm(p - q[i]), 1e-300)


def _inflated_polygon(ob, margin_m: float, given: np.ndarray, big_m: float):
    """Convex polygon containing ``ob`` inflated by ``margin_m``, with no given point inside it."""
    ring = _ngon(margin_m, CIRCLE_SIDES)
    if isinstance(ob, CircleObstacle):
        poly = shapely.Polygon(np.asarray(ob.center, float) + _ngon(ob.radius_m + margin_m, CIRCLE_SIDES))
    else:
        v = np.asarray(ob.vertices, float)
        poly = shapely.MultiPoint((v[:, None, :] + ring[None]).reshape(-1, 2)).convex_hull
    for p in given[shapely.contains_xy(poly, given[:, 0], given[:, 1])]:
        q, n = _nearest_raw(p, ob)
        o = q + min(margin_m, float(np.linalg.norm(p - q)) - _TOL_M) * n  # p strictly outside
        t = np.array([-n[1], n[0]])
        half = shapely.Polygon([o + big_m * t, o - big_m * t, o - big_m * (t + n), o + big_m * (t - n)])
        poly = poly.intersection(half)
    return poly


@dataclasses.dataclass(frozen=True)
class _Scene:
    nodes: np.ndarray          # (v, 2): the given points first, then obstacle vertices
    edges: np.ndarray          # (e, 2) int: visible pairs
    lengths: np.ndarray        # (e,)
    polygons: list
    centers: np.ndarray        # (n_obstacles, 2)
    big_m: float


def _orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Twice the signed area of the triangles ``a, b, c`` (rows, ``(..., 2)``): > 0 counter-clockwise."""
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def _visible_pairs(nodes: np.ndarray, neighbours: np.ndarray, polys: list, keep) -> np.ndarray:
    """Node pairs (e, 2) whose segment avoids the polygons' interiors and stays in ``keep``.

    Only pairs tangent at their polygon-vertex ends (both polygon neighbours on one side) are
    tried: a shortest path bends only there. ``neighbours`` (v, 2, 2): the previous and next vertex
    of each node's polygon (NaN for the given points).
    """
    i, j = np.triu_indices(len(nodes), k=1)
    ok = np.ones(len(i), bool)
    for a, b in ((i, j), (j, i)):
        side = _orient(nodes[a], nodes[b], neighbours[a, 0]) * _orient(nodes[a], nodes[b], neighbours[a, 1])
        ok &= np.isnan(side) | (side >= -1e-12)
    i, j = i[ok], j[ok]
    lines = shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1))
    blocked = np.zeros(len(lines), bool)
    if polys:
        tree = shapely.STRtree(polys)
        li, pj = tree.query(lines, predicate="intersects")
        hit = shapely.relate_pattern(lines[li], np.asarray(tree.geometries)[pj], "T********")
        blocked[li[hit]] = True
    if keep is not None:
        blocked |= ~shapely.covers(keep, lines)
    return np.column_stack([i, j])[~blocked]


def _build_scene(given: np.ndarray, layout: FieldLayout, r_m: float, c_m: float) -> _Scene:
    """Inflated polygons, shrunk keep-in and visibility graph for safety clearance ``c_m``."""
    obs = layout.obstacles
    region = _region(given, layout, r_m)
    big = 10.0 * (1.0 + math.dist(region.bounds[:2], region.bounds[2:]))
    d = _obstacle_distances(given, obs) - r_m
    polys = [_inflated_polygon(ob, r_m + min(c_m, float(d[:, j].min())), given, big) for j, ob in enumerate(obs)]
    keep_c = min(c_m, float(keep_in_clearance_m(given, layout.keep_in, r_m).min()))
    keep = None if layout.keep_in is None else shapely.Polygon(layout.keep_in.vertices).buffer(
        -(r_m + keep_c) + _TOL_M, join_style="mitre")
    rings = [np.asarray(p.exterior.coords)[:-1] for p in polys if not p.is_empty]
    cand = np.vstack(rings) if rings else np.zeros((0, 2))
    around = np.vstack([np.stack([np.roll(r, 1, axis=0), np.roll(r, -1, axis=0)], axis=1) for r in rings]
                       ) if rings else np.zeros((0, 2, 2))
    ok = np.ones(len(cand), bool)
    for p in polys:
        ok &= ~shapely.contains_xy(p, cand[:, 0], cand[:, 1])
    if keep is not None and len(cand):
        ok &= shapely.covers(keep, shapely.points(cand))
    nodes = np.vstack([given, cand[ok]])
    neighbours = np.concatenate([np.full((len(given), 2, 2), np.nan), around[ok]])
    e = _visible_pairs(nodes, neighbours, polys, keep)
    centers = np.array([ob.center if isinstance(ob, CircleObstacle) else np.mean(ob.vertices, axis=0)
                        for ob in obs], float).reshape(-1, 2)
    return _Scene(nodes, e, np.linalg.norm(nodes[e[:, 0]] - nodes[e[:, 1]], axis=1), polys, centers, big)


def _crosses(nodes: np.ndarray, edges: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Which edges (e, 2) touch or cross the segment ``p``-``q``, shape (e,) bool."""
    e0, e1 = nodes[edges[:, 0]], nodes[edges[:, 1]]
    return (_orient(p, q, e0) * _orient(p, q, e1) <= 0.0) & (_orient(e0, e1, p) * _orient(e0, e1, q) <= 0.0)


def _sides(path_xy: np.ndarray, centers: np.ndarray) -> tuple:
    """+1 / -1 per obstacle centre: on the left / right of the path (sign of the swept angle)."""
    rel = path_xy[None, :, :] - centers[:, None, :]
    ang = np.arctan2(rel[..., 1], rel[..., 0])
    swept = np.angle(np.exp(1j * np.diff(ang, axis=1))).sum(axis=1)
    return tuple(int(s) for s in np.where(swept >= 0.0, 1, -1))


def _shortest(scene: _Scene, a: int, b: int, mask: np.ndarray) -> list[int] | None:
    """Node indices of the shortest path from ``a`` to ``b`` over the edges in ``mask``."""
    e, w = scene.edges[mask], scene.lengths[mask] + 1e-12
    n = len(scene.nodes)
    g = csr_matrix((np.concatenate([w, w]), (np.concatenate([e[:, 0], e[:, 1]]),
                                             np.concatenate([e[:, 1], e[:, 0]]))), shape=(n, n))
    dist, pred = dijkstra(g, directed=True, indices=a, return_predecessors=True)
    if not np.isfinite(dist[b]):
        return None
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    return path[::-1]


def _segment_paths(scene: _Scene, k: int, n_given: int, r_m: float, max_paths: int) -> list:
    """Up to ``max_paths`` distinct ways (length, nodes, sides) from given point k to k + 1."""
    a, b = scene.nodes[k], scene.nodes[k + 1]
    other = [i for i in range(n_given) if i not in (k, k + 1)]
    base = ~np.isin(scene.edges, other).any(axis=1)
    seg = shapely.LineString([a, b]) if np.any(a != b) else shapely.Point(a)
    near_d = np.array([seg.distance(p) for p in scene.polygons])
    near = [int(j) for j in np.argsort(near_d, kind="stable") if near_d[j] < r_m][:MAX_SIDE_OBSTACLES]
    u = (b - a) / max(np.linalg.norm(b - a), 1e-300)
    normal = np.array([-u[1], u[0]])
    barrier = {(j, s): _crosses(scene.nodes, scene.edges, scene.centers[j],
                                scene.centers[j] + s * scene.big_m * normal) for j in near for s in (1, -1)}
    found: dict = {}
    for combo in [None, *range(2 ** len(near))]:
        mask = base.copy()
        if combo is not None:
            for bit, j in enumerate(near):
                mask &= ~barrier[(j, 1 if (combo >> bit) & 1 else -1)]
        path = _shortest(scene, k, k + 1, mask)
        if path is None:
            continue
        xy = scene.nodes[path]
        length = float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())
        sides = _sides(xy, scene.centers)
        if sides not in found or found[sides][0] > length:
            found[sides] = (length, path, sides)
    return sorted(found.values(), key=lambda f: f[0])[:max_paths]


def _combine(per_segment: list, max_paths: int) -> list[tuple]:
    """The ``max_paths`` smallest-total-length choices of one way per segment (best-first)."""
    start = (0,) * len(per_segment)
    heap = [(sum(s[0][0] for s in per_segment), start)]
    seen, out = {start}, []
    while heap and len(out) < max_paths:
        total, idx = heapq.heappop(heap)
        out.append(idx)
        for s in range(len(idx)):
            nxt = idx[:s] + (idx[s] + 1,) + idx[s + 1:]
            if nxt[s] < len(per_segment[s]) and nxt not in seen:
                seen.add(nxt)
                heapq.heappush(heap, (total - per_segment[s][idx[s]][0] + per_segment[s][nxt[s]][0], nxt))
    return out


def _paths_at(given: np.ndarray, layout: FieldLayout, r_m: float, c_m: float, max_paths: int) -> list[Polyline]:
    """The polylines with safety clearance ``c_m``; empty when a segment has no path."""
    scene = _build_scene(given, layout, r_m, c_m)
    per_segment = [_segment_paths(scene, k, len(given), r_m, max_paths) for k in range(len(given) - 1)]
    if any(not s for s in per_segment):
        return []
    out = []
    for idx in _combine(per_segment, max_paths):
        nodes, marks = [], []
        for s, i in enumerate(idx):
            path = per_segment[s][i][1]
            marks.append(len(nodes) - (1 if nodes else 0))
            nodes.extend(path[1:] if nodes else path)
        marks.append(len(nodes) - 1)
        pts = scene.nodes[nodes]
        pts[marks] = given  # exactly the given points
        out.append(Polyline(points=pts, point_indices=tuple(marks),
                            length_m=float(sum(per_segment[s][i][0] for s, i in enumerate(idx))),
                            sides=tuple(per_segment[s][i][2] for s, i in enumerate(idx))))
    return out


def candidate_paths(points_xy, layout: FieldLayout, footprint_radius_m: float, max_paths: int = 3,
                    clearance_m: float | None = None) -> list[Polyline]:
    """Shortest collision-free polylines through the given points, one per way around, shortest first.

    Parameters
    ----------
    points_xy : array_like, shape (m, 2)
        The points to pass in order (start, waypoints..., goal) [m], ``m >= 2``.
    layout : FieldLayout
        Its obstacles and keep-in region are used (its waypoints are not: give them in ``points_xy``).
    footprint_radius_m : float
        ``R`` [m].
    max_paths : int
        Largest number of polylines returned (>= 1).
    clearance_m : float, optional
        Safety clearance beyond ``R`` [m]; default :data:`DEFAULT_SAFETY_CLEARANCE_M`. See the
        module's docstring for the approximation of the inflated obstacles and the enumeration.

    Returns
    -------
    list of Polyline
        At least one; the first is the shortest, the others go round some obstacle near the
        straight segments on the other side (distinct ``sides``), by increasing length.

    Raises
    ------
    InfeasibleProblem
        As :func:`check_field`, or when the polygonal approximation leaves no path.
    """
    given = _as_points(points_xy)
    if len(given) < 2 or max_paths < 1:
        raise ValueError("candidate_paths needs at least 2 points and max_paths >= 1")
    names = _point_names(len(given), len(layout.waypoints))
    _check_points(given, names, layout, footprint_radius_m, "candidate_paths")
    _check_connected(given, names, layout, footprint_radius_m, "candidate_paths")
    c = DEFAULT_SAFETY_CLEARANCE_M if clearance_m is None else float(clearance_m)
    for c_m in dict.fromkeys((c, 0.0)):
        paths = _paths_at(given, layout, footprint_radius_m, c_m, max_paths)
        if paths:
            return paths
    raise InfeasibleProblem(
        f"candidate_paths: no collision-free path was found around the obstacles approximated by "
        f"{CIRCLE_SIDES}-gons containing them (footprint {footprint_radius_m:.3f} m): a gap is only "
        "just wide enough for the footprint; widen it slightly",
        {"where": "candidate_paths", "obstacle": None, "footprint_radius_m": footprint_radius_m})
