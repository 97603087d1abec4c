"""Waypoints given per update in the re-planner, on the one NLP compiled at construction.

Each plan's waypoints are re-measured here on its re-simulated states (the dense RK4 check's grid)
at the waypoint's mesh time: the position against the NEW waypoint (and away from the old one),
the heading, the world velocity (rotated here from the body twist) and the time window. Durations
are compared with a cold solve of an NLP built afresh for the moved waypoints (their numbers as
constants in its rows and bounds: the main planner's NLP), which shares neither the parameters nor
the warm start. Bad entries name the key; the NLP, its solvers and the phase split are never rebuilt.
"""

import dataclasses
import math

import numpy as np
import pytest

from planner.ocp.field_limits import ArrivalWindow, WaypointLimit
from planner.ocp.limits import Boundary
from planner.problem.layout import TimeWindow, Waypoint
from planner.replan.replanner import Replanner
from tests.conftest import ROOT

#: the file's waypoints (problems/field_stop_and_turn.yaml)
BASE = ({"x": 0.0, "y": 0.6, "phi_deg": 90.0, "stop": True},
        {"x": 0.6, "y": 0.3, "speed": 0.8, "heading_deg": -30.0, "tolerance": 0.05})
#: both moved by about 0.15 m, the same kinds
MOVED = ({"x": -0.1, "y": 0.5, "phi_deg": 90.0, "stop": True},
         {"x": 0.6, "y": 0.45, "speed": 0.8, "heading_deg": -30.0, "tolerance": 0.05})
#: other kinds: the stop becomes a pass at a given velocity with the heading free, within 5 cm;
#: the pass within 5 cm becomes an exact point with the velocity free
RESHAPED = ({"x": 0.0, "y": 0.6, "tolerance": 0.05, "speed": 0.5, "heading_deg": 0.0},
            {"x": 0.6, "y": 0.3})
POS_TOL, PHI_TOL, VEL_TOL, OMEGA_TOL = 2e-3, 5e-3, 5e-3, 5e-2   # the verdict's defaults


@pytest.fixture(scope="module")
def problem():
    from planner.problem.frozen import load_problem

    return load_problem(ROOT / "problems" / "field_stop_and_turn.yaml")


@pytest.fixture(scope="module")
def rp(problem):
    return Replanner(problem, intervals=60)


def _at_waypoints(rp, plan):
    """``(t_k, state_k)`` of the re-simulation at each waypoint's mesh time."""
    out = []
    for k in range(1, len(rp.method.phase_starts) - 1):
        t = float(plan.times_s[rp.method.phase_starts[k]])
        i = int(np.argmin(np.abs(plan.t_s - t)))
        assert abs(plan.t_s[i] - t) < 1e-9          # a mesh time is a grid point of the check
        out.append((t, plan.states[i]))
    return out


def _world_velocity(x):
    """``(xdot, ydot)`` [m/s] of a state ``(x, y, phi, vx_body, vy_body, omega)``."""
    c, s = math.cos(x[2]), math.sin(x[2])
    return np.array([c * x[3] - s * x[4], s * x[3] + c * x[4]])


def _meets(entry, t, x):
    """Whether the re-simulated state ``x`` at ``t`` meets a waypoint entry (a file dict) on its own."""
    tol = entry.get("tolerance", 0.0)
    ok = math.hypot(x[0] - entry["x"], x[1] - entry["y"]) <= tol + POS_TOL
    if "phi_deg" in entry:
        ok &= abs((x[2] - math.radians(entry["phi_deg"]) + math.pi) % (2 * math.pi) - math.pi) <= PHI_TOL
    if entry.get("stop"):
        ok &= np.hypot(*_world_velocity(x)) <= VEL_TOL and abs(x[5]) <= OMEGA_TOL
    elif "speed" in entry:
        h = math.radians(entry["heading_deg"])
        ok &= np.hypot(*(_world_velocity(x) - entry["speed"] * np.array([math.cos(h), math.sin(h)]))) <= VEL_TOL
    lo, hi = entry.get("not_before_s", -math.inf), entry.get("not_after_s", math.inf)
    return bool(ok and lo - 1e-6 <= t <= hi + 1e-6)


@pytest.mark.parametrize("entries", [MOVED, RESHAPED], ids=["moved", "reshaped"])
def test_the_new_waypoints_are_met_on_re_simulation_and_the_old_ones_no_longer(rp, entries):
    rp.reset()
    before = rp.update(waypoints=list(BASE))
    assert before.verified, before.reason
    assert all(_meets(e, t, x) for e, (t, x) in zip(BASE, _at_waypoints(rp, before), strict=True))
    plan = rp.update(waypoints=list(entries))
    assert plan.verified, plan.reason
    reached = _at_waypoints(rp, plan)
    assert all(_meets(e, t, x) for e, (t, x) in zip(entries, reached, strict=True))
    assert not all(_meets(e, t, x) for e, (t, x) in zip(BASE, reached, strict=True))   # the old ones are missed
    if entries is MOVED:                              # each one moved beyond its tolerance
        for old, (_, x) in zip(BASE, reached, strict=True):
            assert math.hypot(x[0] - old["x"], x[1] - old["y"]) > old.get("tolerance", 0.0) + 0.05
    again = rp.update()                               # None: the last waypoints given stay
    assert again.verified, again.reason
    assert all(_meets(e, t, x) for e, (t, x) in zip(entries, _at_waypoints(rp, again), strict=True))
    back = rp.update(waypoints=list(BASE))
    assert back.duration_s == pytest.approx(before.duration_s, rel=2e-3)


@pytest.mark.parametrize("entries", [MOVED, RESHAPED], ids=["moved", "reshaped"])
def test_the_updated_plan_is_as_fast_as_a_cold_solve_of_an_nlp_built_for_those_waypoints(rp, entries):
    """The same mesh and margins, the waypoints as constants in a new NLP (the main planner's), solved
    cold from the guess through them: the warm update on the parameters agrees within 1 %."""
    from planner.replan.solvers import build_cold_solver, converged
    from planner.replan.waypoints import replan_waypoints
    from planner.solve.attempt import guess_from_motion
    from planner.solve.compiled import Job

    rp.reset()
    plan = rp.update(waypoints=list(entries))
    assert plan.verified, plan.reason
    layout = dataclasses.replace(rp.problem.field_layout, waypoints=replan_waypoints(entries, 2))
    job = Job(rp.planner, rp.problem.replace(field_layout=layout))
    nlp = rp.planner.nlp(rp.method, job.constraints)
    assert nlp is not rp.nlp and nlp.parameter_count == 0
    solver = build_cold_solver(nlp, rp.options, "ipopt")
    motion = job.first_motion()
    b = nlp.bounds(job.boundary(rp.margins), (1e-3, 50 * motion.duration_s + 10))
    sol = solver(x0=guess_from_motion(nlp, motion, motion.duration_s, 0.0, job.motion_alpha(rp.method, motion)), **b)
    assert converged(solver.stats())
    cold_s = nlp.unpack(sol["x"])["T"]
    assert plan.duration_s == pytest.approx(cold_s, rel=0.01)


def test_time_windows_given_per_update_are_met(rp):
    rp.reset()
    free = rp.update(waypoints=list(BASE))
    (t1, _), (t2, _) = _at_waypoints(rp, free)
    cases = [(dict(BASE[0]), dict(BASE[1], not_after_s=round(t2 - 0.08, 3))),           # earlier at waypoint 2
             (dict(BASE[0], not_before_s=round(t1 + 0.5, 3)), dict(BASE[1], not_before_s=round(t2 + 0.7, 3)))]
    for entries in cases:
        assert not all(_meets(e, t, x) for e, (t, x) in zip(entries, _at_waypoints(rp, free), strict=True))
        plan = rp.update(waypoints=list(entries))
        assert plan.verified, plan.reason
        assert all(_meets(e, t, x) for e, (t, x) in zip(entries, _at_waypoints(rp, plan), strict=True))
    back = rp.update(waypoints=list(BASE))            # the windows opened again: free rows
    assert back.duration_s == pytest.approx(free.duration_s, rel=2e-3)


def test_updates_solve_the_one_compiled_nlp(rp, monkeypatch):
    """No NLP transcribed, no CasADi solver built, no phase split computed: the waypoints reach the
    NLP through its bounds and parameters (2 per waypoint: the distance row's centre)."""
    import casadi

    from planner.ocp import transcription
    from planner.solve.compiled import Job

    rp.reset()
    nlp, warm, cold, method = rp.nlp, rp._warm, rp._cold, rp.method
    solvers, nlps = dict(nlp._solvers), dict(rp.planner._nlps)
    assert nlp.parameter_count == 2 * 2

    def built(*args, **kwargs):
        raise AssertionError("built during an update")

    monkeypatch.setattr(casadi, "nlpsol", built)
    monkeypatch.setattr(transcription.NLP, "__init__", built)
    monkeypatch.setattr(Job, "phased", built)
    for entries in (MOVED, RESHAPED, BASE):
        assert rp.update(waypoints=list(entries)).verified
    assert rp.nlp is nlp and rp._warm is warm and rp._cold is cold and rp.method == method
    assert nlp._solvers == solvers and rp.planner._nlps == nlps


@pytest.mark.parametrize("entries, words", [
    ([BASE[0]], "waypoints: 1 given, but the re-planner's NLP has 2"),
    ([*BASE, BASE[1]], "waypoints: 3 given"),
    ([{"y": 0.6}, BASE[1]], "waypoints[0].x"),
    ([BASE[0], dict(BASE[1], x=math.nan)], "waypoints[1].x"),
    ([BASE[0], dict(BASE[1], tolerance=-0.1)], "waypoints[1].tolerance"),
    ([BASE[0], {"x": 0.6, "y": 0.3, "speed": 0.8}], "waypoints[1].speed"),
    ([dict(BASE[0], speed=0.5, heading_deg=0.0), BASE[1]], "waypoints[0].speed"),     # stop with a speed
    ([dict(BASE[0], not_before_s=3.0, not_after_s=2.0), BASE[1]], "waypoints[0].not_before_s"),
    ([dict(BASE[0], z=1.0), BASE[1]], "waypoints[0].z"),
    ([Waypoint(x_m=math.inf, y_m=0.6), BASE[1]], "waypoints[0].x_m"),
    ([BASE[0], Waypoint(x_m=0.6, y_m=0.3, tolerance_m=-1.0)], "waypoints[1].tolerance_m"),
    (["a point", BASE[1]], "waypoints[0]: expected a dict"),
    (BASE[0], "waypoints: expected a list"),
])
def test_bad_waypoints_are_errors_naming_the_entry_and_the_last_ones_stay(rp, entries, words):
    kept = rp.waypoints
    with pytest.raises(ValueError) as info:
        rp.update(waypoints=entries)
    assert words in str(info.value)
    assert rp.waypoints == kept


def test_waypoint_objects_are_taken_as_they_are(rp):
    from planner.replan.waypoints import replan_waypoints

    objects = replan_waypoints(MOVED, 2)
    assert objects[0] == Waypoint(x_m=-0.1, y_m=0.5, phi_rad=math.radians(90.0), stop=True)
    assert objects[1].velocity_world == pytest.approx((0.8 * math.cos(-math.pi / 6), 0.8 * math.sin(-math.pi / 6)))
    rp.library.entries.clear()              # both from the first solve's point
    rp.reset()
    by_dict = rp.update(waypoints=list(MOVED))
    rp.library.entries.clear()
    rp.reset()
    by_object = rp.update(waypoints=list(objects))
    assert rp.waypoints == objects
    assert by_object.iterations == by_dict.iterations
    assert by_object.duration_s == pytest.approx(by_dict.duration_s, rel=1e-9)


# ------------------------------------------------------------------ the constraints on their own


def _boundary(*waypoints):
    z = np.zeros(6)
    return Boundary(x_start=z, x_goal=z, goal_velocity_world=np.zeros(3), margins=None, waypoints=waypoints)


def test_a_per_solve_waypoint_reads_the_solve_s_numbers():
    own = Waypoint(x_m=1.0, y_m=2.0, tolerance_m=0.1)
    given = Waypoint(x_m=-0.5, y_m=0.25, tolerance_m=0.2, speed_m_s=1.0, heading_rad=0.5,
                     window=TimeWindow(not_before_s=1.5))
    c = WaypointLimit(1, own, per_solve=True)
    assert c.parameters == 2
    assert np.allclose(c.parameter_values(_boundary(given)), (-0.5, 0.25))
    assert np.allclose(c.parameter_values(_boundary()), (1.0, 2.0))          # none given: its own
    lo, hi = c.bounds(_boundary(given), 3)
    assert np.allclose(hi, [0.2**2, math.cos(0.5), math.sin(0.5)]) and np.allclose(lo[1:], hi[1:])
    exact = dataclasses.replace(given, tolerance_m=0.0, phi_rad=0.3)           # bounds fix it: free rows
    lo, hi = c.bounds(_boundary(exact), 3)
    assert np.all(np.isinf(hi)) and np.all(np.isinf(lo))
    w = ArrivalWindow(1, TimeWindow())
    assert [float(v[0]) for v in w.bounds(_boundary(given), 1)] == [1.5, math.inf]
    assert [float(v[0]) for v in w.bounds(_boundary(own), 1)] == [-math.inf, math.inf]


def test_a_fixed_waypoint_refuses_another_one():
    """The main planner's constraint (numbers built into its rows) accepts only its own waypoint."""
    own = Waypoint(x_m=1.0, y_m=2.0, tolerance_m=0.1)
    c = WaypointLimit(1, own)
    assert c.parameters == 0
    assert c.bounds(_boundary(own), 1)[1][0] == pytest.approx(0.01)
    with pytest.raises(ValueError, match="per_solve"):
        c.bounds(_boundary(dataclasses.replace(own, x_m=1.5)), 1)
