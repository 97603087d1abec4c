"""What one re-plan returns: :class:`ReplanResult` and its :class:`ReplanStatus`; start and goal dicts."""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping

import numpy as np

from planner.motion.baselines import Samples
from planner.problem.frozen import BoundaryState
from planner.robot.model import HEADING, POSE, TWIST, to_world

#: Keys of a start or goal dict (world frame: m, m, rad, m/s, m/s, rad/s).
STATE_KEYS = ("x", "y", "phi", "vx", "vy", "omega")


class ReplanStatus(str, enum.Enum):
    """Outcome of one :meth:`Replanner.update`."""

    OK = "ok"                          #: solved; verified unless the check is off
    UNVERIFIED = "unverified"          #: solved, but the re-simulation check failed
    NOT_CONVERGED = "not_converged"    #: the solver failed (also from the cubic guess, if tried)
    INFEASIBLE = "infeasible"          #: bad boundary conditions, found before any solve
    STOPPING = "stopping"              #: a stop: under a deadline (or, with ``stop_on_failure``, without a plan)


@dataclasses.dataclass(frozen=True, kw_only=True)
class ReplanResult:
    """One re-planned motion.

    Attributes
    ----------
    status : ReplanStatus
    reason : str
        Why it is not OK (or a note: "check off", the start's escape from circles it is inside);
        "" when OK and verified and the start was clear.
    duration_s : float
        Duration ``T`` [s] (``nan`` without a solution).
    verified : bool
        The re-simulation check ran and passed (never True with the check off).
    solve_time_s : float
        Wall time of the update (bounds, solve, check) [s].
    iterations : int
        Solver iterations (the fallback's included).
    times_s : ndarray, shape (K+1,)
        Control switching times [s].
    voltages_V : ndarray, shape (K, N)
        Held voltages [V]; for a ramp (``Replanner(control="ramp")``), each interval's start voltage.
    node_voltages_V : ndarray, shape (K+1, N), or None
        A ramp's voltages at the switching times [V] (linear between them); ``None``: held.
    slew_V_s : ndarray, shape (K, N), or None
        A ramp's slew rates [V/s] per interval; ``None``: held.
    t_s : ndarray, shape (n,)
        Times of ``states`` [s]: the check grid, or the mesh and collocation points with the check off.
    states : ndarray, shape (n, 6)
        ``(x, y, phi, vx_body, vy_body, omega)`` [m, m, rad, m/s, m/s, rad/s].
    accelerations : ndarray, shape (n, 3)
        World accelerations [m/s^2, m/s^2, rad/s^2].
    check : Verification or None
        The check's figures (None with the check off or without a solution).
    timings_s : dict
        ``bounds``, ``solve``, ``check`` wall times [s].
    fallback : bool
        Whether the solve from the cubic guess was needed.
    source : str
        What the plan is (:data:`planner.replan.deadline.SOURCES`): ``"optimum"`` (the solver
        converged), ``"iterate"`` (under a deadline: the stopped solve's last iterate, which verified),
        ``"shifted"`` (under a deadline: the previous plan from the new start's time on)
        or ``"stop"`` (under a deadline: the fastest stop, status STOPPING); ``""`` without a plan.
    duration_lower_bound_s : float
        A lower bound [s] on the duration of any motion to the goal
        (:func:`planner.solve.preflight.duration_lower_bound_s`; ``nan`` when not computed).
    waypoint_times_s : tuple of float
        When each waypoint is reached [s] (the mesh times where the segments meet), as
        :attr:`PlanResult.waypoint_times_s <planner.result.PlanResult.waypoint_times_s>`; ``()``
        without waypoints or without a solved plan.
    escape : tuple of EscapeNote
        One :class:`~planner.replan.escape.EscapeNote` per circle the start's footprint was inside
        (``Replanner(escape=True)``, the default): how deep, when the re-simulated footprint is out of
        it and when the reference escape is; ``()`` when the start was clear. ``reason`` then says it
        too (``"escaping obstacles[0]: the start is 0.052 m inside, out at t = 0.180 s ..."``), also
        when the plan is OK and verified.
    """

    status: ReplanStatus
    reason: str = ""
    duration_s: float = math.nan
    verified: bool = False
    solve_time_s: float = 0.0
    iterations: int = 0
    times_s: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    voltages_V: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 0)))
    t_s: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    states: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 6)))
    accelerations: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 3)))
    check: object = None
    timings_s: dict = dataclasses.field(default_factory=dict)
    fallback: bool = False
    source: str = ""
    duration_lower_bound_s: float = math.nan
    node_voltages_V: np.ndarray | None = None
    slew_V_s: np.ndarray | None = None
    waypoint_times_s: tuple = ()
    escape: tuple = ()

    @property
    def controls(self):
        """The plan's controls as a :class:`~planner.result.ControlPlan` (held voltages, or a ramp),
        ``None`` without a plan: what the simulator feeds forward."""
        from planner.result import ControlPlan

        if not len(self.times_s):
            return None
        if self.node_voltages_V is not None:
            return ControlPlan(times_s=self.times_s, values=self.slew_V_s, kind="voltage_ramp",
                               voltages_V=self.voltages_V, node_voltages_V=self.node_voltages_V)
        return ControlPlan(times_s=self.times_s, values=self.voltages_V, kind="voltage", voltages_V=self.voltages_V)

    def sample(self, t) -> Samples:
        """World-frame samples at times ``t`` [s], shape (n,) (clipped to ``[0, T]``; linear
        interpolation of :attr:`states`; ``nan`` without a solution)."""
        t = np.atleast_1d(np.asarray(t, float))
        if len(self.t_s) == 0:
            nan = np.full((len(t), 3), np.nan)
            return Samples(t, nan, nan.copy(), nan.copy())
        tc = np.clip(t, 0.0, self.t_s[-1])
        X = self.states
        vel = to_world(X[:, HEADING], X[:, TWIST])

        def interp(Y):
            return np.column_stack([np.interp(tc, self.t_s, Y[:, i]) for i in range(Y.shape[1])])

        return Samples(t, interp(X[:, POSE]), interp(vel), interp(self.accelerations))


def boundary_state(value, default: BoundaryState, which: str) -> BoundaryState:
    """A :class:`BoundaryState` from a dict of :data:`STATE_KEYS` (missing keys: ``default``'s).

    Raises
    ------
    ValueError
        Unknown keys, a non-number, or a heading given for a goal whose heading is free (or the
        reverse): the compiled NLP has one heading mode.
    """
    if value is None:
        return default
    if isinstance(value, BoundaryState):
        if value.phi_free != default.phi_free:
            raise ValueError(f"{which}: phi_free={value.phi_free}, but the compiled NLP has {default.phi_free}")
        return value
    if not isinstance(value, Mapping):
        raise ValueError(f"{which}: expected a dict of {STATE_KEYS} or a BoundaryState, got {type(value).__name__}")
    unknown = sorted(set(value) - set(STATE_KEYS))
    if unknown:
        raise ValueError(f"{which}: unknown key(s) {unknown}; expected some of {STATE_KEYS}")
    if default.phi_free and "phi" in value:
        raise ValueError(f"{which}: the problem's goal heading is free; 'phi' cannot be given")
    old = dict(zip(STATE_KEYS, tuple(default.pose) + tuple(default.velocity), strict=True))
    try:
        v = {k: float(value.get(k, old[k])) for k in STATE_KEYS}
    except (TypeError, ValueError):
        raise ValueError(f"{which}: every value must be a number, got {dict(value)!r}") from None
    return BoundaryState(pose=(v["x"], v["y"], v["phi"]), velocity=(v["vx"], v["vy"], v["omega"]),
                         phi_free=default.phi_free)



__all__ = ["STATE_KEYS", "ReplanResult", "ReplanStatus", "boundary_state"]
