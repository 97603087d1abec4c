"""Drawing a field (:mod:`planner.problem.layout`) on a path figure: obstacles, keep-in region, waypoints, segments.

* :func:`draw_field` -- the obstacles (filled grey) with dashed outlines inflated by the robot's
  footprint radius (where the robot's centre may not go), and the keep-in region's outline with
  its dashed outline shrunk by the footprint (where the centre must stay);
* :func:`draw_waypoints` -- the waypoints, numbered ``1..k``: a marker (filled when the robot stops
  there), an arrow along a fixed heading ``phi_rad``, a ring of radius ``tolerance_m``, and an
  arrow for a fixed velocity (1 s of travel);
* :func:`draw_segments` -- a plan's path coloured by segment, with the positions where it passes
  its waypoints marked.

The geometry (:func:`inflate_convex`, :func:`shrink_convex`) is plain numpy; the drawing uses the
object-oriented matplotlib API on a given axes (no ``pyplot``). Every artist has a gid (listed
with each function) so that tests and callers can find it.
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Circle, Polygon

from planner.problem.layout import CircleObstacle, FieldLayout, PolygonObstacle

__all__ = ["draw_field", "draw_layout", "draw_plan_segments", "draw_segments", "draw_waypoints", "inflate_convex",
           "segment_color", "shrink_convex"]

#: Face and edge colours of the obstacles.
OBSTACLE_FACE, OBSTACLE_EDGE = "0.6", "0.35"
#: Colour of the keep-in region's outlines.
KEEP_IN_COLOR = "tab:green"
#: Colour of the waypoints.
WAYPOINT_COLOR = "tab:purple"
_SEGMENT_COLORS = ("tab:cyan", "tab:olive", "tab:pink", "tab:brown", "tab:gray", "gold", "navy")


def segment_color(k: int) -> str:
    """Colour of segment ``k`` of a plan's path (cycled; distinct from the motions' colours)."""
    return _SEGMENT_COLORS[k % len(_SEGMENT_COLORS)]


# ---------------------------------------------------------------------------- geometry


def _ccw(vertices) -> np.ndarray:
    """The vertices as an array (k, 2) [m], counter-clockwise."""
    P = np.asarray(vertices, float).reshape(-1, 2)
    x, y = P[:, 0], P[:, 1]
    area2 = np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return P if area2 >= 0 else P[::-1]


def inflate_convex(vertices, radius_m: float, arc_points: int = 8) -> np.ndarray:
    """Outline of a convex polygon grown by a disc (its Minkowski sum with a circle).

    Each edge is moved outward by ``radius_m``; around each vertex the outline is a circular arc
    of that radius, sampled at ``arc_points + 1`` points from one edge's normal to the next's.

    Parameters
    ----------
    vertices : array_like, shape (k, 2)
        The convex polygon [m], either orientation.
    radius_m : float
        The disc's radius [m] (``0``: the polygon itself, counter-clockwise).
    arc_points : int
        Segments per vertex arc.

    Returns
    -------
    ndarray, shape (k (arc_points + 1), 2)
        The inflated outline [m], counter-clockwise; every point is at distance ``radius_m`` from
        the polygon.
    """
    P = _ccw(vertices)
    if radius_m <= 0:
        return P
    E = np.roll(P, -1, axis=0) - P  # edge i from vertex i to i + 1
    normal = np.arctan2(-E[:, 0], E[:, 1])  # outward normal angle of each edge (ccw polygon)
    out = []
    for i, v in enumerate(P):
        a0, a1 = normal[i - 1], normal[i]  # from the incoming edge's normal to the outgoing one's
        a1 = a0 + np.mod(a1 - a0, 2.0 * np.pi)
        ang = np.linspace(a0, a1, int(arc_points) + 1)
        out.append(v + radius_m * np.column_stack([np.cos(ang), np.sin(ang)]))
    return np.vstack(out)


def shrink_convex(vertices, radius_m: float) -> np.ndarray:
    """A convex polygon with every edge moved inward by ``radius_m`` (the points at least that deep).

    Parameters
    ----------
    vertices : array_like, shape (k, 2)
        The convex polygon [m], either orientation.
    radius_m : float
        Inward offset [m].

    Returns
    -------
    ndarray, shape (m, 2)
        The shrunk polygon [m], counter-clockwise (``m <= k``; ``m = 0`` when nothing is that deep).
    """
    P = _ccw(vertices)
    out = P.copy()
    for i in range(len(P)):
        a, e = P[i], P[(i + 1) % len(P)] - P[i]
        n_in = np.array([-e[1], e[0]]) / np.hypot(*e)  # inward normal of a ccw polygon's edge
        out = _clip(out, a + radius_m * n_in, n_in)
        if len(out) == 0:
            break
    return out


def _clip(poly: np.ndarray, point: np.ndarray, n_in: np.ndarray) -> np.ndarray:
    """The part of a polygon with ``(x - point) . n_in >= 0`` (one Sutherland-Hodgman step)."""
    if len(poly) == 0:
        return poly
    d = (poly - point) @ n_in
    out = []
    for j in range(len(poly)):
        p, q, dp, dq = poly[j], poly[(j + 1) % len(poly)], d[j], d[(j + 1) % len(poly)]
        if dp >= 0:
            out.append(p)
        if dp * dq < 0:
            out.append(p + dp / (dp - dq) * (q - p))
    return np.array(out).reshape(-1, 2)


# ----------------------------------------------------------------------------- drawing


def _draw_moving(ax, ob, times_s) -> list:
    """A moving circle at later times (faded discs, each with its time) and its velocity arrow."""
    out, times = [], [] if times_s is None else list(times_s)
    if ob.until_s is not None:   # standing still after until_s: drawn once more there
        times = [t for t in times if t < ob.until_s] + ([ob.until_s] if any(t >= ob.until_s for t in times) else [])
    for j, t in enumerate(times):
        c = tuple(float(v) for v in ob.center_at(float(t)))
        disc = Circle(c, float(ob.radius_m), fc=OBSTACLE_FACE, ec=OBSTACLE_EDGE, lw=0.8,
                      alpha=max(0.12, 0.5 - 0.1 * j), zorder=1, gid="obstacle later")
        out.append(ax.add_patch(disc))
        ax.annotate(f"{float(t):.2g} s", c, fontsize=7, ha="center", va="center", color=OBSTACLE_EDGE, zorder=2)
    vx, vy = ob.velocity_m_s
    if vx or vy:
        out.append(ax.annotate("", xy=(ob.center[0] + 0.5 * vx, ob.center[1] + 0.5 * vy), xytext=ob.center,
                               arrowprops={"arrowstyle": "->", "color": OBSTACLE_EDGE}, zorder=2))
    return out


def draw_field(ax, layout: FieldLayout, footprint_radius_m: float, times_s=None) -> dict:
    """Draw a field's obstacles and keep-in region.

    Parameters
    ----------
    ax : matplotlib Axes
    layout : FieldLayout
    footprint_radius_m : float
        The robot's footprint radius [m] (``Robot.footprint_radius_m``, its ``body_radius_m`` when
        given): the obstacles' dashed outlines are grown, the keep-in region's shrunk, by it.
    times_s : sequence of float, optional
        Times [s] at which each moving obstacle is drawn again, faded, with its time (its outline
        at ``t = 0`` is the solid one; its arrow shows half a second of its velocity).

    Returns
    -------
    dict
        ``obstacles``: one filled patch per obstacle (gid ``"obstacle"``; a :class:`Circle` of the
        obstacle's radius, or a :class:`Polygon` of its vertices); ``inflated``: one dashed outline
        per obstacle (gid ``"obstacle inflated"``; a circle of radius ``radius_m + footprint``, or
        the polygon of :func:`inflate_convex`); ``keep_in``: the region's outline (gid
        ``"keep-in"``) and ``keep_in_shrunk`` its dashed inner outline (gid ``"keep-in shrunk"``;
        :func:`shrink_convex`), both ``None`` without a region; ``moving`` (when an obstacle
        moves): its later discs and arrows.
    """
    R = float(footprint_radius_m)
    out = {"obstacles": [], "inflated": [], "keep_in": None, "keep_in_shrunk": None}
    for k, ob in enumerate(layout.obstacles):
        first = k == 0
        if isinstance(ob, CircleObstacle):
            body = Circle(tuple(map(float, ob.center)), float(ob.radius_m))
            grown = Circle(tuple(map(float, ob.center)), float(ob.radius_m) + R)
        elif isinstance(ob, PolygonObstacle):
            body = Polygon(np.asarray(ob.vertices, float), closed=True)
            grown = Polygon(inflate_convex(ob.vertices, R), closed=True)
        else:
            raise TypeError(f"unknown obstacle {type(ob).__name__}")
        body.set(fc=OBSTACLE_FACE, ec=OBSTACLE_EDGE, lw=1.0, alpha=0.8, zorder=1, gid="obstacle",
                 label="obstacle" if first else None)
        grown.set(fill=False, ec=OBSTACLE_EDGE, ls="--", lw=1.0, zorder=1, gid="obstacle inflated",
                  label=f"obstacle grown by the footprint radius {R:.3g} m" if first else None)
        out["obstacles"].append(ax.add_patch(body))
        out["inflated"].append(ax.add_patch(grown))
        if getattr(ob, "moving", False):
            out.setdefault("moving", []).extend(_draw_moving(ax, ob, times_s))
    if layout.keep_in is not None:
        region = Polygon(np.asarray(layout.keep_in.vertices, float), closed=True, fill=False, ec=KEEP_IN_COLOR,
                         lw=1.5, zorder=1, gid="keep-in", label="keep-in region")
        out["keep_in"] = ax.add_patch(region)
        inner = shrink_convex(layout.keep_in.vertices, R)
        if len(inner) >= 3:
            shrunk = Polygon(inner, closed=True, fill=False, ec=KEEP_IN_COLOR, ls="--", lw=1.0, zorder=1,
                             gid="keep-in shrunk", label=f"keep-in region shrunk by {R:.3g} m (robot centre)")
            out["keep_in_shrunk"] = ax.add_patch(shrunk)
    return out


def draw_waypoints(ax, waypoints, arrow_length_m: float, color: str = WAYPOINT_COLOR) -> list[dict]:
    """Draw the waypoints, numbered ``1..k`` in their order.

    Parameters
    ----------
    ax : matplotlib Axes
    waypoints : sequence of Waypoint
    arrow_length_m : float
        Length [m] of the heading arrows (e.g. the footprint radius).
    color : str

    Returns
    -------
    list of dict, one per waypoint
        ``marker``: a Line2D at the position (gid ``"waypoint i"``, i = 1..k; marker face filled
        when ``stop``, white otherwise); ``number``: the annotation ``"i"``; ``heading``: for a fixed
        ``phi_rad``, an annotation arrow (gid ``"waypoint heading"``) from the position (``xyann``)
        to ``position + arrow_length_m (cos phi, sin phi)`` (``xy``), else ``None``; ``ring``: for
        ``tolerance_m > 0`` a dotted :class:`Circle` of that radius (gid ``"waypoint tolerance"``),
        else ``None``; ``velocity``: for a fixed nonzero velocity, a quiver arrow of 1 s of travel
        (gid ``"waypoint velocity"``), else ``None``.
    """
    drawn = []
    for i, wp in enumerate(waypoints, start=1):
        x, y = float(wp.x_m), float(wp.y_m)
        (marker,) = ax.plot([x], [y], marker="D", ls="none", ms=7, mec=color, mew=1.5,
                            mfc=color if wp.stop else "white", zorder=7, gid=f"waypoint {i}")
        number = ax.annotate(str(i), (x, y), xytext=(7, 6), textcoords="offset points", fontsize=10,
                             color=color, fontweight="bold", zorder=7)
        item = {"marker": marker, "number": number, "heading": None, "ring": None, "velocity": None}
        if wp.phi_rad is not None:
            tip = (x + arrow_length_m * np.cos(wp.phi_rad), y + arrow_length_m * np.sin(wp.phi_rad))
            item["heading"] = ax.annotate("", xy=tip, xytext=(x, y), zorder=7,
                                          arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.5})
            item["heading"].set_gid("waypoint heading")
        if wp.tolerance_m > 0:
            item["ring"] = ax.add_patch(Circle((x, y), float(wp.tolerance_m), fill=False, ec=color, ls=":",
                                               lw=1.2, zorder=7, gid="waypoint tolerance"))
        v = wp.velocity_world
        if v is not None and np.hypot(*v) > 0:
            item["velocity"] = ax.quiver([x], [y], [v[0]], [v[1]], angles="xy", scale_units="xy", scale=1.0,
                                         color=color, width=0.004, zorder=7)
            item["velocity"].set_gid("waypoint velocity")
        drawn.append(item)
    if drawn:
        ax.plot([], [], marker="D", ls="none", mec=color, mfc="white", gid="legend",
                label="waypoints 1..k (filled: stop; arrow: heading; dotted ring: tolerance [m])")
    return drawn


def draw_segments(ax, t_s, xy, segment_index, label: str, passes_s=()) -> dict:
    """Draw a plan's path coloured by segment, and mark where it passes its waypoints.

    Parameters
    ----------
    ax : matplotlib Axes
    t_s : array_like, shape (n,)
        Sample times [s], non-decreasing.
    xy : array_like, shape (n, 2)
        Positions [m] at those times.
    segment_index : array_like, shape (n,) int
        The segment of each sample (``PlanResult.segment_of(t_s)``).
    label : str
        The motion's label (in the gids and legend).
    passes_s : sequence of float
        Times [s] the waypoints are reached (``PlanResult.waypoint_times_s``).

    Returns
    -------
    dict
        ``segments``: one line per segment present (gid ``"segment j:<label>"``, j the segment
        index), each from its first sample through the next segment's first one (so they join);
        ``passes``: one Line2D of the interpolated positions at ``passes_s`` (gid
        ``"waypoint pass:<label>"``), or ``None`` without passes.
    """
    t = np.asarray(t_s, float)
    xy = np.asarray(xy, float)
    seg = np.asarray(segment_index, int)
    lines = []
    for j in np.unique(seg):
        idx = np.flatnonzero(seg == j)
        hi = min(idx[-1] + 2, len(t))  # through the next segment's first sample
        (ln,) = ax.plot(xy[idx[0]:hi, 0], xy[idx[0]:hi, 1], color=segment_color(int(j)), lw=3.0, alpha=0.85,
                        solid_capstyle="butt", zorder=3, gid=f"segment {int(j)}:{label}",
                        label=f"{label}: segment {int(j)}")
        lines.append(ln)
    passes = None
    if len(passes_s):
        tp = np.asarray(passes_s, float)
        px, py = np.interp(tp, t, xy[:, 0]), np.interp(tp, t, xy[:, 1])
        (passes,) = ax.plot(px, py, marker="x", ls="none", ms=9, mew=2.0, color="k", zorder=6,
                            gid=f"waypoint pass:{label}", label=f"{label}: passes its waypoints")
        for x, y, ti in zip(px, py, tp, strict=True):
            ax.annotate(f"t = {ti:.2f} s", (x, y), xytext=(7, -12), textcoords="offset points", fontsize=8)
    return {"segments": lines, "passes": passes}


def draw_layout(ax, layout: FieldLayout | None, footprint_radius_m: float, times_s=None) -> dict | None:
    """:func:`draw_field` (moving obstacles also at ``times_s`` [s]) and :func:`draw_waypoints` of a
    layout (arrows as long as the footprint radius).

    Returns
    -------
    dict or None
        ``field`` (:func:`draw_field`'s dict) and ``waypoints`` (:func:`draw_waypoints`' list);
        ``None`` (nothing drawn) when ``layout`` is ``None`` or empty.
    """
    if layout is None or layout.empty:
        return None
    R = float(footprint_radius_m)
    return {"field": draw_field(ax, layout, R, times_s),
            "waypoints": draw_waypoints(ax, layout.waypoints, max(R, 0.05))}


def draw_plan_segments(ax, motion, samples, label: str) -> dict | None:
    """:func:`draw_segments` of a plan with more than one segment (``None``, nothing drawn, otherwise).

    Parameters
    ----------
    ax : matplotlib Axes
    motion : PlanResult or motion
        Drawn when it has ``segments`` (more than one), ``segment_of`` and ``waypoint_times_s``.
    samples : Samples
        The motion's samples the path was drawn from (``t`` (n,), ``pose`` (n, 3)).
    label : str
    """
    if len(getattr(motion, "segments", ()) or ()) <= 1 or not hasattr(motion, "segment_of"):
        return None
    return draw_segments(ax, samples.t, samples.pose[:, :2], motion.segment_of(samples.t), label,
                         tuple(getattr(motion, "waypoint_times_s", ())))
