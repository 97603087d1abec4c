"""Typed results of the planner: :class:`PlanResult`, nested by meaning.

A :class:`PlanResult` holds

* ``trajectory`` -- :class:`Trajectory`, the dense re-simulated motion on the check grid;
* ``controls`` -- :class:`ControlPlan`, the plan's own held controls and switching times;
* ``check`` -- :class:`~planner.check.verification.Verification`, the independent re-simulation check
  (its record lives with the check);
* ``solver`` -- :class:`SolverStats`, what the optimizer did;
* ``provenance`` -- :class:`Provenance`, which problem, robot and constraint set, and notes.

Every record is built by keyword. The most used figures are also properties of the result
(``result.duration_s``, ``result.states``, ``result.voltages_V`` ...).
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from planner.check.field import segment_masks
from planner.check.verification import Verification
from planner.motion.baselines import PeakMixin, Samples
from planner.robot.model import HEADING, POSE, TWIST, to_world


class Status(str, enum.Enum):
    """Outcome of a planner run."""

    VERIFIED = "verified"          #: solved and passed the independent re-simulation check
    UNVERIFIED = "unverified"      #: solved, but the re-simulation check failed
    SOLVER_FAILED = "solver_failed"  #: IPOPT did not converge from any start
    INFEASIBLE = "infeasible"      #: the boundary conditions cannot be met (detected up front)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Trajectory:
    """A dense trajectory on the check grid (each interval sampled at both ends under its own control).

    Attributes
    ----------
    t_s : ndarray, shape (n,)
        Times [s].
    states : ndarray, shape (n, 6)
        ``(x, y, phi, vx_body, vy_body, omega)`` [m, m, rad, m/s, m/s, rad/s].
    accelerations : ndarray, shape (n, 3)
        World accelerations ``(xddot, yddot, phiddot)`` [m/s^2, m/s^2, rad/s^2].
    wheel_speeds_rad_s : ndarray, shape (n, N)
        Wheel speeds (derived from the body velocity).
    traction_N : ndarray, shape (n, N)
        Traction forces of the ground on the wheels.
    voltages_V : ndarray, shape (n, N)
        Motor voltages in force at each time.
    """

    t_s: np.ndarray
    states: np.ndarray
    accelerations: np.ndarray
    wheel_speeds_rad_s: np.ndarray
    traction_N: np.ndarray
    voltages_V: np.ndarray


@dataclasses.dataclass(frozen=True, kw_only=True)
class ControlPlan:
    """The plan's own controls, held on each interval.

    Attributes
    ----------
    times_s : ndarray, shape (K+1,)
        Switching times [s]; control ``k`` holds on ``[times_s[k], times_s[k+1])``.
    values : ndarray, shape (K, nu)
        Voltages [V] (``kind="voltage"``), voltage slew rates [V/s] (``"voltage_ramp"``: the
        voltages ramp linearly between ``node_voltages_V``) or world accelerations
        [m/s^2, m/s^2, rad/s^2] (``"acceleration"``, the ``cones`` set).
    kind : str
        ``"voltage"``, ``"voltage_ramp"`` or ``"acceleration"``.
    voltages_V : ndarray, shape (K, N)
        Held voltages [V]; for a ramp, the voltage at each interval's start; for ``cones``, the
        voltages the EOM needs at each interval start. :meth:`voltages_at` gives them at any time.
    node_voltages_V : ndarray, shape (K+1, N), or None
        A ramp's voltages at the switching times [V] (``None`` for held controls).
    """

    times_s: np.ndarray
    values: np.ndarray
    kind: str
    voltages_V: np.ndarray
    node_voltages_V: np.ndarray | None = None

    @property
    def continuous(self) -> bool:
        """The voltages ramp linearly between the switching times (``kind == "voltage_ramp"``)."""
        return self.node_voltages_V is not None

    def voltages_at(self, t) -> np.ndarray:
        """The voltages [V] in force at times ``t`` [s], shape (n, N): held, or ramped between nodes."""
        t = np.atleast_1d(np.asarray(t, float))
        if self.continuous:
            E = self.node_voltages_V
            return np.column_stack([np.interp(t, self.times_s, E[:, i]) for i in range(E.shape[1])])
        held = self.voltages_V
        k = np.clip(np.searchsorted(self.times_s, t, side="right") - 1, 0, max(len(held) - 1, 0))
        return held[k]

    def span_average_V(self, a, b) -> np.ndarray:
        """The plan's average voltage [V] over each span ``[a_k, b_k]`` [s], shape (n, N).

        Exact for ramped (piecewise-linear) and held (piecewise-constant) voltages
        (:meth:`~planner.result.ControlPlan.voltages_at`); a span of zero length gets the voltages at
        ``a_k`` (at a switch of held voltages: the interval's that starts there).
        """
        a = np.atleast_1d(np.asarray(a, float))
        b = np.maximum(np.atleast_1d(np.asarray(b, float)), a)
        t = np.asarray(self.times_s, float)
        if self.continuous:     # integral of the linear interpolation of the node voltages
            E = np.asarray(self.node_voltages_V, float)
            area = np.vstack([np.zeros((1, E.shape[1])), np.cumsum(0.5 * np.diff(t)[:, None] * (E[:-1] + E[1:]), 0)])

            def integral(x):
                k = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 1)
                return area[k] + 0.5 * (x - t[k])[:, None] * (E[k] + self.voltages_at(x))
        else:                       # integral of the held voltages
            held = np.asarray(self.voltages_V, float)
            area = np.vstack([np.zeros((1, held.shape[1])), np.cumsum(np.diff(t)[:, None] * held, 0)])

            def integral(x):
                k = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(held) - 1)
                return area[k] + (x - t[k])[:, None] * held[k]
        h = b - a
        out = self.voltages_at(a)
        span = h > 0
        out[span] = (integral(b[span]) - integral(a[span])) / h[span, None]
        return out


@dataclasses.dataclass(frozen=True, kw_only=True)
class SolverStats:
    """What the optimizer did.

    Attributes
    ----------
    solve_time_s : float
        Wall time of the whole run (all starts and meshes) [s].
    iterations : int
        IPOPT iterations of the kept solution's final solve.
    intervals : int
        Final mesh size ``K``.
    degree : int
    scheme : str
    starts_tried, starts_converged : int
    start_durations_s : tuple of float
        Durations [s] of the converged starts on the first mesh.
    mesh_change : float
        Relative change of ``T`` between the last two meshes (accuracy estimate).
    mesh_history : tuple of (int, float)
        ``(intervals, duration_s)`` of each mesh solved.
    solver_status : str
        IPOPT's return status of the kept solve.
    phase_intervals : tuple of int
        Intervals of each segment's phase on the final mesh (``(intervals,)`` with one segment).
    duration_error_estimate_s : float
        Richardson's estimate of the final duration's discretisation error from the last two
        meshes (:func:`planner.solve.strategy.duration_error_estimate`) [s]; ``nan`` after one mesh.
    linear_solver : str
        IPOPT's linear solver (``"ldl"``, omniplan's LDLᵀ, or ``"mumps"``; :mod:`planner.linsolve.kkt`).
    linear_solver_fallbacks : int
        IPOPT solves of this plan that did not converge with the LDLᵀ and were solved again with
        MUMPS (:class:`planner.linsolve.kkt.FallbackSolver`).
    """

    solve_time_s: float
    iterations: int
    intervals: int
    degree: int
    scheme: str
    starts_tried: int = 0
    starts_converged: int = 0
    start_durations_s: tuple = ()
    mesh_change: float = 0.0
    mesh_history: tuple = ()
    solver_status: str = ""
    phase_intervals: tuple = ()
    duration_error_estimate_s: float = float("nan")
    linear_solver: str = ""
    linear_solver_fallbacks: int = 0


@dataclasses.dataclass(frozen=True, kw_only=True)
class Provenance:
    """Where a plan comes from.

    Attributes
    ----------
    problem_name : str
    constraints : str
        Constraint set (``full``, ``cones``, ``no_slip_off``).
    robot : Robot
    kind : str
        ``"optimal"``.
    notes : tuple of str
        What was tried (fallbacks, back-offs) and anything a user should know.
    """

    problem_name: str
    constraints: str
    robot: object
    kind: str = "optimal"
    notes: tuple = ()


@dataclasses.dataclass(frozen=True, kw_only=True)
class SegmentSummary:
    """One segment (phase) of a plan: from one waypoint (or the start) to the next (or the goal).

    Attributes
    ----------
    index : int
        0 for start to the first waypoint, ``len(waypoints)`` for the last waypoint to the goal.
    start_s : float
        When the segment begins [s].
    duration_s : float
        Its duration [s].
    peak_speed_m_s : float
        Largest translational speed in it on the check grid [m/s].
    """

    index: int
    start_s: float
    duration_s: float
    peak_speed_m_s: float

    def to_dict(self) -> dict:
        """JSON form."""
        return dataclasses.asdict(self)


def segment_summaries(sim, phase_times_s) -> tuple:
    """One :class:`SegmentSummary` per segment of a re-simulated plan.

    Parameters
    ----------
    sim : Resimulation or Trajectory
        Dense states on the check grid.
    phase_times_s : array_like, shape (K+1,)
        Segment start times and the duration [s].
    """
    v = np.hypot(*to_world(sim.states[:, HEADING], sim.states[:, TWIST])[:, :2].T)
    out = []
    for k, mask in enumerate(segment_masks(sim.t_s, phase_times_s)):
        out.append(SegmentSummary(index=k, start_s=float(phase_times_s[k]),
                                  duration_s=float(phase_times_s[k + 1] - phase_times_s[k]),
                                  peak_speed_m_s=float(v[mask].max()) if mask.any() else 0.0))
    return tuple(out)


@dataclasses.dataclass(frozen=True, kw_only=True)
class PlanResult(PeakMixin):
    """A time-optimal plan, its independent check and how it was found.

    Attributes
    ----------
    status : Status
    duration_s : float
        Motion duration ``T`` [s].
    trajectory : Trajectory
    controls : ControlPlan
    check : Verification
    solver : SolverStats
    provenance : Provenance
    segments : tuple of SegmentSummary
        The plan's segments between waypoints (one segment without waypoints).
    solver_state : object or None
        Internal: the primal-dual point and the NLP it belongs to, so that a re-solve on the same
        NLP can restart IPOPT from it.
    """

    status: Status
    duration_s: float
    trajectory: Trajectory
    controls: ControlPlan
    check: Verification
    solver: SolverStats
    provenance: Provenance
    segments: tuple = ()
    solver_state: object = dataclasses.field(default=None, repr=False, compare=False)

    # -------------------------------------------------------------- short cuts
    @property
    def verified(self) -> bool:
        """True only when the independent check passed."""
        return self.status is Status.VERIFIED

    @property
    def robot(self):
        """The robot planned for."""
        return self.provenance.robot

    @property
    def problem_name(self) -> str:
        return self.provenance.problem_name

    @property
    def constraints(self) -> str:
        return self.provenance.constraints

    @property
    def kind(self) -> str:
        return self.provenance.kind

    @property
    def notes(self) -> tuple:
        return self.provenance.notes

    @property
    def times_s(self) -> np.ndarray:
        """Control switching times [s], shape (K+1,)."""
        return self.controls.times_s

    @property
    def voltages_V(self) -> np.ndarray:
        """Held voltages [V], shape (K, N)."""
        return self.controls.voltages_V

    @property
    def control_kind(self) -> str:
        return self.controls.kind

    @property
    def t_s(self) -> np.ndarray:
        """Times [s] of the dense trajectory, shape (n,)."""
        return self.trajectory.t_s

    @property
    def states(self) -> np.ndarray:
        """Dense states ``(x, y, phi, vx_body, vy_body, omega)``, shape (n, 6)."""
        return self.trajectory.states

    @property
    def accelerations(self) -> np.ndarray:
        return self.trajectory.accelerations

    @property
    def traction_N(self) -> np.ndarray:
        return self.trajectory.traction_N

    @property
    def voltages_on_grid_V(self) -> np.ndarray:
        return self.trajectory.voltages_V

    @property
    def wheel_speeds_rad_s(self) -> np.ndarray:
        return self.trajectory.wheel_speeds_rad_s

    @property
    def intervals(self) -> int:
        return self.solver.intervals

    @property
    def degree(self) -> int:
        return self.solver.degree

    @property
    def scheme(self) -> str:
        return self.solver.scheme

    @property
    def solve_time_s(self) -> float:
        return self.solver.solve_time_s

    @property
    def iterations(self) -> int:
        return self.solver.iterations

    @property
    def mesh_change(self) -> float:
        return self.solver.mesh_change

    @property
    def mesh_history(self) -> tuple:
        return self.solver.mesh_history

    @property
    def starts_tried(self) -> int:
        return self.solver.starts_tried

    @property
    def starts_converged(self) -> int:
        return self.solver.starts_converged

    @property
    def waypoint_times_s(self) -> tuple:
        """When each waypoint is reached [s] (the start of segments 1, 2, ...)."""
        return tuple(seg.start_s for seg in self.segments[1:])

    def segment_of(self, t) -> np.ndarray:
        """The segment index in force at times ``t`` [s], shape (n,) int (a waypoint's time belongs
        to the segment that starts there); all zeros without segments."""
        t = np.atleast_1d(np.asarray(t, float))
        if len(self.segments) <= 1:
            return np.zeros(t.shape, int)
        starts = np.array([seg.start_s for seg in self.segments[1:]])
        return np.searchsorted(starts, t, side="right")

    # ------------------------------------------------------------------ samples
    def samples(self) -> Samples:
        """The dense re-simulated trajectory as world-frame samples."""
        X = self.states
        vel = to_world(X[:, HEADING], X[:, TWIST])
        return Samples(self.t_s, X[:, POSE], vel, self.accelerations)

    def sample(self, t) -> Samples:
        """World-frame samples at times ``t`` [s] (linear interpolation of the dense check grid)."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        s = self.samples()

        def interp(Y):
            return np.column_stack([np.interp(t, s.t, Y[:, i]) for i in range(Y.shape[1])])

        return Samples(t, interp(s.pose), interp(s.velocity), interp(s.acceleration))

    def sample_state(self, t) -> np.ndarray:
        """States ``(x, y, phi, vx_body, vy_body, omega)`` at times ``t``, shape (n, 6) (interpolated)."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        X = self.states
        return np.column_stack([np.interp(t, self.t_s, X[:, i]) for i in range(X.shape[1])])

    def summary(self) -> dict:
        """The JSON object of ``omniplan solve`` (``optimal`` entry)."""
        c, s = self.check, self.solver
        return {
            "duration_s": self.duration_s, "status": self.status.value, "verified": self.verified,
            "constraints": self.constraints, "wheels": int(self.robot.wheel_count) if self.robot else None,
            "solve_time_s": s.solve_time_s,
            "iterations": s.iterations, "intervals": s.intervals, "degree": s.degree,
            "scheme": s.scheme, "starts_tried": s.starts_tried,
            "starts_converged": s.starts_converged,
            "start_durations_s": list(s.start_durations_s), "mesh_change": s.mesh_change,
            "mesh_history": [list(m) for m in s.mesh_history], "phase_intervals": list(s.phase_intervals),
            "duration_error_estimate_s": (None if not np.isfinite(s.duration_error_estimate_s)
                                          else s.duration_error_estimate_s),
            "max_voltage_ratio": c.max_voltage_ratio, "max_traction_ratio": c.max_traction_ratio,
            "max_wheel_speed_ratio": c.max_wheel_speed_ratio,
            "goal_position_error_m": c.goal_position_error_m, "goal_phi_error_rad": c.goal_phi_error_rad,
            "goal_velocity_error_m_s": c.goal_velocity_error_m_s,
            "goal_omega_error_rad_s": c.goal_omega_error_rad_s,
            "check": c.to_dict(), "solver_status": s.solver_status, "linear_solver": s.linear_solver,
            "linear_solver_fallbacks": s.linear_solver_fallbacks, "notes": list(self.notes),
            "peak_speed_m_s": self.peak_speed_m_s if len(self.t_s) else 0.0,
            "peak_accel_m_s2": self.peak_accel_m_s2 if len(self.t_s) else 0.0,
            "waypoint_times_s": list(self.waypoint_times_s),
            "min_clearance_m": None if not np.isfinite(c.min_clearance_m) else c.min_clearance_m,
            "segments": [seg.to_dict() for seg in self.segments],
        }

    def describe(self) -> str:
        """One human-readable paragraph."""
        c, s = self.check, self.solver
        return (f"optimal ({self.constraints}): duration {self.duration_s:.3f} s, status {self.status.value}; "
                f"mesh {s.intervals} intervals (degree {s.degree} {s.scheme}), last mesh change "
                f"{100 * s.mesh_change:.2f} %; starts converged {s.starts_converged}/{s.starts_tried}; "
                f"solve {s.solve_time_s:.2f} s, {s.iterations} iterations\n"
                f"  check ({c.integrator}, {c.grid_points} points): voltage {c.max_voltage_ratio:.4f}, "
                f"traction {c.max_traction_ratio:.4f}, wheel speed {c.max_wheel_speed_ratio:.4f} of limits; "
                f"goal error {c.goal_position_error_m:.2e} m, {c.goal_phi_error_rad:.2e} rad, "
                f"{c.goal_velocity_error_m_s:.2e} m/s"
                + ("" if c.verified else "\n  NOT verified: " + "; ".join(c.reasons)))
