"""Helpers shared by the figure modules: motions, samples, colours, saving, polytope sections.

Nothing here draws a figure; :mod:`planner.plots.cones`, :mod:`planner.plots.motion` and
:mod:`planner.plots.bench` do. Only the figure modules import this one (it imports no
matplotlib itself, so the core stays free of it).

A *motion* is anything with ``duration_s`` and ``sample(t) -> Samples`` (the cubic and
trapezoid baselines, a :class:`~planner.result.PlanResult`). A *plan* additionally carries the
re-simulated states, voltages and traction forces (:func:`is_plan`).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from planner.motion.baselines import Samples

if TYPE_CHECKING:
    from planner.cones.cones import LinearCone

#: Colours of the motions drawn together, in order (cycled).
COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink")

_TAB10 = tuple(f"C{i}" for i in range(10))


def motion_color(k: int) -> str:
    """Colour of the ``k``-th motion of a figure (:data:`COLORS`, cycled)."""
    return COLORS[k % len(COLORS)]


def wheel_colors(n_wheels: int) -> tuple:
    """One distinct colour per wheel, for any number of wheels.

    Parameters
    ----------
    n_wheels : int
        ``N``.

    Returns
    -------
    tuple of str or tuple of RGBA tuples, length ``N``
        Matplotlib's ten-colour cycle for ``N <= 10``; beyond that, evenly spaced hues of the
        ``hsv`` map (so no two wheels share a colour).
    """
    if n_wheels <= len(_TAB10):
        return _TAB10[:n_wheels]
    from matplotlib import colormaps

    cmap = colormaps["hsv"]
    return tuple(cmap(k / n_wheels) for k in range(n_wheels))


def as_motions(motions) -> dict:
    """``{label: motion}`` from a dict, a list or a single motion (labels from ``kind``, made unique)."""
    if isinstance(motions, dict):
        return dict(motions)
    if hasattr(motions, "sample"):
        motions = [motions]
    out = {}
    for m in motions:
        label = str(getattr(m, "kind", "motion"))
        k = 2
        while label in out:
            label, k = f"{getattr(m, 'kind', 'motion')} {k}", k + 1
        out[label] = m
    return out


def is_plan(motion) -> bool:
    """True for planner results (they carry re-simulated states, voltages and traction)."""
    return all(hasattr(motion, a) for a in ("states", "t_s", "voltages_V", "times_s", "traction_N"))


def samples_of(motion, n: int = 801) -> Samples:
    """Dense world-frame samples of a motion: a plan's own check grid, else ``n`` evenly spaced times."""
    if is_plan(motion):
        return motion.samples()
    return motion.sample(np.linspace(0.0, float(motion.duration_s), n))


def body_quantities(s: Samples):
    """``s.in_body_frame()``: body velocity, its derivative and ``R^T a_world`` (each (n, 3))."""
    return s.in_body_frame()


def robot_of(robot, motions: dict):
    """``robot`` if given, else the first motion's ``robot`` (``None`` when none has one)."""
    if robot is not None:
        return robot
    for m in motions.values():
        if getattr(m, "robot", None) is not None:
            return m.robot
    return None


def slug(text: str) -> str:
    """A file-name-safe version of a label (``"optimal (full)"`` -> ``"optimal_full"``)."""
    return re.sub(r"[^a-z0-9]+", "_", str(text).lower()).strip("_") or "motion"


def save(fig, path: Path, dpi: int = 110) -> Path:
    """Save a figure as a file (its folder created when missing) and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def closed(points) -> np.ndarray:
    """The points with the first repeated at the end, shape (k + 1, d) (a closed outline)."""
    points = np.asarray(points, float)
    return np.vstack([points, points[:1]]) if len(points) else points


def hull_2d(points) -> np.ndarray:
    """Convex hull of 2-D points, shape (k, 2), counter-clockwise (monotone chain)."""
    pts = sorted({(round(float(x), 12), round(float(y), 12)) for x, y in np.asarray(points, float)})
    if len(pts) < 3:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


# ------------------------------------------------------------------- polytope sections


def polytope_edges(faces) -> tuple:
    """The edges of a polytope, as sorted index pairs, from its faces (cyclic vertex lists)."""
    edges = set()
    for face in faces:
        f = [int(i) for i in face]
        for a, b in zip(f, f[1:] + f[:1], strict=True):
            edges.add((min(a, b), max(a, b)))
    return tuple(sorted(edges))


def plane_section(vertices, edges, normal, level):
    """Polygon where the plane ``normal . x = level`` cuts a convex polytope given by vertices and edges.

    Returns the points in cyclic order, shape (k, 3) (k = 0 when the plane misses it).
    """
    vertices = np.asarray(vertices, float)
    normal = np.asarray(normal, float)
    h = vertices @ normal - level
    scale = max(np.abs(vertices).max(), 1e-300)
    pts = []
    for i, j in edges:
        hi, hj = h[i], h[j]
        if abs(hi) <= 1e-12 * scale * np.linalg.norm(normal):
            pts.append(vertices[i])
        if abs(hj) <= 1e-12 * scale * np.linalg.norm(normal):
            pts.append(vertices[j])
        if hi * hj < 0:
            pts.append(vertices[i] + hi / (hi - hj) * (vertices[j] - vertices[i]))
    keep = []  # de-duplicate (a vertex on the plane is found once per edge)
    for p in pts:
        if all(np.linalg.norm(p - q) > 1e-9 * scale for q in keep):
            keep.append(p)
    pts = np.array(keep).reshape(-1, 3)
    if len(pts) < 3:
        return pts
    n = normal / np.linalg.norm(normal)
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    c = pts.mean(axis=0)
    ang = np.arctan2((pts - c) @ e2, (pts - c) @ e1)
    return pts[np.argsort(ang)]


def cone_section(cone: LinearCone, rotational: float = 0.0, edges=None) -> np.ndarray:
    """Cross-section of the polytope at a rotational value (the inner hexagon at 0 for three wheels).

    Parameters
    ----------
    cone : LinearCone
    rotational : float
        The third coordinate [rad/s or rad/s^2] of the cutting plane.
    edges : tuple of (int, int), optional
        The polytope's edges (:func:`polytope_edges` of ``cone.faces``), when already known.

    Returns
    -------
    ndarray, shape (k, 3)
        The section's vertices in angular order (k = 6 for the three-wheel hexagon at 0).
    """
    edges = polytope_edges(cone.faces) if edges is None else edges
    return plane_section(cone.vertices, edges, [0.0, 0.0, 1.0], rotational)
