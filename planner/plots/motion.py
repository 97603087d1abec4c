"""Figures of motions: paths with the robot's outline, speed and acceleration, actuators, a GIF.

* :func:`plot_paths` -- paths in the plane with the robot drawn along them (Figure 16): its
  footprint circle (or the polygon of its contact points), its N wheels at their contact points
  along their drive directions, and its heading; and the problem's field (obstacles, keep-in
  region, waypoints, a plan's segments: :mod:`planner.plots.field`);
* :func:`plot_speed_accel` -- speed and acceleration norms against time with the cones' limits
  (Figure 17);
* :func:`plot_actuators` -- the N voltages, traction forces and wheel speeds against their limits;
* :func:`animate_motions` -- a GIF of the motions;
* :func:`write_solution_plots` -- a problem's figures as PNG files.

Every ``plot_*`` function returns a :class:`matplotlib.figure.Figure` (object-oriented API, no
``pyplot``). A PlanResult is drawn from its own re-simulated check grid; a kinematic motion
(a baseline) from ``n`` samples, with the actuators its motion would need (inverse dynamics).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from planner.cones.cones import dynamics_cone, no_slip_cone, velocity_cone
from planner.motion.baselines import Limits
from planner.plots.common import (
    as_motions,
    body_quantities,
    cone_section,
    is_plan,
    motion_color,
    robot_of,
    samples_of,
    save,
    slug,
    wheel_colors,
)
from planner.plots.cones import plot_motion_in_cones
from planner.plots.field import draw_layout, draw_plan_segments
from planner.plots.robot import OUTLINES, draw_robot, move_robot
from planner.robot.model import Robot


def _mark_ends(ax, problem):
    for name, st, mk in (("start", problem.start, "o"), ("goal", problem.goal, "s")):
        x, y = st.pose[0], st.pose[1]
        ax.plot([x], [y], mk, color="k", ms=7, zorder=6)
        ax.annotate(name, (x, y), xytext=(8, -14), textcoords="offset points", fontsize=10)
        if st.speed_m_s > 0:
            q = ax.quiver([x], [y], [st.velocity[0]], [st.velocity[1]], angles="xy", scale_units="xy",
                          scale=1.0, color="k", width=0.005, zorder=6)
            q.set_gid("boundary velocity")
    ax.plot([], [], color="k", marker=r"$\rightarrow$", ls="none", ms=12, label="boundary velocity (1 s of travel)")


def plot_paths(motions, robot: Robot | None = None, outlines: int = 9, outline: str = "circle",
               problem=None, n: int = 801) -> Figure:
    """Paths in the plane with the robot, its wheels and its heading drawn at intervals (Figure 16).

    Parameters
    ----------
    motions : dict of str to motion, or a motion, or a list of motions
    robot : Robot, optional
        The robot drawn; defaults to ``problem.robot`` or a motion's ``robot``.
    outlines : int
        Number of robot drawings per motion, evenly spaced in time (first and last included).
    outline : {"circle", "polygon", "triangle"}
        The footprint circle or the polygon of the wheels' contact points (:func:`planner.plots.robot.robot_shapes`);
        the N wheels are drawn at their contact points along their drive directions, and a line
        from the centre along ``x_m`` shows the heading ``phi``.
    problem : Problem, optional
        Marks the start and goal and their boundary velocities; draws its ``field_layout``
        (:func:`planner.plots.field.draw_layout`).
    n : int
        Samples per motion.

    Returns
    -------
    Figure
        One axes; each path is the line with gid ``"path:<label>"``, each outline a patch with gid
        ``"outline"``, each wheel a patch with gid ``"wheel i"`` (i = 1..N), its drive direction a
        line with gid ``"drive i"`` and each heading a line with gid ``"heading"``; a plan with more
        than one segment also by segment (:func:`planner.plots.field.draw_segments`).
    """
    motions = as_motions(motions)
    if robot is None and problem is not None:
        robot = problem.robot
    robot = robot_of(robot, motions)
    if outline not in OUTLINES:
        raise ValueError(f"outline must be one of {OUTLINES}, got {outline!r}")
    fig = Figure(figsize=(7.5, 7.5), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    for k, (label, m) in enumerate(motions.items()):
        color = motion_color(k)
        s = samples_of(m, n)
        (ln,) = ax.plot(s.pose[:, 0], s.pose[:, 1], color=color, lw=2,
                        label=f"{label}: $\\Delta t$ = {float(m.duration_s):.3f} s")
        ln.set_gid(f"path:{label}")
        draw_plan_segments(ax, m, s, label)
        if robot is not None and outlines > 0:
            for pose in m.sample(np.linspace(0.0, float(m.duration_s), outlines)).pose:
                draw_robot(ax, robot, pose, color, outline)
    if problem is not None:
        longest = max((float(m.duration_s) for m in motions.values()), default=0.0)
        draw_layout(ax, getattr(problem, "field_layout", None), 0.0 if robot is None else robot.footprint_radius_m,
                    times_s=np.linspace(0.0, longest, 5)[1:] if longest > 0 else None)
    if problem is not None and problem.start is not None and problem.goal is not None:
        _mark_ends(ax, problem)
    if robot is not None and outlines > 0:
        what = (f"footprint circle of radius {robot.footprint_radius_m:.3g} m" if outline == "circle"
                else "polygon of the contact points")
        ax.plot([], [], color="0.4", lw=1, label=f"robot: {what}, its {robot.wheel_count} wheels (drive "
                                                 "direction black) and heading $x_m$")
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


# --------------------------------------------------------------------- speed and accel


def _cone_limit_lines(ax_v, ax_a, robot: Robot):
    """The cones' D' and the exact polytopes' translational extremes, as horizontal lines."""
    ns, dy = no_slip_cone(robot), dynamics_cone(robot)
    acc = ns if ns.translational_max <= dy.translational_max else dy
    which = "No-Slip" if acc is ns else "Dynamics"
    for ax, cone, name, unit, rot in ((ax_v, velocity_cone(robot), "Velocity", "m/s", "\\dot{\\phi}"),
                                      (ax_a, acc, which, "m/s$^2$", "\\ddot{\\phi}")):
        d = cone.translational_max
        ax.axhline(d, color="tab:red", ls="-.", lw=1.2,
                   label=f"{name} Cone D' = {d:.4g} {unit} (every heading, ${rot}$ = 0)").set_gid("cone limit")
        section = cone_section(cone, 0.0)
        best = float(np.hypot(section[:, 0], section[:, 1]).max())
        ax.axhline(best, color="0.5", ls=":", lw=1.0, gid="polytope limit",
                   label=f"exact polytope: {best:.4g} {unit} at the best heading, ${rot}$ = 0")
        top = float(np.hypot(cone.vertices[:, 0], cone.vertices[:, 1]).max())
        ax.axhline(top, color="0.5", ls="--", lw=0.8, gid="polytope limit",
                   label=f"exact polytope: {top:.4g} {unit} at most (best heading, rotating)")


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
    motions = as_motions(motions)
    robot = robot_of(robot, motions)
    limits = Limits.for_robot(robot) if robot is not None else None
    fig = Figure(figsize=(12, 7.5), layout="constrained")
    ax_v, ax_a = fig.subplots(2, 1, sharex=True)
    for k, (label, m) in enumerate(motions.items()):
        color = motion_color(k)
        s = samples_of(m, n)
        (lv,) = ax_v.plot(s.t, s.speed_m_s, color=color, lw=2, label=f"{label} ($\\Delta t$ = {m.duration_s:.3f} s)")
        lv.set_gid(f"speed:{label}")
        (la,) = ax_a.plot(s.t, s.accel_m_s2, color=color, lw=2, label=label)
        la.set_gid(f"accel:{label}")
        # the rotation-dependent limits of the rotation-invariant cones bind kinematic plans and the
        # planner's cone constraints; a plan under the full dynamics is held to the exact limits instead
        held = not is_plan(m) or getattr(m, "constraints", "") == "cones"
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
        _cone_limit_lines(ax_v, ax_a, robot)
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
    """Wheel speeds, voltages and traction forces of the N wheels along a motion.

    A PlanResult's own re-simulated wheel speeds, held voltages and traction are used as they
    are; for a kinematic motion they follow from its body velocity and acceleration by inverse
    kinematics and dynamics (:meth:`~planner.robot.model.Robot.wheel_speeds`,
    :meth:`~planner.robot.model.Robot.inverse_dynamics`).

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
        ``t_s`` (n,), ``wheel_speeds_rad_s`` (n, N), ``traction_N`` (n, N), and ``voltage_t_s``,
        ``voltages_V`` (., N) with ``voltage_steps`` True when the voltages are held piecewise
        constant (``voltage_t_s`` has then one more entry than ``voltages_V`` has rows).
    """
    robot = robot if robot is not None else getattr(motion, "robot", None)
    if robot is None:
        raise ValueError("a robot is needed (the motion has none)")
    if is_plan(motion):
        return {"t_s": np.asarray(motion.t_s), "wheel_speeds_rad_s": np.asarray(motion.wheel_speeds_rad_s),
                "traction_N": np.asarray(motion.traction_N), "voltage_t_s": np.asarray(motion.times_s),
                "voltages_V": np.asarray(motion.voltages_V), "voltage_steps": True}
    s = samples_of(motion, n)
    v_body, dv_body, _ = body_quantities(s)
    traction, volts = robot.inverse_dynamics(v_body, dv_body)
    return {"t_s": s.t, "wheel_speeds_rad_s": robot.wheel_speeds(v_body), "traction_N": traction,
            "voltage_t_s": s.t, "voltages_V": volts, "voltage_steps": False}


def plot_actuators(result, robot: Robot | None = None, title: str | None = None) -> Figure:
    """Voltages, traction forces and wheel speeds of the N wheels against time, with their +-limits.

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
        Three axes: voltages with lines at ``+-e``, traction with ``+-mu m g / N`` and wheel speeds
        with ``+-u`` (gid ``"limit"``); each has N data lines (gids ``"wheel 1"`` ... ``"wheel N"``,
        labels ``E_i``, ``T_i``, ``w_i``).
    """
    robot = robot if robot is not None else getattr(result, "robot", None)
    h = actuator_histories(result, robot)
    fig = Figure(figsize=(10, 9), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    name = title or (f"{getattr(result, 'kind', 'motion')}"
                     + (f" ({result.constraints})" if getattr(result, "constraints", None) else "")
                     + f", $\\Delta t$ = {float(result.duration_s):.3f} s")
    N = robot.wheel_count
    fig.suptitle(f"Actuators and traction ({N} wheels): {name}")
    V = h["voltages_V"]
    for i, color in enumerate(wheel_colors(N)):
        kw = dict(color=color, lw=1.5)
        if h["voltage_steps"] and len(V):
            (ln,) = axes[0].plot(h["voltage_t_s"], np.append(V[:, i], V[-1, i]), drawstyle="steps-post",
                                 label=f"$E_{{{i + 1}}}$", **kw)
        else:
            (ln,) = axes[0].plot(h["voltage_t_s"], V[:, i], label=f"$E_{{{i + 1}}}$", **kw)
        ln.set_gid(f"wheel {i + 1}")
        (ln,) = axes[1].plot(h["t_s"], h["traction_N"][:, i], label=f"$T_{{{i + 1}}}$", **kw)
        ln.set_gid(f"wheel {i + 1}")
        (ln,) = axes[2].plot(h["t_s"], h["wheel_speeds_rad_s"][:, i], label=f"$w_{{{i + 1}}}$", **kw)
        ln.set_gid(f"wheel {i + 1}")
    limits = ((robot.voltage_max_V, "e", "V", "motor voltage $E_i$ [V]", "Motor voltages"),
              (robot.traction_limit_N, f"\\mu m g/{N}", "N", "traction force $T_i$ [N]", "Traction forces (no slip)"),
              (robot.wheel_speed_limit_rad_s, "u", "rad/s", "wheel speed $w_i$ [rad/s]", "Wheel speeds"))
    for ax, (lim, sym, unit, ylabel, ttl) in zip(axes, limits, strict=True):
        for sign in (1.0, -1.0):
            ax.axhline(sign * lim, color="k", ls="--", lw=1.2,
                       label=f"$\\pm {sym}$ = $\\pm${lim:.4g} {unit}" if sign > 0 else None).set_gid("limit")
        ax.set_ylabel(ylabel)
        ax.set_title(ttl)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), ncol=1 if N <= 6 else 2)
    axes[-1].set_xlabel("time t [s]")
    return fig


# -------------------------------------------------------------------------- animation


def animate_motions(motions, robot: Robot, path, frames: int = 60, fps: int = 15, outline: str = "circle",
                    dpi: int = 80, layout=None) -> Path:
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
    outline : {"circle", "polygon", "triangle"}
        As in :func:`plot_paths` (the wheels are drawn too).
    dpi : int
    layout : FieldLayout, optional
        Drawn too: its static obstacles and keep-in region, and each moving circle where it stands
        at each frame's time.

    Returns
    -------
    Path
    """
    from matplotlib.animation import PillowWriter

    motions = as_motions(motions)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    T = max(float(m.duration_s) for m in motions.values())
    times = np.linspace(0.0, T, max(int(frames), 1))
    fig = Figure(figsize=(6, 6), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    R = robot.footprint_radius_m
    poses = {}
    for k, (label, m) in enumerate(motions.items()):
        s = samples_of(m)
        ax.plot(s.pose[:, 0], s.pose[:, 1], color=motion_color(k), lw=1, alpha=0.35)
        poses[label] = m.sample(times).pose
    allp = np.vstack(list(poses.values()))[:, :2]
    lo, hi = allp.min(axis=0) - 2 * R, allp.max(axis=0) + 2 * R
    if layout is not None and layout.moving_obstacles:   # where the circles pass, up to 1.5 m around the paths
        near = np.vstack([o.center_at(times) for o in layout.moving_obstacles])
        lo = np.maximum(np.minimum(lo, near.min(axis=0)), lo - 1.5)
        hi = np.minimum(np.maximum(hi, near.max(axis=0)), hi + 1.5)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("$x_w$ [m]")
    ax.set_ylabel("$y_w$ [m]")
    ax.grid(alpha=0.3)
    clock = ax.set_title("")
    moving = _draw_animated_layout(ax, layout, R)
    artists = {}
    for k, label in enumerate(poses):
        (trail,) = ax.plot([], [], color=motion_color(k), lw=2, label=label)
        artists[label] = (trail, draw_robot(ax, robot, poses[label][0], motion_color(k), outline, alpha=1.0))
    ax.legend(fontsize=8, loc="best")
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(path), dpi):
        for i, t in enumerate(times):
            for label, (trail, drawn) in artists.items():
                p = poses[label]
                trail.set_data(p[: i + 1, 0], p[: i + 1, 1])
                move_robot(drawn, robot, p[i], outline)
            for ob, disc in moving:
                disc.set_center(tuple(float(c) for c in ob.center_at(float(t))))
            clock.set_text(f"t = {t:.2f} s")
            writer.grab_frame()
    return path


def _draw_animated_layout(ax, layout, footprint_radius_m: float) -> list:
    """A layout's static part on ``ax``, and ``(obstacle, disc patch)`` of each moving circle (placed
    at ``t = 0``; the animation moves them)."""
    if layout is None or layout.empty:
        return []
    from matplotlib.patches import Circle

    from planner.plots.field import OBSTACLE_EDGE, OBSTACLE_FACE, draw_field

    draw_field(ax, layout.without_moving(), footprint_radius_m)
    out = []
    for ob in layout.moving_obstacles:
        disc = Circle(tuple(ob.center), ob.radius_m, fc=OBSTACLE_FACE, ec=OBSTACLE_EDGE, zorder=2,
                      gid="obstacle moving")
        out.append((ob, ax.add_patch(disc)))
    return out


# ------------------------------------------------------------------------------ writer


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
        Also write ``motion.gif`` (always when the field has moving obstacles: it shows them
        moving with the robot).

    Returns
    -------
    list of Path
        ``path.png`` (with the problem's field, :func:`plot_paths`), ``speed_accel.png``,
        ``cones.png`` and, for each PlanResult, ``actuators_<label>.png`` (and ``motion.gif``).
    """
    directory = Path(directory)
    motions = as_motions(motions)
    robot = problem.robot
    b = problem.baseline
    out = [
        save(plot_paths(motions, robot, problem=problem), directory / "path.png"),
        save(plot_speed_accel(motions, robot, b.v_max_m_s, b.a_max_m_s2), directory / "speed_accel.png"),
        save(plot_motion_in_cones(robot, motions), directory / "cones.png"),
    ]
    for label, m in motions.items():
        if is_plan(m):
            out.append(save(plot_actuators(m, robot, title=f"{problem.name}, {label}, "
                                                           f"$\\Delta t$ = {float(m.duration_s):.3f} s"),
                            directory / f"actuators_{slug(label)}.png"))
    layout = getattr(problem, "field_layout", None)
    if animate or (layout is not None and layout.moving_obstacles):
        out.append(animate_motions(motions, robot, directory / "motion.gif", layout=layout))
    return out
