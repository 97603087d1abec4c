"""Figures of the cones, of motions inside them and of planner results (matplotlib): the facade.

The figures live in three modules; this one re-exports their public names, so
``from planner import plotting`` and ``from planner.plots import ...`` keep working:

* :mod:`planner.plots.cones` -- :func:`plot_cone_3d` (the actuator cube and its image for three
  wheels, the polytope with its faces for N), :func:`plot_cone_views`, :func:`cone_section`,
  :func:`cube_scale`, :func:`plot_motion_in_cones`, :func:`write_cone_plots`;
* :mod:`planner.plots.motion` -- :func:`plot_paths` (with the robot's N wheels),
  :func:`plot_speed_accel`, :func:`plot_actuators`, :func:`actuator_histories`,
  :func:`animate_motions`, :func:`wheel_positions`, :func:`write_solution_plots`;
* :mod:`planner.plots.bench` -- :func:`plot_bench`, :func:`write_bench_plot`;

with the shared helpers (motions, samples, colours, saving) in :mod:`planner.plots.common`.

Every ``plot_*`` function builds and returns a :class:`matplotlib.figure.Figure` with the
object-oriented API (no ``pyplot``, so no GUI backend is needed); the ``write_*`` functions
save them as PNG files. Nothing here solves anything, and no core module imports these (the
CLI imports them lazily).
"""

from __future__ import annotations

from planner.plots.bench import plot_bench, write_bench_plot
from planner.plots.common import cone_section, polytope_edges
from planner.plots.cones import (
    CUBE_EDGES,
    CUBE_FACES,
    CUBE_VERTICES,
    cube_scale,
    plot_cone_3d,
    plot_cone_views,
    plot_motion_in_cones,
    write_cone_plots,
)
from planner.plots.motion import (
    actuator_histories,
    animate_motions,
    plot_actuators,
    plot_paths,
    plot_speed_accel,
    write_solution_plots,
)
from planner.plots.robot import robot_shapes, wheel_positions

__all__ = [
    "CUBE_EDGES", "actuator_histories", "animate_motions", "cone_section", "cube_scale",
    "plot_actuators", "plot_bench", "plot_cone_3d", "plot_cone_views", "plot_motion_in_cones",
    "plot_paths", "plot_speed_accel", "wheel_positions", "write_bench_plot", "write_cone_plots",
    "write_solution_plots",
    # new with the split / N wheels
    "CUBE_FACES", "CUBE_VERTICES", "polytope_edges", "robot_shapes",
]
