"""The module paths of the flat layout (before the sub-packages), kept for one release.

``import planner.verify`` or ``from planner.limits import TractionLimit`` still work: the old name
is a thin module that forwards to the new one and warns (``DeprecationWarning``) once, when it is
first imported. :data:`MOVED` says where each went.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

#: old module name (under ``planner.``) -> its new home
MOVED = {
    "model": "planner.robot.model", "geometry": "planner.robot.geometry", "table2": "planner.robot.table2",
    "integrate": "planner.robot.integrate", "polytope": "planner.cones.polytope", "bounds": "planner.cones.bounds",
    "baselines": "planner.motion.baselines", "schema": "planner.problem.schema",
    "yaml_read": "planner.problem.yaml_read", "yaml_errors": "planner.problem.yaml_errors",
    "field_geometry": "planner.field.geometry", "field_visibility": "planner.field.visibility",
    "field_guess": "planner.field.guess", "field_paths": "planner.field.paths",
    "field_baseline": "planner.field.baseline", "pipeline": "planner.field.problem_baseline",
    "verify": "planner.check.verdict", "field_check": "planner.check.field",
    "limits": "planner.ocp.limits", "field_limits": "planner.ocp.field_limits",
    "transcription": "planner.ocp.transcription", "derivatives": "planner.ocp.derivatives",
    "constraints": "planner.ocp.models", "collocation_defaults": "planner.ocp.meshes", "kkt": "planner.linsolve.kkt",
    "options": "planner.solve.options", "boundary_check": "planner.solve.preflight", "attempt": "planner.solve.attempt",
    "strategy": "planner.solve.strategy", "backoff": "planner.solve.backoff", "planner": "planner.solve.compiled",
    "parallel": "planner.solve.parallel", "replanner": "planner.replan.replanner",
    "replan_solvers": "planner.replan.solvers", "replan_check": "planner.replan.check",
    "sim_settings": "planner.sim.settings", "sim_gains": "planner.sim.gains", "sim_loop": "planner.sim.loop",
    "sim_plant": "planner.sim.plant", "sim_reference": "planner.sim.reference", "sim_result": "planner.sim.result",
    "sim_replan": "planner.sim.replan", "sim_cli": "planner.sim.problems", "simulation": "planner.sim",
    "output": "planner.io.output", "rosbag_out": "planner.io.bag", "jsonio": "planner.io.jsonable",
    "executors": "planner.runs.executors", "streaming": "planner.runs.streaming", "bench": "planner.runs.bench",
    "sweeps": "planner.runs.sweeps", "robustness": "planner.runs.robustness",
    "replan_bench": "planner.runs.replan_bench",
    "field_reference": "planner.runs.field_reference", "bench_plots": "planner.plots.bench",
    "cone_plots": "planner.plots.cones", "motion_plots": "planner.plots.motion", "field_plots": "planner.plots.field",
    "robot_plots": "planner.plots.robot", "sim_plots": "planner.plots.sim", "plot_common": "planner.plots.common",
    "plotting": "planner.plots", "replan_cli": "planner.cli.replan", "sweep_cli": "planner.cli.sweep",
}


class MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds ``planner.<old>`` for the names of :data:`MOVED`: a module forwarding to the new one."""

    def find_spec(self, fullname, path=None, target=None):
        old = fullname.removeprefix("planner.")
        if fullname.startswith("planner.") and old in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        return None   # a plain module, filled by exec_module

    def exec_module(self, module) -> None:
        new = MOVED[module.__name__.removeprefix("planner.")]
        warnings.warn(f"{module.__name__} moved to {new}; the old path goes in the next release",
                      DeprecationWarning, stacklevel=2)
        real = importlib.import_module(new)
        module.__dict__.update({k: v for k, v in vars(real).items() if not k.startswith("__")})
        module.__getattr__ = lambda name: getattr(real, name)
        module.__doc__ = f"Moved to :mod:`{new}`."


def install() -> None:
    """Put the finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, MovedModules) for f in sys.meta_path):
        sys.meta_path.append(MovedModules())
