"""The ROS bag reader: simulated tours written with rosbags' writers and read back."""

import sys

import numpy as np
import pytest
from rosbag_writer import T0, _header, write_bag
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore

from skautomata.datasets import load_rosbag, simulate_orchard_tour
from skautomata.perception import SIGNAL_NAMES, PerceptionSignals, free_space

STORE = get_typestore(Stores.ROS2_HUMBLE)
T = STORE.types


@pytest.fixture(scope="module")
def tour():
    return simulate_orchard_tour(0, n_frames=30)


@pytest.fixture(scope="module")
def ros2_bag(tour, tmp_path_factory):
    return write_bag(tour, tmp_path_factory.mktemp("bags") / "tour")


def _wrapped(a):
    return np.angle(np.exp(1j * a))


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_ros2_round_trip_gives_the_same_scans_and_signals(tour, tmp_path, storage):
    bag = write_bag(tour, tmp_path / "tour", storage=storage)
    back = load_rosbag(bag, "/scan", cloud_topic="/cloud", odom_topic="/odom",
                       laser_height=tour.laser_height)
    assert len(back) == len(tour) and back.max_range == tour.max_range
    # LaserScan ranges are float32: the scans are the recording's, rounded to float32, and
    # every "no return" (+inf in the bag) reads exactly max_range again
    np.testing.assert_array_equal(back.scans, tour.scans.astype(np.float32).astype(float))
    np.testing.assert_array_equal(back.scans == back.max_range, tour.scans >= tour.max_range)
    assert (tour.scans >= tour.max_range).any()
    np.testing.assert_allclose(back.scan_angles, tour.scan_angles, atol=1e-6)
    np.testing.assert_allclose(back.time, tour.time - tour.time[0], atol=1e-9)
    for got, sent in zip(back.clouds, tour.clouds):
        np.testing.assert_array_equal(got, np.asarray(sent, dtype=float))
    np.testing.assert_allclose(back.pose[:, :2], tour.pose[:, :2], atol=1e-12)
    np.testing.assert_allclose(_wrapped(back.pose[:, 2] - tour.pose[:, 2]), 0, atol=1e-12)
    np.testing.assert_array_equal(back.speed, tour.speed)
    np.testing.assert_array_equal(back.moving, tour.moving)
    assert back.meta["start_time"] == T0 and back.meta["n_without_cloud"] == 0

    # the five signals, with the same (default) permeability models on both sides: the
    # recording's laser labels, which a bag does not carry, would fit other ones
    signals = PerceptionSignals(class_models="default")
    original, read = signals.fit_transform(tour), signals.fit_transform(back)
    assert np.isfinite(original[:, :4]).all()
    for k, name in enumerate(SIGNAL_NAMES):
        if name == "y_fs":  # an area of float32 ranges: equal to float32 precision
            np.testing.assert_allclose(read[:, k], original[:, k], rtol=1e-6)
        else:               # counts and shares: identical
            np.testing.assert_array_equal(read[:, k], original[:, k], err_msg=name)


def test_ros1_round_trip_of_the_laser(tour, tmp_path):
    bag = write_bag(tour, tmp_path / "tour.bag", ros1=True, cloud=False, odometry=False)
    back = load_rosbag(bag)        # the only LaserScan topic
    np.testing.assert_array_equal(back.scans, tour.scans.astype(np.float32).astype(float))
    np.testing.assert_allclose(back.time, tour.time - tour.time[0], atol=1e-9)
    assert back.pose is None and back.moving is None
    assert all(c.shape == (0, 3) for c in back.clouds)
    assert back.meta["topics"] == {"/scan": "sensor_msgs/LaserScan"}


def test_a_storage_file_inside_a_bag_folder_reads_the_bag(ros2_bag, tmp_path):
    db3 = next(ros2_bag.glob("*.db3"))
    whole = load_rosbag(ros2_bag, cloud_topic="/cloud", odom_topic="/odom")
    np.testing.assert_array_equal(load_rosbag(db3).scans, whole.scans)
    # a lone storage file has no metadata.yaml (nor message definitions): still read
    lone = tmp_path / "lone.db3"
    lone.write_bytes(db3.read_bytes())
    alone = load_rosbag(lone, cloud_topic="/cloud", odom_topic="/odom")
    np.testing.assert_array_equal(alone.scans, whole.scans)
    np.testing.assert_array_equal(alone.pose, whole.pose)
    assert all(np.array_equal(a, b) for a, b in zip(alone.clouds, whole.clouds))


# ------------------------------------------------------------ hand-made messages
def scan(t, ranges, *, angle_min=-0.5, increment=0.5, range_min=0.1, range_max=8.0):
    return T["sensor_msgs/msg/LaserScan"](
        header=_header(T, t, "laser", False), angle_min=angle_min,
        angle_max=angle_min + increment * (len(ranges) - 1), angle_increment=increment,
        time_increment=0.0, scan_time=0.1, range_min=range_min, range_max=range_max,
        ranges=np.array(ranges, dtype=np.float32), intensities=np.zeros(0, dtype=np.float32))


def odometry(t, x, speed):
    vec = T["geometry_msgs/msg/Vector3"]
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=x, y=0.0, z=0.0),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
    return T["nav_msgs/msg/Odometry"](
        header=_header(T, t, "odom", False), child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=vec(x=speed, y=0.0, z=0.0),
                                               angular=vec(x=0.0, y=0.0, z=0.0)),
            covariance=np.zeros(36)))


def write_messages(path, messages):
    """``messages``: (topic, time in s, message) in the order the bag records them."""
    with Writer(path, version=9) as writer:
        conns = {}
        for topic, t, msg in messages:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msg.__msgtype__, typestore=STORE)
            writer.write(conns[topic], T0 * 10**9 + int(round(t * 1e9)),
                         STORE.serialize_cdr(msg, msg.__msgtype__))
    return path


READINGS = [1.0, np.inf, 9.5, 8.0, np.nan, -np.inf, 0.05, 0.0, 7.5]


def test_no_return_and_invalid_readings(tmp_path):
    bag = write_messages(tmp_path / "b", [("/scan", 0.0, scan(0.0, READINGS))])
    # +inf, beyond and at range_max: no return (max_range); NaN, -inf, below range_min: invalid
    expected = [1.0, 8.0, 8.0, 8.0, np.nan, np.nan, np.nan, np.nan, 7.5]
    rec = load_rosbag(bag)
    np.testing.assert_array_equal(rec.scans[0], expected)
    assert rec.max_range == 8.0 and rec.meta["n_invalid_readings"] == 4
    rec = load_rosbag(bag, invalid="no_return")
    np.testing.assert_array_equal(rec.scans[0], np.where(np.isnan(expected), 8.0, expected))
    # a smaller max_range makes the readings at or beyond it no return too
    np.testing.assert_array_equal(load_rosbag(bag, max_range=7.5).scans[0],
                                  [1.0, 7.5, 7.5, 7.5, np.nan, np.nan, np.nan, np.nan, 7.5])
    # the perception sees the no-return beams as free space out to max_range: the area is
    # the one of the same scan with the invalid beams' triangles left out, by hand
    r = np.array(expected)
    a = rec.scan_angles
    pairs = [(j, j + 1) for j in range(len(r) - 1) if not np.isnan(r[j] + r[j + 1])]
    by_hand = sum(0.5 * r[i] * r[j] * np.sin(a[j] - a[i]) for i, j in pairs)
    assert free_space(load_rosbag(bag).scans[0], a, 8.0, no_return="max_range") == \
        pytest.approx(by_hand)


def test_a_clockwise_scanner_gives_increasing_angles(tmp_path):
    bag = write_messages(tmp_path / "b", [("/scan", 0.0, scan(0.0, [1.0, 2.0, 3.0],
                                                              angle_min=0.5, increment=-0.5))])
    rec = load_rosbag(bag)
    np.testing.assert_array_equal(rec.scan_angles, [-0.5, 0.0, 0.5])
    np.testing.assert_array_equal(rec.scans[0], [3.0, 2.0, 1.0])


def test_odometry_is_the_latest_message_within_the_tolerance(tmp_path):
    scan_times = [0.0, 1.0, 2.0, 3.0, 4.0]
    odom_times = [0.95, 1.5, 2.0, 3.3]       # frame 0: none before; frame 3: 0.3 s stale
    messages = [("/scan", t, scan(t, [1.0, 2.0])) for t in scan_times]
    messages += [("/odom", t, odometry(t, x=10 * t, speed=-0.02 if t == 2.0 else -1.0))
                 for t in odom_times]
    bag = write_messages(tmp_path / "b", sorted(messages, key=lambda m: m[1]))
    tolerance = 0.75
    # by brute force: the latest odometry at or before each scan, if recent enough
    expected = []
    for t in scan_times:
        before = [o for o in odom_times if o <= t]
        expected.append(10 * max(before) if before and t - max(before) <= tolerance
                        else np.nan)
    with pytest.warns(UserWarning, match="2 of 5 frames have no odometry"):
        rec = load_rosbag(bag, odom_topic="/odom", tolerance=tolerance)
    np.testing.assert_allclose(rec.pose[:, 0], expected)
    assert rec.moving is None and rec.meta["n_without_odometry"] == 2
    kept = load_rosbag(bag, odom_topic="/odom", tolerance=tolerance, unmatched="drop")
    np.testing.assert_allclose(kept.pose[:, 0], [e for e in expected if e == e])
    # time counts from the first scan kept
    np.testing.assert_allclose(kept.time, [0.0, 1.0, 3.0])
    assert kept.meta["start_time"] == T0 + 1.0
    # moving: |speed| above the threshold (reversing counts; at 2 s nearly still)
    np.testing.assert_array_equal(kept.moving, [1, 0, 1])
    assert kept.meta["n_dropped"] == 2



def test_non_finite_odometry_is_left_out_not_read_as_standing_still(tmp_path):
    nan_speed = odometry(1.0, x=1.0, speed=np.nan)
    nan_pose = odometry(2.0, x=np.nan, speed=1.0)
    no_yaw = odometry(3.0, x=3.0, speed=1.0)
    no_yaw.pose.pose.orientation = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0,
                                                                     w=0.0)
    odom = [(0.0, odometry(0.0, x=0.0, speed=1.0)), (1.0, nan_speed), (2.0, nan_pose),
            (3.0, no_yaw)]
    messages = [("/scan", t, scan(t, [1.0, 2.0])) for t in (0.0, 1.0, 2.0, 3.0)]
    messages += [("/odom", t, m) for t, m in odom]
    bag = write_messages(tmp_path / "b", sorted(messages, key=lambda m: m[1]))
    # only the message at 0 s is finite: frames 0 and 1 take it (within 1.5 s), 2 and 3 none
    with pytest.warns(UserWarning) as caught:
        rec = load_rosbag(bag, odom_topic="/odom", tolerance=1.5)
    text = " | ".join(str(w.message) for w in caught)
    assert "3 of 4 odometry messages on '/odom' have a non-finite pose or speed" in text
    assert "2 of 4 frames have no finite odometry message on '/odom'" in text
    np.testing.assert_array_equal(rec.pose[:, 0], [0.0, 0.0, np.nan, np.nan])
    np.testing.assert_array_equal(rec.speed, [1.0, 1.0, np.nan, np.nan])
    assert rec.moving is None  # unknown motion is not "standing still"
    assert rec.meta["n_nonfinite_odometry"] == 3 and rec.meta["n_without_odometry"] == 2
    with pytest.warns(UserWarning, match="non-finite"):
        kept = load_rosbag(bag, odom_topic="/odom", tolerance=1.5, unmatched="drop")
    np.testing.assert_array_equal(kept.moving, [1, 1])
    assert kept.meta["n_dropped"] == 2


def test_odometry_that_is_nan_everywhere_gives_no_motion_input(tmp_path):
    messages = [("/scan", t, scan(t, [1.0, 2.0])) for t in (0.0, 1.0)]
    messages += [("/odom", t, odometry(t, x=np.nan, speed=np.nan)) for t in (0.0, 1.0)]
    bag = write_messages(tmp_path / "b", sorted(messages, key=lambda m: m[1]))
    with pytest.warns(UserWarning) as caught:
        rec = load_rosbag(bag, odom_topic="/odom")
    messages = [str(w.message) for w in caught]
    assert len(messages) == 2
    assert "2 of 2 odometry messages on '/odom' have a non-finite" in messages[0]
    assert "2 of 2 frames have no finite odometry message on '/odom'" in messages[1]
    assert rec.moving is None and np.isnan(rec.pose).all() and np.isnan(rec.speed).all()
    with pytest.warns(UserWarning, match="2 of 2 odometry messages"), \
            pytest.raises(ValueError, match="no laser scan has a cloud and finite odometry"):
        load_rosbag(bag, odom_topic="/odom", unmatched="drop")

def test_scans_are_put_in_stamp_order(tmp_path):
    bag = write_messages(tmp_path / "b", [("/scan", 0.0, scan(1.0, [2.0, 2.0])),
                                          ("/scan", 0.1, scan(0.0, [1.0, 1.0]))])
    rec = load_rosbag(bag)
    np.testing.assert_array_equal(rec.scans[:, 0], [1.0, 2.0])
    np.testing.assert_array_equal(load_rosbag(bag, stamps="receipt").scans[:, 0], [2.0, 1.0])


def test_unset_header_stamps_are_warned_about(tmp_path):
    zero = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0),
                                    frame_id="laser")
    messages = []
    for t in (0.0, 0.5):
        msg = scan(t, [1.0, 2.0])
        msg.header = zero
        messages.append(("/scan", t, msg))
    bag = write_messages(tmp_path / "b", messages)
    with pytest.warns(UserWarning, match="header stamp is zero.*stamps='receipt'"):
        assert load_rosbag(bag).time.tolist() == [0.0, 0.0]
    assert load_rosbag(bag, stamps="receipt").time.tolist() == [0.0, 0.5]


def test_point_cloud_layouts(tmp_path):
    """float64 fields after another field, padding in each point and row, NaN points."""
    points = np.array([[1.0, 2.0, 3.0], [np.nan, 0.0, 0.0], [4.0, 5.0, 6.0],
                       [7.0, 8.0, 9.0]])
    step, width, height = 40, 2, 2
    row_step = width * step + 8
    data = np.zeros((height, row_step), dtype=np.uint8)
    for k, p in enumerate(points):
        row, col = divmod(k, width)
        data[row, col * step + 8:col * step + 32] = np.frombuffer(p.tobytes(), np.uint8)
    field = T["sensor_msgs/msg/PointField"]
    fields = [field(name="intensity", offset=0, datatype=7, count=1)] + \
        [field(name=n, offset=8 + 8 * k, datatype=8, count=1) for k, n in enumerate("xyz")]
    cloud = T["sensor_msgs/msg/PointCloud2"](
        header=_header(T, 0.0, "base_link", False), height=height, width=width,
        fields=fields, is_bigendian=False, point_step=step, row_step=row_step,
        data=data.reshape(-1), is_dense=False)
    bag = write_messages(tmp_path / "b", [("/cloud", 0.0, cloud),
                                          ("/scan", 0.0, scan(0.0, [1.0, 2.0]))])
    rec = load_rosbag(bag, cloud_topic="/cloud")
    np.testing.assert_array_equal(rec.clouds[0], points[[0, 2, 3]])


# ------------------------------------------------------------------ errors
def test_a_missing_topic_names_the_bag_topics(ros2_bag):
    with pytest.raises(ValueError, match=r"no topic '/laser'.*/scan \(sensor_msgs/LaserScan"):
        load_rosbag(ros2_bag, "/laser")
    with pytest.raises(ValueError, match=r"no topic '/points' \(cloud_topic\).*/cloud "
                                         r"\(sensor_msgs/PointCloud2, 30 messages\)"):
        load_rosbag(ros2_bag, cloud_topic="/points")


def test_a_topic_of_another_type_is_refused(ros2_bag):
    with pytest.raises(ValueError, match=r"'/odom' \(scan_topic\) holds nav_msgs/Odometry "
                                         r"messages, not sensor_msgs/LaserScan"):
        load_rosbag(ros2_bag, "/odom")
    with pytest.raises(ValueError, match=r"'/scan' \(odom_topic\) holds sensor_msgs/LaserScan"):
        load_rosbag(ros2_bag, odom_topic="/scan")


def test_no_or_several_laser_topics_need_scan_topic(tour, tmp_path):
    bag = write_bag(tour[:2], tmp_path / "two", cloud=False, odometry=False, extra={
        "/scan2": ("sensor_msgs/msg/LaserScan", lambda i: scan(float(tour.time[i]), [1.0, 2.0]))})
    with pytest.raises(ValueError, match=r"2 sensor_msgs/LaserScan topics; give scan_topic="):
        load_rosbag(bag)
    assert load_rosbag(bag, "/scan2").n_beams == 2
    bag = write_messages(tmp_path / "none", [("/odom", 0.0, odometry(0.0, 0.0, 0.0))])
    with pytest.raises(ValueError, match=r"no sensor_msgs/LaserScan topics.*/odom \(nav_msgs"):
        load_rosbag(bag)


def test_scans_of_changing_geometry_are_refused(tmp_path):
    bag = write_messages(tmp_path / "b", [("/scan", 0.0, scan(0.0, [1.0, 2.0])),
                                          ("/scan", 1.0, scan(1.0, [1.0, 2.0, 3.0]))])
    with pytest.raises(ValueError, match="laser message 1 has 3 beams"):
        load_rosbag(bag)


def test_missing_unreadable_and_other_files(tmp_path):
    with pytest.raises(ValueError, match="ROS bag not found"):
        load_rosbag(tmp_path / "nothing.bag")
    (tmp_path / "log.csv").write_text("a,b\n")
    with pytest.raises(ValueError, match="not a ROS bag"):
        load_rosbag(tmp_path / "log.csv")
    (tmp_path / "broken.bag").write_bytes(b"#ROSBAG V2.0\n" + b"\x00" * 64)
    with pytest.raises(ValueError, match="broken.bag: cannot read the bag"):
        load_rosbag(tmp_path / "broken.bag")
    (tmp_path / "folder").mkdir()
    with pytest.raises(ValueError, match="without metadata.yaml"):
        load_rosbag(tmp_path / "folder")


def test_bad_options(ros2_bag):
    for kwargs, match in [({"invalid": "zero"}, "invalid must be"),
                          ({"unmatched": "fill"}, "unmatched must be"),
                          ({"stamps": "bag"}, "stamps must be"),
                          ({"tolerance": -1}, "tolerance must be")]:
        with pytest.raises(ValueError, match=match):
            load_rosbag(ros2_bag, **kwargs)



@pytest.mark.parametrize("name", ["max_range", "tolerance", "laser_height", "moving_threshold"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, -1.0, True, "0.5", None])
def test_a_numeric_argument_that_is_not_a_finite_number_in_range_is_named(ros2_bag, name,
                                                                          value):
    if value is None and name == "max_range":
        return  # None is max_range's default: the scans' range_max
    with pytest.raises(ValueError, match=rf"^{name} must be a (positive|non-negative) finite "):
        load_rosbag(ros2_bag, odom_topic="/odom", **{name: value})


@pytest.mark.parametrize("name", ["max_range", "laser_height"])
def test_a_length_of_zero_is_refused(ros2_bag, name):
    with pytest.raises(ValueError, match=rf"^{name} must be a positive finite"):
        load_rosbag(ros2_bag, **{name: 0.0})


def test_numpy_scalars_and_a_tolerance_longer_than_the_bag(tmp_path, ros2_bag):
    plain = load_rosbag(ros2_bag, odom_topic="/odom", max_range=6.0, laser_height=0.4,
                        moving_threshold=0.05)
    numpy = load_rosbag(ros2_bag, odom_topic="/odom", max_range=np.float32(6.0),
                        laser_height=np.float64(0.4), moving_threshold=np.float32(0.05),
                        tolerance=np.int64(0))
    np.testing.assert_array_equal(numpy.scans, plain.scans)
    np.testing.assert_array_equal(numpy.moving, plain.moving)
    assert numpy.laser_height == plain.laser_height
    # a tolerance too long for nanoseconds in int64 still means "any earlier message"
    bag = write_messages(tmp_path / "b", [("/odom", 0.0, odometry(0.0, x=5.0, speed=1.0)),
                                          ("/scan", 100.0, scan(100.0, [1.0, 2.0]))])
    for tolerance in (1e300, 1e9, 100.0):
        assert load_rosbag(bag, odom_topic="/odom", tolerance=tolerance).pose[0, 0] == 5.0
    with pytest.warns(UserWarning, match="1 of 1 frames have no odometry message on '/odom'"):
        assert np.isnan(load_rosbag(bag, odom_topic="/odom", tolerance=99.9).pose[0, 0])

def test_without_rosbags_the_error_names_the_extra(ros2_bag, monkeypatch):
    for name in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, "rosbags", None)
    with pytest.raises(ImportError, match=r"pip install 'skautomata\[ros\]'"):
        load_rosbag(ros2_bag)


def test_the_docstring_example_runs():
    import doctest

    import skautomata.datasets._rosbag as module

    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
