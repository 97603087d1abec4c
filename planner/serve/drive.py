"""Driving the page in a browser, for the browser tests and the drag benchmark: wait for plans, drag a
handle, measure what the user sees.

The functions take a Playwright ``Page`` (sync API) and use only its methods, so this module does not
import Playwright: the tests and ``benchmarks/serve_drag.py`` bring it.
"""

from __future__ import annotations

import dataclasses
import time

__all__ = ["DragFigures", "drag_handle", "status", "wait_idle_server", "wait_plan"]


def status(page) -> dict:
    """``#status``'s data attributes: ``verified``, ``durationS``, ``source``, ``planId``, ``busy``, ``error``."""
    return page.eval_on_selector("#status", "e => ({...e.dataset})")


def wait_plan(page, after_id: int, source: str = "solve", timeout_s: float = 90.0) -> dict:
    """The status once a plan newer than ``after_id`` from ``source`` (``solve`` or ``replan``) is drawn."""
    page.wait_for_function(
        "([id, src]) => { const d = document.querySelector('#status').dataset;"
        " return Number(d.planId) > id && d.source === src && d.busy !== 'true'; }",
        arg=[after_id, source], timeout=timeout_s * 1000)
    return status(page)


def wait_idle_server(page, timeout_s: float = 120.0) -> None:
    """Wait until the drags' re-planner is built and the solver thread is idle (``GET /api/health``).

    Raises
    ------
    TimeoutError
        Not within ``timeout_s`` [s].
    """
    deadline = time.monotonic() + timeout_s
    while not page.evaluate("async () => { const h = await (await fetch('/api/health')).json();"
                            " return h.live_ready && h.jobs === 0; }"):
        if time.monotonic() > deadline:
            raise TimeoutError(f"the drags' re-planner was not ready in {timeout_s} s")
        page.wait_for_timeout(250)


@dataclasses.dataclass(frozen=True)
class DragFigures:
    """What one drag gave, as the page saw it.

    Attributes
    ----------
    drag_s : float
        The drag's wall time [s] (mouse down to the last move).
    live_replies, live_verified : int
        Live re-plans drawn during the drag, and how many of them were verified.
    live_solve_ms : tuple of float
        Each live re-plan's server-side solve time [ms].
    release_to_verified_s : float
        From the mouse release to a verified plan of the released position on screen [s]: the live
        re-plan of it, or the full solve if that comes first (``nan``: none was verified).
    release_to_full_solve_s : float
        From the mouse release to the full solve's plan on screen [s].
    after : dict
        The status then (:func:`status`).
    """

    drag_s: float
    live_replies: int
    live_verified: int
    live_solve_ms: tuple
    release_to_verified_s: float
    release_to_full_solve_s: float
    after: dict

    @property
    def live_redraws_per_s(self) -> float:
        """Live redraws per second of dragging [1/s]."""
        return self.live_replies / self.drag_s if self.drag_s > 0 else 0.0

    def to_dict(self) -> dict:
        return {**{k: v for k, v in dataclasses.asdict(self).items() if k != "after"},
                "live_redraws_per_s": self.live_redraws_per_s, "verified": self.after.get("verified") == "true",
                "duration_s": float(self.after.get("durationS") or "nan")}


def drag_handle(page, selector: str, dx_px: float, dy_px: float, steps: int = 90, step_ms: float = 16.0,
                settle_ms: float = 0.0, timeout_s: float = 90.0) -> DragFigures:
    """Drag the handle ``selector`` by ``(dx_px, dy_px)`` screen pixels in ``steps`` mouse moves ``step_ms``
    apart (default: a mouse's pointer events at about 60 Hz, less the browser's own time), hold still
    ``settle_ms`` [ms] (0: let go at once, as a hand does), release, and wait for the full solve's plan."""
    box = page.locator(selector).bounding_box()
    x0, y0 = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x0, y0)
    page.mouse.down()
    first_reply = page.evaluate("() => window.omniplan.liveReplies.length")
    t0 = time.perf_counter()
    for k in range(1, steps + 1):
        page.mouse.move(x0 + dx_px * k / steps, y0 + dy_px * k / steps)
        page.wait_for_timeout(step_ms)
    drag_s = time.perf_counter() - t0
    if settle_ms > 0:
        page.wait_for_timeout(settle_ms)
    replies = [r for r in page.evaluate("() => window.omniplan.liveReplies")[first_reply:] if r["ok"]]
    before = status(page)
    current = page.evaluate("() => window.omniplan.drawnIsCurrent()")
    live_id = int(before["planId"])
    t_release = time.perf_counter()
    page.mouse.up()
    if current and before["verified"] == "true":   # the last live re-plan is of the released position already
        verified_s, first = 0.0, before
    else:
        first = None
    page.wait_for_function(   # a plan drawn for the released position: verified, or the full solve
        "(id) => { const d = document.querySelector('#status').dataset;"
        " return Number(d.planId) > id && window.omniplan.drawnIsCurrent()"
        " && (d.verified === 'true' || d.source === 'solve'); }",
        arg=live_id, timeout=timeout_s * 1000)
    if first is None:
        first = status(page)
        verified_s = time.perf_counter() - t_release if first["verified"] == "true" else float("nan")
    shown = status(page)
    after = shown if shown["source"] == "solve" else wait_plan(page, int(shown["planId"]), timeout_s=timeout_s)
    return DragFigures(drag_s=drag_s, live_replies=len(replies),
                       live_verified=sum(bool(r.get("verified")) for r in replies),
                       live_solve_ms=tuple(round(1e3 * r["solve_time_s"], 1) for r in replies if r.get("solve_time_s")),
                       release_to_verified_s=verified_s, release_to_full_solve_s=time.perf_counter() - t_release,
                       after=after)
