"""Robot files under bad input (issues 6 and 9): every robot-file error path, the ``wheels:`` list
of an N-wheel robot (each bad list named by key and reason, exit status 2), and the shipped
robots' wheel placements and Jacobians, recomputed by hand."""

import json
import math
import pathlib

import numpy as np
import pytest

from planner.errors import ProblemFileError
from planner.problem.frozen import load_problem, load_robot, load_robot_file
from tests._yaml_helpers import GOOD, PROBLEMS_DIR, run, write
from tests.conftest import MODEL, ROOT

# --------------------------------------------------------------------- robot-file error paths

ROBOT_CASES = [
    ("mass: 2.36", "mass: 0", "body.mass", "greater than 0"),
    ("mass: 2.36", "mass: -1", "body.mass", "greater than 0"),
    ("mass: 2.36", "mass: true", "body.mass", "valid number"),
    ("mass: 2.36", "mass: '2.36'", "body.mass", "valid number"),
    ("mass: 2.36", "mass: .inf", "body.mass", "finite"),
    ("radius: 0.02", "radius: 0.0", "wheel.radius", "greater than 0"),
    ("resistance: 8.71", "resistance: -8.71", "motor.resistance", "greater than 0"),
    ("gear_ratio: 14", "gear_ratio: 0", "motor.gear_ratio", "greater than 0"),
    ("voltage_max: 12.0", "voltage_max: .nan", "motor.voltage_max", "finite"),
    ("friction: 0.25", "friction: 0", "ground.friction", "greater than 0"),
    ("friction: 0.25", "friction: 2.01", "ground.friction", "less than or equal to 2"),
    ("friction: 0.25", "friction: -0.25", "ground.friction", "greater than 0"),
    ("inertia: 8.0e-5", "inertia: -8.0e-5", "wheel.inertia", "greater than or equal to 0"),
    ("gravity: 9.81", "gravity: 0", "ground.gravity", "greater than 0"),
    ("body:   {mass: 2.36, inertia: 4.6e-3, wheel_distance: 0.07}", "body: [2.36, 4.6e-3, 0.07]", "body",
     "expected a mapping"),
    ("wheel_distance: 0.07", "wheel_dist: 0.07", "body.wheel_dist", "did you mean 'wheel_distance'"),
]


@pytest.mark.parametrize("old, new, field, words", ROBOT_CASES, ids=[c[1] for c in ROBOT_CASES])
def test_robot_file_errors(folder, old, new, field, words):
    text = MODEL.read_text()
    assert old in text
    (folder / "robot.yaml").write_text(text.replace(old, new))
    with pytest.raises(ProblemFileError) as info:
        load_robot(folder / "robot.yaml")
    assert info.value.field == field and words in info.value.reason, str(info.value)
    assert info.value.path == str(folder / "robot.yaml")


def test_friction_two_is_the_largest_accepted(folder):
    (folder / "robot.yaml").write_text(MODEL.read_text().replace("friction: 0.25", "friction: 2"))
    assert load_robot(folder / "robot.yaml").friction == 2.0


def test_controller_mapping_accepts_numbers_and_lists(folder):
    text = MODEL.read_text() + "controller: {kp: 2, ki: [1, 2.5, 3e-2], kd: 0.5}\n"
    (folder / "robot.yaml").write_text(text)
    assert load_robot_file(folder / "robot.yaml").controller == {"kp": 2.0, "ki": [1.0, 2.5, 0.03], "kd": 0.5}
    (folder / "robot.yaml").write_text(MODEL.read_text() + "controller: {kp: [1, x]}\n")
    with pytest.raises(ProblemFileError) as info:
        load_robot_file(folder / "robot.yaml")
    assert info.value.field == "controller.kp[1]" and "'x'" in info.value.reason


def test_bad_robot_file_via_cli_json(capsys, folder):
    (folder / "robot.yaml").write_text(MODEL.read_text().replace("friction: 0.25", "friction: 5"))
    rc, out, err = run(capsys, "solve", write(folder, GOOD), "--method", "cubic", "--json")
    assert rc == 2
    d = json.loads(out)["error"]
    assert d["type"] == "ProblemFileError" and d["field"] == "ground.friction"
    assert d["file"].endswith("robot.yaml")
    assert len(err.strip().splitlines()) == 1


# ------------------------------------------------------------- N-wheel robot files (issue 9)

PAPER_BODY = "body:   {mass: 2.36, inertia: 4.6e-3, wheel_distance: 0.07}"
NO_DISTANCE_BODY = "body:   {mass: 2.36, inertia: 4.6e-3}"


def robot_text(wheels: str | None = None, body: str = PAPER_BODY) -> str:
    """The shipped robot's text with another ``body:`` line and, if given, a ``wheels:`` list."""
    text = MODEL.read_text()
    assert PAPER_BODY in text
    text = text.replace(PAPER_BODY, body)
    return text if wheels is None else text + f"wheels: {wheels}\n"


def write_robot(folder, text):
    path = folder / "robot.yaml"
    path.write_text(text)
    return path


WHEEL_CASES = [
    # (id, wheels list or None, body line, key path, words in the reason)
    ("two-wheels", "[{angle_deg: 0}, {angle_deg: 180}]", PAPER_BODY, "wheels", ["at least 3 wheels", "got 2"]),
    ("empty-list", "[]", PAPER_BODY, "wheels", ["at least 3 wheels", "got 0"]),
    ("null-list", "null", PAPER_BODY, "wheels", ["expected a list", "null", "remove the key"]),
    ("mapping-for-list", "{angle_deg: 0}", PAPER_BODY, "wheels", ["valid list"]),
    ("same-angle", "[{angle_deg: 0}, {angle_deg: 120}, {angle_deg: 0}]", PAPER_BODY, "wheels",
     ["same position", "wheels 1 and 3", "wheels[k-1]"]),
    ("same-point-other-spelling", "[{angle_deg: 0}, {angle_deg: 120}, {angle_deg: 360, distance: 0.07}]",
     PAPER_BODY, "wheels", ["same position"]),
    ("parallel-drives", "[{angle_deg: 0, drive_deg: 90}, {angle_deg: 120, drive_deg: 90}, "
     "{angle_deg: 240, drive_deg: 270}]", PAPER_BODY, "wheels", ["rank 2 < 3", "cannot be driven"]),
    ("radial-drives", "[{angle_deg: 0, drive_deg: 0}, {angle_deg: 120, drive_deg: 120}, "
     "{angle_deg: 240, drive_deg: 60}]", PAPER_BODY, "wheels", ["rank 2 < 3"]),
    ("nan-angle", "[{angle_deg: 0}, {angle_deg: .nan}, {angle_deg: 240}]", PAPER_BODY, "wheels[1].angle_deg",
     ["finite"]),
    ("inf-distance", "[{angle_deg: 0}, {angle_deg: 120}, {angle_deg: 240, distance: .inf}]", PAPER_BODY,
     "wheels[2].distance", ["finite"]),
    ("nan-drive", "[{angle_deg: 0, drive_deg: .nan}, {angle_deg: 120}, {angle_deg: 240}]", PAPER_BODY,
     "wheels[0].drive_deg", ["finite"]),
    ("negative-distance", "[{angle_deg: 0, distance: -0.07}, {angle_deg: 120}, {angle_deg: 240}]", PAPER_BODY,
     "wheels[0].distance", ["greater than 0", "-0.07", "[m]"]),
    ("bool-angle", "[{angle_deg: 0}, {angle_deg: true}, {angle_deg: 240}]", PAPER_BODY, "wheels[1].angle_deg",
     ["valid number", "True", "[deg]"]),
    ("string-drive", "[{angle_deg: 0}, {angle_deg: 120, drive_deg: left}, {angle_deg: 240}]", PAPER_BODY,
     "wheels[1].drive_deg", ["valid number", "'left'"]),
    ("missing-angle", "[{angle_deg: 0}, {distance: 0.07}, {angle_deg: 240}]", PAPER_BODY, "wheels[1].angle_deg",
     ["required field is missing", "[deg]"]),
    ("angle-typo", "[{angle: 0}, {angle_deg: 120}, {angle_deg: 240}]", PAPER_BODY, "wheels[0].angle",
     ["unknown key", "did you mean 'angle_deg'"]),
    ("number-for-wheel", "[0, {angle_deg: 120}, {angle_deg: 240}]", PAPER_BODY, "wheels[0]",
     ["expected a mapping", "angle_deg, distance, drive_deg"]),
    ("no-default-distance", "[{angle_deg: 0, distance: 0.07}, {angle_deg: 120}, {angle_deg: 240, distance: 0.07}]",
     NO_DISTANCE_BODY, "wheels[1].distance", ["required field is missing", "no body.wheel_distance"]),
    ("no-wheels-no-distance", None, NO_DISTANCE_BODY, "body.wheel_distance",
     ["required field is missing", "paper's three wheels"]),
    ("zero-body-radius", None, PAPER_BODY.replace("}", ", radius: 0}"), "body.radius", ["greater than 0", "[m]"]),
]


@pytest.mark.parametrize("wheels, body, field, words", [c[1:] for c in WHEEL_CASES], ids=[c[0] for c in WHEEL_CASES])
def test_wheel_list_errors_name_the_key_and_the_reason(folder, wheels, body, field, words):
    path = write_robot(folder, robot_text(wheels, body))
    with pytest.raises(ProblemFileError) as info:
        load_robot(path)
    err = info.value
    assert err.path == str(path) and err.field == field, str(err)
    for w in words:
        assert w in err.reason, str(err)
    assert err.exit_code == 2


def test_bad_wheel_list_exits_2_via_cli_json(capsys, folder):
    write_robot(folder, robot_text("[{angle_deg: 0}, {angle_deg: 180}]"))
    rc, out, _ = run(capsys, "solve", write(folder, GOOD), "--method", "cubic", "--json")
    assert rc == 2
    d = json.loads(out)["error"]
    assert d["type"] == "ProblemFileError" and d["field"] == "wheels" and "at least 3" in d["reason"]


def test_explicit_paper_wheel_list_is_the_default_robot(folder):
    default = load_robot(MODEL)
    explicit = load_robot(write_robot(folder, robot_text("[{angle_deg: 0}, {angle_deg: 240}, {angle_deg: 120}]")))
    assert explicit == default and hash(explicit) == hash(default)
    np.testing.assert_array_equal(explicit.J, default.J)
    # the same wheels, each at its own distance and with its drive direction spelled out
    spelled = load_robot(write_robot(folder, robot_text(
        "[{angle_deg: 0, distance: 0.07, drive_deg: 90}, {angle_deg: 240, distance: 0.07, drive_deg: 330}, "
        "{angle_deg: 120, distance: 0.07, drive_deg: 210}]", NO_DISTANCE_BODY)))
    assert spelled.wheels == default.wheels and spelled.wheel_distance_m is None
    np.testing.assert_allclose(spelled.J, default.J, atol=1e-15)
    # and another order is another numbering of the same robot: the rows of J are permuted
    other = load_robot(write_robot(folder, robot_text("[{angle_deg: 0}, {angle_deg: 120}, {angle_deg: 240}]")))
    assert other != default
    np.testing.assert_allclose(other.J, default.J[[0, 2, 1]], atol=1e-15)


def jacobian_row(angle_deg, distance_m, drive_deg):
    """``(d_x, d_y, p x d)`` of one wheel, computed by hand from its placement."""
    a, b = math.radians(angle_deg), math.radians(drive_deg)
    px, py = distance_m * math.cos(a), distance_m * math.sin(a)
    dx, dy = math.cos(b), math.sin(b)
    return [dx, dy, px * dy - py * dx]


def test_four_wheel_ssl_robot_file():
    robot = load_robot(ROOT / "models" / "ssl_4wheel.yaml")
    assert robot.wheel_count == 4 and robot.J.shape == (4, 3)
    angles = [w.angle_deg for w in robot.wheels]
    assert angles == [55.0, 135.0, 225.0, 305.0]
    # front-left wheel: contact at 55 deg, 0.08 m; drive tangential at 145 deg
    np.testing.assert_allclose(robot.J[0], [-0.8191520442889918, 0.573576436351046, 0.08], atol=1e-15)
    for row, a in zip(robot.J, angles, strict=True):
        np.testing.assert_allclose(row, jacobian_row(a, 0.08, a + 90), atol=1e-15)
    assert robot.footprint_radius_m == 0.09 and robot.body_radius_m == 0.09
    # equal share of the weight: mu m g / 4
    assert robot.traction_limit_N == pytest.approx(0.6 * 2.5 * 9.81 / 4, rel=1e-12)
    # steady no-load wheel speed, n k_M e / R = (c_L + n^2 c_m + n^2 k_M k_E / R) u, recomputed from the file
    n, kM, kE, R, e, c_m = 4.5, 0.036, 0.036, 0.942, 24.0, 1.31e-5
    u = (n * kM * e / R) / (n**2 * c_m + n**2 * kM * kE / R)
    assert robot.wheel_speed_limit_rad_s == pytest.approx(u, rel=1e-12)
    assert 2.0 < u * robot.wheel_radius_m < 4.0  # an SSL robot's top speed [m/s]


def test_uneven_three_wheel_robot_file():
    robot = load_robot(ROOT / "models" / "uneven_3wheel.yaml")
    placements = [(w.angle_deg, w.distance_m, w.drive_deg) for w in robot.wheels]
    assert placements == [(0.0, 0.07, 90.0), (150.0, 0.07, 240.0), (240.0, 0.085, 330.0)]
    # the wheel set further out: contact at 240 deg, 0.085 m, drive at 330 deg
    np.testing.assert_allclose(robot.J[2], [math.sqrt(3) / 2, -0.5, 0.085], atol=1e-15)
    for row, p in zip(robot.J, placements, strict=True):
        np.testing.assert_allclose(row, jacobian_row(*p), atol=1e-15)
    assert robot.footprint_radius_m == pytest.approx(0.085 + 0.02)  # no body.radius: largest distance + r
    assert robot.traction_limit_N == pytest.approx(0.25 * 2.5 * 9.81 / 3, rel=1e-12)


def test_drive_direction_off_the_tangent(folder):
    """``drive_deg`` 60 deg off the radius: the moment arm is L sin(60 deg), and d is the drive direction."""
    robot = load_robot(write_robot(folder, robot_text(
        "[{angle_deg: 10, drive_deg: 70}, {angle_deg: 130, drive_deg: 190, distance: 0.09}, {angle_deg: 250}]")))
    np.testing.assert_allclose(robot.J[0], [math.cos(math.radians(70)), math.sin(math.radians(70)),
                                            0.07 * math.sin(math.radians(60))], atol=1e-15)
    np.testing.assert_allclose(robot.J[1, 2], 0.09 * math.sin(math.radians(60)), atol=1e-15)
    np.testing.assert_allclose(robot.J[2], jacobian_row(250, 0.07, 340), atol=1e-15)


def test_shipped_robots_keep_loading_and_problems_name_them():
    """Every robot file loads; every new robot has at least two problems."""
    from planner.problem.frozen import problem_paths

    robots = {p.name: load_robot(p) for p in sorted((ROOT / "models").glob("*.yaml"))}
    assert {"ssl_4wheel.yaml", "uneven_3wheel.yaml"} <= set(robots)
    for name in ("ou_phase6.yaml", "ou_phase6_mu005.yaml", "ou_phase6_mu18.yaml"):
        assert robots[name].wheel_count == 3 and robots[name].wheels == load_robot(MODEL).wheels
    users: dict = {}
    for path in problem_paths(PROBLEMS_DIR):
        p = load_problem(path)
        users.setdefault(pathlib.Path(p.robot_path).name, []).append(p)
    for name in ("ssl_4wheel.yaml", "uneven_3wheel.yaml"):
        assert len(users[name]) >= 2 and all(p.expect == "verified" for p in users[name])
