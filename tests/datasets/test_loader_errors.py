"""Loaders: every broken file is a ValueError naming the file (and the line), never a raw crash.

Fractional or missing occupancy targets, unsorted rows, header-only and empty files,
bad dates; truncated or corrupted gzip CARMEN logs.
"""

import gzip
import re

import numpy as np
import pytest

from skautomata.datasets import load_carmen_log, load_occupancy

HEADER = '"Date","Temperature","Humidity","Light","CO2","HumidityRatio","Occupancy"\n'


def _row(minute, occupancy="0", date=None, co2="700"):
    date = date or f"2015-02-04 10:{minute:02d}:00"
    return f'"{date}",21.5,27.2,420,{co2},0.0048,{occupancy}\n'


def _folder(tmp_path, body):
    (tmp_path / "datatraining.txt").write_text(body)
    return tmp_path


def test_a_good_copy_loads(tmp_path):
    rows = [_row(m, str(m % 2)) for m in range(4)]
    b = load_occupancy(_folder(tmp_path, HEADER + "".join(rows)))
    assert b.target.tolist() == [0, 1, 0, 1] and b.target.dtype == np.int64
    assert b.time.tolist() == [0.0, 60.0, 120.0, 180.0]


@pytest.mark.parametrize("body, message", [
    (HEADER + _row(0) + _row(1, "0.5") + _row(2), r"line 3: Occupancy must be 0 or 1, got 0\.5"),
    (HEADER + _row(0, "1.5"), r"line 2: Occupancy must be 0 or 1, got 1\.5"),
    (HEADER + _row(0) + _row(1, ""), "line 3: Occupancy must be 0 or 1, got missing"),
    (HEADER + _row(0, "2"), "line 2: Occupancy must be 0 or 1, got 2"),
    (HEADER + _row(2) + _row(1) + _row(0), "line 3: the date .* is earlier than the one before"),
    (HEADER + _row(0) + _row(1, date="2015-02-31 25:00:00"), "line 3: cannot read the date"),
    (HEADER + _row(0) + _row(1, co2="high"), "line 3: CO2 is not a number"),
    (HEADER, "no data rows after the header"),
    ("", "empty file"),
    (HEADER + _row(0) + '"2015-02-04 10:01:00",1,2\n', "line 3: Occupancy must be 0 or 1"),
])
def test_broken_occupancy_files_name_the_file_and_line(tmp_path, body, message):
    folder = _folder(tmp_path, body)
    with pytest.raises(ValueError, match=re.escape(str(folder / "datatraining.txt"))) as err:
        load_occupancy(folder)
    assert re.search(message, str(err.value)), str(err.value)
    assert type(err.value) is ValueError  # not a pandas subclass leaking through


def test_empty_sensor_fields_are_missing_readings(tmp_path):
    body = HEADER + _row(0) + _row(1, co2="") + _row(2)
    b = load_occupancy(_folder(tmp_path, body))
    assert np.isnan(b.data[1, 3]) and np.isfinite(b.data[[0, 2]]).all()


# --------------------------------------------------------------------------- CARMEN
def _flaser(k):
    ranges = " ".join(["1.5"] * 180)
    return f"FLASER 180 {ranges} {k}.0 0.0 0.0 {k}.0 0.0 0.0 {k}.5 host {k}.5\n"


@pytest.fixture
def carmen_gz(tmp_path):
    path = tmp_path / "log.gz"
    with gzip.open(path, "wt") as fh:
        fh.writelines(_flaser(k) for k in range(200))
    return path


def test_good_gzip_log_loads(carmen_gz):
    assert len(load_carmen_log(carmen_gz)) == 200


def test_truncated_gzip_log_names_the_file(carmen_gz):
    data = carmen_gz.read_bytes()
    carmen_gz.write_bytes(data[:len(data) // 2])
    with pytest.raises(ValueError, match=re.escape(str(carmen_gz)) + ".*truncated or corrupted"):
        load_carmen_log(carmen_gz)


@pytest.mark.parametrize("where", ["body", "header"])
def test_corrupted_gzip_log_names_the_file(carmen_gz, where):
    data = bytearray(carmen_gz.read_bytes())
    if where == "body":
        for k in range(40, len(data) - 20, 7):
            data[k] ^= 0x5A
    else:
        data[3] = 0xFF  # reserved flag bits: not a valid gzip header
    carmen_gz.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=re.escape(str(carmen_gz))) as err:
        load_carmen_log(carmen_gz)
    assert type(err.value) is ValueError


@pytest.mark.parametrize("start, res, message", [
    ("nan", "0.5", r"scan_angles\[0\] is nan"),
    ("1.0", "-0.5", "strictly increasing"),
])
def test_carmen_beam_angles_from_the_log_are_checked(tmp_path, start, res, message):
    pose_etc = "0 0 0 0 0 0 0 0 0 0 0 0 host 0"
    line = f"ROBOTLASER1 0 {start} 1 {res} 30 0.01 0 3 1.0 2.0 3.0 0 {pose_etc}\n"
    path = tmp_path / "angles.log"
    path.write_text(line + line)
    with pytest.raises(ValueError, match=re.escape(str(path)) + ".*" + message):
        load_carmen_log(path)
