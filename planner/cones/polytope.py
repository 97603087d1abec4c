"""Centrally symmetric 3-D polytopes ``{y : |rows y| <= 1}`` and zonotopes: facet rows, vertices,
cyclically ordered facets, and the vertices of a bounded polygon (the geometry under
:mod:`planner.cones.cones`; no robot in here)."""

from __future__ import annotations

import itertools

import numpy as np

#: The unit cube's vertices, shape (8, 3); for three wheels the cones' vertices are their images, in this order.
CUBE_VERTICES = np.array(list(itertools.product([-1.0, 1.0], repeat=3)))
#: Relative tolerance of the polytope computations (tight facets, parallel normals, duplicate vertices).
TOL = 1e-9


def zonotope_rows(G) -> np.ndarray:
    """Facet rows of the zonotope ``{G c : |c_i| <= 1}``: ``n / h(n)`` for ``n = g_i x g_j``.

    Parameters
    ----------
    G : array_like, shape (3, N)
        Generators (columns), rank 3.

    Returns
    -------
    ndarray, shape (h, 3)
        One row per pair of opposite facets (parallel normals merged), so that the zonotope is
        ``|rows x| <= 1``. Each row is oriented so that its product with the first generator not
        in its plane is positive, and the rows are ordered by that generator: for N = 3 they are
        the rows of ``G^-1``.
    """
    G = np.asarray(G, float)
    if G.ndim != 2 or G.shape[0] != 3 or np.linalg.matrix_rank(G) < 3:
        raise ValueError(f"a zonotope needs generators G of shape (3, N) and rank 3, got shape {G.shape}")
    axes = np.abs(G).max(axis=1)                          # work in units where every axis spans ~1
    G = G / axes[:, None]
    scale = np.linalg.norm(G, axis=0)
    units, keys = [], []
    for i, j in itertools.combinations(range(G.shape[1]), 2):
        n = np.cross(G[:, i], G[:, j])
        if np.linalg.norm(n) <= TOL * scale[i] * scale[j]:
            continue                                     # parallel generators span no plane
        n = n / np.linalg.norm(n)
        if any(np.linalg.norm(np.cross(n, m)) <= TOL for m in units):
            continue                                     # a plane already found
        dots = n @ G
        first = int(np.flatnonzero(np.abs(dots) > TOL * scale)[0])
        units.append(n * np.sign(dots[first]))
        keys.append(first)
    order = np.argsort(keys, kind="stable")
    N = np.array(units)[order]
    return N / np.sum(np.abs(N @ G), axis=1)[:, None] / axes[None, :]


def _distinct(points, tol):
    """The points (k, 3) without repeats: the first of each group within ``tol`` (max norm)."""
    keep = []
    for i, p in enumerate(points):
        if all(np.max(np.abs(points[j] - p)) > tol for j in keep):
            keep.append(i)
    return points[keep]


def symmetric_polytope(rows, G=None):
    """Vertices and cyclically ordered facets of ``{y : |rows y| <= 1}`` (3-D, bounded).

    Parameters
    ----------
    rows : ndarray, shape (h, 3)
    G : ndarray, shape (3, 3), optional
        For a parallelepiped ``G = rows^-1``: vertices ``G`` times :data:`CUBE_VERTICES`, in that order.

    Returns
    -------
    vertices : ndarray, shape (k, 3)
        The cube's images when ``G`` is given, else by enumeration of facet triples (each vertex
        lies on three independent facets), repeats merged.
    faces : tuple of ndarray of int
        For each facet of ``[rows; -rows]`` the indices of its vertices, counter-clockwise seen
        from outside.
    """
    rows = np.asarray(rows, float)
    s = 1.0 / np.abs(rows).max(axis=0)                  # per-axis scaling: every column's max is 1
    R = rows * s
    if G is not None:
        X = CUBE_VERTICES @ np.asarray(G, float).T
        Y = X / s
    else:
        Y = _enumerate_vertices(R)
        X = Y * s
    A = np.vstack([R, -R])
    faces = []
    for a in A:
        on = np.flatnonzero(np.abs(Y @ a - 1.0) <= 100 * TOL)
        faces.append(_cyclic(Y[on], a, on))
    return X, tuple(faces)


def _enumerate_vertices(R):
    """Vertices of ``{y : |R y| <= 1}``, shape (k, 3), for a well-scaled ``R`` (h, 3)."""
    cand = []
    norms = np.linalg.norm(R, axis=1)
    for tri in itertools.combinations(range(len(R)), 3):
        Mt = R[list(tri)]
        if abs(np.linalg.det(Mt)) <= TOL * np.prod(norms[list(tri)]):
            continue                                     # three facets without a common point
        cand.append(np.linalg.solve(Mt, CUBE_VERTICES.T).T)
    cand = np.vstack(cand)
    cand = cand[np.max(np.abs(cand @ R.T), axis=1) <= 1.0 + 10 * TOL]
    return _distinct(cand, 100 * TOL * np.abs(cand).max())


def _cyclic(points, normal, index):
    """``index`` sorted counter-clockwise around ``normal`` by the angle of ``points`` (k, 3) about their centroid."""
    if len(points) < 3:
        return np.asarray(index, int)
    n = normal / np.linalg.norm(normal)
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    d = points - points.mean(axis=0)
    return np.asarray(index, int)[np.argsort(np.arctan2(d @ e2, d @ e1))]


def polygon_vertices(A2, b):
    """Vertices of the bounded polygon ``{p : A2 p <= b}`` (A2 of shape (m, 2)), shape (k, 2)."""
    pts = []
    for i, j in itertools.combinations(range(len(b)), 2):
        Mt = A2[[i, j]]
        det = Mt[0, 0] * Mt[1, 1] - Mt[0, 1] * Mt[1, 0]
        if abs(det) <= TOL * np.abs(Mt).max() ** 2:
            continue
        pts.append(np.linalg.solve(Mt, b[[i, j]]))
    pts = np.array(pts)
    norms = np.hypot(A2[:, 0], A2[:, 1])
    slack = (pts @ A2.T - b) / norms
    # tolerance on the polygon's own scale (its facets' distances), not on the farthest intersection
    # of two nearly parallel lines, which would let an outside point in
    size = max(float(np.max(np.abs(b) / norms)), 1e-300)
    return pts[np.max(slack, axis=1) <= 1e3 * TOL * size]


__all__ = ["CUBE_VERTICES", "TOL", "polygon_vertices", "symmetric_polytope", "zonotope_rows"]
