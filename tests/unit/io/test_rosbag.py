"""``omniplan solve --rosbag``: the plan as a ROS 2 bag, read back with rosbags and compared with the CSVs."""

import json
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import Reader  # a dev dependency: a missing package fails here, it is not skipped
from rosbags.typesys import Stores, get_typestore

from planner.cli.main import main
from planner.io.output import write_solution
from planner.ocp.transcription import Collocation
from planner.problem.frozen import load_problem
from planner.robot.model import TWIST, to_body
from planner.solve.api import solve

ROOT = Path(__file__).resolve().parents[3]
MODEL = ROOT / "models" / "ou_phase6.yaml"
TYPES = get_typestore(Stores.ROS2_JAZZY)

COARSE_PROBLEM = """name: coarse
robot: {robot}
start: {{x: 0.95, y: 0.05, phi: 0.5235987755982988}}
goal: {{x: 0.05, y: 0.9, phi: 2.0}}
planner: {{intervals: 20, starts: 1, refine: false, control: hold}}
"""


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def read_bag(path):
    """``{topic: [(log_time_ns, message), ...]}`` and ``{topic: msgtype}`` of a bag."""
    msgs, types = {}, {}
    with Reader(path) as bag:
        for c in bag.connections:
            types[c.topic] = c.msgtype
        for c, t, raw in bag.messages():
            msgs.setdefault(c.topic, []).append((t, TYPES.deserialize_cdr(raw, c.msgtype)))
    return msgs, types


def ns(msg_time):
    return msg_time.sec * 10**9 + msg_time.nanosec


def check_bag_equals_csvs(out: Path, robot, stamp_s: float, ramped: bool = True):
    """Every message of ``out/plan_bag`` against ``trajectory.csv`` and ``setpoints.csv``."""
    n = robot.wheel_count
    traj = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    sp = np.loadtxt(out / "setpoints.csv", delimiter=",", skiprows=1)
    bag = out / "plan_bag"
    assert (bag / "metadata.yaml").exists() and list(bag.glob("*.mcap"))
    msgs, types = read_bag(bag)
    assert types == {"/plan/trajectory": "trajectory_msgs/msg/MultiDOFJointTrajectory",
                     "/plan/path": "nav_msgs/msg/Path", "/plan/cmd_vel": "geometry_msgs/msg/TwistStamped",
                     "/plan/wheels": "sensor_msgs/msg/JointState"}
    counts = {k: len(v) for k, v in msgs.items()}
    assert counts == {"/plan/trajectory": 1, "/plan/path": 1, "/plan/cmd_vel": len(sp), "/plan/wheels": len(sp)}
    start = round(stamp_s * 1e9)

    # /plan/trajectory: one point per trajectory.csv row
    (t_log, tr), = msgs["/plan/trajectory"]
    assert t_log == start and ns(tr.header.stamp) == start and tr.header.frame_id == "map"
    assert tr.joint_names == ["base_link"] and len(tr.points) == len(traj)
    tfs = np.array([ns(p.time_from_start) for p in tr.points])
    np.testing.assert_allclose(tfs, traj[:, 0] * 1e9, atol=1.0)  # [ns]
    xyz = np.array([[p.transforms[0].translation.x, p.transforms[0].translation.y, p.transforms[0].translation.z]
                    for p in tr.points])
    np.testing.assert_allclose(xyz, np.column_stack([traj[:, 1:3], np.zeros(len(traj))]), atol=1e-9)
    q = np.array([[p.transforms[0].rotation.x, p.transforms[0].rotation.y, p.transforms[0].rotation.z,
                   p.transforms[0].rotation.w] for p in tr.points])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert np.all(q[:, :2] == 0)
    yaw = 2 * np.arctan2(q[:, 2], q[:, 3])
    np.testing.assert_allclose(np.cos(yaw), np.cos(traj[:, 3]), atol=1e-9)
    np.testing.assert_allclose(np.sin(yaw), np.sin(traj[:, 3]), atol=1e-9)

    def planar(twist):
        return [twist.linear.x, twist.linear.y, twist.angular.z, twist.linear.z, twist.angular.x, twist.angular.y]

    vel = np.array([planar(p.velocities[0]) for p in tr.points])
    acc = np.array([planar(p.accelerations[0]) for p in tr.points])
    assert np.all(vel[:, 3:] == 0) and np.all(acc[:, 3:] == 0)
    v_body = to_body(traj[:, 3], traj[:, 4:7])  # the CSV's world velocity in the body frame
    np.testing.assert_allclose(vel[:, :3], v_body, atol=1e-9)
    # accelerations, expressed in base_link: the plan's at each row's time. A ramped plan's rows carry
    # the ramp's average over the row, not the voltage at its time, so there they are checked against
    # central differences of the CSV's world velocity (the ramp's acceleration is continuous)
    if ramped:
        t, vw = traj[:, 0], traj[:, 4:7]
        a_fd = (vw[2:] - vw[:-2]) / (t[2:] - t[:-2])[:, None]
        a_body = to_body(traj[1:-1, 3], a_fd)
        np.testing.assert_allclose(acc[1:-1, :3], a_body, atol=5e-3 * max(1.0, np.abs(a_body).max()))  # kinks at nodes
    else:   # the EOM at the CSV's state and held voltage
        state = np.column_stack([traj[:, 1:4], v_body])
        a_body = robot.body_acceleration(v_body, robot.f(state, traj[:, 7 + n:7 + 2 * n])[:, TWIST])
        np.testing.assert_allclose(acc[:, :3], a_body, atol=1e-6 * max(1.0, np.abs(a_body).max()))

    # /plan/path: the same poses, stamped start + t, in map
    (t_log, path), = msgs["/plan/path"]
    assert t_log == start and path.header.frame_id == "map" and len(path.poses) == len(traj)
    assert all(p.header.frame_id == "map" for p in path.poses)
    np.testing.assert_allclose([ns(p.header.stamp) - start for p in path.poses], traj[:, 0] * 1e9, atol=1.0)
    np.testing.assert_allclose([[p.pose.position.x, p.pose.position.y] for p in path.poses], traj[:, 1:3], atol=1e-9)
    np.testing.assert_allclose([[p.pose.orientation.z, p.pose.orientation.w] for p in path.poses], q[:, 2:], atol=0)

    # /plan/cmd_vel and /plan/wheels: one message per setpoints.csv row, logged at start + t
    for topic in ("/plan/cmd_vel", "/plan/wheels"):
        log = np.array([t for t, _ in msgs[topic]])
        np.testing.assert_allclose(log - start, sp[:, 0] * 1e9, atol=1.0)
        assert [ns(m.header.stamp) for _, m in msgs[topic]] == list(log)
        assert all(m.header.frame_id == "base_link" for _, m in msgs[topic])
    cmd = np.array([planar(m.twist) for _, m in msgs["/plan/cmd_vel"]])
    assert np.all(cmd[:, 3:] == 0)
    np.testing.assert_allclose(cmd[:, :3], sp[:, 1:4], atol=1e-9)
    wheels = [m for _, m in msgs["/plan/wheels"]]
    assert all(m.name == [f"wheel_{i}" for i in range(1, n + 1)] and len(m.position) == 0 for m in wheels)
    w = np.array([m.velocity for m in wheels])
    np.testing.assert_allclose(w, sp[:, 4:4 + n], atol=1e-8)
    np.testing.assert_allclose(w, robot.wheel_speeds(cmd[:, :3]), atol=1e-8)  # rolling wheels at cmd_vel
    np.testing.assert_allclose([m.effort for m in wheels], sp[:, 4 + n:4 + 2 * n], atol=1e-9)  # volts
    return counts


@pytest.fixture(scope="module")
def ssl4():
    problem = load_problem(ROOT / "problems" / "ssl4_cross.yaml")
    return problem, solve(problem, method=Collocation(20, 3), starts=1, refine=False)


@pytest.mark.slow
def test_three_wheel_bag_from_the_cli_equals_the_csvs(capsys, tmp_path):
    prob = tmp_path / "coarse.yaml"
    prob.write_text(COARSE_PROBLEM.format(robot=MODEL))
    out = tmp_path / "out"
    rc, stdout, _ = run(capsys, "solve", prob, "--out", out, "--rosbag", "--export-rate", "100",
                        "--stamp", "1700000000.25", "--method", "optimal", "--json")
    assert rc == 0
    rep = json.loads(stdout)
    assert rep["rosbag"]["path"] == "plan_bag" and rep["rosbag"]["rate_hz"] == 100
    assert json.loads((out / "summary.json").read_text()) == rep
    problem = load_problem(prob)
    counts = check_bag_equals_csvs(out, problem.robot, 1700000000.25, ramped=False)
    assert counts["/plan/cmd_vel"] == int(np.floor(rep["optimal"]["duration_s"] * 100 + 1e-9)) + 1


@pytest.mark.slow
def test_four_wheel_bag_equals_the_csvs_at_the_default_rate(ssl4, tmp_path):
    problem, result = ssl4
    assert result.verified and result.robot.wheel_count == 4
    out = write_solution(tmp_path / "out", {"problem": problem.name}, result, problem, rosbag=True)
    counts = check_bag_equals_csvs(out, problem.robot, 0.0)
    sp = np.loadtxt(out / "setpoints.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(np.diff(sp[:, 0]), 1 / 50)  # DEFAULT_BAG_RATE_HZ
    assert counts["/plan/wheels"] == len(sp)


@pytest.mark.slow
def test_a_failing_bag_leaves_no_folder(ssl4, tmp_path, monkeypatch):
    import planner.io.bag as rb

    def broken(self, *a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(rb._Messages, "wheels", broken)
    problem, result = ssl4
    with pytest.raises(RuntimeError, match="disk full"):
        write_solution(tmp_path / "out", {}, result, problem, rosbag=True)
    assert list(tmp_path.iterdir()) == []  # neither the folder nor its temporary twin


@pytest.mark.parametrize("argv, words", [
    (["--rosbag"], "--out"),
    (["--rosbag", "--out", "OUT", "--method", "cubic"], "optimal"),
    (["--rosbag", "--out", "OUT", "--stamp", "-1"], "--stamp"),
])
def test_rosbag_usage_errors_exit_2(capsys, tmp_path, argv, words):
    argv = [str(tmp_path / "out") if a == "OUT" else a for a in argv]
    rc, _, err = run(capsys, "solve", ROOT / "problems" / "table3.yaml", *argv)
    assert rc == 2 and words in err
    assert not (tmp_path / "out").exists()
