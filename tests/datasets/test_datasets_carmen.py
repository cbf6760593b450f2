"""The CARMEN log reader, on hand-written logs and (if present) the Radish logs."""

import gzip

import numpy as np
import pytest

from skautomata.datasets import SensorRecording, get_data_home, load_carmen_log

CARMEN = get_data_home() / "carmen"


def flaser(ranges, pose, t):
    r = " ".join(f"{v:g}" for v in ranges)
    x, y, th = pose
    return f"FLASER {len(ranges)} {r} {x} {y} {th} {x + 1} {y} {th} {t} host {t + 0.01}\n"


def robotlaser(ranges, pose, t, start=-1.0, res=0.5, max_range=30.0):
    r = " ".join(f"{v:g}" for v in ranges)
    x, y, th = pose
    return (f"ROBOTLASER1 0 {start} {res * (len(ranges) - 1)} {res} {max_range} 0.01 0 "
            f"{len(ranges)} {r} 2 0.5 0.6 {x} {y} {th} {x - 0.1} {y} {th} 0 0 0.5 0.2 0 "
            f"{t} host {t}\n")


def write(path, text, compress):
    if compress:
        with gzip.open(path, "wt") as fh:
            fh.write(text)
    else:
        path.write_text(text)
    return path


@pytest.mark.parametrize("compress", [True, False])
def test_flaser_log(tmp_path, compress):
    text = ("# a comment\nPARAM robot_front_laser_max 80.99 nohost 0\n"
            + flaser([1.0, 81.91, 3.5, 2.0], (0.0, 0.0, 0.0), 100.0)
            + "ODOM 0.1 0.2 0.3 0.4 0 0 100.05 host 100.05\n"
            + flaser([1.5, 2.5, 81.91, 6.0], (1.0, 0.0, 0.1), 101.0)
            + "\nSYNC something we do not read\n")
    rec = load_carmen_log(write(tmp_path / "a.log.gz", text, compress))
    assert isinstance(rec, SensorRecording) and len(rec) == 2
    assert rec.max_range == 6.0
    assert rec.scans.tolist() == [[1.0, 6.0, 3.5, 2.0], [1.5, 2.5, 6.0, 6.0]]
    assert rec.time.tolist() == [0.0, 1.0]
    assert rec.pose.tolist() == [[0.0, 0.0, 0.0], [1.0, 0.0, 0.1]]
    assert rec.speed == pytest.approx([1.0, 1.0])
    assert rec.moving.tolist() == [1, 1]
    assert rec.scan_angles[0] == pytest.approx(-np.pi / 2)
    assert rec.scan_angles[-1] == pytest.approx(np.pi / 2)
    assert all(c.shape == (0, 3) for c in rec.clouds)
    assert rec.zone is None
    assert rec.meta["params"]["robot_front_laser_max"] == "80.99"
    assert rec.meta["odometry"].shape == (1, 7)
    assert rec.meta["start_time"] == 100.0


def test_flaser_of_180_beams_has_one_degree_steps(tmp_path):
    text = flaser(np.full(180, 2.0), (0, 0, 0), 0.0)
    rec = load_carmen_log(write(tmp_path / "b.log", text, False))
    assert rec.scan_angles[0] == pytest.approx(-np.pi / 2)
    assert np.allclose(np.diff(rec.scan_angles), np.deg2rad(1.0))


def test_robotlaser_log_and_max_range_parameter(tmp_path):
    text = (robotlaser([1.0, 2.0, 40.0], (5.0, 5.0, 1.0), 10.0)
            + robotlaser([3.0, 9.0, 2.0], (5.0, 6.0, 1.0), 12.0))
    rec = load_carmen_log(write(tmp_path / "c.log", text, False), max_range=8.0)
    assert rec.max_range == 8.0
    # 40 m is beyond the scanner's own 30 m maximum: no return
    assert rec.scans.tolist() == [[1.0, 2.0, 8.0], [3.0, 8.0, 2.0]]
    assert rec.scan_angles == pytest.approx([-1.0, -0.5, 0.0])
    assert rec.pose.tolist() == [[5.0, 5.0, 1.0], [5.0, 6.0, 1.0]]
    assert rec.speed == pytest.approx([0.5, 0.5])


def test_rear_laser_is_separate(tmp_path):
    text = flaser([1.0, 2.0], (0, 0, 0), 0.0) + flaser([1.0, 2.0], (0, 0, 0), 1.0).replace(
        "FLASER", "RLASER")
    assert len(load_carmen_log(write(tmp_path / "d.log", text, False))) == 1
    assert len(load_carmen_log(tmp_path / "d.log", laser="rear")) == 1


@pytest.mark.parametrize("bad_line", [
    "FLASER 4 1.0 2.0 abc 3.0 0 0 0 0 0 0 5.0 host 5.0\n",
    "FLASER 4 1.0 2.0\n",
    "FLASER x\n",
    "ODOM 1 2\n",
    "ROBOTLASER1 0 -1 1 0.5 30 0.01 0 3 1.0 2.0\n",
])
def test_malformed_line_names_its_number(tmp_path, bad_line):
    text = "# header\n" + flaser([1.0, 2.0, 3.0, 4.0], (0, 0, 0), 0.0) + bad_line
    with pytest.raises(ValueError, match="line 3"):
        load_carmen_log(write(tmp_path / "e.log", text, False))


def test_beam_count_change_is_an_error(tmp_path):
    text = flaser([1.0, 2.0, 3.0], (0, 0, 0), 0.0) + flaser([1.0, 2.0], (0, 0, 0), 1.0)
    with pytest.raises(ValueError, match="line 2.*2 readings"):
        load_carmen_log(write(tmp_path / "f.log", text, False))


def test_missing_file_and_empty_log(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        load_carmen_log(tmp_path / "nope.log.gz")
    with pytest.raises(ValueError, match="no FLASER"):
        load_carmen_log(write(tmp_path / "g.log", "ODOM 0 0 0 0 0 0 1 h 1\n", False))
    with pytest.raises(ValueError, match="laser"):
        load_carmen_log(tmp_path / "g.log", laser="side")


@pytest.mark.parametrize("name, n_scans, n_beams", [
    ("intel-corrected.log.gz", 910, 180),
    ("freiburg-101-corrected.log.gz", 292, 360),
])
def test_real_radish_logs(name, n_scans, n_beams):
    path = CARMEN / name
    if not path.is_file():
        pytest.skip(f"real data not available: {path}")
    rec = load_carmen_log(path, max_range=20.0)
    assert rec.scans.shape == (n_scans, n_beams)
    assert rec.max_range == 20.0 and rec.scans.max() <= 20.0
    assert np.all(rec.scans > 0)
    assert np.all(np.isfinite(rec.pose))
    # the robot drives: its track is metres long, at indoor walking speeds
    track = np.sum(np.hypot(*np.diff(rec.pose[:, :2], axis=0).T))
    assert track > 10.0
    assert 0.0 < np.median(rec.speed) < 1.5
    # indoors, most beams see a wall within 20 m
    assert np.mean(rec.scans < 20.0) > 0.8


def test_clock_stepping_back_is_held(tmp_path):
    text = "".join(flaser([1.0, 2.0], (float(i), 0.0, 0.0), t)
                   for i, t in enumerate([10.0, 11.0, 10.5, 12.0]))
    rec = load_carmen_log(write(tmp_path / "h.log", text, False))
    assert rec.time.tolist() == [0.0, 1.0, 1.0, 2.0]
    assert rec.meta["raw_time"].tolist() == [10.0, 11.0, 10.5, 12.0]
    assert rec.meta["n_time_reversals"] == 1
    assert np.all(np.isfinite(rec.speed))


def test_real_logs_have_non_decreasing_time():
    path = CARMEN / "intel-corrected.log.gz"
    if not path.is_file():
        pytest.skip(f"real data not available: {path}")
    rec = load_carmen_log(path)
    assert np.all(np.diff(rec.time) >= 0)
    assert rec.meta["n_time_reversals"] == 4
