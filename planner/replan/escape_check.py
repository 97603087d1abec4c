"""The notes and the check of an escape (:mod:`planner.replan.escape`): each circle the start was inside
measured on the re-simulation against the escape's allowance (:func:`check_escape`), and what the plan
did about it (:class:`EscapeNote`, :func:`escape_notes`)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from planner.replan.escape_reference import Escape
from planner.robot.model import POSITION

__all__ = ["EscapeNote", "check_escape", "escape_notes"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class EscapeNote:
    """What a plan did about one circle its start was inside (:attr:`ReplanResult.escape
    <planner.replan.result.ReplanResult.escape>`).

    Attributes
    ----------
    obstacle : str
        ``"obstacles[i]"``.
    depth_m : float
        How far the start's footprint was inside [m].
    left_s : float
        When the re-simulated footprint is first out of it [s] (``nan``: never, or no plan).
    reference_s : float
        When the reference escape is out of it (the allowance is 0 from then on) [s].
    peak_depth_m : float
        The re-simulated footprint's largest overlap with it [m] (``nan`` without a plan).
    """

    obstacle: str
    depth_m: float
    left_s: float = math.nan
    reference_s: float = math.nan
    peak_depth_m: float = math.nan

    def describe(self) -> str:
        out = f"escaping {self.obstacle}: the start is {self.depth_m:.3f} m inside"
        if math.isfinite(self.left_s):
            out += f", out at t = {self.left_s:.3f} s (the reference by {self.reference_s:.3f} s)"
        return out


# ----------------------------------------------------------------------------- the check

def _overlap(escape: Escape, i: int, t_s, states) -> np.ndarray:
    ob = escape.circles[i].obstacle
    p = np.asarray(states)[:, POSITION]
    return ob.radius_m + escape.footprint_radius_m - np.hypot(*(p - ob.center_at(t_s)).T)


def check_escape(check, sim, escape: Escape, tol):
    """``check`` with the circles the start was inside measured by the escape's rule
    (:mod:`planner.replan.escape`'s docstring): the overlap ``e(t)`` within ``max(Ã_i(t), 0) +
    tol.clearance_m`` until the footprint is first out, then within ``tol.clearance_m``;
    ``min_clearance_m`` the smaller of ``check``'s and the overlapped circles' (negative: the start
    was inside).

    Parameters
    ----------
    check : Verification
        The verdict on everything else (the other obstacles measured by
        :func:`planner.check.field.check_field`).
    sim : Resimulation
    escape : Escape
    tol : Tolerances
    """
    if not len(sim.t_s):
        return check
    t = np.asarray(sim.t_s, float)
    reasons = list(check.reasons)
    c_min = check.min_clearance_m
    for i, c in enumerate(escape.circles):
        e = _overlap(escape, i, t, sim.states)
        out = np.maximum.accumulate(e <= 0.0)
        allow = np.where(out, 0.0, escape.allowance_m(i, t))
        excess = e - allow
        k = int(np.argmax(excess))
        if excess[k] > tol.clearance_m:
            where = f"at t = {t[k]:.3f} s ({sim.states[k, 0]:.3f}, {sim.states[k, 1]:.3f})"
            if out[k]:
                why = f"re-enters {c.name} by {1000 * e[k]:.2f} mm {where} after leaving it"
            elif t[k] > escape.exit_s[i]:
                why = (f"is still {1000 * e[k]:.2f} mm inside {c.name} {where}, after the reference escape "
                       f"left it (t = {escape.exit_s[i]:.3f} s)")
            else:
                why = (f"is {1000 * e[k]:.2f} mm inside {c.name} {where}, deeper than the escape allows "
                       f"({1000 * allow[k]:.2f} mm; the start was {1000 * c.depth_m:.2f} mm inside)")
            reasons.append(f"the footprint {why}")
        c_min = min(c_min, float(-e.max()))
    return dataclasses.replace(check, verified=not reasons, reasons=tuple(reasons), min_clearance_m=c_min)


def escape_notes(escape: Escape, t_s, states) -> tuple:
    """One :class:`EscapeNote` per circle: when the re-simulated footprint (``t_s`` (n,), ``states``
    (n, >= 2)) is first out of it, and its largest overlap; without states, the start's depth only."""
    notes = []
    for i, c in enumerate(escape.circles):
        left = peak = math.nan
        if len(t_s):
            e = _overlap(escape, i, np.asarray(t_s, float), states)
            k = np.flatnonzero(e <= 0.0)
            left = float(np.asarray(t_s)[k[0]]) if len(k) else math.nan
            peak = float(e.max())
        notes.append(EscapeNote(obstacle=c.name, depth_m=c.depth_m, left_s=left, reference_s=escape.exit_s[i],
                                peak_depth_m=peak))
    return tuple(notes)
