"""What a :class:`~planner.replan.replanner.Replanner` is built from: its planner (held or ramped
voltages), its options, its jobs (obstacle places that a start inside a circle relaxes) and its
solvers."""

from __future__ import annotations

import dataclasses

from planner.ocp.field_limits import ObstacleSlot
from planner.problem.frozen import Problem
from planner.replan.escape import EscapeBoundary, EscapeSlot
from planner.replan.solvers import build_cold_solver
from planner.solve.compiled import Job, Planner
from planner.solve.options import SolverOptions


def held_problem(problem: Problem) -> Problem:
    """``problem`` with held voltages (``planner.control: hold``) where the settings have that choice."""
    if getattr(problem.settings, "control", "hold") != "hold":
        return problem.with_settings(control="hold")
    return problem


def replanner_options(options: SolverOptions) -> SolverOptions:
    """``options`` as the re-planner uses them: the NLP expanded to SX (it is solved again and again),
    IPOPT's tolerance 1e-6; the rest (the linear solver, the check's tolerances ...) as given."""
    return dataclasses.replace(options, expand=True, tol=1e-6)


def held_planner(problem: Problem, options: SolverOptions | None = None, extra_limits: tuple = (),
                 control: str = "hold") -> Planner:
    """The :class:`Planner` of ``problem`` with the voltages held per interval (the re-planner's model),
    or ramped (``control="ramp"``: the voltages are states, their slew rates the controls).

    Raises
    ------
    ValueError
        When the planning model is not the EOM with that control (``cones``, or a planner without it).
    """
    ps = problem.settings
    slew = getattr(ps, "smooth", None) if control == "ramp" else None
    try:
        planner = Planner(problem.robot, ps.constraints, options, ps.facets, extra_limits=extra_limits,
                          control=control, slew_V_s=slew)
    except TypeError:   # a Planner without a choice of voltage control holds them
        planner = Planner(problem.robot, ps.constraints, options, ps.facets, extra_limits=extra_limits)
    model, n = planner.model, problem.robot.wheel_count
    nx = 6 + (n if control == "ramp" else 0)
    if not planner.cset.dynamic or model.nx != nx or model.nu != n:
        raise ValueError(f"the re-planner needs {'ramped' if control == 'ramp' else 'held'} voltages on the EOM: "
                         "constraint set 'full' or 'no_slip_off'")
    return planner


@dataclasses.dataclass(frozen=True)
class CompiledSolvers:
    """One compiled NLP of the re-planner with its warm and cold solvers and its deadline clock."""

    nlp: object
    warm: object
    cold: object
    clock: object


class LazyCold:
    """The cold solver of an NLP (:func:`~planner.replan.solvers.build_cold_solver`, with IPOPT's
    iteration ``callback``), built when first called (the escape's: only its fallbacks use one)."""

    def __init__(self, nlp, options, solver: str, callback=None):
        self._args, self._solver = (nlp, options, solver, callback), None

    def _built(self):
        if self._solver is None:
            self._solver = build_cold_solver(*self._args)
        return self._solver

    def __call__(self, **kwargs):
        return self._built()(**kwargs)

    def stats(self) -> dict:
        return self._built().stats()


#: The re-planner's default mesh is Hermite-Simpson from this many intervals on (degree-3 Radau below).
HS_FROM_INTERVALS = 60


class ReplanJob(Job):
    """A :class:`Job` of the re-planner: with ``escape_slots`` its obstacle places are
    :class:`~planner.replan.escape.EscapeSlot` s, and its attribute ``escape``
    (:class:`~planner.replan.escape.Escape`, ``None`` when the start is clear) fills their escape
    parameters through :meth:`boundary`; ``interval_scale`` is the back-off factors its solve is
    bounded by (``Boundary.interval_scale``; carried over from the previous update, None: none)."""

    escape = None
    interval_scale = None

    def __init__(self, planner, problem, obstacle_slots: int = 0, per_solve_waypoints: bool = False,
                 escape_slots: bool = False):
        super().__init__(planner, problem, obstacle_slots=obstacle_slots, per_solve_waypoints=per_solve_waypoints)
        if escape_slots:
            self.constraints = tuple(EscapeSlot.of(c) if type(c) is ObstacleSlot else c for c in self.constraints)
        self.places = {j: k for k, j in enumerate(j for j, o in enumerate(self.layout.obstacles)
                                                  if any(o is c for c in self.slotted))}  # obstacles[j] -> place

    def boundary(self, margins, interval_scale: dict | None = None):
        b = super().boundary(margins, interval_scale)
        if self.escape is None:
            return b
        places = tuple((self.places[c.index], self.escape.slot_parameters(i))
                       for i, c in enumerate(self.escape.circles))
        return EscapeBoundary(**{f.name: getattr(b, f.name) for f in dataclasses.fields(b)}, escape_slots=places)


__all__ = ["HS_FROM_INTERVALS", "CompiledSolvers", "LazyCold", "ReplanJob", "held_planner", "held_problem",
           "replanner_options"]
