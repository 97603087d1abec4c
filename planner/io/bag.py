"""A plan as a ROS 2 bag (rosbag2, MCAP storage), written with the pure-Python ``rosbags`` package.

``omniplan solve ... --out DIR --rosbag`` writes ``DIR/plan_bag/`` (inside the atomic output
folder, so a failure leaves nothing) beside ``trajectory.csv`` and ``setpoints.csv``, whose values it
carries. It plays with ``ros2 bag play DIR/plan_bag`` and opens in Foxglove; no ROS installation is
needed to write it. Message definitions: ROS 2 Jazzy (unchanged since Humble for these types);
bag format version 8.

Topics
------
``/plan/trajectory`` -- ``trajectory_msgs/msg/MultiDOFJointTrajectory``, one message (latched):
    ``header.frame_id = "map"``, ``header.stamp`` = the start time; ``joint_names = ["base_link"]``;
    one point per row of ``trajectory.csv``: ``transforms[0]`` the pose of ``base_link`` in ``map``
    (translation ``(x, y, 0)`` [m], rotation the heading ``phi`` as a quaternion about z),
    ``velocities[0]`` the twist in the body frame ``base_link`` (``vx_body, vy_body`` [m/s],
    angular z ``omega`` [rad/s]), ``accelerations[0]`` the body's acceleration expressed in
    ``base_link`` (``R(phi)^T`` times the world acceleration [m/s^2], angular z ``phi''``
    [rad/s^2]; this is ``d/dt v_body + omega x v_body``, what an IMU on the robot reads),
    ``time_from_start`` the row's ``t``.
``/plan/path`` -- ``nav_msgs/msg/Path`` in ``map``, one message (latched): a ``PoseStamped`` per row
    of ``trajectory.csv``, stamped start time + ``t``.
``/plan/cmd_vel`` -- ``geometry_msgs/msg/TwistStamped`` per row of ``setpoints.csv`` (the export
    rate), ``frame_id = "base_link"``: ``vx_body, vy_body`` [m/s], ``omega`` [rad/s].
``/plan/wheels`` -- ``sensor_msgs/msg/JointState`` per row of ``setpoints.csv``: ``name`` =
    ``wheel_1 .. wheel_N``, ``velocity`` the wheel-speed setpoints [rad/s], ``effort`` the
    feed-forward motor voltages [V] (a voltage, not a torque: JointState has no voltage field),
    ``position`` empty (not planned).

Every message is logged at its header stamp: the start time (``--stamp``, default 0 s) plus the
plan's time. Conventions of REP-103 / REP-105: SI units, radians, x forward, y left, z up;
``map`` -> ``base_link``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from planner.errors import ProblemFileError
from planner.io.rows import setpoint_rows, trajectory_keep, trajectory_rows
from planner.robot.model import HEADING, TWIST, to_body

#: The bag's folder inside the output folder.
BAG_DIR = "plan_bag"
#: The fixed frame and the robot's frame (REP-105).
MAP_FRAME, BASE_FRAME = "map", "base_link"
#: Topic -> message type.
TOPICS = {"/plan/trajectory": "trajectory_msgs/msg/MultiDOFJointTrajectory",
          "/plan/path": "nav_msgs/msg/Path",
          "/plan/cmd_vel": "geometry_msgs/msg/TwistStamped",
          "/plan/wheels": "sensor_msgs/msg/JointState"}
#: The rate of ``/plan/cmd_vel`` and ``/plan/wheels`` when ``--export-rate`` is not given [Hz].
DEFAULT_BAG_RATE_HZ = 50.0
#: rosbag2 metadata version written (ROS 2 Jazzy reads it).
BAG_VERSION = 8


def require_rosbags():
    """Import ``rosbags``, or raise :class:`ProblemFileError` saying how to install it (exit 2)."""
    try:
        import rosbags.rosbag2
        import rosbags.typesys
    except ImportError as exc:
        raise ProblemFileError("--rosbag", "", f"needs the rosbags package (pip install \"omniplan[ros]\"): {exc}") \
            from None
    return rosbags


def stamp_ns(stamp_s: float) -> int:
    """The bag's start time ``stamp_s`` [s] in integer nanoseconds (validated: finite, 0 <= t < 2^31 s)."""
    s = float(stamp_s)
    if not (math.isfinite(s) and 0.0 <= s < 2.0**31):
        raise ProblemFileError("--stamp", "--stamp", f"must be a time in [0, 2^31) s, got {stamp_s}")
    return round(s * 1e9)


def yaw_quaternions(phi) -> np.ndarray:
    """Quaternions ``(x, y, z, w)`` of rotations by ``phi`` [rad] about z, shape (n, 4)."""
    phi = np.atleast_1d(np.asarray(phi, float))
    z = np.zeros_like(phi)
    return np.column_stack([z, z, np.sin(phi / 2), np.cos(phi / 2)])


def bag_streams(result, rate_hz: float) -> dict:
    """The arrays the bag carries (the rows of the CSVs, plus the body-frame accelerations).

    Parameters
    ----------
    result : PlanResult
    rate_hz : float
        Rate of ``/plan/cmd_vel`` and ``/plan/wheels`` [Hz].

    Returns
    -------
    dict
        ``trajectory`` (n, 7 + 3 N) (:func:`planner.io.rows.trajectory_rows`), its ``pose`` (n, 3),
        ``twist_body`` (n, 3) and ``accel_body`` (n, 3) on the same rows, ``setpoints`` (m, 4 + 2 N)
        (:func:`planner.io.rows.setpoint_rows`).
    """
    keep = trajectory_keep(result)
    X = result.states[keep]
    a_world = result.accelerations[keep]
    accel_body = to_body(X[:, HEADING], a_world)  # (R^T a_xy, phi'')
    traj = trajectory_rows(result)
    return {"trajectory": traj, "pose": traj[:, 1:4], "twist_body": X[:, TWIST], "accel_body": accel_body,
            "setpoints": setpoint_rows(result, rate_hz)}


class _Messages:
    """Builds the bag's messages from a typestore (the ROS 2 Jazzy message definitions)."""

    def __init__(self, typestore):
        self.ts = typestore
        self.T = typestore.types

    def time(self, ns: int):
        return self.T["builtin_interfaces/msg/Time"](sec=int(ns // 10**9), nanosec=int(ns % 10**9))

    def duration(self, ns: int):
        return self.T["builtin_interfaces/msg/Duration"](sec=int(ns // 10**9), nanosec=int(ns % 10**9))

    def header(self, ns: int, frame: str):
        return self.T["std_msgs/msg/Header"](stamp=self.time(ns), frame_id=frame)

    def vector(self, x, y, z):
        return self.T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def twist(self, planar):
        return self.T["geometry_msgs/msg/Twist"](linear=self.vector(planar[0], planar[1], 0.0),
                                                 angular=self.vector(0.0, 0.0, planar[2]))

    def quaternion(self, q):
        return self.T["geometry_msgs/msg/Quaternion"](x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))

    def trajectory(self, start_ns, t_ns, pose, twist, accel):
        quats = yaw_quaternions(pose[:, 2])
        T = self.T
        points = [T["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"](
            transforms=[T["geometry_msgs/msg/Transform"](translation=self.vector(p[0], p[1], 0.0),
                                                         rotation=self.quaternion(q))],
            velocities=[self.twist(v)], accelerations=[self.twist(a)], time_from_start=self.duration(dt))
            for p, q, v, a, dt in zip(pose, quats, twist, accel, t_ns, strict=True)]
        return T["trajectory_msgs/msg/MultiDOFJointTrajectory"](header=self.header(start_ns, MAP_FRAME),
                                                                joint_names=[BASE_FRAME], points=points)

    def path(self, start_ns, t_ns, pose):
        T = self.T
        quats = yaw_quaternions(pose[:, 2])
        poses = [T["geometry_msgs/msg/PoseStamped"](
            header=self.header(start_ns + dt, MAP_FRAME),
            pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=0.0),
                                             orientation=self.quaternion(q)))
            for p, q, dt in zip(pose, quats, t_ns, strict=True)]
        return T["nav_msgs/msg/Path"](header=self.header(start_ns, MAP_FRAME), poses=poses)

    def cmd_vel(self, ns, twist):
        return self.T["geometry_msgs/msg/TwistStamped"](header=self.header(ns, BASE_FRAME), twist=self.twist(twist))

    def wheels(self, ns, names, w, E):
        return self.T["sensor_msgs/msg/JointState"](header=self.header(ns, BASE_FRAME), name=list(names),
                                                    position=np.zeros(0), velocity=np.asarray(w, float),
                                                    effort=np.asarray(E, float))


def _qos(latched: bool):
    """QoS offered on playback: reliable; latched topics transient-local with depth 1."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    zero = QosTime(0, 0)
    return [Qos(QosHistory.KEEP_LAST, 1 if latched else 10, QosReliability.RELIABLE,
                QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE, zero, zero,
                QosLiveliness.AUTOMATIC, zero, False)]


def write_plan_bag(path, result, rate_hz: float = DEFAULT_BAG_RATE_HZ, stamp_s: float = 0.0) -> dict:
    """Write a plan as a rosbag2 folder (MCAP) at ``path`` (module docstring for the topics).

    Parameters
    ----------
    path : path
        The bag folder to create (must not exist; put it inside an atomic output folder).
    result : PlanResult
        A plan with a dense trajectory.
    rate_hz : float
        Rate of ``/plan/cmd_vel`` and ``/plan/wheels`` [Hz] (the rows of ``setpoints.csv``).
    stamp_s : float
        The bag's start time [s] (the ``header.stamp`` of ``t = 0``).

    Returns
    -------
    dict
        ``path``, ``stamp_s``, ``rate_hz`` and ``messages`` (topic -> count).
    """
    require_rosbags()
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    start = stamp_ns(stamp_s)
    data = bag_streams(result, rate_hz)
    traj, sp = data["trajectory"], data["setpoints"]
    n_wheels = result.robot.wheel_count
    t_traj = [round(t * 1e9) for t in traj[:, 0]]
    msgs = _Messages(get_typestore(Stores.ROS2_JAZZY))
    names = [f"wheel_{i}" for i in range(1, n_wheels + 1)]
    counts = dict.fromkeys(TOPICS, 0)
    with Writer(Path(path), version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP) as bag:
        conn = {topic: bag.add_connection(topic, kind, typestore=msgs.ts,
                                          offered_qos_profiles=_qos(topic in ("/plan/trajectory", "/plan/path")))
                for topic, kind in TOPICS.items()}

        def put(topic, ns, msg):
            bag.write(conn[topic], ns, msgs.ts.serialize_cdr(msg, TOPICS[topic]))
            counts[topic] += 1

        put("/plan/trajectory", start, msgs.trajectory(start, t_traj, data["pose"], data["twist_body"],
                                                       data["accel_body"]))
        put("/plan/path", start, msgs.path(start, t_traj, data["pose"]))
        for row in sp:
            ns = start + round(row[0] * 1e9)
            put("/plan/cmd_vel", ns, msgs.cmd_vel(ns, row[1:4]))
            put("/plan/wheels", ns, msgs.wheels(ns, names, row[4:4 + n_wheels], row[4 + n_wheels:4 + 2 * n_wheels]))
    return {"path": str(path), "stamp_s": float(stamp_s), "rate_hz": float(rate_hz), "messages": counts}
