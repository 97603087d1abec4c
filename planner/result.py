"""Typed results of the planner: :class:`PlanResult` and its :class:`Verification`."""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from .baselines import PeakMixin, Samples


class Status(str, enum.Enum):
    """Outcome of a planner run."""

    VERIFIED = "verified"          #: solved and passed the independent re-simulation check
    UNVERIFIED = "unverified"      #: solved, but the re-simulation check failed
    SOLVER_FAILED = "solver_failed"  #: IPOPT did not converge from any start
    INFEASIBLE = "infeasible"      #: the boundary conditions cannot be met (detected up front)


@dataclasses.dataclass(frozen=True)
class Verification:
    """Figures of the independent check of a plan (dense re-simulation through the EOM).

    Attributes
    ----------
    verified : bool
        All ratios <= ``ratio_tolerance`` and all goal errors within their tolerances.
    max_voltage_ratio, max_traction_ratio, max_wheel_speed_ratio : float
        Largest ``|E_i|/e``, ``|T_i|/(mu m g/3)``, ``|w_i|/u`` on the check grid (limits
        before planning margins).
    goal_position_error_m, goal_phi_error_rad, goal_velocity_error_m_s, goal_omega_error_rad_s : float
        Distance of the re-simulated final state from the goal.
    grid_points : int
        Number of samples of the check grid.
    integrator : str
        What re-simulated the plan.
    checked_limits : tuple of str
        The limits the constraint set promises (``"voltage"``, ``"traction"``, ``"wheel_speed"``).
    reasons : tuple of str
        Why ``verified`` is false (empty when true).
    field_violation_m : float
        Largest excursion outside the problem's field bounds [m] (0 inside or without bounds).
    """

    verified: bool
    max_voltage_ratio: float
    max_traction_ratio: float
    max_wheel_speed_ratio: float
    goal_position_error_m: float
    goal_phi_error_rad: float
    goal_velocity_error_m_s: float
    goal_omega_error_rad_s: float
    grid_points: int
    integrator: str
    checked_limits: tuple = ("voltage", "traction", "wheel_speed")
    reasons: tuple = ()
    field_violation_m: float = 0.0

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        d = dataclasses.asdict(self)
        d["checked_limits"] = list(self.checked_limits)
        d["reasons"] = list(self.reasons)
        return d


@dataclasses.dataclass(frozen=True)
class PlanResult(PeakMixin):
    """A time-optimal plan, its solver statistics and its independent check.

    Attributes
    ----------
    problem_name : str
    status : Status
    constraints : str
        Name of the constraint set (``full``, ``cones``, ``no_slip_off``).
    duration_s : float
        Motion duration ``T`` [s].
    times_s : ndarray, shape (K+1,)
        Control switching times [s]; control ``k`` holds on ``[times_s[k], times_s[k+1])``.
    voltages_V : ndarray, shape (K, 3)
        Held motor voltages [V] (for ``cones``: the voltages the EOM needs at each interval
        start, from inverse dynamics; the plan itself holds accelerations).
    t_s : ndarray, shape (n,)
        Times [s] of the dense re-simulated trajectory (the check grid).
    states : ndarray, shape (n, 6)
        Re-simulated states ``(x, y, phi, w1, w2, w3)`` on ``t_s``.
    accelerations : ndarray, shape (n, 3)
        World accelerations ``(xddot, yddot, phiddot)`` on ``t_s`` (under the interval's own control).
    traction_N : ndarray, shape (n, 3)
        Traction forces on ``t_s``.
    voltages_on_grid_V : ndarray, shape (n, 3)
        Voltage in force at each ``t_s``.
    check : Verification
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
        Durations of the converged starts on the final mesh.
    mesh_change : float
        Relative change of ``T`` between the last two meshes (accuracy estimate).
    mesh_history : tuple of (int, float)
        ``(intervals, duration_s)`` of each mesh solved.
    solver_status : str
        IPOPT's return status of the kept solve.
    notes : tuple of str
        What was tried (fallbacks) and anything a user should know.
    controls : ndarray, shape (K, 3)
        The plan's own held controls: voltages [V] (dynamic sets) or world accelerations
        [m/s^2, m/s^2, rad/s^2] (``cones``).
    control_kind : str
        ``"voltage"`` or ``"acceleration"``.
    solver_state : dict or None
        The NLP's primal-dual solution (internal: lets ``solve(..., warm_start=result)`` restart
        IPOPT from it when the mesh is the same).
    """

    problem_name: str
    status: Status
    constraints: str
    duration_s: float
    times_s: np.ndarray
    voltages_V: np.ndarray
    t_s: np.ndarray
    states: np.ndarray
    accelerations: np.ndarray
    traction_N: np.ndarray
    voltages_on_grid_V: np.ndarray
    check: Verification
    solve_time_s: float
    iterations: int
    intervals: int
    degree: int
    scheme: str
    starts_tried: int
    starts_converged: int
    start_durations_s: tuple
    mesh_change: float
    mesh_history: tuple
    solver_status: str
    robot: object = None
    notes: tuple = ()
    kind: str = "optimal"
    controls: np.ndarray | None = None
    control_kind: str = "voltage"
    solver_state: dict | None = dataclasses.field(default=None, repr=False, compare=False)

    @property
    def verified(self) -> bool:
        """True only when the independent check passed."""
        return self.status is Status.VERIFIED

    def samples(self) -> Samples:
        """The dense re-simulated trajectory as world-frame samples."""
        vel = self.robot.world_velocity(self.states[:, 2], self.states[:, 3:])
        return Samples(self.t_s, self.states[:, :3], vel, self.accelerations)

    def sample(self, t) -> Samples:
        """World-frame samples at times ``t`` [s] (linear interpolation of the dense check grid)."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        s = self.samples()

        def interp(Y):
            return np.column_stack([np.interp(t, s.t, Y[:, i]) for i in range(Y.shape[1])])

        return Samples(t, interp(s.pose), interp(s.velocity), interp(s.acceleration))

    def sample_state(self, t) -> np.ndarray:
        """States ``(x, y, phi, w1, w2, w3)`` at times ``t``, shape (n, 6) (interpolated)."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration_s)
        return np.column_stack([np.interp(t, self.t_s, self.states[:, i]) for i in range(6)])

    def summary(self) -> dict:
        """The JSON object of ``omniplan solve`` (``optimal`` entry)."""
        c = self.check
        return {
            "duration_s": self.duration_s, "status": self.status.value, "verified": self.verified,
            "constraints": self.constraints, "solve_time_s": self.solve_time_s,
            "iterations": self.iterations, "intervals": self.intervals, "degree": self.degree,
            "scheme": self.scheme, "starts_tried": self.starts_tried,
            "starts_converged": self.starts_converged,
            "start_durations_s": list(self.start_durations_s), "mesh_change": self.mesh_change,
            "mesh_history": [list(m) for m in self.mesh_history],
            "max_voltage_ratio": c.max_voltage_ratio, "max_traction_ratio": c.max_traction_ratio,
            "max_wheel_speed_ratio": c.max_wheel_speed_ratio,
            "goal_position_error_m": c.goal_position_error_m, "goal_phi_error_rad": c.goal_phi_error_rad,
            "goal_velocity_error_m_s": c.goal_velocity_error_m_s,
            "goal_omega_error_rad_s": c.goal_omega_error_rad_s,
            "check": c.to_dict(), "solver_status": self.solver_status, "notes": list(self.notes),
            "peak_speed_m_s": self.peak_speed_m_s if len(self.t_s) else 0.0,
            "peak_accel_m_s2": self.peak_accel_m_s2 if len(self.t_s) else 0.0,
        }

    def describe(self) -> str:
        """One human-readable paragraph."""
        c = self.check
        return (f"optimal ({self.constraints}): duration {self.duration_s:.3f} s, status {self.status.value}; "
                f"mesh {self.intervals} intervals (degree {self.degree} {self.scheme}), last mesh change "
                f"{100 * self.mesh_change:.2f} %; starts converged {self.starts_converged}/{self.starts_tried}; "
                f"solve {self.solve_time_s:.2f} s, {self.iterations} iterations\n"
                f"  check ({c.integrator}, {c.grid_points} points): voltage {c.max_voltage_ratio:.4f}, "
                f"traction {c.max_traction_ratio:.4f}, wheel speed {c.max_wheel_speed_ratio:.4f} of limits; "
                f"goal error {c.goal_position_error_m:.2e} m, {c.goal_phi_error_rad:.2e} rad, "
                f"{c.goal_velocity_error_m_s:.2e} m/s"
                + ("" if c.verified else "\n  NOT verified: " + "; ".join(c.reasons)))
