"""The GIF of a plan among moving circles: the circles move with the robot, frame by frame."""

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from planner.motion.baselines import CubicTrajectory
from planner.plots.motion import _draw_animated_layout, animate_motions
from planner.problem.layout import CircleObstacle, FieldLayout


def test_moving_circles_are_animated_where_their_prediction_puts_them(table3, tmp_path):
    moving = CircleObstacle(center=(0.0, 1.0), radius_m=0.1, velocity_m_s=(0.5, 0.0))
    layout = FieldLayout(obstacles=(CircleObstacle(center=(1.0, 0.0), radius_m=0.2), moving))
    ax = Figure().add_subplot(1, 1, 1)
    drawn = _draw_animated_layout(ax, layout, 0.09)
    assert [ob for ob, _ in drawn] == [moving] and drawn[0][1].center == (0.0, 1.0)
    assert [p.get_gid() for p in ax.patches].count("obstacle") == 1        # the static one, drawn once
    motion = CubicTrajectory.through(np.zeros(3), np.zeros(3), np.array([1.0, 1.0, 0.0]), np.zeros(3), 2.0)
    gif = animate_motions({"cubic": motion}, table3.robot, tmp_path / "m.gif", frames=12, layout=layout)
    im = Image.open(gif)
    assert im.n_frames == 12
    first = np.asarray(im.convert("RGB"), float)
    im.seek(11)
    last = np.asarray(im.convert("RGB"), float)
    assert np.abs(first - last).max() > 0                                  # things moved
