"""The warm re-plans behind the page's drags: one :class:`~planner.replan.replanner.Replanner` per
problem structure, started from the main planner's verified plan.

While the user drags a point, only numbers change: the start, the goal, the waypoints (their count
fixed) and the circles (up to the re-planner's places for them). Those are the re-planner's
per-update inputs, so a drag costs one warm update, not a solve. Anything else (a waypoint added, the
keep-in moved, a polygon, the robot, the settings) is another structure: the page waits for the full
solve on release, which builds the next re-planner.
"""

from __future__ import annotations

import copy
import dataclasses
import json

from planner.problem.layout import CircleObstacle
from planner.serve.view import plan_view

__all__ = ["LivePlanner", "structure_key"]


def structure_key(problem_data: dict, robot_text: str, circle_places: int) -> str:
    """What must stay the same for one re-planner to serve a problem: everything but the start's and the
    goal's numbers (the goal's heading being free or not excepted), the waypoints' (their count
    excepted) and the circles' (their count up to ``circle_places`` excepted)."""
    d = copy.deepcopy(problem_data)
    for key in ("name", "description", "expect"):
        d.pop(key, None)
    goal = d.pop("goal", None) or {}
    d.pop("start", None)
    d["goal_phi_free"] = goal.get("phi") == "free"
    d["waypoints"] = len(d.get("waypoints") or [])
    obstacles = d.pop("obstacles", None) or []
    circles = [o for o in obstacles if isinstance(o, dict) and "circle" in o]
    d["polygons"] = [o for o in obstacles if not (isinstance(o, dict) and "circle" in o)]
    d["too_many_circles"] = len(circles) > circle_places
    return json.dumps([d, robot_text], sort_keys=True, default=str)


@dataclasses.dataclass
class _Live:
    key: str
    replanner: object


class LivePlanner:
    """Builds a re-planner for a solved problem and re-plans drags of it.

    Parameters
    ----------
    intervals : int
        The re-planner's mesh (:class:`~planner.replan.replanner.Replanner`), default 100.
    control : str
        ``"ramp"`` (default: the main planner's voltages) or ``"hold"``.
    traction_margin : float
        The re-planner's extra friction margin (default 0.05). Measured on ``field_benchmark`` (20
        drags of a waypoint or a circle by 2 cm, started from the main planner's plan): ramped on 100
        intervals with 0.05, every update verified, p50 18–31 ms, plans about 3 % longer than the full
        solve's; with the re-planner's default 0.005, 10 to 15 of 20 verified (traction 3–5 % over
        between collocation points); held voltages on 40–100 intervals, none verified.
    spare_circles : int
        Places for this many circles beyond the problem's own (obstacles added while dragging).

    The re-planner has no escape NLP (``escape=False``): a start dragged into a circle is the full
    solve's verdict on release, as ``omniplan solve`` would give it. Not thread-safe: the application
    calls it from its one solver thread.
    """

    def __init__(self, intervals: int = 100, control: str = "ramp", traction_margin: float = 0.05,
                 spare_circles: int = 2):
        self.intervals = int(intervals)
        self.control = control
        self.traction_margin = float(traction_margin)
        self.spare_circles = int(spare_circles)
        self._live: _Live | None = None

    @property
    def ready(self) -> bool:
        """Whether a re-planner is built (for the structure of the last plan prepared)."""
        return self._live is not None

    @staticmethod
    def _circles(problem) -> list:
        return [o for o in problem.field_layout.obstacles if isinstance(o, CircleObstacle)]

    def prepare(self, request, problem, result) -> bool:
        """Build the re-planner of ``request``'s structure from ``result`` (a verified plan of ``problem``),
        unless the one kept has that structure. Returns whether a re-planner for it is ready."""
        from planner.replan.replanner import Replanner

        places = len(self._circles(problem)) + self.spare_circles
        key = structure_key(request.problem_data(), request.robot_text, places)
        if self._live is not None and self._live.key == key:
            return True
        if result is None or not result.verified or problem.start is None or problem.goal is None:
            return False
        self._live = None
        rp = Replanner(problem, intervals=self.intervals, control=self.control, max_obstacles=places,
                       traction_margin=self.traction_margin, first_plan=result, escape=False)
        self._live = _Live(key=key, replanner=rp)
        return True

    def replan(self, request) -> dict:
        """One drag: ``{"ok": True, "view": {"plan": ...}, "status": {...}}`` from a warm update, or
        ``{"ok": False, "reason": ...}`` (no re-planner for this structure yet, or a bad problem)."""
        live = self._live
        if live is None:
            return {"ok": False, "reason": "no live re-planner yet: release to plan"}
        problem_data = request.problem_data()
        places = live.replanner.max_obstacles
        if structure_key(problem_data, request.robot_text, places) != live.key:
            return {"ok": False, "reason": "the problem's structure changed: release to plan"}
        problem = request.problem()
        layout = problem.field_layout
        res = live.replanner.update(start=problem.start, goal=problem.goal, obstacles=self._circles(problem),
                                    waypoints=list(layout.waypoints) if layout.waypoints else None)
        plan = plan_view(problem, res, "replan")
        status = {"verified": bool(res.verified), "duration_s": float(res.duration_s),
                  "reasons": [] if res.verified else [res.reason or res.status.value],
                  "solve_time_s": float(res.solve_time_s), "status": res.status.value}
        return {"ok": plan is not None, "view": {"plan": plan}, "status": status,
                **({} if plan is not None else {"reason": res.reason or res.status.value})}
