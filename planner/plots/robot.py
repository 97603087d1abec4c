"""The robot drawn in the plane: its footprint (circle, or the polygon of its contact points), its
N wheels at their contact points along their drive directions, and its heading.

:func:`robot_shapes` gives the shapes in world coordinates; :func:`draw_robot` adds them to an
axes and :func:`move_robot` moves them (an animation's frames). Used by :mod:`planner.plots.motion`.
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Circle, Polygon

from planner.robot.model import Robot, rotation

__all__ = ["OUTLINES", "draw_robot", "move_robot", "robot_shapes", "wheel_positions"]


#: The outlines :func:`robot_shapes` draws.
OUTLINES = ("circle", "polygon", "triangle")


def wheel_positions(robot: Robot) -> np.ndarray:
    """Wheel contact points in the body frame [m], shape (N, 2), in the robot's wheel order."""
    return np.asarray(robot.wheel_positions_m, float)


def robot_shapes(robot: Robot, pose, outline: str = "circle") -> dict:
    """The robot drawn at a pose, in world coordinates [m].

    Parameters
    ----------
    robot : Robot
    pose : array_like, shape (3,)
        ``(x [m], y [m], phi [rad])``.
    outline : {"circle", "polygon", "triangle"}
        The footprint circle (radius :attr:`~planner.robot.model.Robot.footprint_radius_m`), or the polygon
        of the wheels' contact points in counter-clockwise order from the body x axis (``"triangle"``:
        the same, its three-wheel name).

    Returns
    -------
    dict
        ``centre`` (2,); ``radius`` (the footprint, also the heading line's length) [m];
        ``polygon`` (N, 2) (only for a polygon outline); ``wheels`` (N, 4, 2), each wheel a
        rectangle of length ``2 r`` along its drive direction centred at its contact point;
        ``drives`` (N, 2, 2), a segment of length ``2 r`` from each contact point along the direction
        a positive wheel speed pushes the body; ``heading`` (2, 2), from the centre along ``x_m``.
    """
    if outline not in OUTLINES:
        raise ValueError(f"outline must be one of {OUTLINES}, got {outline!r}")
    x, y, phi = (float(v) for v in pose)
    Rot = rotation(phi)[:2, :2]
    centre = np.array([x, y])
    P_body = wheel_positions(robot)
    P = P_body @ Rot.T + centre
    D = np.array([w.direction for w in robot.wheels]) @ Rot.T
    Nrm = np.column_stack([-D[:, 1], D[:, 0]])
    r = robot.wheel_radius_m
    corners = ((1, 1), (-1, 1), (-1, -1), (1, -1))
    wheels = np.stack([P + a * r * D + b * 0.3 * r * Nrm for a, b in corners], axis=1)
    R = robot.footprint_radius_m
    out = {"centre": centre, "radius": R, "wheels": wheels, "drives": np.stack([P, P + 2 * r * D], axis=1),
           "heading": np.array([centre, centre + R * np.array([np.cos(phi), np.sin(phi)])])}
    if outline != "circle":
        out["polygon"] = P[np.argsort(np.mod(np.arctan2(P_body[:, 1], P_body[:, 0]), 2.0 * np.pi))]
    return out


def draw_robot(ax, robot: Robot, pose, color, outline: str, alpha: float = 0.8) -> dict:
    """Add the robot's artists at a pose (gids ``outline``, ``wheel i``, ``drive i``, ``heading``)."""
    s = robot_shapes(robot, pose, outline)
    if outline == "circle":
        patch = Circle(tuple(s["centre"]), s["radius"], fill=False, ec=color, lw=1.0, alpha=alpha)
    else:
        patch = Polygon(s["polygon"], closed=True, fill=False, ec=color, lw=1.0, alpha=alpha)
    patch.set_gid("outline")
    ax.add_patch(patch)
    wheels, drives = [], []
    for i, (w, d) in enumerate(zip(s["wheels"], s["drives"], strict=True)):
        wp = Polygon(w, closed=True, fc=color, ec="k", lw=0.5, alpha=alpha)
        wp.set_gid(f"wheel {i + 1}")
        ax.add_patch(wp)
        wheels.append(wp)
        (dl,) = ax.plot(*d.T, color="k", lw=0.8, alpha=alpha)
        dl.set_gid(f"drive {i + 1}")
        drives.append(dl)
    (h,) = ax.plot(*s["heading"].T, color=color, lw=1.4, alpha=alpha)
    h.set_gid("heading")
    return {"outline": patch, "wheels": wheels, "drives": drives, "heading": h}


def move_robot(artists: dict, robot: Robot, pose, outline: str) -> None:
    """Move the artists of :func:`draw_robot` to a new pose."""
    s = robot_shapes(robot, pose, outline)
    if outline == "circle":
        artists["outline"].set_center(tuple(s["centre"]))
    else:
        artists["outline"].set_xy(s["polygon"])
    for wp, w in zip(artists["wheels"], s["wheels"], strict=True):
        wp.set_xy(w)
    for dl, d in zip(artists["drives"], s["drives"], strict=True):
        dl.set_data(*d.T)
    artists["heading"].set_data(*s["heading"].T)
