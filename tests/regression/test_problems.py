"""The shipped problems are the regression suite: each is loaded by the project's own loader
and solved on a fixed coarse mesh; its ``expect:`` entry says what must come out."""

import pytest

from planner.errors import InfeasibleProblem
from planner.field.problem_baseline import baseline_motion
from planner.ocp.transcription import Collocation
from planner.problem.frozen import load_problem
from planner.solve.api import solve
from tests.conftest import PROBLEMS

BOUNDARY = [p for p in PROBLEMS if load_problem(p).start is not None]


@pytest.mark.slow
@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_every_problem_loads(path):
    p = load_problem(path)
    assert p.name
    if p.start is not None:
        try:
            assert baseline_motion(p).duration_s >= 0
        except InfeasibleProblem:
            assert p.expect == "infeasible", f"{path.name}: its baseline is infeasible but expect is {p.expect}"


@pytest.mark.slow
@pytest.mark.parametrize("path", BOUNDARY, ids=lambda p: p.stem)
def test_problem_outcome_matches_expect(path):
    p = load_problem(path)
    if p.expect is None:
        pytest.skip(f"{path.name} states no expect: entry")
    try:
        # a free move on one coarse mesh; a field problem (its obstacles need more points) through the
        # default pipeline from its own first mesh, one start
        if p.field_layout.empty:
            r = solve(p, method=Collocation(30, 3), starts=1, refine=False)
        else:
            r = solve(p, starts=1)
    except InfeasibleProblem as exc:
        assert p.expect == "infeasible", f"{path.name}: reported infeasible: {exc}"
        assert str(exc)
        return
    if p.expect == "verified":
        assert r.verified, r.describe()
        # an independent check of the goal: the result's own re-simulated end
        assert r.check.goal_position_error_m < 2e-3
    else:
        assert not r.verified, r.describe()
        assert r.check.reasons or r.notes
