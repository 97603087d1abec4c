"""One IPOPT solve of a transcribed problem, its independent check, and initial guesses.

:class:`Attempt` is the record of one solve: the solution, the dense re-simulation of its
controls and the verdict. The guess builders turn a kinematic motion (the cubic baseline), an
earlier attempt (a finer mesh) or an earlier plan (re-planning) into an NLP starting point.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

from planner.check.field import check_field
from planner.check.resimulate import Resimulation, resimulate_accelerations, resimulate_ramps, resimulate_voltages
from planner.check.verdict import verify
from planner.motion.baselines import Samples
from planner.ocp.models import RampModel
from planner.ocp.transcription import NLP
from planner.robot.model import HEADING, POSE, TWIST, to_world


@dataclasses.dataclass(frozen=True)
class SolverState:
    """A primal-dual point of one NLP, for a warm re-solve on the same NLP.

    Attributes
    ----------
    planner : Planner
        The planner that owns ``nlp``.
    nlp : NLP
    alpha : ndarray, shape (N,)
        The mesh fractions it was solved on.
    x, lam_x, lam_g : ndarray
        Primal solution and multipliers.
    """

    planner: object
    nlp: NLP
    alpha: np.ndarray
    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray


class Attempt:
    """One IPOPT solve and its verification.

    Parameters
    ----------
    job : planner.solve.compiled.Job
        The problem being solved (robot, boundary conditions, options).
    nlp : NLP
    sol : dict
        IPOPT's solution (``x``, ``lam_x``, ``lam_g``).
    stats : dict
        IPOPT's statistics.
    margins : planner.problem.Margins
        The margins this solve used.
    alpha_used : ndarray, shape (N,)
        The mesh fractions of the solve.
    dense : bool
        Check on the dense grid of a returned plan (with ramped voltages at least
        ``ramp_rows_hz`` points per second, so that the rows of ``trajectory.csv`` pass too);
        ``False``: on ``check_factor * (degree + 1) + 1`` points per interval only (the
        multi-start and the race, whose plans are not returned; :meth:`rechecked` makes it dense).
    interval_scale : dict or None
        The per-interval limit factors of the solve (:attr:`planner.ocp.limits.Boundary.interval_scale`).
    """

    def __init__(self, job, nlp: NLP, sol: dict, stats: dict, margins, alpha_used, dense: bool = True,
                 interval_scale: dict | None = None):
        self.nlp = nlp
        self.margins = margins
        self.interval_scale = interval_scale
        self.alpha_used = np.asarray(alpha_used)
        self.solver_state = SolverState(job.planner, nlp, self.alpha_used, np.asarray(sol["x"]).ravel(),
                                        np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
        self.values = nlp.unpack(sol["x"])
        self.T = self.values["T"]
        self.success = bool(stats.get("success")) or stats.get("return_status") == "Solved_To_Acceptable_Level"
        self.status = str(stats.get("return_status"))
        self.iterations = int(stats.get("iter_count", 0))
        self.intervals = nlp.layout.N
        H = np.maximum(self.values["H"], 0.0)
        self.times = np.concatenate([[0.0], np.cumsum(H)])
        self.alpha = H / H.sum() if H.sum() > 0 else nlp.uniform()
        self.dense = bool(dense)
        self._job = job
        self.ppi = self._grid(job)
        self._sim = self._verdict = None
        #: ``{factor: Attempt}``: this attempt solved on finer meshes by the race
        #: (:func:`planner.solve.strategy.race_leg`)
        self.race_legs: dict = {}

    def _grid(self, job) -> int:
        """Points per interval of this attempt's check grid."""
        nlp, H = self.nlp, np.diff(self.times)
        ppi = job.options.check_factor * (nlp.layout.d + 1) + 1
        if self.dense and isinstance(nlp.model, RampModel) and len(H):   # rows >= ramp_rows_hz: held, they pass
            ppi = max(ppi, min(int(np.ceil(H.max() * job.options.ramp_rows_hz)) + 1, 4001))
        return ppi

    def _check(self) -> None:
        """Re-simulate the controls on this attempt's grid and judge the result."""
        job = self._job
        self._sim = resimulate(job, self.nlp, self.times, self.values, self.ppi)
        g = job.problem.goal
        check = verify(job.robot, self._sim, g.pose, g.velocity, g.phi_free, job.constraints,
                       job.options.tolerances, job.integrator_description, job.problem.field,
                       phase_times_s=self.phase_times_s)
        self._verdict = check_field(check, self._sim, job.problem, self.phase_times_s, job.options.tolerances)

    @property
    def sim(self) -> Resimulation:
        """The dense re-simulation of this attempt's controls (made when first asked for: the
        multi-start's starts that are not raced are never re-simulated)."""
        if self._sim is None:
            self._check()
        return self._sim

    @property
    def check(self):
        """The verdict of the re-simulation (:class:`~planner.check.verification.Verification`, field included)."""
        if self._verdict is None:
            self._check()
        return self._verdict

    def rechecked(self, job) -> "Attempt":
        """This attempt, checked on the dense grid (itself when it already was)."""
        if self.dense:
            return self
        out = copy.copy(self)
        out.dense = True
        out._job = job
        out.ppi = out._grid(job)
        out._sim = out._verdict = None
        return out

    @property
    def phase_times_s(self) -> np.ndarray:
        """When each segment (phase) starts, and the duration at the end [s], shape (K+1,)."""
        return self.times[self.nlp.method.phase_starts]

    @property
    def verified(self) -> bool:
        return self.success and self.check.verified


def resimulate(job, nlp: NLP, times, values: dict, ppi: int) -> Resimulation:
    """The dense re-simulation of a solution's controls (held voltages, ramped voltages from the plan's
    start voltages, or held accelerations for ``cones``); ``values`` as from :meth:`NLP.unpack`."""
    U = values["U"]
    model = nlp.model
    if isinstance(model, RampModel):   # the plan's own start voltages, then its slew rates
        start = job.x_start(model)
        x0 = np.concatenate([start, values["X"][0, len(start):]])
        return resimulate_ramps(job.robot, x0, times, U, ppi, job.planner.integrator)
    if job.cset.dynamic:
        return resimulate_voltages(job.robot, job.x_start(model), times, U, ppi, job.planner.integrator)
    return resimulate_accelerations(job.robot, job.x_start(nlp.model), times, U, ppi)


def bent(samples: Samples, T: float, amplitude: float) -> Samples:
    """The motion with ``amplitude * sin(pi t / T)`` [rad] added to its heading profile."""
    if amplitude == 0 or T <= 0:
        return samples
    w = math.pi / T
    t = samples.t
    pose, vel, acc = samples.pose.copy(), samples.velocity.copy(), samples.acceleration.copy()
    pose[:, HEADING] += amplitude * np.sin(w * t)
    vel[:, HEADING] += amplitude * w * np.cos(w * t)
    acc[:, HEADING] -= amplitude * w * w * np.sin(w * t)
    return Samples(t, pose, vel, acc)


def _interpolator(t, Y):
    """``t' -> Y(t')`` by linear interpolation, column by column."""
    t, Y = np.asarray(t, float), np.asarray(Y, float)
    return lambda tt: np.column_stack([np.interp(tt, t, Y[:, i]) for i in range(Y.shape[1])])


def _held(times, U):
    """``t' -> U[k]`` for ``times[k] <= t' < times[k+1]``."""
    times, U = np.asarray(times, float), np.asarray(U, float)
    return lambda tm: U[np.clip(np.searchsorted(times, tm, side="right") - 1, 0, len(U) - 1)]


def guess_from_motion(nlp: NLP, motion, T: float, amplitude: float, alpha) -> np.ndarray:
    """Guess from a kinematic motion (the cubic), stretched to duration ``T`` and heading-bent."""
    scale = T / motion.duration_s if motion.duration_s > 0 else 1.0
    tt = np.linspace(0, motion.duration_s, 801)
    s = motion.sample(tt)
    s = bent(Samples(tt * scale, s.pose, s.velocity / scale, s.acceleration / scale**2), T, amplitude)
    X, U = nlp.model.guess_from_motion(s)
    return nlp.guess(T, _interpolator(s.t, X), _interpolator(s.t, U), alpha)


def guess_from_attempt(nlp: NLP, prev: Attempt, alpha) -> np.ndarray:
    """Guess for ``nlp`` (a finer mesh, or tighter margins) from a previous solution."""
    P = prev.values
    tk, tc = prev.nlp.node_times(P["T"], prev.alpha)
    t_all = np.concatenate([tk, tc])
    X_all = np.vstack([P["X"], P["Xc"]])
    order = np.argsort(t_all, kind="stable")
    return nlp.guess(P["T"], _interpolator(t_all[order], X_all[order]), _held(prev.times, P["U"]), alpha)


def guess_from_result(nlp: NLP, result, alpha) -> np.ndarray:
    """Guess for ``nlp`` from a previous plan (a re-solve with new boundary conditions)."""
    X = result.states
    if isinstance(nlp.model, RampModel):
        X = np.column_stack([X, result.trajectory.voltages_V])
    if nlp.model.world_velocity_in_state:
        X = np.column_stack([X[:, POSE], to_world(X[:, HEADING], X[:, TWIST])])
    U = result.controls.values
    return nlp.guess(result.duration_s, _interpolator(result.t_s, X), _held(result.times_s, U), alpha)
