"""Planning among moving obstacles and with time windows, checked independently of the optimizer.

A disc crossing the straight way at 1.2 m/s: the plan without it would be hit; the plan with it is
re-simulated by a second integrator (CVODES) and its clearance re-computed against the disc's own
closed-form motion; its duration is compared with the independent multiple-shooting reference
(:mod:`planner.runs.field_reference`, which writes the disc's motion itself). Time windows: a
waypoint's ``not_before_s`` later than its free arrival holds exactly, the check rejects a plan
outside a window, and the up-front bound never exceeds a real plan's arrival times."""

import types

import numpy as np
import pytest

from planner.check.field import check_field
from planner.check.verdict import Tolerances
from planner.errors import InfeasibleProblem
from planner.problem.frozen import load_problem
from planner.runs.field_reference import reference_solve
from planner.solve.api import solve
from planner.solve.preflight import check_windows, speed_bound_m_s
from tests.conftest import ROOT
from tests.integration.test_field_planning import _independent_resim

CROSSING = f"""name: crossing
robot: {ROOT / "models" / "ssl_4wheel.yaml"}
start: {{x: 0, y: 0, phi: 0}}
goal: {{x: 3, y: 0, phi: 0}}
"""
DISC = "obstacles:\n  - {circle: {x: 1.5, y: -1.0, radius: 0.09}, velocity: {x: 0, y: 1.2}}\n"


def _disc_at(t):
    """The crossing disc's centre, written here from the problem's numbers."""
    t = np.asarray(t, float)
    return np.column_stack([np.full_like(t, 1.5), -1.0 + 1.2 * t])


def _gap(t, xy, R):
    return np.hypot(*(np.asarray(xy) - _disc_at(t)).T) - 0.09 - R


@pytest.fixture(scope="module")
def ssl4_robot():
    from planner.problem.frozen import load_robot

    return load_robot(ROOT / "models" / "ssl_4wheel.yaml")


@pytest.fixture(scope="module")
def crossing(tmp_path_factory):
    d = tmp_path_factory.mktemp("crossing")
    (d / "free.yaml").write_text(CROSSING)
    (d / "disc.yaml").write_text(CROSSING + DISC)
    return load_problem(d / "free.yaml"), load_problem(d / "disc.yaml")


@pytest.mark.slow
def test_a_crossing_disc_is_dodged_in_time(crossing):
    free_problem, problem = crossing
    R = problem.robot.footprint_radius_m
    free = solve(free_problem)
    assert _gap(free.t_s, free.states[:, :2], R).min() < -0.05     # planned without it, the disc hits
    plan = solve(problem)
    assert plan.verified, plan.check.reasons
    sim = _independent_resim(plan, problem)                       # a second integrator
    assert np.max(np.abs(sim.states[-1, :2] - [3.0, 0.0])) < 2e-3
    gap = _gap(sim.t_s, sim.states[:, :2], R)
    assert gap.min() >= -1e-3                                      # clear of the disc where it really is
    assert gap.min() < 0.02                                        # and it did have to dodge it
    assert plan.check.min_clearance_m == pytest.approx(_gap(plan.t_s, plan.states[:, :2], R).min(), abs=1e-6)
    assert plan.duration_s > free.duration_s
    ref = reference_solve(problem, plan=plan, substeps=2, obstacle_margin_m=0.003)   # its own RK4 mesh
    assert ref.converged and ref.min_clearance_m >= -1e-6
    assert plan.duration_s <= 1.02 * ref.duration_s
    assert plan.duration_s >= 0.97 * ref.duration_s


@pytest.mark.slow
def test_a_waypoint_window_later_than_the_free_arrival_holds_exactly(tmp_path):
    text = (ROOT / "problems" / "field_stop_and_turn.yaml").read_text().replace("../models", str(ROOT / "models"))
    free = solve(load_problem(_write(tmp_path, "free.yaml", text)))
    later = text.replace("stop: true}", "stop: true, not_before_s: 2.0}").replace(
        "phi_deg: 180.0}", "phi_deg: 180.0, not_after_s: 3.5}")
    problem = load_problem(_write(tmp_path, "later.yaml", later))
    assert free.waypoint_times_s[0] < 1.9                         # the window binds
    plan = solve(problem)
    assert plan.verified, plan.check.reasons
    assert plan.waypoint_times_s[0] == pytest.approx(2.0, abs=1e-6)
    assert plan.duration_s <= 3.5 + 1e-9 and plan.duration_s > free.duration_s
    # the free plan, checked against the windows, is rejected for them
    sim = types.SimpleNamespace(t_s=free.t_s, states=free.states)
    times = [0.0, *free.waypoint_times_s, free.duration_s]
    verdict = check_field(free.check, sim, problem, times, Tolerances())
    assert not verdict.verified
    assert any("waypoint 1 reached at" in r and "time window [2, -] s" in r for r in verdict.reasons)


def _write(folder, name, text):
    path = folder / name
    path.write_text(text)
    return path


def test_the_speed_bound_covers_every_speed_the_wheels_allow(ssl4_robot):
    """Brute force: for 720 directions and 2001 turn rates, the largest speed with every wheel
    within its limit (wheel speeds are linear in the speed: the smallest ratio), below the bound."""
    B, u = np.asarray(ssl4_robot.body_to_wheel), ssl4_robot.wheel_speed_limit_rad_s
    best = 0.0
    for a in np.linspace(0, 2 * np.pi, 720, endpoint=False):
        d = np.array([np.cos(a), np.sin(a), 0.0])
        for w in np.linspace(-60, 60, 2001):
            lin, const = B @ d, B[:, 2] * w
            if np.any(np.abs(const) > u):
                continue
            with np.errstate(divide="ignore"):
                room = np.where(lin > 0, (u - const) / lin, np.where(lin < 0, (-u - const) / lin, np.inf))
            best = max(best, float(room.min()))
    bound = speed_bound_m_s(ssl4_robot)
    assert best <= bound <= 1.001 * best


def test_a_goal_window_closing_before_the_goal_can_be_reached_fails_up_front(tmp_path):
    text = CROSSING.replace("goal: {x: 3, y: 0, phi: 0}", "goal: {x: 3, y: 0, phi: 0, not_after_s: 0.6}")
    problem = load_problem(_write(tmp_path, "late.yaml", text))
    from planner.ocp.models import constraint_set

    with pytest.raises(InfeasibleProblem, match="not_after_s = 0.6 s") as info:
        check_windows(problem, constraint_set("full"))
    assert info.value.details["where"] == "goal" and info.value.details["lower_bound_s"] > 0.6


@pytest.mark.slow
@pytest.mark.parametrize("name", ["field_stop_and_turn", "field_slalom", "field_benchmark"])
def test_the_window_bound_is_below_every_real_arrival(name):
    """The up-front bound at each waypoint and the goal is a lower bound: a verified plan's arrival
    times are never earlier (a window ``not_after_s`` just under each real arrival is not refused
    up front unless it is truly unreachable, which no plan shows)."""
    import dataclasses

    from planner.ocp.models import constraint_set
    from planner.problem.layout import TimeWindow

    problem = load_problem(ROOT / "problems" / f"{name}.yaml")
    plan = solve(problem)
    assert plan.verified
    arrivals = [*plan.waypoint_times_s, plan.duration_s]
    lay = problem.field_layout
    for k, t in enumerate(arrivals):
        window = TimeWindow(not_after_s=t)
        if k < len(lay.waypoints):
            wps = tuple(dataclasses.replace(w, window=window) if j == k else w for j, w in enumerate(lay.waypoints))
            lay_k = dataclasses.replace(lay, waypoints=wps)
        else:
            lay_k = dataclasses.replace(lay, goal_window=window)
        check_windows(problem.replace(field_layout=lay_k), constraint_set(problem.settings.constraints))


ACCEL = """obstacles:
  - {circle: {x: 1.5, y: -1.2, radius: 0.12}, velocity: {x: 0, y: 0.4}, acceleration: {x: 0, y: 1.5}, until_s: 1.1}
"""


def _accel_disc_at(t):
    """The accelerating disc, written here: y = -1.2 + 0.4 s + 0.75 s^2, s = min(t, 1.1), then still."""
    s = np.minimum(np.asarray(t, float), 1.1)
    return np.column_stack([np.full_like(s, 1.5), -1.2 + 0.4 * s + 0.75 * s**2])


@pytest.mark.slow
def test_an_accelerating_disc_that_stops_on_the_way_is_avoided_where_it_stops(tmp_path):
    """It accelerates towards the straight way and stands still from 1.1 s on at y = 0.1475 m, closer
    to the way than its radius plus the footprint: the plan must pass clear of both its motion and
    where it stays (re-simulated by a second integrator), and the reference agrees on the duration."""
    problem = load_problem(_write(tmp_path, "accel.yaml", CROSSING + ACCEL))
    R = problem.robot.footprint_radius_m
    stop = _accel_disc_at([5.0])[0]
    assert stop == pytest.approx((1.5, -1.2 + 0.44 + 0.9075))
    plan = solve(problem)
    assert plan.verified, plan.check.reasons
    sim = _independent_resim(plan, problem)
    gap = np.hypot(*(sim.states[:, :2] - _accel_disc_at(sim.t_s)).T) - 0.12 - R
    assert gap.min() >= -1e-3
    # it had to go around the stopped disc: the straight line would overlap it
    assert abs(stop[1]) < 0.12 + R
    ref = reference_solve(problem, plan=plan, substeps=2, obstacle_margin_m=0.003)
    assert ref.converged and ref.min_clearance_m >= -1e-6
    assert 0.97 * ref.duration_s <= plan.duration_s <= 1.02 * ref.duration_s
