"""The kept warm point of a re-planner and its library of earlier optima (:class:`KeptMixin`, a part
of :class:`~planner.replan.replanner.Replanner`): what a solve keeps as the next warm start, the
nearer earlier optimum an update starts from instead (:mod:`planner.replan.library`), and, after a
solve, whose boundary conditions the kept point is and what goes into the library."""

from __future__ import annotations

import numpy as np

from planner.replan.library import WarmEntry
from planner.replan.result import ReplanResult, ReplanStatus
from planner.solve.compiled import Job


class KeptMixin:
    """The kept point of a :class:`~planner.replan.replanner.Replanner` (its ``_point``, ``_converged``,
    back-off factors ``_scale``, the kept point's key ``_kept_key``) and its ``library``."""

    def _keep(self, sol, stopped: bool = False) -> None:
        """Keep ``sol``'s primal-dual point as the next warm start; a converged one also as
        :attr:`_converged` (``stopped``: an iterate a deadline stopped, resumed only under a deadline)."""
        self._point = tuple(np.asarray(sol[k], float).ravel() for k in ("x", "lam_x", "lam_g"))
        if not stopped:
            self._converged = self._point

    def _from_library(self, key) -> None:
        """Start from the nearest earlier optimum (:meth:`WarmLibrary.nearer
        <planner.replan.library.WarmLibrary.nearer>`) when it is nearer ``key`` than the kept point."""
        entry = self.library.nearer(key, self._kept_key)
        if entry is not None:
            self._point = self._converged = entry.point
            self._scale, self._kept_key = entry.scale, entry.key

    def _noted_point(self, res: ReplanResult, job: Job, key, kept) -> None:
        """After a solve of boundary conditions ``key``: the point kept since ``kept`` is theirs, and a
        verified optimum goes into the library."""
        if self._point is not kept:
            self._kept_key = key
        if res.status == ReplanStatus.OK and res.source == "optimum" and getattr(job, "escape", None) is None:
            self.library.add(WarmEntry(key=key, point=self._converged, scale=self._scale))


__all__ = ["KeptMixin"]
