"""Figures of the cones, of motions inside them and of planner results (matplotlib).

Every ``plot_*`` function builds and returns a :class:`matplotlib.figure.Figure` with the
object-oriented API (no ``pyplot``, so no GUI backend is needed); the ``write_*`` functions
save them as PNG files. Nothing here solves anything: the functions take robots, cones and
motions made elsewhere.

A *motion* is anything with ``duration_s`` and ``sample(t) -> Samples`` (the cubic and trapezoid
baselines, a :class:`~planner.result.PlanResult`). A *PlanResult* additionally carries the
re-simulated states, voltages and traction forces, drawn by :func:`plot_actuators`.

The figures follow the paper (Wu, Williams & Lew 2006):

* :func:`plot_cone_3d` -- the actuator cube and its image polytope (Figures 7, 9, 11, 12, 14);
* :func:`plot_cone_views` -- top and side views of a polytope (Figures 8, 10, 13, 15);
* :func:`plot_motion_in_cones` -- a motion's body-frame velocity and acceleration inside the
  Velocity and No-Slip cones;
* :func:`plot_paths` -- paths in the plane with the robot's outline (Figure 16);
* :func:`plot_speed_accel` -- speed and acceleration norms against time (Figure 17);
* :func:`plot_actuators` -- voltages, traction forces and wheel speeds against their limits;
* :func:`animate_motions` -- a GIF of the motions;
* :func:`plot_bench` -- optimal against cubic durations of a benchmark.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from .baselines import Limits, Samples
from .check import body_quantities
from .cones import CUBE_VERTICES, LinearCone, dynamics_cone, no_slip_cone, velocity_cone
from .model import Robot, rotation

__all__ = [
    "CUBE_EDGES", "actuator_histories", "animate_motions", "cone_section", "cube_scale",
    "plot_actuators", "plot_bench", "plot_cone_3d", "plot_cone_views", "plot_motion_in_cones",
    "plot_paths", "plot_speed_accel", "wheel_positions", "write_bench_plot", "write_cone_plots",
    "write_solution_plots",
]

#: The 12 edges of the cube, as index pairs into ``CUBE_VERTICES`` (vertices differing in one coordinate).
CUBE_EDGES = tuple((i, j) for i in range(8) for j in range(i + 1, 8)
                   if int(np.sum(CUBE_VERTICES[i] != CUBE_VERTICES[j])) == 1)

#: The 6 faces of the cube, each as 4 indices into ``CUBE_VERTICES`` in cyclic order.
CUBE_FACES = tuple(
    tuple(int(np.flatnonzero((CUBE_VERTICES[:, k] == s)
                             & (CUBE_VERTICES[:, (k + 1) % 3] == a) & (CUBE_VERTICES[:, (k + 2) % 3] == b))[0])
          for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)))
    for k in range(3) for s in (-1.0, 1.0))

_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink")
_WHEEL_COLORS = ("tab:blue", "tab:orange", "tab:green")

_VEL = (r"$\dot{x}_m$ [m/s]", r"$\dot{y}_m$ [m/s]", r"$\dot{\phi}$ [rad/s]")
_ACC = (r"$\ddot{x}_m$ [m/s$^2$]", r"$\ddot{y}_m$ [m/s$^2$]", r"$\ddot{\phi}$ [rad/s$^2$]")

#: What each cone is called and drawn with: title, paper figures, axis labels, translational unit,
#: cube title, cube axis symbol and unit, cube limit symbol.
_CONE_INFO = {
    "velocity": dict(title="Velocity Cone", figures="Figures 7-10", axes=_VEL, unit="m/s",
                     rot_unit="rad/s", trans=r"$|v|$", rot=r"$\dot{\phi}$",
                     cube_title="wheel angular velocity space", cube_symbol=r"\dot{{q}}_{{L{i}}}",
                     cube_unit="rad/s", limit="u"),
    "dynamics": dict(title="Dynamics Acceleration Cone (zero wheel speed)", figures="Figures 11-13",
                     axes=_ACC, unit="m/s$^2$", rot_unit="rad/s$^2$", trans=r"$|a|$", rot=r"$\ddot{\phi}$",
                     cube_title="input voltage space", cube_symbol="E_{i}", cube_unit="V", limit="e"),
    "no_slip": dict(title="No-Slip Acceleration Cone", figures="Figures 14-15", axes=_ACC,
                    unit="m/s$^2$", rot_unit="rad/s$^2$", trans=r"$|a|$", rot=r"$\ddot{\phi}$",
                    cube_title="traction force space", cube_symbol="T_{i}", cube_unit="N",
                    limit=r"\mu m g/3"),
}


# ------------------------------------------------------------------------------ helpers


def _info(cone: LinearCone) -> dict:
    try:
        return _CONE_INFO[cone.name]
    except KeyError:
        raise ValueError(f"unknown cone {cone.name!r}; expected one of {sorted(_CONE_INFO)}") from None


def cube_scale(robot: Robot, cone: LinearCone) -> float:
    """The physical size of one half-width of the cone's cube.

    Parameters
    ----------
    robot : Robot
    cone : LinearCone
        Made from ``robot`` by :func:`~planner.cones.velocity_cone`, :func:`~planner.cones.dynamics_cone`
        or :func:`~planner.cones.no_slip_cone` (possibly :meth:`~planner.cones.LinearCone.scaled`).

    Returns
    -------
    float
        The wheel speed limit ``u`` [rad/s], the voltage limit ``e`` [V] or the traction limit
        ``mu m g / 3`` [N] (times the cone's scale factor).
    """
    reference = {"velocity": velocity_cone, "dynamics": dynamics_cone, "no_slip": no_slip_cone}[cone.name](robot)
    nominal = {"velocity": robot.wheel_speed_limit_rad_s, "dynamics": robot.voltage_max_V,
               "no_slip": robot.traction_limit_N}[cone.name]
    return float(nominal * np.linalg.norm(cone.G) / np.linalg.norm(reference.G))


def _plane_section(vertices, normal, level):
    """Polygon where the plane ``normal . x = level`` cuts the hull of a cube's image.

    Returns the points in cyclic order, shape (k, 3) (k = 0 when the plane misses it).
    """
    vertices = np.asarray(vertices, float)
    normal = np.asarray(normal, float)
    h = vertices @ normal - level
    scale = max(np.abs(vertices).max(), 1e-300)
    pts = []
    for i, j in CUBE_EDGES:
        hi, hj = h[i], h[j]
        if abs(hi) <= 1e-12 * scale * np.linalg.norm(normal):
            pts.append(vertices[i])
        if hi * hj < 0:
            pts.append(vertices[i] + hi / (hi - hj) * (vertices[j] - vertices[i]))
    if not pts:
        return np.zeros((0, 3))
    pts = np.array(pts)
    # de-duplicate (a vertex on the plane is found once per edge)
    keep = []
    for p in pts:
        if all(np.linalg.norm(p - q) > 1e-9 * scale for q in keep):
            keep.append(p)
    pts = np.array(keep)
    if len(pts) < 3:
        return pts
    n = normal / np.linalg.norm(normal)
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    c = pts.mean(axis=0)
    ang = np.arctan2((pts - c) @ e2, (pts - c) @ e1)
    return pts[np.argsort(ang)]


def cone_section(cone: LinearCone, rotational: float = 0.0) -> np.ndarray:
    """Cross-section of the polytope at a rotational value (the inner hexagon at 0).

    Parameters
    ----------
    cone : LinearCone
    rotational : float
        The third coordinate [rad/s or rad/s^2] of the cutting plane.

    Returns
    -------
    ndarray, shape (k, 3)
        The section's vertices in angular order (k = 6 for the hexagon at 0).
    """
    return _plane_section(cone.vertices, [0.0, 0.0, 1.0], rotational)


def _hull_2d(points):
    """Convex hull of 2-D points in counter-clockwise order (monotone chain)."""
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


def _closed(points):
    points = np.asarray(points, float)
    return np.vstack([points, points[:1]]) if len(points) else points


def _as_motions(motions) -> dict:
    """``{label: motion}`` from a dict, a list or a single motion."""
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


def _is_plan(motion) -> bool:
    """True for planner results (they carry re-simulated states, voltages and traction)."""
    return all(hasattr(motion, a) for a in ("states", "t_s", "voltages_V", "times_s", "traction_N"))


def _samples(motion, n: int = 801) -> Samples:
    """Dense samples of a motion: a plan's own check grid, else ``n`` evenly spaced times."""
    if _is_plan(motion):
        return motion.samples()
    return motion.sample(np.linspace(0.0, float(motion.duration_s), n))


def _robot_of(robot, motions: dict):
    if robot is not None:
        return robot
    for m in motions.values():
        if getattr(m, "robot", None) is not None:
            return m.robot
    return None


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", str(text).lower()).strip("_") or "motion"


def wheel_positions(robot: Robot) -> np.ndarray:
    """Wheel contact points in the body frame [m], shape (3, 2), in the paper's numbering.

    Wheel ``i`` sits where its traction direction (column ``i`` of ``B``, eq. 1) gives the moment
    arm ``L``: wheel 1 on the ``+x_m`` axis, wheels 2 and 3 at 240 and 120 degrees.
    """
    B = robot.B
    d = B[:2, :].T
    # p x d = L with p perpendicular to d: p = L * (d_y, -d_x)
    return robot.wheel_distance_m * np.column_stack([d[:, 1], -d[:, 0]])


# ------------------------------------------------------------------------- cone figures


def _draw_polytope_3d(ax, vertices, color, faces=True):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if faces:
        polys = [vertices[list(f)] for f in CUBE_FACES]
        ax.add_collection3d(Poly3DCollection(polys, facecolor=color, alpha=0.08, edgecolor="none"))
    for k, (i, j) in enumerate(CUBE_EDGES):
        (line,) = ax.plot(*vertices[[i, j]].T, color=color, lw=1.2, label="edges" if k == 0 else None)
        line.set_gid("edge")
    (pts,) = ax.plot(*vertices.T, "o", color=color, ms=4, label="vertices")
    pts.set_gid("vertices")


def _point_3d(ax, p, name, color):
    (mk,) = ax.plot([p[0]], [p[1]], [p[2]], "o", color=color, ms=7, mec="k", label=name)
    mk.set_gid(name)
    ax.text(p[0], p[1], p[2], f"  {name}", color="k", fontsize=10, fontweight="bold")


def plot_cone_3d(cone: LinearCone, robot: Robot) -> Figure:
    """The actuator cube and the polytope it maps to, in 3-D (Figures 7, 9, 11, 12, 14).

    Left: the cube ``|c_i| <= 1`` in physical units (wheel speeds [rad/s], voltages [V] or
    traction forces [N]) with the zero-rotation plane through it and the points ``P``, ``D``
    whose images are ``P'`` and ``D'``. Right: the polytope ``G c + offset`` with its 8 vertices,
    its inner hexagon (zero rotation), the rotation-invariant double cone and ``D'``, ``P'``.

    Parameters
    ----------
    cone : LinearCone
    robot : Robot
        The robot the cone was made from (for the cube's physical scale).

    Returns
    -------
    Figure
        Two 3-D axes; the polytope's vertices are the line with gid ``"vertices"`` and ``D'``,
        ``P'`` the markers with gids ``"D'"`` and ``"P'"``.
    """
    info = _info(cone)
    scale = cube_scale(robot, cone)
    fig = Figure(figsize=(12.5, 5.6), layout="constrained")
    fig.suptitle(f"{info['title']}: the linear map from the {info['cube_title']} ({info['figures']})")

    # -- the cube
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    cube = CUBE_VERTICES * scale
    _draw_polytope_3d(ax, cube, "0.35")
    plane = _plane_section(cube, cone.G[2] / scale, -cone.offset[2])
    if len(plane) >= 3:
        (h,) = ax.plot(*_closed(plane).T, color="tab:blue", lw=2, label="maps to zero rotation")
        h.set_gid("hexagon")
    _point_3d(ax, cone.cube_coordinates(cone.P_prime) * scale, "P", "tab:red")
    _point_3d(ax, cone.cube_coordinates(cone.D_prime) * scale, "D", "tab:green")
    u = info["cube_unit"]
    ax.set_xlabel(f"${info['cube_symbol'].format(i=1)}$ [{u}]")
    ax.set_ylabel(f"${info['cube_symbol'].format(i=2)}$ [{u}]")
    ax.set_zlabel(f"${info['cube_symbol'].format(i=3)}$ [{u}]")
    ax.set_title(f"{info['cube_title'].capitalize()}: $|{info['cube_symbol'].format(i='i')}| \\leq "
                 f"{info['limit']}$ = {scale:.4g} {u}")
    ax.legend(loc="upper left", fontsize=8)

    # -- the polytope
    ax = fig.add_subplot(1, 2, 2, projection="3d")
    V = cone.vertices
    _draw_polytope_3d(ax, V, "k")
    hexagon = cone_section(cone, 0.0)
    if len(hexagon) >= 3:
        (h,) = ax.plot(*_closed(hexagon).T, color="tab:blue", lw=2, label="inner hexagon (zero rotation)")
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
    return fig


def _annotate(ax, name, xy, offset=(8, 8)):
    a = ax.annotate(name, xy=(float(xy[0]), float(xy[1])), xytext=offset, textcoords="offset points",
                    fontsize=11, fontweight="bold", arrowprops=dict(arrowstyle="-", color="0.3", lw=0.8))
    a.set_gid(name)
    ax.plot([xy[0]], [xy[1]], "o", color="k", ms=5, zorder=5)
    return a


def _top_view(ax, cone: LinearCone, info: dict, edges: bool = True):
    V = cone.vertices
    if edges:
        for i, j in CUBE_EDGES:
            ax.plot(V[[i, j], 0], V[[i, j], 1], color="0.75", lw=0.7, zorder=1)
    outline = _closed(_hull_2d(V[:, :2]))
    (o,) = ax.plot(outline[:, 0], outline[:, 1], color="k", lw=1.6, label="polytope (all rotations)")
    o.set_gid("outline")
    levels = sorted({round(float(z), 9) for z in V[:, 2]} - {round(float(V[:, 2].max()), 9),
                                                             round(float(V[:, 2].min()), 9), 0.0})
    for k, z in enumerate(levels):
        sec = cone_section(cone, z)
        if len(sec) >= 3:
            ax.plot(*_closed(sec)[:, :2].T, ls="--", color="0.45", lw=1,
                    label=f"sections at {info['rot']} = $\\pm${abs(z):.3g} {info['rot_unit']}" if k == 0 else None)
    hexagon = cone_section(cone, 0.0)
    if len(hexagon) >= 3:
        (h,) = ax.fill(hexagon[:, 0], hexagon[:, 1], color="tab:blue", alpha=0.15)
        (hl,) = ax.plot(*_closed(hexagon)[:, :2].T, color="tab:blue", lw=1.8,
                        label=f"inner hexagon ({info['rot']} = 0)")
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


def _side_view(ax, cone: LinearCone, info: dict, edges: bool = True, half: bool = False):
    """Projection on the (y_m, rotation) plane; ``half``: magnitude >= 0 only, without the outline."""
    V = cone.vertices
    if edges:
        for i, j in CUBE_EDGES:
            ax.plot(V[[i, j], 1], V[[i, j], 2], color="0.75", lw=0.7, zorder=1)
    if not half:
        outline = _closed(_hull_2d(V[:, 1:]))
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
    ax.set_xlabel(info["axes"][1])
    ax.set_ylabel(info["axes"][2])
    ax.grid(alpha=0.3)


def plot_cone_views(cone: LinearCone) -> Figure:
    """Top and side views of a cone's polytope (Figures 8, 10, 13, 15).

    Top view (looking down the rotational axis): the polytope's outline, the inner hexagon of
    zero rotation, the (dashed) sections through the other vertices and the rotation-invariant
    circle of radius ``D'``. Side view (the ``y_m``-rotation plane): the outline and the
    rotation-invariant cone, the line ``P'D'`` of (25)/(29). ``D'`` and ``P'`` are annotated.

    Parameters
    ----------
    cone : LinearCone

    Returns
    -------
    Figure
        Two axes; the annotations with gids ``"D'"`` and ``"P'"`` are at the points' coordinates in
        each view.
    """
    info = _info(cone)
    fig = Figure(figsize=(12.5, 5.6), layout="constrained")
    fig.suptitle(f"{info['title']}: top and side views ({info['figures']})")
    ax = fig.add_subplot(1, 2, 1)
    _top_view(ax, cone, info)
    _annotate(ax, "D'", cone.D_prime[:2])
    ax.set_title(f"Top view (along {info['rot']})")
    ax.legend(loc="upper left", fontsize=8, bbox_to_anchor=(0.0, -0.12), ncol=2)
    ax = fig.add_subplot(1, 2, 2)
    _side_view(ax, cone, info)
    _annotate(ax, "D'", cone.D_prime[1:])
    _annotate(ax, "P'", cone.P_prime[1:])
    ax.set_title(f"Side view (along {info['axes'][0].split(' ')[0]})")
    ax.legend(loc="upper left", fontsize=8, bbox_to_anchor=(0.0, -0.12))
    return fig


# ----------------------------------------------------------------- motions in the cones


def _outer_envelope(cone: LinearCone, n: int = 81):
    """Largest translational magnitude at each rotational level (reachable at *some* heading)."""
    z = np.linspace(-cone.rotational_max, cone.rotational_max, n)
    r = []
    for zi in z:
        sec = cone_section(cone, zi)
        r.append(np.hypot(sec[:, 0], sec[:, 1]).max() if len(sec) else 0.0)
    return np.array(r), z


def plot_motion_in_cones(robot: Robot, motions, n: int = 801, active: float = 0.99) -> Figure:
    """Motions' body-frame velocities in the Velocity Cone and accelerations in the No-Slip Cone.

    Top row: ``v_body = (xdot_m, ydot_m, phidot)`` against the Velocity Cone; bottom row:
    ``R^T a_world = (xddot_m, yddot_m, phiddot)`` against the No-Slip Cone. Left: top view
    (body-frame x-y); right: translational magnitude against the rotational component, with the
    rotation-invariant cone (the paper's planning limit) and the outer envelope reachable only at
    some headings. Samples where a wheel speed or a traction force is at ``active`` or more of its
    limit are marked, so the active limit can be read off along the motion.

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
    motions = _as_motions(motions)
    cones = (velocity_cone(robot), no_slip_cone(robot))
    fig = Figure(figsize=(12.5, 10.5), layout="constrained")
    fig.suptitle("Motions inside the Velocity Cone (top) and the No-Slip Acceleration Cone (bottom), body frame")
    axes = fig.subplots(2, 2)
    for row, cone in enumerate(cones):
        info = _info(cone)
        _top_view(axes[row, 0], cone, info, edges=False)
        _side_view(axes[row, 1], cone, info, edges=False, half=True)
        axes[row, 1].set_xlabel(f"translational {info['trans']} = "
                                f"$|(${info['axes'][0].split(' ')[0]}, {info['axes'][1].split(' ')[0]}$)|$"
                                f" [{info['unit']}]")
        r_out, z_out = _outer_envelope(cone)
        axes[row, 1].plot(r_out, z_out, color="k", ls="--", lw=1.2,
                          label="polytope's outer edge: reachable at some headings only")
        axes[row, 1].set_xlim(0.0, 1.08 * r_out.max())
        _annotate(axes[row, 0], "D'", cone.D_prime[:2])
        _annotate(axes[row, 1], "D'", cone.D_prime[1:])
        _annotate(axes[row, 1], "P'", cone.P_prime[1:])
        what = "velocity" if row == 0 else "acceleration"
        axes[row, 0].set_title(f"{info['title']}: body-frame {what}, top view")
        axes[row, 1].set_title(f"{info['title']}: translation against rotation")
    for k, (label, m) in enumerate(motions.items()):
        color = _COLORS[k % len(_COLORS)]
        s = _samples(m, n)
        v_body, _, a_body = body_quantities(robot, s)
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


# --------------------------------------------------------------------- path and profiles


def _draw_robot(ax, robot: Robot, pose, color, outline: str, alpha: float = 0.8):
    x, y, phi = (float(v) for v in pose)
    R = robot.wheel_distance_m + robot.wheel_radius_m
    if outline == "circle":
        patch = Circle((x, y), R, fill=False, ec=color, lw=1.0, alpha=alpha)
    elif outline == "triangle":
        w = wheel_positions(robot) @ rotation(phi)[:2, :2].T + [x, y]
        patch = Polygon(w, closed=True, fill=False, ec=color, lw=1.0, alpha=alpha)
    else:
        raise ValueError(f"outline must be 'circle' or 'triangle', got {outline!r}")
    patch.set_gid("outline")
    ax.add_patch(patch)
    (h,) = ax.plot([x, x + R * math.cos(phi)], [y, y + R * math.sin(phi)], color=color, lw=1.4, alpha=alpha)
    h.set_gid("heading")
    return patch, h


def plot_paths(motions, robot: Robot | None = None, outlines: int = 9, outline: str = "circle",
               problem=None, n: int = 801) -> Figure:
    """Paths in the plane with the robot's outline and heading drawn at intervals (Figure 16).

    Parameters
    ----------
    motions : dict of str to motion, or a motion, or a list of motions
    robot : Robot, optional
        For the outline's size; defaults to ``problem.robot`` or a motion's ``robot``.
    outlines : int
        Number of outlines per motion, evenly spaced in time (first and last included).
    outline : {"circle", "triangle"}
        A circle of radius ``L + r`` or the triangle of the wheels' contact points; a line from the
        centre along ``x_m`` shows the heading ``phi``.
    problem : Problem, optional
        Marks the start and goal and their boundary velocities.
    n : int
        Samples per motion.

    Returns
    -------
    Figure
        One axes; each path is the line with gid ``"path:<label>"``, each outline a patch with gid
        ``"outline"`` and each heading a line with gid ``"heading"``.
    """
    motions = _as_motions(motions)
    if robot is None and problem is not None:
        robot = problem.robot
    robot = _robot_of(robot, motions)
    fig = Figure(figsize=(7.5, 7.5), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    for k, (label, m) in enumerate(motions.items()):
        color = _COLORS[k % len(_COLORS)]
        s = _samples(m, n)
        (ln,) = ax.plot(s.pose[:, 0], s.pose[:, 1], color=color, lw=2,
                        label=f"{label}: $\\Delta t$ = {float(m.duration_s):.3f} s")
        ln.set_gid(f"path:{label}")
        if robot is not None and outlines > 0:
            for pose in m.sample(np.linspace(0.0, float(m.duration_s), outlines)).pose:
                _draw_robot(ax, robot, pose, color, outline)
    if problem is not None and problem.start is not None and problem.goal is not None:
        for name, st, mk in (("start", problem.start, "o"), ("goal", problem.goal, "s")):
            x, y = st.pose[0], st.pose[1]
            ax.plot([x], [y], mk, color="k", ms=7, zorder=6)
            ax.annotate(name, (x, y), xytext=(8, -14), textcoords="offset points", fontsize=10)
            if st.speed_m_s > 0:
                q = ax.quiver([x], [y], [st.velocity[0]], [st.velocity[1]], angles="xy", scale_units="xy",
                              scale=1.0, color="k", width=0.005, zorder=6)
                q.set_gid("boundary velocity")
        ax.plot([], [], color="k", marker=r"$\rightarrow$", ls="none", ms=12, label="boundary velocity (1 s of travel)")
    if robot is not None and outlines > 0:
        R = robot.wheel_distance_m + robot.wheel_radius_m
        what = f"circle of radius L + r = {R:.3g} m" if outline == "circle" else "triangle of the wheels"
        ax.plot([], [], color="0.4", lw=1, label=f"robot outline ({what}) and heading $x_m$")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("$x_w$ [m]")
    ax.set_ylabel("$y_w$ [m]")
    title = "Path in the plane (Figure 16)"
    if problem is not None:
        title = f"{problem.name}: path in the plane (Figure 16)"
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig


def plot_speed_accel(motions, robot: Robot | None = None, v_max_m_s: float | None = None,
                     a_max_m_s2: float | None = None, n: int = 801) -> Figure:
    """Speed and acceleration norms against time with their limits (Figure 17).

    Parameters
    ----------
    motions : dict of str to motion, or a motion, or a list of motions
    robot : Robot, optional
        Adds the cones' limits at zero rotation (``D'`` of the Velocity Cone; the smaller ``D'``
        of the No-Slip and Dynamics cones), the exact polytope's translational extremes (at the
        best heading without rotation, and anywhere), and for a rotating kinematic motion (or a
        plan under the cone constraints) the rotation-dependent limit of the rotation-invariant
        cone along it (dotted). A plan under the full dynamics is held to the exact limits, not
        to the rotation-invariant cones, and may pass ``D'`` at favourable headings.
    v_max_m_s, a_max_m_s2 : float, optional
        A baseline's own limits (e.g. Table III's 0.8 m/s and 1.2 m/s^2).
    n : int
        Samples per motion.

    Returns
    -------
    Figure
        Two axes (speed, acceleration); the limits are horizontal lines with gids ``"limit"``
        (the given ones), ``"cone limit"`` (``D'``) and ``"polytope limit"``; the dotted
        rotation-dependent limits have the gid ``"rotating limit"``.
    """
    motions = _as_motions(motions)
    robot = _robot_of(robot, motions)
    limits = Limits.for_robot(robot) if robot is not None else None
    fig = Figure(figsize=(12, 7.5), layout="constrained")
    ax_v, ax_a = fig.subplots(2, 1, sharex=True)
    for k, (label, m) in enumerate(motions.items()):
        color = _COLORS[k % len(_COLORS)]
        s = _samples(m, n)
        (lv,) = ax_v.plot(s.t, s.speed_m_s, color=color, lw=2, label=f"{label} ($\\Delta t$ = {m.duration_s:.3f} s)")
        lv.set_gid(f"speed:{label}")
        (la,) = ax_a.plot(s.t, s.accel_m_s2, color=color, lw=2, label=label)
        la.set_gid(f"accel:{label}")
        # the rotation-dependent limits of the rotation-invariant cones bind kinematic plans and the
        # planner's cone constraints; a plan under the full dynamics is held to the exact limits instead
        held = not _is_plan(m) or getattr(m, "constraints", "") == "cones"
        if held and limits is not None and np.abs(s.velocity[:, 2]).max() > 1e-9:
            ax_v.plot(s.t, limits.velocity.limit(s.velocity[:, 2]), color=color, ls=":", lw=1.2, gid="rotating limit",
                      label=f"{label}: Velocity Cone limit at its $\\dot{{\\phi}}$")
        if held and limits is not None and np.abs(s.acceleration[:, 2]).max() > 1e-9:
            ax_a.plot(s.t, limits.acceleration.limit(s.acceleration[:, 2]), color=color, ls=":", lw=1.2,
                      gid="rotating limit", label=f"{label}: acceleration cone limit at its $\\ddot{{\\phi}}$")
    if v_max_m_s is not None:
        ax_v.axhline(v_max_m_s, color="k", ls="--", lw=1.2, label=f"$v_{{max}}$ = {v_max_m_s:.4g} m/s").set_gid("limit")
    if a_max_m_s2 is not None:
        ax_a.axhline(a_max_m_s2, color="k", ls="--", lw=1.2,
                     label=f"$a_{{max}}$ = {a_max_m_s2:.4g} m/s$^2$").set_gid("limit")
    if limits is not None:
        ns, dy = no_slip_cone(robot), dynamics_cone(robot)
        acc = ns if ns.translational_max <= dy.translational_max else dy
        which = "No-Slip" if acc is ns else "Dynamics"
        for ax, cone, name, unit, rot in ((ax_v, velocity_cone(robot), "Velocity", "m/s", "\\dot{\\phi}"),
                                          (ax_a, acc, which, "m/s$^2$", "\\ddot{\\phi}")):
            d = cone.translational_max
            ax.axhline(d, color="tab:red", ls="-.", lw=1.2,
                       label=f"{name} Cone D' = {d:.4g} {unit} (every heading, ${rot}$ = 0)").set_gid("cone limit")
            hexagon = cone_section(cone, 0.0)
            best = float(np.hypot(hexagon[:, 0], hexagon[:, 1]).max())
            ax.axhline(best, color="0.5", ls=":", lw=1.0, gid="polytope limit",
                       label=f"exact polytope: {best:.4g} {unit} at the best heading, ${rot}$ = 0")
            top = float(np.hypot(cone.vertices[:, 0], cone.vertices[:, 1]).max())
            ax.axhline(top, color="0.5", ls="--", lw=0.8, gid="polytope limit",
                       label=f"exact polytope: {top:.4g} {unit} at most (best heading, rotating)")
    ax_v.set_ylabel("speed $|(\\dot{x}_w, \\dot{y}_w)|$ [m/s]")
    ax_v.set_title("Speed (Figure 17a)")
    ax_a.set_ylabel("acceleration $|(\\ddot{x}_w, \\ddot{y}_w)|$ [m/s$^2$]")
    ax_a.set_xlabel("time t [s]")
    ax_a.set_title("Acceleration norm (Figure 17b)")
    for ax in (ax_v, ax_a):
        ax.set_ylim(0.0, 1.1 * ax.get_ylim()[1])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


# -------------------------------------------------------------------------- actuators


def actuator_histories(motion, robot: Robot | None = None, n: int = 801) -> dict:
    """Wheel speeds, voltages and traction forces along a motion.

    A PlanResult's own re-simulated states, held voltages and traction are used as they are;
    for a kinematic motion they follow from inverse kinematics and dynamics (eq. 4, 20, 8).

    Parameters
    ----------
    motion : PlanResult or motion
    robot : Robot, optional
        Defaults to ``motion.robot``.
    n : int
        Samples of a kinematic motion.

    Returns
    -------
    dict
        ``t_s`` (n,), ``wheel_speeds_rad_s`` (n, 3), ``traction_N`` (n, 3), and ``voltage_t_s``,
        ``voltages_V`` with ``voltage_steps`` True when the voltages are held piecewise constant
        (``voltage_t_s`` has then one more entry than ``voltages_V`` has rows).
    """
    robot = robot if robot is not None else getattr(motion, "robot", None)
    if robot is None:
        raise ValueError("a robot is needed (the motion has none)")
    if _is_plan(motion):
        return {"t_s": np.asarray(motion.t_s), "wheel_speeds_rad_s": np.asarray(motion.states)[:, 3:6],
                "traction_N": np.asarray(motion.traction_N), "voltage_t_s": np.asarray(motion.times_s),
                "voltages_V": np.asarray(motion.voltages_V), "voltage_steps": True}
    s = _samples(motion, n)
    v_body, dv_body, _ = body_quantities(robot, s)
    w = robot.wheel_speeds(v_body)
    return {"t_s": s.t, "wheel_speeds_rad_s": w, "traction_N": robot.traction_from_world(s.pose[:, 2], s.acceleration),
            "voltage_t_s": s.t, "voltages_V": robot.voltages(w, robot.wheel_speeds(dv_body)), "voltage_steps": False}


def plot_actuators(result, robot: Robot | None = None, title: str | None = None) -> Figure:
    """Voltages, traction forces and wheel speeds against time, with their +-limits.

    Parameters
    ----------
    result : PlanResult or motion
        A PlanResult (its held voltages are drawn as steps); a kinematic motion also works, with the
        voltages and traction its motion would need.
    robot : Robot, optional
        Defaults to ``result.robot``.
    title : str, optional

    Returns
    -------
    Figure
        Three axes: voltages with lines at ``+-e``, traction with ``+-mu m g / 3`` and wheel speeds
        with ``+-u`` (gid ``"limit"``); each has three data lines (gids ``"wheel 1"``...).
    """
    robot = robot if robot is not None else getattr(result, "robot", None)
    h = actuator_histories(result, robot)
    fig = Figure(figsize=(10, 9), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    name = title or (f"{getattr(result, 'kind', 'motion')}"
                     + (f" ({result.constraints})" if getattr(result, "constraints", None) else "")
                     + f", $\\Delta t$ = {float(result.duration_s):.3f} s")
    fig.suptitle(f"Actuators and traction: {name}")
    V = h["voltages_V"]
    for i in range(3):
        if h["voltage_steps"] and len(V):
            (ln,) = axes[0].plot(h["voltage_t_s"], np.append(V[:, i], V[-1, i]), drawstyle="steps-post",
                                 color=_WHEEL_COLORS[i], lw=1.5, label=f"$E_{i + 1}$")
        else:
            (ln,) = axes[0].plot(h["voltage_t_s"], V[:, i], color=_WHEEL_COLORS[i], lw=1.5, label=f"$E_{i + 1}$")
        ln.set_gid(f"wheel {i + 1}")
        (ln,) = axes[1].plot(h["t_s"], h["traction_N"][:, i], color=_WHEEL_COLORS[i], lw=1.5, label=f"$T_{i + 1}$")
        ln.set_gid(f"wheel {i + 1}")
        (ln,) = axes[2].plot(h["t_s"], h["wheel_speeds_rad_s"][:, i], color=_WHEEL_COLORS[i], lw=1.5,
                             label=f"$\\dot{{q}}_{{L{i + 1}}}$")
        ln.set_gid(f"wheel {i + 1}")
    limits = ((robot.voltage_max_V, "e", "V", "motor voltage $E_i$ [V]", "Motor voltages"),
              (robot.traction_limit_N, "\\mu m g/3", "N", "traction force $T_i$ [N]", "Traction forces (no slip)"),
              (robot.wheel_speed_limit_rad_s, "u", "rad/s", "wheel speed $\\dot{q}_{Li}$ [rad/s]", "Wheel speeds"))
    for ax, (lim, sym, unit, ylabel, ttl) in zip(axes, limits, strict=True):
        for sign in (1.0, -1.0):
            ax.axhline(sign * lim, color="k", ls="--", lw=1.2,
                       label=f"$\\pm {sym}$ = $\\pm${lim:.4g} {unit}" if sign > 0 else None).set_gid("limit")
        ax.set_ylabel(ylabel)
        ax.set_title(ttl)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[-1].set_xlabel("time t [s]")
    return fig


# -------------------------------------------------------------------------- animation


def animate_motions(motions, robot: Robot, path, frames: int = 60, fps: int = 15, outline: str = "circle",
                    dpi: int = 80) -> Path:
    """Write a GIF of the motions (matplotlib's Pillow writer), all on the same axes and clock.

    Parameters
    ----------
    motions : dict of str to motion, or a motion, or a list of motions
    robot : Robot
    path : str or Path
        The GIF file to write.
    frames : int
        Number of frames, evenly spaced from 0 to the longest duration (a motion that has
        finished rests at its goal).
    fps : int
        Frames per second of the GIF.
    outline : {"circle", "triangle"}
    dpi : int

    Returns
    -------
    Path
    """
    from matplotlib.animation import PillowWriter

    motions = _as_motions(motions)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    T = max(float(m.duration_s) for m in motions.values())
    times = np.linspace(0.0, T, max(int(frames), 1))
    fig = Figure(figsize=(6, 6), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    R = robot.wheel_distance_m + robot.wheel_radius_m
    poses = {}
    for k, (label, m) in enumerate(motions.items()):
        s = _samples(m)
        ax.plot(s.pose[:, 0], s.pose[:, 1], color=_COLORS[k % len(_COLORS)], lw=1, alpha=0.35)
        poses[label] = m.sample(times).pose
    allp = np.vstack(list(poses.values()))
    ax.set_xlim(allp[:, 0].min() - 2 * R, allp[:, 0].max() + 2 * R)
    ax.set_ylim(allp[:, 1].min() - 2 * R, allp[:, 1].max() + 2 * R)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("$x_w$ [m]")
    ax.set_ylabel("$y_w$ [m]")
    ax.grid(alpha=0.3)
    clock = ax.set_title("")
    artists = {}
    for k, label in enumerate(poses):
        color = _COLORS[k % len(_COLORS)]
        (trail,) = ax.plot([], [], color=color, lw=2, label=label)
        artists[label] = (trail, *_draw_robot(ax, robot, poses[label][0], color, outline, alpha=1.0))
    ax.legend(fontsize=8, loc="best")
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(path), dpi):
        for i, t in enumerate(times):
            for label, (trail, patch, heading) in artists.items():
                p = poses[label]
                trail.set_data(p[: i + 1, 0], p[: i + 1, 1])
                x, y, phi = p[i]
                if isinstance(patch, Circle):
                    patch.set_center((x, y))
                else:
                    patch.set_xy(wheel_positions(robot) @ rotation(phi)[:2, :2].T + [x, y])
                heading.set_data([x, x + R * math.cos(phi)], [y, y + R * math.sin(phi)])
            clock.set_text(f"t = {t:.2f} s")
            writer.grab_frame()
    return path


# ---------------------------------------------------------------------------- benchmark


def _num(row: dict, key: str) -> float:
    v = row.get(key)
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.nan
    return v if math.isfinite(v) else math.nan


def plot_bench(rows: list) -> Figure:
    """Optimal against cubic durations of a set of problems (one point per problem and planner).

    The main comparison is with the cubic at the cones' own limits (the same limits the
    planner's cone constraints use); the problem's own cubic (e.g. Table III's, at 0.8 m/s and
    1.2 m/s^2) is added in grey.

    Parameters
    ----------
    rows : list of dict
        Keys ``problem``, ``cubic_duration_s`` (the problem's own cubic), ``cubic_cone_duration_s``
        (the cubic at the cones' own limits), ``cones_duration_s`` and ``full_duration_s`` (the
        optimal motion under the cone constraints and under the full dynamics) and ``verified``
        (of the full solve; ``cones_verified``, when present, for the cone solve). Missing or
        non-finite durations are skipped; unverified optimal motions are drawn hollow.

    Returns
    -------
    Figure
        One axes with the scatter collections (gids ``"full:verified"``, ``"full:unverified"``,
        ``"cones:verified"``, ``"cones:unverified"``, ``"own:verified"``, ``"own:unverified"``)
        and the diagonal (gid ``"diagonal"``).
    """
    fig = Figure(figsize=(7.5, 7), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    series = (("full", "cubic_cone_duration_s", "full_duration_s", "verified", "o", "tab:blue", 55,
               "optimal (full dynamics) vs cubic at the cones' limits"),
              ("cones", "cubic_cone_duration_s", "cones_duration_s", "cones_verified", "s", "tab:orange", 45,
               "optimal (cone constraints) vs cubic at the cones' limits"),
              ("own", "cubic_duration_s", "full_duration_s", "verified", "D", "0.55", 25,
               "optimal (full dynamics) vs the problem's own cubic"))
    hi = 0.0
    for name, xk, yk, vk, marker, color, size, label in series:
        for ok in (True, False):
            pts = [(_num(r, xk), _num(r, yk), r.get("problem", "")) for r in rows
                   if bool(r.get(vk, r.get("verified"))) == ok]
            pts = [p for p in pts if not (math.isnan(p[0]) or math.isnan(p[1]))]
            if not pts:
                continue
            x = np.array([p[0] for p in pts])
            y = np.array([p[1] for p in pts])
            hi = max(hi, x.max(), y.max())
            sc = ax.scatter(x, y, marker=marker, s=size, zorder=3,
                            facecolors=color if ok else "none", edgecolors=color, linewidths=1.5,
                            label=label + ("" if ok else " (NOT verified)"))
            sc.set_gid(f"{name}:{'verified' if ok else 'unverified'}")
            if name == "full":  # label the named problems; random ones would only clutter
                for xi, yi, txt in pts:
                    if not str(txt).startswith("random_"):
                        ax.annotate(str(txt), (xi, yi), xytext=(5, 4), textcoords="offset points", fontsize=7)
    hi = 1.05 * hi if hi > 0 else 1.0
    (d,) = ax.plot([0, hi], [0, hi], color="k", lw=1, label="equal duration")
    d.set_gid("diagonal")
    ax.plot([0, hi], [0, hi / 2], color="0.5", lw=0.8, ls="--", label="twice as fast")
    ax.set_xlim(0, hi)
    ax.set_ylim(0, hi)
    ax.set_aspect("equal")
    ax.set_xlabel("cubic duration $\\Delta t$ [s]")
    ax.set_ylabel("optimal duration $T$ [s]")
    ax.set_title("Time-optimal against cubic durations (below the diagonal: optimal is faster)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return fig


# ------------------------------------------------------------------------------ writers


def _save(fig: Figure, path: Path, dpi: int = 110) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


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
        ``{velocity,dynamics,no_slip}_cone_3d.png`` (cube and polytope) and
        ``{velocity,dynamics,no_slip}_cone_views.png`` (top and side views).
    """
    directory = Path(directory)
    out = []
    for cone in (velocity_cone(robot), dynamics_cone(robot), no_slip_cone(robot)):
        out.append(_save(plot_cone_3d(cone, robot), directory / f"{cone.name}_cone_3d.png"))
        out.append(_save(plot_cone_views(cone), directory / f"{cone.name}_cone_views.png"))
    return out


def write_solution_plots(problem, motions: dict, directory, *, animate: bool = False) -> list[Path]:
    """Write a problem's figures as PNG files (``omniplan solve ... --plot DIR``).

    Parameters
    ----------
    problem : Problem
    motions : dict of str to motion
        E.g. ``{"cubic": baseline, "optimal (full)": result}``.
    directory : str or Path
        Created when missing.
    animate : bool
        Also write ``motion.gif``.

    Returns
    -------
    list of Path
        ``path.png``, ``speed_accel.png``, ``cones.png`` and, for each PlanResult,
        ``actuators_<label>.png`` (and ``motion.gif``).
    """
    directory = Path(directory)
    motions = _as_motions(motions)
    robot = problem.robot
    b = problem.baseline
    out = [
        _save(plot_paths(motions, robot, problem=problem), directory / "path.png"),
        _save(plot_speed_accel(motions, robot, b.v_max_m_s, b.a_max_m_s2), directory / "speed_accel.png"),
        _save(plot_motion_in_cones(robot, motions), directory / "cones.png"),
    ]
    for label, m in motions.items():
        if _is_plan(m):
            out.append(_save(plot_actuators(m, robot, title=f"{problem.name}, {label}, "
                                                            f"$\\Delta t$ = {float(m.duration_s):.3f} s"),
                             directory / f"actuators_{_slug(label)}.png"))
    if animate:
        out.append(animate_motions(motions, robot, directory / "motion.gif"))
    return out


def write_bench_plot(rows: list, path) -> Path:
    """Write :func:`plot_bench` of the rows as a PNG file and return its path."""
    return _save(plot_bench(rows), Path(path))
