"""A warm optimum that is a detour (:data:`planner.replan.solving.DETOUR_FACTOR`): the uneven
three-wheel robot (friction 0.25) starting a crossing among moving circles from a plan of other
boundary conditions, against the main planner's cold solve of the same crossing among the same
circles."""

import dataclasses

import numpy as np
import pytest

import planner.replan.solving as solving
from planner.problem.frozen import load_problem
from planner.replan.obstacles import circle_obstacles
from planner.replan.replanner import Replanner
from planner.replan.result import boundary_state
from planner.runs.replan_bench import _Opponents
from planner.solve.api import solve
from tests.conftest import ROOT

CROSSING = f"""name: uneven3_crossing
robot: {ROOT / "models" / "uneven_3wheel.yaml"}
start: {{x: -1.0, y: -0.7, phi: 0.3, speed: 0.4, heading_deg: 40.0}}
goal:  {{x: 1.1, y: 0.5, phi: -0.2, speed: 0.3, heading_deg: 10.0}}
"""


def _first_crossing(problem, factor, monkeypatch):
    """The re-planner's plan of the opponents scenario's first crossing (seed 0) with ``factor``."""
    monkeypatch.setattr(solving, "DETOUR_FACTOR", factor)
    rp = Replanner(problem, intervals=20, control="ramp", scheme="radau", max_obstacles=6)
    gen = _Opponents(problem, np.random.default_rng(0))
    start, goal, dt, _ = gen.next(None)
    obstacles = gen.obstacles()
    return rp.update(start=start, goal=goal, shift_s=dt, obstacles=obstacles), (start, goal, obstacles)


@pytest.mark.slow
def test_a_detour_is_solved_again_from_the_cubic_and_the_shorter_kept(tmp_path, monkeypatch):
    path = tmp_path / "crossing.yaml"
    path.write_text(CROSSING)
    problem = load_problem(path)
    factor = solving.DETOUR_FACTOR
    plan, (start, goal, obstacles) = _first_crossing(problem, factor, monkeypatch)
    assert plan.verified, plan.reason
    q = problem.replace(start=boundary_state(start, problem.start, "start"),
                        goal=boundary_state(goal, problem.goal, "goal"))
    q = q.replace(field_layout=dataclasses.replace(q.field_layout, obstacles=circle_obstacles(obstacles, 99)))
    cold = solve(q, refine=False)                 # the main planner: its own mesh, multi-start
    assert cold.verified
    assert plan.duration_s <= 1.03 * cold.duration_s
    assert plan.fallback                           # the cubic's solve, not the warm one
    # without the second solve the warm start ends in the detour
    detour, _ = _first_crossing(problem, float("inf"), monkeypatch)
    assert detour.duration_s > 2.0 * cold.duration_s
    assert detour.duration_s > factor * detour.duration_lower_bound_s    # what the rule tests
