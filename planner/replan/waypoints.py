"""The waypoints a :class:`~planner.replan.replanner.Replanner` update passes (``waypoints=``), read
and checked."""

from __future__ import annotations

import math
from collections.abc import Mapping

from planner.problem.frozen import waypoint
from planner.problem.layout import TimeWindow, Waypoint
from planner.problem.schema import WaypointSpec
from planner.problem.yaml_errors import validate_entry

__all__ = ["replan_waypoints"]

#: a :class:`Waypoint`'s numbers: attribute, may be None, smallest value
_NUMBERS = (("x_m", False, -math.inf), ("y_m", False, -math.inf), ("phi_rad", True, -math.inf),
            ("speed_m_s", True, 0.0), ("heading_rad", True, -math.inf), ("tolerance_m", False, 0.0))


def _checked(i: int, w: Waypoint) -> Waypoint:
    """A :class:`Waypoint` object given as it is, its numbers checked (finite, in range)."""
    for name, optional, least in _NUMBERS:
        v = getattr(w, name)
        if v is None and optional:
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < least:
            need = "a finite number" + ("" if least == -math.inf else f" >= {least:g}")
            need += " or None" if optional else ""
            raise ValueError(f"waypoints[{i}].{name}: expected {need}, got {v!r}")
    if not isinstance(w.stop, bool):
        raise ValueError(f"waypoints[{i}].stop: expected True or False, got {w.stop!r}")
    if not isinstance(w.window, TimeWindow):
        raise ValueError(f"waypoints[{i}].window: expected a TimeWindow, got {type(w.window).__name__}")
    return w


def replan_waypoints(items, count: int) -> tuple:
    """The waypoints of an :meth:`Replanner.update`'s ``waypoints``, in order: :class:`Waypoint` objects
    or the problem file's ``waypoints:`` entries (``{x, y, phi | phi_deg, stop, speed, heading |
    heading_deg, tolerance, not_before_s, not_after_s}``: metres, radians or degrees, m/s, seconds
    from the new plan's start), read by the problem file's schema
    (:class:`~planner.problem.schema.WaypointSpec`).

    Parameters
    ----------
    items : iterable of dict or Waypoint
    count : int
        The waypoints the re-planner's NLP has (its phases less one, fixed when it is built).

    Returns
    -------
    tuple of Waypoint

    Raises
    ------
    ValueError
        Not ``count`` of them, or a bad entry: naming ``waypoints[i]`` and the key.
    """
    if isinstance(items, (Mapping, Waypoint, str)):
        raise ValueError(f"waypoints: expected a list of waypoints, got {type(items).__name__}")
    items = list(items)
    if len(items) != count:
        raise ValueError(f"waypoints: {len(items)} given, but the re-planner's NLP has {count} (one phase per "
                         "segment between them, fixed when it is built from the problem's waypoints)")
    out = []
    for i, item in enumerate(items):
        if isinstance(item, Waypoint):
            out.append(_checked(i, item))
            continue
        spec = validate_entry("waypoints", i, WaypointSpec, item,
                              "a dict {x, y, ...} (a problem file's waypoints: entry) or a Waypoint")
        out.append(waypoint(spec))
    return tuple(out)
