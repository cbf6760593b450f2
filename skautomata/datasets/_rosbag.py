"""Reader of ROS 1 and ROS 2 bags: laser scans, point clouds and odometry of a real robot.

The bags are read with the pure-Python ``rosbags`` library (the ``ros`` extra:
``pip install "skautomata[ros]"``), imported only when a bag is read.

Understood messages:

* ``sensor_msgs/LaserScan``: one frame of the recording per message.
* ``sensor_msgs/PointCloud2``: the ``x``, ``y``, ``z`` fields (float32 or
  float64) as an ``(m, 3)`` cloud of the frame.
* ``nav_msgs/Odometry``: ``(x, y, yaw)`` of the pose and the forward speed
  (``twist.linear.x``) of the frame.

Laser ranges are mapped to the conventions of :class:`SensorRecording` and the
perception (REP 117 on the ROS side): ``+inf`` and readings at or above the
scan's ``range_max`` are "no return" and read exactly ``max_range``; ``NaN``,
``-inf`` and readings below ``range_min`` are invalid (``NaN``, which the
perception leaves out, or "no return" with ``invalid="no_return"``).
"""

from __future__ import annotations

import math
from numbers import Real
from pathlib import Path

import numpy as np

from .._warnings import warn
from ._recording import SensorRecording

LASER_SCAN = "sensor_msgs/msg/LaserScan"
POINT_CLOUD2 = "sensor_msgs/msg/PointCloud2"
ODOMETRY = "nav_msgs/msg/Odometry"

# PointField datatypes the reader understands (FLOAT32 = 7, FLOAT64 = 8)
_FIELD_TYPES = {7: "f4", 8: "f8"}


def _import_rosbags():
    try:
        from rosbags.highlevel import AnyReader, AnyReaderError
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:
        raise ImportError(
            "load_rosbag needs the rosbags package, which is not installed: "
            "pip install 'skautomata[ros]' (or pip install rosbags)") from exc
    return AnyReader, AnyReaderError, Stores, get_typestore


def _short_type(msgtype):
    """``sensor_msgs/msg/LaserScan`` -> ``sensor_msgs/LaserScan`` (both spellings accepted)."""
    return None if msgtype is None else msgtype.replace("/msg/", "/")


def _check_number(name, value, what, *, positive=False):
    """``value`` as a float: a real number (not a bool), finite, non-negative or positive."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real) \
            or not math.isfinite(value) or value < 0 or (positive and value == 0):
        raise ValueError(f"{name} must be a {'positive' if positive else 'non-negative'} "
                         f"finite {what}, got {value!r}")
    return float(value)


def _bag_paths(path):
    """The paths to give ``AnyReader`` for ``path`` (a ROS 1 file or a ROS 2 bag)."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"ROS bag not found: {path}")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise ValueError(f"{path}: a folder without metadata.yaml is not a ROS 2 bag")
        return [path]
    if path.suffix == ".bag":
        return [path]
    if path.suffix in (".db3", ".mcap"):
        # a storage file of a bag folder: read the whole bag (all its split files)
        if (path.parent / "metadata.yaml").is_file():
            return [path.parent]
        return [path]
    raise ValueError(f"{path}: not a ROS bag (expected a ROS 1 .bag file, a ROS 2 bag folder, "
                     "or a ROS 2 .db3 or .mcap file)")


def _describe_topics(topics):
    return ", ".join(f"{name} ({_short_type(info.msgtype)}, {info.msgcount} messages)"
                     for name, info in sorted(topics.items())) or "no topics"


def _connections(reader, topic, msgtype, role, source):
    """The connections of ``topic``, checked to carry ``msgtype``."""
    topics = reader.topics
    if topic is None:  # the bag's only topic of that type
        matching = [name for name, info in topics.items()
                    if _short_type(info.msgtype) == _short_type(msgtype)]
        if len(matching) != 1:
            what = "no" if not matching else f"{len(matching)}"
            raise ValueError(f"{source}: {what} {_short_type(msgtype)} topics; give "
                             f"{role}= (the bag holds {_describe_topics(topics)})")
        topic = matching[0]
    if topic not in topics:
        raise ValueError(f"{source}: no topic {topic!r} ({role}); the bag holds "
                         f"{_describe_topics(topics)}")
    info = topics[topic]
    types = {_short_type(c.msgtype) for c in info.connections}
    if types != {_short_type(msgtype)}:
        raise ValueError(f"{source}: topic {topic!r} ({role}) holds "
                         f"{', '.join(sorted(t for t in types if t))} messages, not "
                         f"{_short_type(msgtype)}; the bag holds {_describe_topics(topics)}")
    if info.msgcount == 0:
        raise ValueError(f"{source}: topic {topic!r} ({role}) has no messages")
    return topic, info.connections


def _stamp_ns(msg, receipt_ns, stamps):
    if stamps == "receipt":
        return int(receipt_ns)
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)


def _read_topic(reader, connections, stamps, convert):
    times, values = [], []
    for connection, receipt_ns, raw in reader.messages(connections=connections):
        msg = reader.deserialize(raw, connection.msgtype)
        times.append(_stamp_ns(msg, receipt_ns, stamps))
        values.append(convert(msg, len(values)))
    return np.array(times, dtype=np.int64), values


def _scan(msg, k):
    """One LaserScan as (ranges, angle_min, angle_increment, range_min, range_max, frame_id)."""
    ranges = np.asarray(msg.ranges, dtype=np.float64)
    return ranges, float(msg.angle_min), float(msg.angle_increment), float(msg.range_min), \
        float(msg.range_max), str(msg.header.frame_id)


def _cloud(msg, k):
    """The (m, 3) float64 points of one PointCloud2 (non-finite points left out)."""
    fields = {f.name: f for f in msg.fields}
    missing = [n for n in "xyz" if n not in fields]
    if missing:
        raise ValueError(f"PointCloud2 message {k} has no field {missing[0]!r} "
                         f"(its fields: {', '.join(fields) or 'none'})")
    formats = []
    for name in "xyz":
        f = fields[name]
        if f.datatype not in _FIELD_TYPES:
            raise ValueError(f"PointCloud2 message {k}: field {name!r} has datatype "
                             f"{f.datatype}; only FLOAT32 (7) and FLOAT64 (8) are read")
        formats.append((">" if msg.is_bigendian else "<") + _FIELD_TYPES[f.datatype])
    n_points = int(msg.height) * int(msg.width)
    step, row_step = int(msg.point_step), int(msg.row_step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if n_points == 0:
        return np.zeros((0, 3))
    if row_step < msg.width * step or data.size < msg.height * row_step or \
            max(fields[n].offset + np.dtype(fmt).itemsize
                for n, fmt in zip("xyz", formats)) > step:
        raise ValueError(f"PointCloud2 message {k}: {data.size} bytes do not hold "
                         f"{msg.height} x {msg.width} points of {step} bytes "
                         f"(row_step {row_step})")
    rows = data[:msg.height * row_step].reshape(msg.height, row_step)[:, :msg.width * step]
    dtype = np.dtype({"names": list("xyz"), "formats": formats,
                      "offsets": [fields[n].offset for n in "xyz"], "itemsize": step})
    points = np.ascontiguousarray(rows).view(dtype).reshape(-1)
    cloud = np.column_stack([points[n].astype(np.float64) for n in "xyz"])
    return cloud[np.isfinite(cloud).all(axis=1)]


def _odometry(msg, k):
    """(x, y, yaw, forward speed) of one Odometry message."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    if q.x == q.y == q.z == q.w == 0:  # an unset orientation has no yaw (not 0)
        return float(p.x), float(p.y), math.nan, float(msg.twist.twist.linear.x)
    # the yaw of the rotation; this form does not need a normalised quaternion
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), q.w * q.w + q.x * q.x - q.y * q.y - q.z * q.z)
    return float(p.x), float(p.y), yaw, float(msg.twist.twist.linear.x)


def _align(frame_ns, times, tolerance_ns):
    """Index of the latest message at or before each frame within the tolerance, else -1."""
    if len(times) == 0:
        return np.full(len(frame_ns), -1)
    order = np.argsort(times, kind="stable")
    sorted_times = times[order]
    pos = np.searchsorted(sorted_times, frame_ns, side="right") - 1
    ok = pos >= 0
    idx = np.full(len(frame_ns), -1)
    idx[ok] = order[pos[ok]]
    late = ok & (frame_ns - sorted_times[np.maximum(pos, 0)] > tolerance_ns)
    idx[late] = -1
    return idx


def _laser_array(scans, source, max_range, invalid):
    """Ranges (n_frames, n_beams), beam angles and the maximum range of the scans."""
    n_beams = len(scans[0][0])
    angle_min, increment = scans[0][1], scans[0][2]
    if n_beams < 2:
        raise ValueError(f"{source}: the laser scans have {n_beams} beams (at least 2 needed)")
    if not np.isfinite(increment) or increment == 0:
        raise ValueError(f"{source}: angle_increment is {increment} (laser message 0)")
    for k, (ranges, a0, inc, *_) in enumerate(scans):
        if len(ranges) != n_beams or a0 != angle_min or inc != increment:
            raise ValueError(f"{source}: laser message {k} has {len(ranges)} beams from "
                             f"{a0:.6g} rad by {inc:.6g} rad; earlier messages have {n_beams} "
                             f"from {angle_min:.6g} by {increment:.6g}")
    range_max = np.array([s[4] for s in scans])
    range_min = np.array([s[3] for s in scans])
    usable = np.isfinite(range_max) & (range_max > 0)
    if max_range is None:
        if not usable.any():
            raise ValueError(f"{source}: no laser message has a positive finite range_max; "
                             "pass max_range")
        max_range = float(range_max[usable].max())
    if not np.isfinite(max_range) or max_range <= 0:
        raise ValueError(f"max_range must be positive and finite, got {max_range}")
    limit = np.minimum(np.where(usable, range_max, np.inf), max_range)[:, None]
    low = np.where(np.isfinite(range_min), range_min, 0.0)[:, None]
    r = np.vstack([s[0] for s in scans])
    bad = np.isnan(r) | (r < low)          # -inf and readings below range_min included
    no_return = ~bad & (r >= limit)        # +inf included
    r[no_return] = max_range
    r[bad] = np.nan if invalid == "nan" else max_range
    angles = angle_min + increment * np.arange(n_beams)
    if increment < 0:  # a clockwise scanner: beams in increasing angle
        r, angles = r[:, ::-1].copy(), angles[::-1].copy()
    return r, angles, max_range, int(bad.sum())


def load_rosbag(path, scan_topic=None, *, cloud_topic=None, odom_topic=None, max_range=None,
                invalid="nan", tolerance=0.1, unmatched="keep", stamps="header",
                laser_height=0.5, moving_threshold=0.05):
    """Read a ROS 1 or ROS 2 bag into a :class:`SensorRecording`, one frame per laser scan.

    Needs the ``rosbags`` package (``pip install "skautomata[ros]"``).

    Parameters
    ----------
    path : str or Path
        A ROS 1 ``.bag`` file, a ROS 2 bag folder (with ``metadata.yaml``),
        or a ROS 2 ``.db3`` / ``.mcap`` file (a file inside a bag folder
        reads the whole bag).
    scan_topic : str, optional
        The ``sensor_msgs/LaserScan`` topic; default: the bag's only one.
    cloud_topic : str, optional
        A ``sensor_msgs/PointCloud2`` topic whose ``x, y, z`` points become
        the frames' clouds; without it every cloud is empty.
    odom_topic : str, optional
        A ``nav_msgs/Odometry`` topic giving ``pose`` (x, y, yaw) and
        ``speed`` (``twist.linear.x``); without it ``pose``, ``speed`` and
        ``moving`` are None. A message whose pose or speed is not finite (NaN
        or inf, e.g. from a diverged filter; an all-zero quaternion has no
        yaw) is left out with a warning, as if never received: a frame takes
        the latest finite message within the tolerance, and a frame without
        one has no odometry (see Returns).
    max_range : float, optional
        Readings at or beyond it are "no return". Default: the largest
        ``range_max`` of the scans. A reading at or above its own message's
        ``range_max`` is always "no return". Positive and finite.
    invalid : {"nan", "no_return"}, default="nan"
        What ``NaN``, ``-inf`` and readings below ``range_min`` become:
        ``NaN`` (the perception leaves the beam out) or ``max_range`` (no
        return, as :func:`load_carmen_log` does).
    tolerance : float, default=0.1
        Seconds. A frame takes the latest cloud and odometry message stamped
        at or before its scan and at most ``tolerance`` older; none such:
        an empty cloud, NaN pose and speed. Non-negative and finite (a
        tolerance longer than the recording lets every frame take the latest
        earlier message, however old).
    unmatched : {"keep", "drop"}, default="keep"
        Frames lacking a cloud or (finite) odometry message (of the topics
        given) within the tolerance are kept or left out.
    stamps : {"header", "receipt"}, default="header"
        The messages' time: the ``header.stamp`` or when the bag recorded them.
    laser_height : float, default=0.5
        Height of the laser above the ground, metres (a bag does not say it
        without its transforms). Positive and finite.
    moving_threshold : float, default=0.05
        Speed (m/s, either direction) above which a frame counts as moving.
        Non-negative and finite.

    Returns
    -------
    recording : SensorRecording
        ``time`` in seconds since the first scan (scans in stamp order),
        ``scans`` with "no return" exactly ``max_range``, ``scan_angles``
        increasing (a clockwise scanner's beams are reversed), ``clouds`` in
        the cloud messages' own frame (no transform applied: they must be in
        the vehicle frame, x forward, y left, z up), ``pose``, ``speed`` and
        ``moving`` (None if a kept frame has no finite odometry message
        within the tolerance, a warning naming the topic and saying how
        many: an unknown motion is never read as standing still). ``meta`` holds ``source``,
        ``start_time`` (the first scan's stamp, s), ``topics`` (topic ->
        type of the whole bag), the topics read, ``frame_id``,
        ``n_invalid_readings``, ``n_without_cloud``, ``n_without_odometry``,
        ``n_nonfinite_odometry`` (messages left out) and ``n_dropped``.

    Raises
    ------
    ImportError
        If ``rosbags`` is not installed.
    ValueError
        A missing or unreadable bag, a missing topic, a topic of another
        message type (the message lists the bag's topics and types), scans
        of changing geometry, an unreadable point cloud, or a numeric
        argument (``max_range``, ``tolerance``, ``laser_height``,
        ``moving_threshold``) that is not a finite real number in its range
        (NaN, inf, negative, a bool or a string; the message names it).

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from rosbags.rosbag2 import Writer
    >>> from rosbags.typesys import Stores, get_typestore
    >>> from skautomata.datasets import load_rosbag
    >>> store = get_typestore(Stores.ROS2_HUMBLE)
    >>> T = store.types
    >>> def scan(sec, ranges):
    ...     header = T["std_msgs/msg/Header"](
    ...         stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=0), frame_id="laser")
    ...     return T["sensor_msgs/msg/LaserScan"](
    ...         header=header, angle_min=-0.5, angle_max=0.5, angle_increment=0.5,
    ...         time_increment=0.0, scan_time=0.1, range_min=0.1, range_max=8.0,
    ...         ranges=np.array(ranges, dtype=np.float32),
    ...         intensities=np.zeros(0, dtype=np.float32))
    >>> bag = os.path.join(tempfile.mkdtemp(), "tiny")
    >>> with Writer(bag, version=9) as writer:
    ...     c = writer.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=store)
    ...     for sec, r in [(10, [1.0, np.inf, 9.5]), (11, [2.0, np.nan, 0.05])]:
    ...         writer.write(c, sec * 10**9, store.serialize_cdr(scan(sec, r), c.msgtype))
    >>> rec = load_rosbag(bag)
    >>> rec.scans.tolist()     # inf and beyond range_max: no return; NaN, below range_min: invalid
    [[1.0, 8.0, 8.0], [2.0, nan, nan]]
    >>> rec.time.tolist(), rec.scan_angles.tolist()
    ([0.0, 1.0], [-0.5, 0.0, 0.5])
    """
    if invalid not in ("nan", "no_return"):
        raise ValueError(f"invalid must be 'nan' or 'no_return', got {invalid!r}")
    if unmatched not in ("keep", "drop"):
        raise ValueError(f"unmatched must be 'keep' or 'drop', got {unmatched!r}")
    if stamps not in ("header", "receipt"):
        raise ValueError(f"stamps must be 'header' or 'receipt', got {stamps!r}")
    tolerance = _check_number("tolerance", tolerance, "number of seconds")
    laser_height = _check_number("laser_height", laser_height, "number of metres",
                                 positive=True)
    moving_threshold = _check_number("moving_threshold", moving_threshold, "speed (m/s)")
    if max_range is not None:
        max_range = _check_number("max_range", max_range, "number of metres", positive=True)
    AnyReader, AnyReaderError, Stores, get_typestore = _import_rosbags()
    paths = _bag_paths(path)
    source = Path(path)
    is_ros1 = paths[0].suffix == ".bag"
    store = get_typestore(Stores.ROS1_NOETIC if is_ros1 else Stores.LATEST)
    try:
        with AnyReader(paths, default_typestore=store) as reader:
            all_topics = {name: _short_type(info.msgtype)
                          for name, info in sorted(reader.topics.items())}
            scan_topic, scan_conns = _connections(reader, scan_topic, LASER_SCAN,
                                                  "scan_topic", source)
            frame_ns, scans = _read_topic(reader, scan_conns, stamps, _scan)
            clouds = odometry = None
            if cloud_topic is not None:
                cloud_topic, conns = _connections(reader, cloud_topic, POINT_CLOUD2,
                                                  "cloud_topic", source)
                clouds = _read_topic(reader, conns, stamps, _cloud)
            if odom_topic is not None:
                odom_topic, conns = _connections(reader, odom_topic, ODOMETRY,
                                                 "odom_topic", source)
                odometry = _read_topic(reader, conns, stamps, _odometry)
    except AnyReaderError as exc:
        raise ValueError(f"{source}: cannot read the bag ({exc})") from None
    except ValueError as exc:
        if str(exc).startswith(str(source)):
            raise
        raise ValueError(f"{source}: {exc}") from None
    except (ImportError, MemoryError, RecursionError):
        raise
    except Exception as exc:  # a damaged record the reader does not catch itself
        text = str(exc).strip().splitlines()
        raise ValueError(f"{source}: cannot read the bag, it is damaged "
                         f"({type(exc).__name__}{': ' + text[0] if text else ''})") from None

    if stamps == "header" and not frame_ns.any():
        warn(f"{source}: every scan's header stamp is zero (not set by the driver): "
             "the frames have no time; pass stamps='receipt' for the recording time",
             UserWarning)
    frame_id = scans[0][5]
    order = np.argsort(frame_ns, kind="stable")
    n_reversals = int(np.sum(np.diff(frame_ns) < 0))
    frame_ns = frame_ns[order]
    ranges, angles, max_range, n_invalid = _laser_array([scans[i] for i in order], source,
                                                        max_range, invalid)
    # a tolerance longer than any recording: every earlier message is recent enough
    tol_ns = min(tolerance * 1e9, float(np.iinfo(np.int64).max))
    tol_ns = int(np.iinfo(np.int64).max) if tol_ns >= np.iinfo(np.int64).max else round(tol_ns)
    keep = np.ones(len(frame_ns), dtype=bool)
    cloud_idx = odom_idx = None
    if clouds is not None:
        cloud_idx = _align(frame_ns, clouds[0], tol_ns)
        keep &= (cloud_idx >= 0) | (unmatched == "keep")
    n_nonfinite = 0
    if odometry is not None:
        table = np.array(odometry[1], dtype=np.float64).reshape(-1, 4)
        # a message with a NaN or infinite pose or speed (a diverged filter, an unset
        # field) says nothing of the motion: it is left out as if never received
        finite = np.flatnonzero(np.isfinite(table).all(axis=1))
        n_nonfinite = len(table) - len(finite)
        if n_nonfinite:
            warn(f"{source}: {n_nonfinite} of {len(table)} odometry messages on "
                 f"{odom_topic!r} have a non-finite pose or speed (NaN or inf); they "
                 "are left out (a frame takes the latest finite one within the "
                 "tolerance)", UserWarning)
        odom_idx = _align(frame_ns, odometry[0][finite], tol_ns)
        odom_idx[odom_idx >= 0] = finite[odom_idx[odom_idx >= 0]]
        keep &= (odom_idx >= 0) | (unmatched == "keep")
    if not keep.any():
        raise ValueError(f"{source}: no laser scan has a cloud and "
                         f"{'finite ' if n_nonfinite else ''}odometry message within "
                         f"tolerance={tolerance} s before it")
    n_dropped = int((~keep).sum())
    frame_ns, ranges = frame_ns[keep], ranges[keep]
    n = len(frame_ns)
    empty = np.zeros((0, 3))
    frame_clouds = [empty] * n
    n_without_cloud = n_without_odometry = 0
    if cloud_idx is not None:
        cloud_idx = cloud_idx[keep]
        frame_clouds = [clouds[1][i] if i >= 0 else empty for i in cloud_idx]
        n_without_cloud = int((cloud_idx < 0).sum())
    pose = speed = moving = None
    if odom_idx is not None:
        odom_idx = odom_idx[keep]
        values = np.where((odom_idx >= 0)[:, None], table[np.maximum(odom_idx, 0)], np.nan)
        pose, speed = values[:, :3], values[:, 3]
        n_without_odometry = int((odom_idx < 0).sum())
        if n_without_odometry:
            warn(f"{source}: {n_without_odometry} of {n} frames have no "
                 f"{'finite ' if n_nonfinite else ''}odometry message on "
                 f"{odom_topic!r} within tolerance={tolerance} s (NaN pose and speed, "
                 "no 'moving' input); raise the tolerance or pass unmatched='drop'",
                 UserWarning)
        else:
            moving = (np.abs(speed) > moving_threshold).astype(np.int64)
    return SensorRecording(
        time=(frame_ns - frame_ns[0]) / 1e9, scans=ranges, scan_angles=angles,
        max_range=float(max_range), clouds=frame_clouds, pose=pose, speed=speed,
        moving=moving, laser_height=float(laser_height),
        sequence_id=np.full(n, source.name.split(".")[0]),
        meta={"source": source.name, "start_time": float(frame_ns[0]) / 1e9,
              "topics": all_topics, "scan_topic": scan_topic, "cloud_topic": cloud_topic,
              "odom_topic": odom_topic, "frame_id": frame_id, "tolerance": float(tolerance),
              "n_invalid_readings": n_invalid, "n_without_cloud": n_without_cloud,
              "n_without_odometry": n_without_odometry, "n_nonfinite_odometry": n_nonfinite,
              "n_dropped": n_dropped,
              "n_time_reversals": n_reversals})
