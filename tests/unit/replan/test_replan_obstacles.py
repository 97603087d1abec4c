"""Obstacles in the re-planner: circles (static or moving) as NLP parameters, changed per update.

Each plan's clearance is re-computed here from its re-simulated states against the circles'
closed-form motion; an obstacle put on the previous plan's way makes the new plan go around it
(the old one would hit it); removing it gives back the plan without it (empty places cost nothing
in the plan); a start inside a circle is INFEASIBLE with the reason; bad entries name the key."""

import numpy as np
import pytest

from planner.replan.replanner import Replanner, ReplanStatus


@pytest.fixture(scope="module")
def rp(table3):
    return Replanner(table3, intervals=60, max_obstacles=3)


def _gap(plan, center0, velocity, radius, R):
    c = np.asarray(center0) + np.outer(plan.t_s, velocity)
    return np.hypot(*(plan.states[:, :2] - c).T) - radius - R


def test_a_circle_on_the_way_is_gone_around_and_removing_it_gives_the_plan_back(rp, table3):
    R = table3.robot.footprint_radius_m
    free = rp.update(obstacles=[])
    assert free.verified
    mid = free.sample(free.duration_s / 2).pose[0, :2]
    assert _gap(free, mid, (0, 0), 0.1, R).min() < -0.1           # the free plan runs through it
    around = rp.update(obstacles=[{"circle": {"x": float(mid[0]), "y": float(mid[1]), "radius": 0.1}}])
    assert around.status is ReplanStatus.OK and around.verified, around.reason
    assert _gap(around, mid, (0, 0), 0.1, R).min() >= -1e-3
    assert around.check.min_clearance_m == pytest.approx(_gap(around, mid, (0, 0), 0.1, R).min(), abs=1e-9)
    assert around.duration_s > free.duration_s
    back = rp.update(obstacles=[])
    assert back.duration_s == pytest.approx(free.duration_s, rel=1e-4)


def test_a_moving_circle_is_avoided_where_it_will_be(rp, table3):
    R = table3.robot.footprint_radius_m
    free = rp.update(obstacles=[])
    t_mid = free.duration_s / 2
    mid = free.sample(t_mid).pose[0, :2]
    v = (1.0 / t_mid, 0.0)                                        # it reaches the middle of the way then
    c0 = (float(mid[0]) - 1.0, float(mid[1]))
    assert _gap(free, c0, v, 0.1, R).min() < -0.1
    plan = rp.update(obstacles=[{"circle": {"x": c0[0], "y": c0[1], "radius": 0.1}, "velocity": {"x": v[0], "y": 0}}])
    assert plan.verified, plan.reason
    assert _gap(plan, c0, v, 0.1, R).min() >= -1e-3
    # the same circle held still where it starts is not in the way: the motion is what is avoided
    assert _gap(free, c0, (0, 0), 0.1, R).min() > 0


def test_empty_places_have_constant_rows(rp, table3):
    """An empty place's rows are the constant 1 with a zero Jacobian at any point (nothing acts);
    a filled one's are not. The first cold solves with three empty places and with none end
    within 0.2 % (two local optima of a non-convex NLP, not the same iterates)."""
    import casadi as ca

    from planner.ocp.field_limits import ObstacleSlot

    nlp = rp.nlp
    assert nlp.parameter_count == 3 * 9
    rows = [b.rows for b in nlp.blocks if isinstance(b.constraint, ObstacleSlot)]
    assert len(rows) == 3
    V, P = nlp._nlp["x"], nlp._nlp["p"]
    g = ca.Function("g", [V, P], [nlp._nlp["g"], ca.jacobian(nlp._nlp["g"], V)])
    rng = np.random.default_rng(0)
    x = rng.normal(size=V.shape[0])
    from planner.problem.layout import CircleObstacle
    from planner.solve.compiled import Job

    job = Job(rp.planner, rp.problem, obstacle_slots=3)
    empty = nlp.bounds(job.boundary(rp.margins))["p"]
    job.slotted = (CircleObstacle(center=(0.1, 0.2), radius_m=0.1, velocity_m_s=(1.0, 0.0)),)
    filled = nlp.bounds(job.boundary(rp.margins))["p"]
    ge, Je = (np.asarray(a) for a in g(x, empty))
    gf, Jf = (np.asarray(a) for a in g(x, filled))
    for r in rows:
        assert np.all(ge[r] == 1.0) and not np.any(Je[r])
    assert not np.allclose(gf[rows[0]], 1.0) and np.any(Jf[rows[0]])
    assert np.all(gf[rows[1]] == 1.0) and np.all(gf[rows[2]] == 1.0)
    plain = Replanner(table3, intervals=60)
    assert rp.first_duration_s == pytest.approx(plain.first_duration_s, rel=2e-3)


def test_a_start_inside_a_circle_is_infeasible_with_the_reason(rp, table3):
    x, y = table3.start.pose[:2]
    r = rp.update(obstacles=[{"circle": {"x": float(x), "y": float(y), "radius": 0.1}}])
    assert r.status is ReplanStatus.INFEASIBLE and "obstacles[0]" in r.reason and "start" in r.reason
    assert rp.update(obstacles=[]).verified


@pytest.mark.parametrize("obstacles, words", [
    ([{"circle": {"x": 0, "y": 0, "radius": 0.1}, "velocity": {"x": 1}}], "obstacles[0].velocity.y"),
    ([{"circle": {"x": 0, "y": 0, "radius": -1}}], "obstacles[0].circle.radius"),
    ([{"circle": {"x": 0, "y": 0, "radius": 0.1}, "until_s": -1, "velocity": {"x": 1, "y": 0}}],
     "obstacles[0].until_s"),
    ([{"polygon": [[0, 0], [1, 0], [0, 1]]}], "obstacles[0].polygon"),
    ([{"circle": {"x": 5, "y": 5, "radius": 0.1}}] * 4, "places for 3"),
    (["a circle"], "obstacles[0]: expected a dict"),
])
def test_bad_obstacles_are_errors_naming_the_entry(rp, obstacles, words):
    with pytest.raises(ValueError) as info:
        rp.update(obstacles=obstacles)
    assert words in str(info.value)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["field_stop_and_turn", "field_lane"])
def test_waypoints_and_segment_limits_are_re_planned_on_one_phase_per_segment(name):
    """A field with waypoints (and segment limits, keep-in): the re-planner's mesh has one phase per
    segment; a moved goal is verified (waypoints reached, segment limits measured) and within 1 % of
    a cold multi-start of the same boundary conditions on the same mesh."""
    from planner.problem.frozen import BoundaryState, load_problem
    from planner.replan.replanner import held_planner, held_problem
    from tests.conftest import ROOT

    problem = load_problem(ROOT / "problems" / f"{name}.yaml")
    rp = Replanner(problem, intervals=60)
    assert len(rp.method.phase_counts) == len(problem.field_layout.waypoints) + 1
    gx, gy, gphi = problem.goal.pose
    plan = rp.update(goal={"x": gx + 0.05, "y": gy - 0.05})
    assert plan.verified, plan.reason
    assert max(plan.check.waypoint_errors_m) <= 2e-3
    for seg in problem.field_layout.segments:    # each segment limit measured on the re-simulation
        if seg.max_speed_m_s is not None:
            entry = plan.check.limits[f"segment_speed[{seg.index}]"]
            assert entry.checked and entry.ratio <= 1.005
    q = held_problem(problem).replace(goal=BoundaryState(pose=(gx + 0.05, gy - 0.05, gphi),
                                                         velocity=problem.goal.velocity,
                                                         phi_free=problem.goal.phi_free))
    cold = held_planner(q).solve(q, method=rp.method, refine=False)
    assert cold.verified
    assert plan.duration_s <= 1.01 * cold.duration_s


def test_tightened_slots_pushes_out_the_clipped_slot_alone():
    """Four intervals of three check points; a circle moving at 1 m/s along x, in slot 1, is clipped by
    1 mm in interval 2: that interval and its neighbours get ``(1 + (m - c) / rho)^2`` on slot 1's
    rows (times the attempt's own factors), slot 0's far circle none; a circle the start escapes
    from is left to the escape's rule; no clip, no factors."""
    from types import SimpleNamespace

    from planner.problem.layout import CircleObstacle, FieldLayout
    from planner.solve.backoff import tightened_slots

    R, m, r = 0.09, 0.003, 0.2
    far = CircleObstacle(center=(0.0, 5.0), radius_m=r)
    moving = CircleObstacle(center=(-0.7, 0.0), radius_m=r, velocity_m_s=(1.0, 0.0))
    t = np.arange(12) * 0.1
    xy = np.column_stack([t - 0.7, np.full(12, 1.0)])              # 1 m beside the circle's way
    xy[7] = (t[7] - 0.7, r + R - 1e-3)                             # clipped at t = 0.7 s (interval 2)
    job = SimpleNamespace(slotted=(far, moving), layout=FieldLayout(obstacles=(far, moving)),
                          robot=SimpleNamespace(footprint_radius_m=R), options=SimpleNamespace(obstacle_margin_m=m))
    att = SimpleNamespace(intervals=4, interval_scale={"obstacle_slot[1]": np.array([1.0, 1.0, 1.0, 2.0])},
                          sim=SimpleNamespace(t_s=t, states=np.column_stack([xy, np.zeros((12, 4))])))
    out = tightened_slots(job, att)
    f = (1.0 + (m + 1e-3) / (r + R + m)) ** 2
    assert set(out) == {"obstacle_slot[1]"}
    np.testing.assert_allclose(out["obstacle_slot[1]"], [1.0, f, f, 2.0 * f], rtol=1e-12)
    job.escape = SimpleNamespace(circles=(SimpleNamespace(index=1),))
    assert tightened_slots(job, att) == {}
    job.escape = None
    att.sim.states[7, 1] += 2e-3
    assert tightened_slots(job, att) == {}


def test_a_plan_that_clips_a_moving_circle_between_points_is_backed_off_to_clearance(table3):
    """On 20 intervals a circle crossing the way at 2 m/s is clipped between the constraint points
    (the check, and the gap recomputed here, find the overlap); with the back-off the same update
    from the same warm start keeps the clearance, as recomputed here."""
    R = table3.robot.footprint_radius_m
    plain = Replanner(table3, intervals=20, max_obstacles=1, backoff=False)
    backed = Replanner(table3, intervals=20, max_obstacles=1)
    free = plain.update(obstacles=[])
    t_m = 0.7 * free.duration_s
    mid = free.sample(t_m).pose[0, :2]
    c0, v = (float(mid[0]), float(mid[1]) - 2.0 * t_m), (0.0, 2.0)
    ob = [{"circle": {"x": c0[0], "y": c0[1], "radius": 0.1}, "velocity": {"x": v[0], "y": v[1]}}]
    plain.reset()
    clipped = plain.update(obstacles=ob)
    assert clipped.status is ReplanStatus.UNVERIFIED and "overlaps an obstacle" in clipped.reason
    assert _gap(clipped, c0, v, 0.1, R).min() < -5e-3
    backed.reset()
    kept = backed.update(obstacles=ob)
    assert kept.status is ReplanStatus.OK, kept.reason
    assert _gap(kept, c0, v, 0.1, R).min() >= -1e-3
    assert kept.check.min_clearance_m == pytest.approx(_gap(kept, c0, v, 0.1, R).min(), abs=1e-9)


OPPONENTS_1 = {   # crossing 1 of benchmarks/opponents.py --seed 0, the circles as seen at t = 0
    "start": {"x": -3.5, "y": 0.9179862439359936, "phi": 0.0}, "goal": {"x": 3.5, "y": 0.17449996586169148, "phi": 0.0},
    "obstacles": [{"circle": {"x": 3.6168627179635955, "y": 1.3465649818425711, "radius": 0.09},
                   "velocity": {"x": -0.9277877340791912, "y": -0.38128728745913504}},
                  {"circle": {"x": -1.310688885602732, "y": 1.770704868894881, "radius": 0.09},
                   "velocity": {"x": -0.7739941640129288, "y": -0.9977194441913328}},
                  {"circle": {"x": 4.41, "y": 0.9915683214932534, "radius": 0.09},
                   "velocity": {"x": -1.4962094502789711, "y": -0.2377830911543918}},
                  {"circle": {"x": -2.581004147306809, "y": 2.3237622188796534, "radius": 0.09},
                   "velocity": {"x": 0.5866011564256294, "y": -1.4799844468254373}},
                  {"circle": {"x": 4.41, "y": 0.9903346631176084, "radius": 0.09},
                   "velocity": {"x": -1.6548211315591481, "y": -0.23625128966624603}}]}


def test_one_back_off_round_is_too_few_among_opponents(tmp_path, monkeypatch):
    """On 30 Radau intervals among five circles at up to 1.7 m/s, the first plan clips a circle
    between the points and exceeds the traction limit; one back-off round pushes the circle's rows
    out and moves the traction peak elsewhere (still unverified), three rounds verify. The clearance
    is recomputed here against every circle's constant-velocity motion, the traction by SciPy's
    integrator from the plan's voltages."""
    import yaml

    import planner.replan.verdicts as verdicts
    from planner import load_problem
    from tests.conftest import ROOT

    path = tmp_path / "opponents_1.yaml"
    path.write_text(yaml.safe_dump({"name": "opponents_1", "robot": str(ROOT / "models" / "ssl_4wheel.yaml"),
                                    **OPPONENTS_1}))
    problem = load_problem(path)
    R = problem.robot.footprint_radius_m
    obstacles = OPPONENTS_1["obstacles"]
    monkeypatch.setattr(verdicts, "BACKOFF_ROUNDS", 1)
    one = Replanner(problem, intervals=30, max_obstacles=5).update(obstacles=obstacles)
    assert one.status is ReplanStatus.UNVERIFIED and "traction" in one.reason, one.reason
    monkeypatch.setattr(verdicts, "BACKOFF_ROUNDS", 3)
    three = Replanner(problem, intervals=30, max_obstacles=5).update(obstacles=obstacles)
    assert three.status is ReplanStatus.OK, three.reason
    gaps = [_gap(three, (o["circle"]["x"], o["circle"]["y"]), (o["velocity"]["x"], o["velocity"]["y"]), 0.09, R).min()
            for o in obstacles]
    assert min(gaps) >= -1e-3
    robot = problem.robot
    _, X, E = robot.simulate(three.states[0], three.times_s, three.voltages_V,
                             t_eval=np.linspace(0, three.times_s[-1], 2000))
    assert np.all(np.abs(robot.traction_from_controls(X, E)) <= 1.005 * robot.traction_limits_N[None])
