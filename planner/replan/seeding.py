"""Starting a re-planner from a plan: the main planner's (``Replanner(first_plan=solve(problem))``) or a
re-planner's (:meth:`Replanner.seed <planner.replan.replanner.Replanner.seed>`), checked and interpolated
onto the re-planner's mesh."""

from __future__ import annotations

import math

import numpy as np

from planner.ocp.models import RampModel
from planner.ocp.transcription import NLP
from planner.replan.result import ReplanResult
from planner.result import PlanResult

__all__ = ["checked_first_plan", "guess_from_plan", "plan_segment_durations_s"]


def plan_segment_durations_s(plan) -> np.ndarray:
    """The durations [s] of a plan's segments (between the start, its waypoints and the goal), shape (K,):
    from :attr:`PlanResult.waypoint_times_s <planner.result.PlanResult.waypoint_times_s>` or
    :attr:`ReplanResult.waypoint_times_s <planner.replan.result.ReplanResult.waypoint_times_s>`."""
    edges = np.concatenate([[0.0], np.asarray(plan.waypoint_times_s, float), [float(plan.duration_s)]])
    return np.diff(edges)


def checked_first_plan(plan, segment_count: int, wheel_count: int, name: str = "first_plan"):
    """``plan`` when it can seed a re-planner's solve (a plan of voltages, ``segment_count`` segments and
    ``wheel_count`` wheels, of positive finite duration).

    Raises
    ------
    TypeError
        Neither a :class:`~planner.result.PlanResult` nor a :class:`ReplanResult`.
    ValueError
        No plan in it (a failed solve), a plan of accelerations (``cones``), another number of
        wheels or of segments (waypoints + 1); the message names ``name``.
    """
    if not isinstance(plan, (PlanResult, ReplanResult)):
        raise TypeError(f"{name} must be a PlanResult (planner.solve.api.solve) or a ReplanResult, "
                        f"got {type(plan).__name__}")
    T = float(plan.duration_s)
    controls = plan.controls
    if controls is None or not len(plan.t_s) or not (math.isfinite(T) and T > 0):
        raise ValueError(f"{name} has no motion to start from (status {getattr(plan.status, 'value', plan.status)}, "
                         f"duration {T} s)")
    if controls.kind not in ("voltage", "voltage_ramp"):
        raise ValueError(f"{name}: its controls are {controls.kind!r}, the re-planner needs a plan of voltages "
                         "(constraint set 'full' or 'no_slip_off')")
    if np.shape(controls.voltages_V)[1] != wheel_count:
        raise ValueError(f"{name}: voltages of {np.shape(controls.voltages_V)[1]} wheels, the robot has {wheel_count}")
    if segment_count > 1 and len(plan.waypoint_times_s) != segment_count - 1:
        raise ValueError(f"{name}: {len(plan.waypoint_times_s)} waypoint times, the problem has "
                         f"{segment_count - 1} waypoints")
    return plan


def guess_from_plan(nlp: NLP, plan, alpha=None) -> np.ndarray:
    """The primal guess of ``nlp`` (a re-planner's held or ramped voltages) from a plan of voltages.

    The states at the mesh and collocation times of ``nlp`` at the plan's duration (the plan's
    re-simulated states, linearly interpolated); held voltages: each interval's average of the plan's
    voltages (:meth:`ControlPlan.span_average_V <planner.result.ControlPlan.span_average_V>`); ramped
    voltages (``nlp.model`` with the voltages as states): the plan's voltages at those times
    (:meth:`ControlPlan.voltages_at <planner.result.ControlPlan.voltages_at>`) and the slew rates from their
    differences [V/s].

    Parameters
    ----------
    nlp : NLP
    plan : PlanResult or ReplanResult
        Held or ramped voltages (:func:`checked_first_plan`).
    alpha : ndarray, shape (N,), optional
        Mesh fractions of the guess (e.g. the plan's segment durations over the phases' counts);
        uniform by default.

    Returns
    -------
    ndarray
        The scaled decision vector.
    """
    T = float(plan.duration_s)
    controls = plan.controls
    t_plan, X_plan = np.asarray(plan.t_s, float), np.asarray(plan.states, float)
    ramp = isinstance(nlp.model, RampModel)
    tk, _ = nlp.node_times(T, alpha)
    if ramp:
        E = controls.voltages_at(tk)                                # (N+1, n) [V]
        U = np.diff(E, axis=0) / np.maximum(np.diff(tk), 1e-12)[:, None]
    else:
        U = controls.span_average_V(tk[:-1], tk[1:])                # (N, n) [V]

    def state_at(t):
        X = np.column_stack([np.interp(t, t_plan, X_plan[:, i]) for i in range(X_plan.shape[1])])
        return np.column_stack([X, controls.voltages_at(t)]) if ramp else X

    return nlp.guess(T, state_at, lambda _midpoints: U, alpha)   # U: on this mesh's intervals already
