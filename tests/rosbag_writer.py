"""Test helper: a SensorRecording written as a ROS 1 or ROS 2 bag with rosbags' writers.

Independent of the reader under test: messages are built field by field from the
recording, as a robot's drivers would publish them (LaserScan ranges as float32,
+inf for "no return"; PointCloud2 as packed float32 x, y, z; Odometry with the
heading as a quaternion about z).
"""

import numpy as np
from rosbags.typesys import Stores, get_typestore

T0 = 1_700_000_000  # seconds of the first stamp: a plausible wall-clock time


def _ns(t):
    return T0 * 10**9 + int(round(float(t) * 1e9))


def _header(T, t, frame_id, ros1):
    ns = _ns(t)
    stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
    if ros1:
        return T["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame_id)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)


def scan_message(T, rec, i, ros1=False, no_return=np.inf):
    ranges = np.asarray(rec.scans[i], dtype=np.float32).copy()
    ranges[np.asarray(rec.scans[i]) >= rec.max_range] = no_return
    a = np.asarray(rec.scan_angles)
    return T["sensor_msgs/msg/LaserScan"](
        header=_header(T, rec.time[i], "laser", ros1), angle_min=float(a[0]),
        angle_max=float(a[-1]), angle_increment=float((a[-1] - a[0]) / (len(a) - 1)),
        time_increment=0.0, scan_time=0.1, range_min=0.05, range_max=float(rec.max_range),
        ranges=ranges, intensities=np.zeros(0, dtype=np.float32))


def cloud_message(T, rec, i, ros1=False):
    points = np.ascontiguousarray(rec.clouds[i], dtype=np.float32)
    field = T["sensor_msgs/msg/PointField"]
    fields = [field(name=n, offset=4 * k, datatype=7, count=1) for k, n in enumerate("xyz")]
    return T["sensor_msgs/msg/PointCloud2"](
        header=_header(T, rec.time[i], "base_link", ros1), height=1, width=len(points),
        fields=fields, is_bigendian=False, point_step=12, row_step=12 * len(points),
        data=points.view(np.uint8).reshape(-1), is_dense=True)


def odometry_message(T, rec, i, ros1=False):
    x, y, heading = rec.pose[i]
    quat = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=float(np.sin(heading / 2)),
                                             w=float(np.cos(heading / 2)))
    point = T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0)
    vec = T["geometry_msgs/msg/Vector3"]
    twist = T["geometry_msgs/msg/Twist"](linear=vec(x=float(rec.speed[i]), y=0.0, z=0.0),
                                         angular=vec(x=0.0, y=0.0, z=0.0))
    return T["nav_msgs/msg/Odometry"](
        header=_header(T, rec.time[i], "odom", ros1), child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](
            pose=T["geometry_msgs/msg/Pose"](position=point, orientation=quat),
            covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))


def write_bag(rec, path, *, ros1=False, storage="sqlite3", cloud=True, odometry=True,
              extra=None):
    """Write ``rec`` to a bag at ``path``: /scan, and /cloud and /odom when asked.

    ``extra`` maps more topic names to a message type and a function ``i ->
    message`` (for topics of other types). Returns the path.
    """
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2

    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    T = store.types
    topics = {"/scan": ("sensor_msgs/msg/LaserScan", lambda i: scan_message(T, rec, i, ros1))}
    if cloud:
        topics["/cloud"] = ("sensor_msgs/msg/PointCloud2",
                            lambda i: cloud_message(T, rec, i, ros1))
    if odometry:
        topics["/odom"] = ("nav_msgs/msg/Odometry", lambda i: odometry_message(T, rec, i, ros1))
    topics.update(extra or {})
    if ros1:
        writer = Writer1(path)
        serialize = store.serialize_ros1
    else:
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        writer = Writer2(path, version=9, storage_plugin=plugin)
        serialize = store.serialize_cdr
    with writer:
        conns = {name: writer.add_connection(name, msgtype, typestore=store)
                 for name, (msgtype, _) in topics.items()}
        for i in range(len(rec)):
            for name, (msgtype, make) in topics.items():
                writer.write(conns[name], _ns(rec.time[i]), serialize(make(i), msgtype))
    return path
