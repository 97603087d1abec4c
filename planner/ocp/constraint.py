"""The limit contract: the base class every constraint derives from and what it is given.

:class:`Constraint` (a limit's name, margin, where it applies, its rows or box bounds and its own
check), :class:`Where` (where a row constraint applies), :class:`Box` (the decision variables' bounds
that box constraints narrow) and :class:`Boundary` (the numbers of one solve that the bounds read).
The two canonical forms and how the transcription, the check and the back-off use them are described
in :mod:`planner.ocp.limits`, which re-exports these names.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

__all__ = ["Boundary", "Box", "Constraint", "Where"]


class Where(str, enum.Enum):
    """Where a row constraint applies."""

    POINTS = "points"        #: every constraint point of every interval, under that interval's control
    INTERVAL = "interval"    #: once per interval, on the held control alone
    START = "start"          #: the first mesh point
    GOAL = "goal"            #: the last mesh point (under the last interval's control)
    WAYPOINT = "waypoint"    #: the mesh point where phase ``waypoint`` starts (under the arriving control)


@dataclasses.dataclass
class Box:
    """Bounds on the scaled decision variables, narrowed by the box constraints.

    Arrays are in physical units here (the NLP scales them): ``X`` (nx, N+1) mesh points,
    ``Xc`` (nx, d N) collocation points, ``U`` (nu, N) controls; each has ``lo`` and ``hi``.
    """

    X_lo: np.ndarray
    X_hi: np.ndarray
    Xc_lo: np.ndarray
    Xc_hi: np.ndarray
    U_lo: np.ndarray
    U_hi: np.ndarray
    phase_starts: np.ndarray | None = None

    def phase_nodes(self, phase: int) -> tuple[slice, slice]:
        """Mesh points (both ends included) and collocation columns of ``phase``."""
        N = self.X_lo.shape[1] - 1
        starts = np.array([0, N]) if self.phase_starts is None else np.asarray(self.phase_starts)
        d = self.Xc_lo.shape[1] // N
        a, b = int(starts[phase]), int(starts[phase + 1])
        return slice(a, b + 1), slice(a * d, b * d)

    def node(self, waypoint: int) -> int:
        """The mesh point of phase boundary ``waypoint`` (where phase ``waypoint`` starts)."""
        return int(self.phase_starts[waypoint])

    def phase_states(self, index, lo, hi, phase: int, interval_factor=None) -> None:
        """Intersect the bounds of state components ``index`` with ``[lo, hi]`` on one phase.

        ``interval_factor`` (N,), optional: ``lo`` and ``hi`` times the factor of each interval at
        its collocation points, and times the smaller of the two adjacent intervals' at a mesh point.
        """
        nodes, cols = self.phase_nodes(phase)
        f_nodes = f_cols = 1.0
        if interval_factor is not None:
            f = np.asarray(interval_factor, float)[nodes.start:nodes.stop - 1]
            f_cols = np.repeat(f, (cols.stop - cols.start) // max(len(f), 1))
            f_nodes = np.minimum(np.append(f, f[-1]), np.insert(f, 0, f[0]))
        for X_lo, X_hi, sl, fac in ((self.X_lo, self.X_hi, nodes, f_nodes), (self.Xc_lo, self.Xc_hi, cols, f_cols)):
            X_lo[index, sl] = np.maximum(X_lo[index, sl], lo * fac)
            X_hi[index, sl] = np.minimum(X_hi[index, sl], hi * fac)

    def states(self, index, lo, hi, nodes=slice(None), collocation: bool = True) -> None:
        """Intersect the bounds of state components ``index`` with ``[lo, hi]`` at mesh ``nodes``."""
        self.X_lo[index, nodes] = np.maximum(self.X_lo[index, nodes], lo)
        self.X_hi[index, nodes] = np.minimum(self.X_hi[index, nodes], hi)
        if collocation:
            self.Xc_lo[index] = np.maximum(self.Xc_lo[index], lo)
            self.Xc_hi[index] = np.minimum(self.Xc_hi[index], hi)

    def fix(self, index, value, node: int) -> None:
        """Fix state components ``index`` at mesh ``node`` to ``value``."""
        self.X_lo[index, node] = value
        self.X_hi[index, node] = value

    def controls(self, lo, hi) -> None:
        """Intersect every control's bounds with ``[lo, hi]`` (arrays of shape (nu,))."""
        self.U_lo = np.maximum(self.U_lo, np.asarray(lo, float)[:, None])
        self.U_hi = np.minimum(self.U_hi, np.asarray(hi, float)[:, None])


@dataclasses.dataclass(frozen=True)
class Boundary:
    """The numbers of one solve that constraints read when their bounds are set.

    Attributes
    ----------
    x_start, x_goal : ndarray, shape (nx,)
        Model states at the start and the goal (the goal's heading ignored when free).
    goal_velocity_world : ndarray, shape (3,)
        Goal world velocity ``(xdot, ydot, phidot)`` [m/s, m/s, rad/s].
    margins : planner.problem.Margins
        Fractions of the limits kept in reserve.
    field : tuple ((x_min, x_max), (y_min, y_max)) or None
        Field bounds [m].
    interval_scale : dict or None
        ``{limit name: ndarray (N,)}``: factors (<= 1) on that limit's row bounds in each mesh
        interval, on top of the margin (the local back-off of :func:`planner.solve.backoff.back_off`).
    obstacles : tuple of CircleObstacle
        The circles in the NLP's obstacle slots this solve (:class:`planner.ocp.field_limits.ObstacleSlot`;
        a slot past the end is empty).
    waypoints : tuple of Waypoint
        The waypoints of this solve (:class:`planner.problem.layout.Waypoint`, positions [m], headings
        [rad], windows [s]), in order, one per phase boundary: the numbers a
        :class:`~planner.ocp.field_limits.WaypointLimit` and an
        :class:`~planner.ocp.field_limits.ArrivalWindow` read (a re-planner's update may move them on
        the same NLP). Empty: each constraint's own waypoint.
    """

    x_start: np.ndarray
    x_goal: np.ndarray
    goal_velocity_world: np.ndarray
    margins: object
    field: tuple | None = None
    interval_scale: dict | None = None
    obstacles: tuple = ()
    waypoints: tuple = ()


class Constraint:
    """Base class: a limit with a name, the margin that shrinks it and where it applies.

    Subclasses override :meth:`expression` (row constraints) and/or :meth:`narrow` (box
    constraints). Instances must be immutable and hashable: the NLP is cached by them.
    """

    name = "constraint"
    where = Where.POINTS
    #: attribute of :class:`~planner.problem.frozen.Margins` that shrinks this limit ("" for none)
    margin = ""
    #: ``-hi <= g <= hi`` when True, else ``g <= hi``
    two_sided = True
    #: whether the rows depend on the control; a state-only row is not repeated at an interval's start,
    #: which is the previous interval's end (and, for the first interval, the given start state)
    uses_control = True
    #: whether the rows depend on the time [s from the plan's start] (a moving obstacle, a time
    #: window): the transcription then calls ``expression(model, x, u, t)`` with the point's time
    uses_time = False
    #: numbers the rows read per solve, given through the NLP's parameters (an obstacle slot's
    #: position and motion): the transcription then calls ``expression(model, x, u, t, theta)`` with
    #: its ``theta`` (shape (parameters,)) and fills it from ``parameter_values(boundary)``
    parameters = 0
    #: the phase (segment) a :attr:`Where.POINTS` / :attr:`Where.INTERVAL` row applies on; None: all
    phase = None
    #: the phase boundary a :attr:`Where.WAYPOINT` constraint applies at (1 = the first waypoint)
    waypoint = None
    #: the power of the measured ratio in the rows (a row on a squared speed: 2): the back-off
    #: multiplies a row's bounds by ``(kept / ratio) ** ratio_power`` where the check found it exceeded
    ratio_power = 1
    #: the limit holds exactly between the collocation points when it holds at them (a bound on a
    #: held or linearly ramped control): a finer mesh cannot help it
    exact_between_points = False
    #: a box limit that reads its per-interval back-off factors from :attr:`Boundary.interval_scale`
    #: itself (a row limit's factors are applied to its rows by the transcription)
    reads_interval_scale = False

    @property
    def label(self) -> str:
        """The limit's key in :attr:`planner.check.verification.Verification.limits`: its name, with the
        segment (phase) it applies on when it applies on one (``segment_speed[1]``)."""
        return self.name if self.phase is None else f"{self.name}[{self.phase}]"

    @property
    def scale_key(self) -> str:
        """The key of this limit's per-interval back-off factors in :attr:`Boundary.interval_scale`
        (its name: every constraint of a kind shares them; an obstacle slot has its own)."""
        return self.name

    def ratios(self, robot, sim, phase_times_s=None):
        """The use of this limit at each point of a re-simulation, as a fraction of the limit.

        Parameters
        ----------
        robot : Robot
        sim : planner.check.resimulate.Resimulation
            The dense re-simulation (``t_s`` (n,), ``states`` (n, 6), ``controls``, ``voltages_V``,
            ``traction_N``, ``wheel_speeds_rad_s``, ``accelerations``).
        phase_times_s : ndarray, shape (K+1,), optional
            Segment start times and the duration [s] (for a limit on one segment).

        Returns
        -------
        ndarray, shape (n,), or None
            ``1`` at the limit itself (before planning margins); 0 where it does not apply.
            ``None``: not a limit the check measures (boundary conditions; the field's geometry,
            which :mod:`planner.check.field` measures as distances).
        """
        return None

    def excess_reason(self, ratio: float, worst_t_s: float, tol: float) -> str:
        """Why a plan that uses ``ratio`` of this limit (> ``tol``) at ``worst_t_s`` is rejected."""
        return f"{self.label} ratio {ratio:.4f} > {tol}"

    def in_phase(self, t_s, phase_times_s) -> np.ndarray:
        """Mask (n,) of the grid times ``t_s`` on this limit's segment (both ends; all without one)."""
        t = np.asarray(t_s, float)
        if self.phase is None or phase_times_s is None:
            return np.ones(t.shape, bool)
        a, b = float(phase_times_s[self.phase]), float(phase_times_s[self.phase + 1])
        eps = 1e-12 * max(1.0, float(phase_times_s[-1]))
        return (t >= a - eps) & (t <= b + eps)

    def expression(self, model, x, u):
        """Rows ``g`` (CasADi, shape (m,)) at one state ``x`` under control ``u``; ``None``: no rows.

        A constraint with :attr:`uses_time` takes a fourth argument ``t``, the point's time [s]."""
        return None

    def bounds(self, boundary: Boundary, m: int) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` of the ``m`` rows: ``1 - margin`` on each side (or one side)."""
        keep = 1.0 - (getattr(boundary.margins, self.margin) if self.margin else 0.0)
        hi = np.full(m, keep)
        return (-hi if self.two_sided else np.full(m, -np.inf)), hi

    def narrow(self, model, box: Box, boundary: Boundary) -> None:
        """Narrow the variable bounds (box constraints); rows-only constraints do nothing."""

    def __eq__(self, other):
        return type(self) is type(other) and vars(self) == vars(other)

    def __hash__(self):
        return hash((type(self).__name__, tuple(sorted(vars(self).items()))))

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in sorted(vars(self).items()))
        return f"{type(self).__name__}({args})"
