"""Real fields in problem files: ``waypoints``, ``obstacles``, ``keep_in`` and ``segments``.

A file using every feature loads into the expected :class:`~planner.problem.layout.FieldLayout` (degrees
converted, vertices as tuples, segments by index); every rule of the format gives a
:class:`~planner.errors.ProblemFileError` naming the key path and the reason; a bad field file
exits the CLI with status 2. Nothing here solves a problem."""

import json
import math

import pytest

from planner.problem import schema
from planner.problem.frozen import load_problem
from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn, PointAt, PolygonObstacle, Segment, Waypoint
from tests._yaml_helpers import GOOD, PROBLEMS_DIR, assert_names, load_error, run, write

FIELD_SPECS = (schema.WaypointSpec, schema.CircleSpec, schema.ObstacleSpec, schema.KeepInSpec,
               schema.PointAtSpec, schema.SegmentSpec)


# ------------------------------------------------------------------------------ a good file

FULL = GOOD + """waypoints:
  - {x: 0.5, y: 1.0}
  - {x: 1.0, y: 2.0, phi_deg: 90, stop: true}
  - {x: 1.5, y: 1.2, speed: 0.8, heading_deg: -45, tolerance: 0.05}
  - {x: 1.2, y: 0.4, phi: 0.5, speed: 0.3, heading: 1.0}
  - {x: 1.1, y: 0.2, speed: 0}
obstacles:
  - {circle: {x: 0.0, y: 0.5, radius: 0.3}}
  - {polygon: [[1, 1], [1.5, 1], [1.5, 1.4]]}
  - {polygon: [[2, 0], [2, 1], [3, 1], [3, 0]]}
keep_in: {polygon: [[-3, -2], [3, -2], [3, 2.5], [-3, 2.5]]}
segments:
  - {index: 2, point_at: {x: 3.0, y: 0.0, tolerance_deg: 5}}
  - {index: 1, max_speed: 0.5, max_omega: 2.0}
  - {index: 5, max_omega: 1}
"""


def test_every_feature_reaches_the_field_layout(folder):
    p = load_problem(write(folder, FULL))
    expected = FieldLayout(
        waypoints=(
            Waypoint(x_m=0.5, y_m=1.0),
            Waypoint(x_m=1.0, y_m=2.0, phi_rad=math.pi / 2, stop=True),
            Waypoint(x_m=1.5, y_m=1.2, speed_m_s=0.8, heading_rad=-math.pi / 4, tolerance_m=0.05),
            Waypoint(x_m=1.2, y_m=0.4, phi_rad=0.5, speed_m_s=0.3, heading_rad=1.0),
            Waypoint(x_m=1.1, y_m=0.2, speed_m_s=0.0),
        ),
        obstacles=(
            CircleObstacle(center=(0.0, 0.5), radius_m=0.3),
            PolygonObstacle(vertices=((1.0, 1.0), (1.5, 1.0), (1.5, 1.4))),
            PolygonObstacle(vertices=((2.0, 0.0), (2.0, 1.0), (3.0, 1.0), (3.0, 0.0))),  # clockwise
        ),
        keep_in=KeepIn(vertices=((-3.0, -2.0), (3.0, -2.0), (3.0, 2.5), (-3.0, 2.5))),
        segments=(  # sorted by index
            Segment(index=1, max_speed_m_s=0.5, max_omega_rad_s=2.0),
            Segment(index=2, point_at=PointAt(x_m=3.0, y_m=0.0, tolerance_rad=math.radians(5))),
            Segment(index=5, max_omega_rad_s=1.0),
        ),
    )
    assert p.field_layout == expected
    assert p.field is None and p.field_layout.segment_count == 6
    wp = p.field_layout.waypoints
    assert wp[1].velocity_world == (0.0, 0.0) and wp[0].velocity_world is None
    assert wp[2].velocity_world == pytest.approx((0.8 / math.sqrt(2), -0.8 / math.sqrt(2)))
    # speed 0 without a heading: the velocity is fixed to zero, the turn rate is not (not a stop)
    assert wp[4].velocity_world == (0.0, 0.0) and not wp[4].stop
    # plain floats and tuples, nothing of the schema leaks through
    assert all(type(c) is float for v in p.field_layout.keep_in.vertices for c in v)
    assert type(p.field_layout.obstacles[0].center) is tuple
    assert p.field_layout.segment(2).point_at.tolerance_rad == pytest.approx(0.0872664626)


def test_a_file_without_a_field_has_an_empty_layout(folder):
    p = load_problem(write(folder, GOOD))
    assert p.field_layout == FieldLayout() and p.field_layout.empty


def test_the_last_segment_may_have_limits_and_a_field_may_have_obstacles(folder):
    text = GOOD + ("field: {x: [-2, 2], y: [-2, 2]}\nwaypoints: [{x: 0.5, y: 0.5}]\n"
                   "obstacles: [{circle: {x: 0.5, y: -0.5, radius: 0.1}}]\nsegments: [{index: 1, max_speed: 1}]\n")
    p = load_problem(write(folder, text))
    assert p.field == ((-2.0, 2.0), (-2.0, 2.0)) and p.field_layout.keep_in is None
    assert p.field_layout.segments == (Segment(index=1, max_speed_m_s=1.0),)


def test_every_field_spec_field_is_described():
    """Descriptions (meaning and unit) are quoted in error messages."""
    for spec in FIELD_SPECS:
        assert spec.__name__ in schema.__all__
        for name, info in spec.model_fields.items():
            assert info.description, f"{spec.__name__}.{name}"
    for name in ("x", "y", "phi", "phi_deg", "speed", "heading", "heading_deg", "tolerance"):
        assert "[" in schema.WaypointSpec.model_fields[name].description, name
    for name in ("waypoints", "obstacles", "keep_in", "segments"):
        assert schema.ProblemFile.model_fields[name].description


@pytest.mark.parametrize("name", ["field_slalom", "field_wall_gap", "field_stop_and_turn", "field_lane",
                                  "field_point_at", "field_benchmark"])
def test_shipped_field_problems_load(name):
    p = load_problem(PROBLEMS_DIR / f"{name}.yaml")
    assert p.description and not p.field_layout.empty
    r = p.robot.footprint_radius_m
    for w in p.field_layout.waypoints:  # no waypoint inside an inflated circle
        for o in p.field_layout.obstacles:
            if isinstance(o, CircleObstacle):
                assert math.dist(w.position, o.center) > o.radius_m + r


# ------------------------------------------------------------------------------ error paths

FIELD_CASES = [
    # (id, text appended to the good problem, key path, words in the reason)
    # waypoints
    ("wp-phi-and-phi-deg", "waypoints: [{x: 0.5, y: 0, phi: 0, phi_deg: 3}]", "waypoints[0].phi_deg",
     ["give phi or phi_deg, not both"]),
    ("wp-heading-and-heading-deg", "waypoints: [{x: 0.5, y: 0, speed: 1, heading: 0, heading_deg: 0}]",
     "waypoints[0].heading_deg", ["give heading or heading_deg, not both"]),
    ("wp-heading-deg-without-speed", "waypoints: [{x: 0.5, y: 0}, {x: 1, y: 2, heading_deg: 30}]",
     "waypoints[1].heading_deg", ["without speed"]),
    ("wp-heading-without-speed", "waypoints: [{x: 0.5, y: 0, heading: 0.3}]", "waypoints[0].heading",
     ["without speed"]),
    ("wp-stop-with-speed", "waypoints: [{x: 0.5, y: 0, stop: true, speed: 0.5, heading: 0}]", "waypoints[0].speed",
     ["stop: true", "at rest", "0.5 m/s"]),
    ("wp-speed-without-heading", "waypoints: [{x: 0.5, y: 0, speed: 0.5}]", "waypoints[0].speed",
     ["without heading", "heading_deg"]),
    ("wp-negative-speed", "waypoints: [{x: 0.5, y: 0, speed: -0.5, heading: 0}]", "waypoints[0].speed",
     ["greater than or equal to 0", "[m/s]"]),
    ("wp-negative-tolerance", "waypoints: [{x: 0.5, y: 0, tolerance: -0.01}]", "waypoints[0].tolerance",
     ["greater than or equal to 0", "distance", "[m]"]),
    ("wp-missing-y", "waypoints: [{x: 0.5}]", "waypoints[0].y", ["required field is missing", "[m"]),
    ("wp-typo", "waypoints: [{x: 0.5, y: 0, phi_degs: 3}]", "waypoints[0].phi_degs", ["did you mean 'phi_deg'"]),
    ("wp-int-stop", "waypoints: [{x: 0.5, y: 0, stop: 1}]", "waypoints[0].stop", ["valid boolean"]),
    ("wp-string-x", "waypoints: [{x: far, y: 0}]", "waypoints[0].x", ["valid number", "far"]),
    ("wp-phi-free", "waypoints: [{x: 0.5, y: 0, phi: free}]", "waypoints[0].phi", ["valid number", "free"]),
    ("wp-not-a-list", "waypoints: {x: 0.5, y: 0}", "waypoints", ["valid list"]),
    ("wp-top-level-typo", "waypoint: [{x: 0.5, y: 0}]", "waypoint", ["did you mean 'waypoints'"]),
    # obstacles
    ("obstacle-empty", "obstacles: [{}]", "obstacles[0]", ["exactly one of circle", "polygon"]),
    ("obstacle-both", "obstacles: [{circle: {x: 0, y: 0, radius: 1}, polygon: [[0, 0], [1, 0], [0, 1]]}]",
     "obstacles[0].polygon", ["give circle or polygon, not both"]),
    ("obstacle-flat-circle", "obstacles: [{x: 0, y: 0, radius: 0.3}]", "obstacles[0].x",
     ["unknown key", "circle, polygon"]),
    ("circle-zero-radius", "obstacles: [{circle: {x: 0, y: 0, radius: 0}}]", "obstacles[0].circle.radius",
     ["greater than 0", "[m]"]),
    ("circle-typo", "obstacles: [{circle: {x: 0, y: 0, radus: 0.3}}]", "obstacles[0].circle.radus",
     ["did you mean 'radius'"]),
    ("circle-missing-x", "obstacles: [{circle: {y: 0, radius: 0.3}}]", "obstacles[0].circle.x",
     ["required field is missing"]),
    ("polygon-two-vertices", "obstacles: [{polygon: [[0, 0], [1, 0]]}]", "obstacles[0].polygon",
     ["at least 3 vertices", "got 2"]),
    ("polygon-collinear", "obstacles: [{circle: {x: 5, y: 5, radius: 1}}, {polygon: [[0, 0], [1, 0], [2, 0], [1, 1]]}]",
     "obstacles[1].polygon", ["vertex [1]", "collinear"]),
    ("polygon-zero-area", "obstacles: [{polygon: [[0, 0], [1, 1], [2, 2]]}]", "obstacles[0].polygon",
     ["zero area", "one line"]),
    ("polygon-not-convex", "obstacles: [{polygon: [[0, 0], [2, 0], [2, 2], [1, 0.5], [0, 2]]}]",
     "obstacles[0].polygon", ["not convex"]),
    ("polygon-bow-tie", "obstacles: [{polygon: [[0, 0], [1, 1], [1, 0], [0, 1]]}]", "obstacles[0].polygon",
     ["not convex", "in order"]),
    ("polygon-pentagram", "obstacles: [{polygon: [[1, 0], [-0.809, 0.588], [0.309, -0.951], [0.309, 0.951], "
                          "[-0.809, -0.588]]}]", "obstacles[0].polygon", ["self-intersecting"]),
    ("polygon-closed", "obstacles: [{polygon: [[0, 0], [1, 0], [0, 1], [0, 0]]}]", "obstacles[0].polygon",
     ["repeats the first"]),
    ("polygon-repeated-vertex", "obstacles: [{polygon: [[0, 0], [1, 0], [1, 0], [0, 1]]}]", "obstacles[0].polygon",
     ["vertices [1] and [2] are the same point", "[1.0, 0.0]"]),
    ("polygon-nan", "obstacles: [{polygon: [[0, 0], [.nan, 0], [0, 1]]}]", "obstacles[0].polygon[1][0]",
     ["finite"]),
    ("polygon-string-vertex", "obstacles: [{polygon: [[0, 0], [1, a], [0, 1]]}]", "obstacles[0].polygon[1][1]",
     ["valid number", "'a'"]),
    ("polygon-short-vertex", "obstacles: [{polygon: [[0, 0], [1], [0, 1]]}]", "obstacles[0].polygon[1][1]",
     ["missing"]),
    # keep_in
    ("keep-in-and-field", "field: {x: [-2, 2], y: [-2, 2]}\nkeep_in: {polygon: [[-2, -2], [2, -2], [2, 2]]}",
     "keep_in", ["give field or keep_in, not both"]),
    ("keep-in-not-convex", "keep_in: {polygon: [[0, 0], [2, 0], [2, 2], [1, 0.5], [0, 2]]}", "keep_in.polygon",
     ["not convex"]),
    ("keep-in-missing-polygon", "keep_in: {}", "keep_in.polygon", ["required field is missing", "convex polygon"]),
    ("keep-in-list", "keep_in: [[0, 0], [1, 0], [0, 1]]", "keep_in", ["expected a mapping", "polygon"]),
    # segments
    ("segment-does-not-exist", "waypoints: [{x: 0.5, y: 0}, {x: 1, y: 1}]\nsegments: [{index: 3, max_speed: 1}]",
     "segments[0].index", ["segment 3 does not exist: with 2 waypoints the segments are 0..2"]),
    ("segment-without-waypoints", "segments: [{index: 0, max_speed: 1}, {index: 1, max_speed: 1}]",
     "segments[1].index", ["segment 1 does not exist: with 0 waypoints the segments are 0..0"]),
    ("segment-twice", "waypoints: [{x: 0.5, y: 0}]\nsegments: [{index: 1, max_speed: 1}, {index: 0, max_omega: 1},"
                      " {index: 1, max_omega: 1}]", "segments[2].index",
     ["segment 1 is given twice", "segments[0]", "segments[2]"]),
    ("segment-negative-index", "segments: [{index: -1, max_speed: 1}]", "segments[0].index",
     ["greater than or equal to 0"]),
    ("segment-float-index", "segments: [{index: 0.0, max_speed: 1}]", "segments[0].index", ["valid integer"]),
    ("segment-missing-index", "segments: [{max_speed: 1}]", "segments[0].index", ["required field is missing"]),
    ("segment-zero-speed", "segments: [{index: 0, max_speed: 0}]", "segments[0].max_speed",
     ["greater than 0", "[m/s]"]),
    ("segment-negative-omega", "segments: [{index: 0, max_omega: -1}]", "segments[0].max_omega",
     ["greater than 0", "[rad/s]"]),
    ("segment-no-limit", "waypoints: [{x: 0.5, y: 0}]\nsegments: [{index: 0, max_speed: 1}, {index: 1}]",
     "segments[1]", ["segment 1 has no limit", "max_speed", "max_omega", "point_at"]),
    ("segment-typo", "segments: [{index: 0, max_sped: 1}]", "segments[0].max_sped", ["did you mean 'max_speed'"]),
    ("point-at-tolerance-90", "segments: [{index: 0, point_at: {x: 1, y: 0, tolerance_deg: 90}}]",
     "segments[0].point_at.tolerance_deg", ["less than 90", "[deg]"]),
    ("point-at-tolerance-0", "segments: [{index: 0, point_at: {x: 1, y: 0, tolerance_deg: 0}}]",
     "segments[0].point_at.tolerance_deg", ["greater than 0"]),
    ("point-at-no-tolerance", "segments: [{index: 0, point_at: {x: 1, y: 0}}]",
     "segments[0].point_at.tolerance_deg", ["required field is missing", "[deg]"]),
    ("point-at-tolerance-rad", "segments: [{index: 0, point_at: {x: 1, y: 0, tolerance: 0.1}}]",
     "segments[0].point_at.tolerance", ["did you mean 'tolerance_deg'"]),
]


@pytest.mark.parametrize("extra, field, words", [c[1:] for c in FIELD_CASES], ids=[c[0] for c in FIELD_CASES])
def test_field_file_errors_name_the_key_path_and_the_reason(folder, extra, field, words):
    path = write(folder, GOOD + extra + "\n")
    assert_names(load_error(path), path, field, words)


@pytest.mark.parametrize("extra", [
    "waypoints: [{x: 0.5, y: 0, speed: 0}]",                               # speed 0 needs no heading
    "waypoints: [{x: 0.5, y: 0, stop: true, speed: 0}]",                   # nor does a stop
    "waypoints: [{x: 0.5, y: 0, speed: 0, heading_deg: 10}]",
    "waypoints: []\nobstacles: []\nsegments: []\nkeep_in: null",
    "obstacles: [{polygon: [[0, 0], [0, 1], [1, 0]]}]",                    # clockwise
    "obstacles: [{polygon: [[0, 0], [1e-3, 0], [0, 1e-3]]}]",              # small but not degenerate
    "keep_in: {polygon: [[-2, -2], [2, -2], [2, 2], [-2, 2]]}",
    "segments: [{index: 0, point_at: {x: 1, y: 0, tolerance_deg: 89.9}}]",
])
def test_edge_cases_that_are_valid(folder, extra):
    load_problem(write(folder, GOOD + extra + "\n"))


def test_bad_field_file_via_cli_exits_2(capsys, folder):
    path = write(folder, GOOD + "waypoints: [{x: 0.5, y: 0}, {x: 1, y: 2, heading_deg: 30}]\n")
    rc, out, err = run(capsys, "check", path, "--json")
    assert rc == 2
    e = json.loads(out)["error"]
    assert e["type"] == "ProblemFileError" and e["field"] == "waypoints[1].heading_deg" and e["file"] == str(path)
    assert "without speed" in e["reason"]
    rc, _, err = run(capsys, "check", write(folder, GOOD + "keep_in: {polygon: [[0, 0], [1, 0]]}\n"))
    assert rc == 2 and "keep_in.polygon" in err and "at least 3 vertices" in err
