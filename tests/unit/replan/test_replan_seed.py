"""The re-planner started from a given plan (``Replanner(first_plan=...)``, ``Replanner.seed``).

On ``field_benchmark`` (three waypoints, five circles) the cubic guess leads the re-planner's first
solve around the circles on other sides than the main planner's multi-start finds: 100 ramped
Hermite-Simpson intervals give 6.25 s from the cubic against the main planner's verified 5.80 s
(measured). Started from ``solve(p)``, the first solve stays on the main planner's way around
(within 2 % of its duration, on its own coarser mesh with a 0.5 % traction margin: 5.83 s measured)
and its updates go on from there. Held voltages are not tested here: on 100 intervals they are slower
than ramped ones by the physics (the voltage cannot follow the back-EMF within an interval: the main
planner's held plan on 100 intervals is 7.93 s, measured) and the held updates are not verified on
this problem (traction between the collocation points).
"""

import dataclasses
import math

import numpy as np
import pytest

from planner.ocp.transcription import Collocation
from planner.problem.frozen import load_problem
from planner.replan.replanner import Replanner, held_planner
from planner.replan.result import ReplanResult, ReplanStatus
from planner.replan.seeding import guess_from_plan, plan_segment_durations_s
from planner.solve.api import solve
from planner.solve.compiled import Job
from tests.conftest import ROOT

#: the file's waypoints (problems/field_benchmark.yaml), exact points (tolerance 0)
WAYPOINTS = ({"x": -1.5, "y": 1.0}, {"x": 0.0, "y": -1.0}, {"x": 1.5, "y": 1.0})
POS_TOL = 2e-3      # the verdict's default position tolerance [m]


@pytest.fixture(scope="module")
def problem():
    return load_problem(ROOT / "problems" / "field_benchmark.yaml")


@pytest.fixture(scope="module")
def plan(problem):
    """The main planner's plan (ramped voltages, refined to about 200 intervals)."""
    out = solve(problem)
    assert out.verified and out.controls.continuous
    return out


@pytest.fixture(scope="module")
def seeded(problem, plan):
    return Replanner(problem, intervals=100, control="ramp", first_plan=plan)


@pytest.fixture(scope="module")
def cubic(problem):
    return Replanner(problem, intervals=100, control="ramp")


def _positions_at_fractions(t_s, states, fractions):
    """``(x, y)`` [m] of a re-simulation at ``fractions`` of its duration, shape (n, 2)."""
    t = np.asarray(fractions) * t_s[-1]
    return np.column_stack([np.interp(t, t_s, states[:, i]) for i in (0, 1)])


def test_the_seeded_first_solve_is_within_2_percent_of_the_main_planner_and_shorter_than_the_cubics(
        seeded, cubic, plan):
    assert seeded.first_seeded and not cubic.first_seeded
    assert seeded.first_duration_s == pytest.approx(plan.duration_s, rel=0.02)
    assert seeded.first_duration_s < 0.97 * cubic.first_duration_s      # 5.83 against 6.25 s measured
    # the phases follow the plan's segment durations, not the guess path's
    durations = plan_segment_durations_s(plan)
    assert seeded.method.phase_counts == tuple(int(c) for c in np.round(100 * durations / durations.sum()))
    assert seeded.method.phase_counts != cubic.method.phase_counts
    # and the first solve keeps the plan's way around the circles (the cubic's goes another)
    seeded.reset()
    first = seeded.update()
    assert first.verified, first.reason
    f = np.linspace(0.0, 1.0, 201)
    ours = _positions_at_fractions(first.t_s, first.states, f)
    theirs = _positions_at_fractions(plan.t_s, plan.states, f)
    assert np.abs(ours - theirs).max() < 0.1
    np.testing.assert_allclose(first.waypoint_times_s, plan.waypoint_times_s, rtol=0.03)


def test_a_waypoint_moved_by_10_cm_from_the_seeded_point_is_met_on_re_simulation(seeded):
    seeded.reset()
    moved = [dict(w) for w in WAYPOINTS]
    moved[1]["x"] += 0.1
    res = seeded.update(waypoints=moved)
    assert res.status == ReplanStatus.OK and res.verified, res.reason
    assert not res.fallback and res.source == "optimum"
    new, old = np.array([moved[1]["x"], moved[1]["y"]]), np.array([WAYPOINTS[1]["x"], WAYPOINTS[1]["y"]])
    xy = res.states[:, :2]
    assert np.hypot(*(xy - new).T).min() <= POS_TOL            # the re-simulated path passes the new point
    t_k = res.waypoint_times_s[1]
    i = int(np.argmin(np.abs(res.t_s - t_k)))
    assert res.t_s[i] == pytest.approx(t_k, abs=1e-9)          # the waypoint's time is a grid point
    assert math.hypot(*(xy[i] - new)) <= POS_TOL                # ... and there it is at the new point
    assert math.hypot(*(xy[i] - old)) > 0.09
    assert res.duration_s == pytest.approx(seeded.first_duration_s, rel=0.02)


def test_seed_restarts_a_cubic_re_planner_from_a_plan_and_its_updates_go_on_from_there(cubic, seeded, plan):
    cubic.reset()
    seeded.reset()
    res = cubic.seed(seeded.update())            # a ReplanResult (its waypoint times) is a plan too
    assert res.status == ReplanStatus.OK and res.verified, res.reason
    assert res.duration_s == pytest.approx(plan.duration_s, rel=0.02)
    assert res.duration_s < 0.97 * cubic.first_duration_s
    again = cubic.update()                       # warm from the seeded point, not from the first solve's
    assert again.source == "optimum" and not again.fallback
    # the seed's plan was backed off (traction tightened where it was over); the update, untightened,
    # is its neighbour (5.842 against 5.856 s measured; verified or not: the back-off's business)
    assert again.duration_s == pytest.approx(res.duration_s, rel=5e-3)
    assert again.duration_s < 0.97 * cubic.first_duration_s
    cubic.reset()                                # back to the first (cubic) solve's point
    assert cubic.update().duration_s == pytest.approx(cubic.first_duration_s, rel=0.01)


def test_the_guess_interpolates_the_plan_onto_the_mesh(problem, plan, seeded):
    """Ramped: the voltage states are the plan's voltages at the mesh times, the slew rates their
    differences; held (another NLP): each interval's average voltage; both put the phase boundaries
    at the plan's waypoint times, where the plan's states are the waypoints."""
    durations = plan_segment_durations_s(plan)
    held = held_planner(problem.with_settings(control="hold"))
    held_method = Collocation(24, 1, "hermite_simpson").in_proportion(durations)
    held_nlp = held.nlp(held_method, Job(held, problem).constraints)
    for nlp in (seeded.nlp, held_nlp):
        counts = np.asarray(nlp.method.phase_counts)
        alpha = np.repeat(durations / counts, counts) / plan.duration_s
        v = nlp.unpack(guess_from_plan(nlp, plan, alpha))
        tk = np.concatenate([[0.0], np.cumsum(v["H"])])
        assert v["T"] == pytest.approx(plan.duration_s, rel=1e-12)
        np.testing.assert_allclose(tk[nlp.method.phase_starts[1:-1]], plan.waypoint_times_s, rtol=1e-12)
        wp = np.array([[w["x"], w["y"]] for w in WAYPOINTS])
        np.testing.assert_allclose(v["X"][nlp.method.phase_starts[1:-1], :2], wp, atol=POS_TOL)
        if nlp is held_nlp:
            np.testing.assert_allclose(v["U"], plan.controls.span_average_V(tk[:-1], tk[1:]), atol=1e-9)
        else:
            E = plan.controls.voltages_at(tk)
            np.testing.assert_allclose(v["X"][:, 6:], E, atol=1e-9)
            np.testing.assert_allclose(v["U"] * np.diff(tk)[:, None], np.diff(E, axis=0), atol=1e-9)


@pytest.mark.parametrize("bad", [{"duration_s": 5.8}, "plan.json", 5.8], ids=["dict", "str", "float"])
def test_a_first_plan_of_another_type_is_a_type_error_naming_it(problem, bad):
    with pytest.raises(TypeError, match="first_plan"):
        Replanner(problem, intervals=40, first_plan=bad)


def test_a_first_plan_without_a_motion_or_of_other_waypoints_is_a_value_error_naming_it(problem, plan, seeded):
    with pytest.raises(ValueError, match="first_plan"):
        Replanner(problem, intervals=40, first_plan=ReplanResult(status=ReplanStatus.NOT_CONVERGED))
    with pytest.raises(ValueError, match="first_plan.*2 waypoint times.*3 waypoints"):
        Replanner(problem, intervals=40, first_plan=dataclasses.replace(plan, segments=plan.segments[:3]))
    with pytest.raises(TypeError, match="plan"):
        seeded.seed(problem)
