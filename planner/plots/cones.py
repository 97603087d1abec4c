"""Figures of the cones and of motions inside them (Figures 7-15 of the paper, for any N wheels).

Each cone is a convex polytope in a 3-D body-frame velocity or acceleration space
(:class:`~planner.cones.cones.LinearCone`: its ``vertices``, ``faces`` and, when it is the image of the
box of actuator limits, the map ``G`` of shape (3, N)):

* three wheels (``G`` of shape (3, 3)): the actuator cube ``|c_i| <= 1`` and its image, a
  parallelepiped, side by side, as in the paper;
* N > 3 wheels: the polytope alone with its faces -- the image of the N-dimensional box of
  actuator limits (a zonotope: the dynamics and no-slip cones), or the intersection of 2N
  half-spaces ``|w_i| <= u`` (the velocity cone, which has no ``G`` then).

Every ``plot_*`` function returns a :class:`matplotlib.figure.Figure` (object-oriented API, no
``pyplot``); :func:`write_cone_plots` saves them.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from planner.cones.cones import LinearCone, dynamics_cone, no_slip_cone, velocity_cone
from planner.plots.common import (
    as_motions,
    body_quantities,
    closed,
    cone_section,
    hull_2d,
    motion_color,
    plane_section,
    polytope_edges,
    samples_of,
    save,
)
from planner.robot.model import Robot

#: The 8 vertices of the unit cube ``[-1, 1]^3`` (the three-wheel actuator cube).
CUBE_VERTICES = np.array(list(itertools.product([-1.0, 1.0], repeat=3)))

#: The 12 edges of the cube, as index pairs into ``CUBE_VERTICES`` (vertices differing in one coordinate).
CUBE_EDGES = tuple((i, j) for i in range(8) for j in range(i + 1, 8)
                   if int(np.sum(CUBE_VERTICES[i] != CUBE_VERTICES[j])) == 1)

#: The 6 faces of the cube, each as 4 indices into ``CUBE_VERTICES`` in cyclic order.
CUBE_FACES = tuple(
    tuple(int(np.flatnonzero((CUBE_VERTICES[:, k] == s)
                             & (CUBE_VERTICES[:, (k + 1) % 3] == a) & (CUBE_VERTICES[:, (k + 2) % 3] == b))[0])
          for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)))
    for k in range(3) for s in (-1.0, 1.0))

_VEL = (r"$\dot{x}_m$ [m/s]", r"$\dot{y}_m$ [m/s]", r"$\dot{\phi}$ [rad/s]")
_ACC = (r"$\ddot{x}_m$ [m/s$^2$]", r"$\ddot{y}_m$ [m/s$^2$]", r"$\ddot{\phi}$ [rad/s$^2$]")

#: What each cone is called and drawn with: title, paper figures, axis labels, units, actuator
#: space, actuator symbol (``{i}``: the wheel) and unit, limit symbol (``{n}``: the wheel count).
_CONE_INFO = {
    "velocity": dict(title="Velocity Cone", figures="Figures 7-10", axes=_VEL, unit="m/s",
                     rot_unit="rad/s", trans=r"$|v|$", rot=r"$\dot{\phi}$",
                     cube_title="wheel angular velocity space", cube_symbol="w_{{{i}}}",
                     cube_unit="rad/s", limit="u"),
    "dynamics": dict(title="Dynamics Acceleration Cone (zero wheel speed)", figures="Figures 11-13",
                     axes=_ACC, unit="m/s$^2$", rot_unit="rad/s$^2$", trans=r"$|a|$", rot=r"$\ddot{\phi}$",
                     cube_title="input voltage space", cube_symbol="E_{{{i}}}", cube_unit="V", limit="e"),
    "no_slip": dict(title="No-Slip Acceleration Cone", figures="Figures 14-15", axes=_ACC,
                    unit="m/s$^2$", rot_unit="rad/s$^2$", trans=r"$|a|$", rot=r"$\ddot{\phi}$",
                    cube_title="traction force space", cube_symbol="T_{{{i}}}", cube_unit="N",
                    limit=r"\mu m g/{n}"),
}


# ------------------------------------------------------------------------------ geometry


def _info(cone: LinearCone) -> dict:
    try:
        return _CONE_INFO[cone.name]
    except KeyError:
        raise ValueError(f"unknown cone {cone.name!r}; expected one of {sorted(_CONE_INFO)}") from None


def _has_cube(cone: LinearCone) -> bool:
    """True when the cone is the image of a 3-D actuator cube (``G`` of shape (3, 3))."""
    return cone.G is not None and np.shape(cone.G) == (3, 3)


def actuator_count(cone: LinearCone) -> int:
    """Number of actuators ``N`` behind a cone: columns of ``G``, else half the rows of ``A``."""
    return int(np.shape(cone.G)[1]) if cone.G is not None else len(cone.b) // 2


def cube_scale(robot: Robot, cone: LinearCone) -> float:
    """The physical size of one half-width of the cone's actuator box.

    Parameters
    ----------
    robot : Robot
        The robot the cone was made from (kept for the signature; the cone knows its limit).
    cone : LinearCone
        Made by :func:`~planner.cones.cones.velocity_cone`, :func:`~planner.cones.cones.dynamics_cone` or
        :func:`~planner.cones.cones.no_slip_cone` (possibly :meth:`~planner.cones.cones.LinearCone.scaled`).

    Returns
    -------
    float
        The limit of one actuator: the wheel speed limit ``u`` [rad/s], the voltage limit ``e``
        [V] or the traction limit ``mu m g / N`` [N] (times the cone's scale factor).
    """
    return float(cone.actuator_limit)


def _section_label(k: int, where: str) -> str:
    """Legend text of the zero-rotation section with ``k`` corners (the paper's inner hexagon for k = 6)."""
    return f"inner hexagon ({where})" if k == 6 else f"section at {where} ({k} corners)"


def _describe(cone: LinearCone, info: dict) -> str:
    """What the polytope is, for a title."""
    n = actuator_count(cone)
    sym = info["cube_symbol"].format(i="i")
    limit = info["limit"].format(n=n)
    if _has_cube(cone):
        return f"the linear map from the {info['cube_title']} ({info['figures']})"
    if cone.G is None:
        return f"the intersection of the {2 * n} half-spaces $|{sym}| \\leq {limit}$ ({n} wheels)"
    return (f"the image of the {n}-dimensional box $|{sym}| \\leq {limit}$ of the {info['cube_title']} "
            f"(a zonotope; {n} wheels)")


# ------------------------------------------------------------------------- 3-D figure


def _draw_polytope_3d(ax, vertices, faces, color):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    polys = [vertices[[int(i) for i in f]] for f in faces]
    coll = Poly3DCollection(polys, facecolor=color, alpha=0.08, edgecolor="none")
    coll.set_gid("faces")
    ax.add_collection3d(coll)
    for k, (i, j) in enumerate(polytope_edges(faces)):
        (line,) = ax.plot(*vertices[[i, j]].T, color=color, lw=1.2, label="edges" if k == 0 else None)
        line.set_gid("edge")
    (pts,) = ax.plot(*vertices.T, "o", color=color, ms=4, label="vertices")
    pts.set_gid("vertices")


def _point_3d(ax, p, name, color):
    (mk,) = ax.plot([p[0]], [p[1]], [p[2]], "o", color=color, ms=7, mec="k", label=name)
    mk.set_gid(name)
    ax.text(p[0], p[1], p[2], f"  {name}", color="k", fontsize=10, fontweight="bold")


def _cube_axes(ax, cone: LinearCone, info: dict, scale: float):
    """The three-wheel actuator cube in physical units, the plane mapping to zero rotation, D and P."""
    cube = CUBE_VERTICES * scale
    _draw_polytope_3d(ax, cube, CUBE_FACES, "0.35")
    G = np.asarray(cone.G, float)
    plane = plane_section(cube, CUBE_EDGES, G[2] / scale, -cone.offset[2])
    if len(plane) >= 3:
        (h,) = ax.plot(*closed(plane).T, color="tab:blue", lw=2, label="maps to zero rotation")
        h.set_gid("hexagon")
    G_inv = np.linalg.inv(G)
    _point_3d(ax, G_inv @ (cone.P_prime - cone.offset) * scale, "P", "tab:red")
    _point_3d(ax, G_inv @ (cone.D_prime - cone.offset) * scale, "D", "tab:green")
    u = info["cube_unit"]
    for k in range(3):
        getattr(ax, "set_" + "xyz"[k] + "label")(f"${info['cube_symbol'].format(i=k + 1)}$ [{u}]")
    ax.set_title(f"{info['cube_title'].capitalize()}: $|{info['cube_symbol'].format(i='i')}| \\leq "
                 f"{info['limit'].format(n=3)}$ = {scale:.4g} {u}")
    ax.legend(loc="upper left", fontsize=8)


def _polytope_axes(ax, cone: LinearCone, info: dict):
    """The polytope with its faces, its zero-rotation section, the rotation-invariant cone, D' and P'."""
    faces = cone.faces
    _draw_polytope_3d(ax, cone.vertices, faces, "k")
    section = cone_section(cone, 0.0, polytope_edges(faces))
    if len(section) >= 3:
        (h,) = ax.plot(*closed(section).T, color="tab:blue", lw=2,
                       label=_section_label(len(section), "zero rotation"))
        h.set_gid("hexagon")
    inv = cone.invariant
    theta = np.linspace(0.0, 2.0 * np.pi, 73)
    (c,) = ax.plot(inv.radius * np.cos(theta), inv.radius * np.sin(theta), 0 * theta, color="tab:red", lw=1.5,
                   label="rotation-invariant cone")
    c.set_gid("invariant")
    for a in np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False):
        x, y = inv.radius * np.cos(a), inv.radius * np.sin(a)
        for z in (inv.apex, -inv.apex):
            ax.plot([x, 0.0], [y, 0.0], [0.0, z], color="tab:red", lw=0.6, alpha=0.6)
    _point_3d(ax, cone.P_prime, "P'", "tab:red")
    _point_3d(ax, cone.D_prime, "D'", "tab:green")
    for k in range(3):
        getattr(ax, "set_" + "xyz"[k] + "label")(info["axes"][k])
    ax.set_title(f"{info['title']}: D' = {cone.translational_max:.4g} {info['unit']}, "
                 f"P' = {cone.rotational_max:.4g} {info['rot_unit']}")
    ax.legend(loc="upper left", fontsize=8)


def plot_cone_3d(cone: LinearCone, robot: Robot) -> Figure:
    """The cone's polytope in 3-D, with the actuator cube it is the image of for three wheels.

    Three wheels (``cone.G`` of shape (3, 3); Figures 7, 9, 11, 12, 14): left, the cube
    ``|c_i| <= 1`` in physical units (wheel speeds [rad/s], voltages [V] or traction forces [N])
    with the plane that maps to zero rotation and the points ``P``, ``D`` whose images are ``P'``
    and ``D'``; right, the polytope ``G c + offset``. Otherwise (N > 3, or no ``G``) the polytope
    alone, and the title says what it is: the image of an N-dimensional box or the intersection of
    2N half-spaces. The polytope is drawn with its faces, edges and vertices, its zero-rotation
    section (the inner hexagon for three wheels), the rotation-invariant double cone, ``D'`` and
    ``P'``.

    Parameters
    ----------
    cone : LinearCone
    robot : Robot
        The robot the cone was made from.

    Returns
    -------
    Figure
        Two 3-D axes (cube, polytope) or one (polytope). The vertices are the line with gid
        ``"vertices"``, each edge a line with gid ``"edge"``, the faces a collection with gid
        ``"faces"``; ``D'`` and ``P'`` the markers with gids ``"D'"`` and ``"P'"``.
    """
    info = _info(cone)
    cube = _has_cube(cone)
    fig = Figure(figsize=(12.5, 5.6) if cube else (7.5, 6.5), layout="constrained")
    fig.suptitle(f"{info['title']}: {_describe(cone, info)}" if cube else f"{info['title']}:\n{_describe(cone, info)}")
    if cube:
        _cube_axes(fig.add_subplot(1, 2, 1, projection="3d"), cone, info, cube_scale(robot, cone))
    _polytope_axes(fig.add_subplot(1, 2, 2, projection="3d") if cube else fig.add_subplot(1, 1, 1, projection="3d"),
                   cone, info)
    return fig


# ------------------------------------------------------------------------ 2-D views


def _annotate(ax, name, xy, offset=(8, 8)):
    a = ax.annotate(name, xy=(float(xy[0]), float(xy[1])), xytext=offset, textcoords="offset points",
                    fontsize=11, fontweight="bold", arrowprops=dict(arrowstyle="-", color="0.3", lw=0.8))
    a.set_gid(name)
    ax.plot([xy[0]], [xy[1]], "o", color="k", ms=5, zorder=5)
    return a


def _section_levels(z, most: int = 6) -> list:
    """Rotational levels of the vertices other than the extremes and zero (at most ``most``, evenly picked)."""
    levels = sorted({round(float(v), 9) for v in z} - {round(float(z.max()), 9), round(float(z.min()), 9), 0.0})
    if len(levels) > most:
        levels = [levels[int(k)] for k in np.round(np.linspace(0, len(levels) - 1, most))]
    return levels


def _top_view(ax, cone: LinearCone, info: dict, edges: bool = True):
    V = cone.vertices
    E = polytope_edges(cone.faces)
    if edges:
        for i, j in E:
            ax.plot(V[[i, j], 0], V[[i, j], 1], color="0.75", lw=0.7, zorder=1)
    outline = closed(hull_2d(V[:, :2]))
    (o,) = ax.plot(outline[:, 0], outline[:, 1], color="k", lw=1.6, label="polytope (all rotations)")
    o.set_gid("outline")
    levels = _section_levels(V[:, 2])
    for k, z in enumerate(levels):
        sec = plane_section(V, E, [0.0, 0.0, 1.0], z)
        if len(sec) >= 3:
            text = ", ".join(f"{m:.3g}" for m in sorted({abs(v) for v in levels}))
            ax.plot(*closed(sec)[:, :2].T, ls="--", color="0.45", lw=1,
                    label=f"sections at {info['rot']} = $\\pm${text} {info['rot_unit']}" if k == 0 else None)
    section = plane_section(V, E, [0.0, 0.0, 1.0], 0.0)
    if len(section) >= 3:
        ax.fill(section[:, 0], section[:, 1], color="tab:blue", alpha=0.15)
        (hl,) = ax.plot(*closed(section)[:, :2].T, color="tab:blue", lw=1.8,
                        label=_section_label(len(section), f"{info['rot']} = 0"))
        hl.set_gid("hexagon")
    theta = np.linspace(0.0, 2.0 * np.pi, 181)
    r = cone.invariant.radius
    (c,) = ax.plot(r * np.cos(theta), r * np.sin(theta), color="tab:red", lw=1.5,
                   label=f"rotation-invariant cone, radius D' = {r:.4g} {info['unit']}")
    c.set_gid("invariant")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(info["axes"][0])
    ax.set_ylabel(info["axes"][1])
    ax.grid(alpha=0.3)


def side_direction(cone: LinearCone) -> np.ndarray:
    """Unit translation direction (2,) of the side views: towards ``D'`` (``+y_m`` for three wheels)."""
    d = np.asarray(cone.D_prime[:2], float)
    return d / np.linalg.norm(d)


def _side_labels(cone: LinearCone, info: dict):
    """Horizontal-axis label and what the side view looks along."""
    u = side_direction(cone)
    if np.allclose(u, [0.0, 1.0], atol=1e-9):
        return info["axes"][1], info["axes"][0].split(" ")[0]
    theta = np.degrees(np.arctan2(u[1], u[0]))
    return (f"translation towards D' ({theta:.0f} deg from $x_m$) [{info['unit']}]",
            f"the horizontal at {theta - 90:.0f} deg")


def _side_view(ax, cone: LinearCone, info: dict, edges: bool = True, half: bool = False):
    """Projection on the plane of the rotational axis and the direction of D' (:func:`side_direction`).

    ``half``: magnitude >= 0 only, without the outline.
    """
    V = cone.vertices
    P = np.column_stack([V[:, :2] @ side_direction(cone), V[:, 2]])
    if edges:
        for i, j in polytope_edges(cone.faces):
            ax.plot(P[[i, j], 0], P[[i, j], 1], color="0.75", lw=0.7, zorder=1)
    if not half:
        outline = closed(hull_2d(P))
        (o,) = ax.plot(outline[:, 0], outline[:, 1], color="k", lw=1.6, label="polytope (all rotations)")
        o.set_gid("outline")
    inv = cone.invariant
    d, p = inv.radius, inv.apex
    ll = cone.limit_line()
    xs, ys = ([0, d, 0], [p, 0, -p]) if half else ([0, d, 0, -d, 0], [p, 0, -p, 0, p])
    (c,) = ax.plot(xs, ys, color="tab:red", lw=1.5,
                   label=f"rotation-invariant cone: {info['rot']} + {ll['slope']:.4g} {info['trans']}"
                         f" = {ll['intercept']:.4g}")
    c.set_gid("invariant")
    ax.margins(0.08)
    ax.set_xlabel(_side_labels(cone, info)[0])
    ax.set_ylabel(info["axes"][2])
    ax.grid(alpha=0.3)


def _side_point(cone: LinearCone, x) -> tuple:
    """A 3-D point in the coordinates of the side view."""
    return float(np.asarray(x[:2]) @ side_direction(cone)), float(x[2])


def plot_cone_views(cone: LinearCone) -> Figure:
    """Top and side views of a cone's polytope (Figures 8, 10, 13, 15 for three wheels).

    Top view (looking down the rotational axis): the polytope's outline, its zero-rotation
    section (the inner hexagon for three wheels), the (dashed) sections through other vertices
    and the rotation-invariant circle of radius ``D'``. Side view (the plane of the rotational
    axis and the direction of ``D'``: the ``y_m``-rotation plane for three wheels): the outline
    and the rotation-invariant cone, the line ``P'D'`` of (25)/(29). ``D'`` and ``P'`` are
    annotated.

    Parameters
    ----------
    cone : LinearCone

    Returns
    -------
    Figure
        Two axes; the annotations with gids ``"D'"`` and ``"P'"`` are at the points' coordinates in
        each view (``(|D'|, 0)`` and ``(0, |P'|)`` in the side view).
    """
    info = _info(cone)
    fig = Figure(figsize=(12.5, 5.6), layout="constrained")
    what = info["figures"] if _has_cube(cone) else f"{actuator_count(cone)} wheels"
    fig.suptitle(f"{info['title']}: top and side views ({what})")
    ax = fig.add_subplot(1, 2, 1)
    _top_view(ax, cone, info)
    _annotate(ax, "D'", cone.D_prime[:2])
    ax.set_title(f"Top view (along {info['rot']})")
    ax.legend(loc="upper left", fontsize=8, bbox_to_anchor=(0.0, -0.12), ncol=2)
    ax = fig.add_subplot(1, 2, 2)
    _side_view(ax, cone, info)
    _annotate(ax, "D'", _side_point(cone, cone.D_prime))
    _annotate(ax, "P'", _side_point(cone, cone.P_prime))
    ax.set_title(f"Side view (along {_side_labels(cone, info)[1]})")
    ax.legend(loc="upper left", fontsize=8, bbox_to_anchor=(0.0, -0.12))
    return fig


# ----------------------------------------------------------------- motions in the cones


def _outer_envelope(cone: LinearCone, n: int = 81):
    """Largest translational magnitude at each rotational level (reachable at *some* heading).

    Over the polytope's whole rotational extent (beyond ``P'`` when its top is a face, N > 3).
    """
    edges = polytope_edges(cone.faces)
    z = np.linspace(cone.vertices[:, 2].min(), cone.vertices[:, 2].max(), n)
    r = []
    for zi in z:
        sec = cone_section(cone, zi, edges)
        r.append(np.hypot(sec[:, 0], sec[:, 1]).max() if len(sec) else 0.0)
    return np.array(r), z


def _cone_panels(axes_row, cone: LinearCone, what: str):
    """Top view and translation-against-rotation view of one cone (a row of plot_motion_in_cones)."""
    info = _info(cone)
    top, side = axes_row
    _top_view(top, cone, info, edges=False)
    _side_view(side, cone, info, edges=False, half=True)
    side.set_xlabel(f"translational {info['trans']} = "
                    f"$|(${info['axes'][0].split(' ')[0]}, {info['axes'][1].split(' ')[0]}$)|$ [{info['unit']}]")
    r_out, z_out = _outer_envelope(cone)
    side.plot(r_out, z_out, color="k", ls="--", lw=1.2, label="polytope's outer edge: reachable at some headings only")
    side.set_xlim(0.0, 1.08 * r_out.max())
    _annotate(top, "D'", cone.D_prime[:2])
    _annotate(side, "D'", _side_point(cone, cone.D_prime))
    _annotate(side, "P'", _side_point(cone, cone.P_prime))
    top.set_title(f"{info['title']}: body-frame {what}, top view")
    side.set_title(f"{info['title']}: translation against rotation")


def plot_motion_in_cones(robot: Robot, motions, n: int = 801, active: float = 0.99) -> Figure:
    """Motions' body-frame velocities in the Velocity Cone and accelerations in the No-Slip Cone.

    Top row: ``v_body = (xdot_m, ydot_m, phidot)`` against the Velocity Cone; bottom row:
    ``R^T a_world = (xddot_m, yddot_m, phiddot)`` against the No-Slip Cone. Left: top view
    (body-frame x-y); right: translational magnitude against the rotational component, with the
    rotation-invariant cone (the paper's planning limit) and the outer envelope reachable only at
    some headings. Samples where a wheel speed or a traction force is at ``active`` or more of its
    limit (:meth:`~planner.cones.cones.LinearCone.ratio`) are marked, so the active limit can be read
    off along the motion.

    Parameters
    ----------
    robot : Robot
    motions : dict of str to motion, or a motion, or a list of motions
        Anything with ``duration_s`` and ``sample(t)``.
    n : int
        Samples per motion (a PlanResult uses its own check grid).
    active : float
        Fraction of a limit from which a sample is marked as *at the limit*.

    Returns
    -------
    Figure
        Four axes (velocity top/side, no-slip top/side); each motion's curve carries the gid
        ``"motion:<label>"`` and the marked samples ``"active:<label>"``.
    """
    motions = as_motions(motions)
    cones = (velocity_cone(robot), no_slip_cone(robot))
    fig = Figure(figsize=(12.5, 10.5), layout="constrained")
    fig.suptitle("Motions inside the Velocity Cone (top) and the No-Slip Acceleration Cone (bottom), body frame"
                 + ("" if robot.wheel_count == 3 else f"; {robot.wheel_count} wheels"))
    axes = fig.subplots(2, 2)
    for row, cone in enumerate(cones):
        _cone_panels(axes[row], cone, "velocity" if row == 0 else "acceleration")
    for k, (label, m) in enumerate(motions.items()):
        color = motion_color(k)
        v_body, _, a_body = body_quantities(samples_of(m, n))
        for row, (cone, x) in enumerate(zip(cones, (v_body, a_body), strict=True)):
            hit = cone.ratio(x) >= active
            mag = np.hypot(x[:, 0], x[:, 1])
            (ln,) = axes[row, 0].plot(x[:, 0], x[:, 1], color=color, lw=2, label=label)
            ln.set_gid(f"motion:{label}")
            (ls,) = axes[row, 1].plot(mag, x[:, 2], color=color, lw=2, label=label)
            ls.set_gid(f"motion:{label}")
            what = "wheel speed" if row == 0 else "traction"
            for ax, xs, ys in ((axes[row, 0], x[hit, 0], x[hit, 1]), (axes[row, 1], mag[hit], x[hit, 2])):
                (mk,) = ax.plot(xs, ys, "x", color=color, ms=6, mew=1.5,
                                label=f"{label}: {what} $\\geq$ {100 * active:.0f} % of limit" if hit.any() else None)
                mk.set_gid(f"active:{label}")
    for ax in axes.ravel():
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.12), ncol=2)
    return fig


# ------------------------------------------------------------------------------ writer


def write_cone_plots(robot: Robot, directory) -> list[Path]:
    """Write the three cones' figures as PNG files (``omniplan cones MODEL --plot DIR``).

    Parameters
    ----------
    robot : Robot
    directory : str or Path
        Created when missing.

    Returns
    -------
    list of Path
        ``{velocity,dynamics,no_slip}_cone_3d.png`` (cube and polytope, or the polytope) and
        ``{velocity,dynamics,no_slip}_cone_views.png`` (top and side views).
    """
    directory = Path(directory)
    out = []
    for cone in (velocity_cone(robot), dynamics_cone(robot), no_slip_cone(robot)):
        out.append(save(plot_cone_3d(cone, robot), directory / f"{cone.name}_cone_3d.png"))
        out.append(save(plot_cone_views(cone), directory / f"{cone.name}_cone_views.png"))
    return out
