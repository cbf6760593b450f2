"""The UCI Wall-Following loader, on hand-written copies and on the real file (shipped)."""

import doctest

import numpy as np
import pandas as pd
import pytest

from skautomata.datasets import _wall_following, load_wall_following

HEADER = ",".join(f"S{k}" for k in range(1, 25)) + ",OUTPUT\n"
ACTIONS = ["Move-Forward", "Sharp-Right-Turn", "Slight-Left-Turn", "Slight-Right-Turn"]


def _line(k, action):
    return ",".join(f"{0.5 + 0.01 * (k + j):.3f}" for j in range(24)) + f",{action}\n"


@pytest.fixture
def tiny(tmp_path):
    actions = ["Move-Forward", "Move-Forward", "Sharp-Right-Turn", "Slight-Left-Turn",
               "Slight-Right-Turn"]
    file = tmp_path / "sensor_readings_24.data"
    file.write_text(HEADER + "".join(_line(k, a) for k, a in enumerate(actions)))
    return file


def test_bunch_from_a_copy(tiny):
    b = load_wall_following(tiny.parent)  # the folder works as well as the file
    assert b.data.shape == (5, 24) and b.data.dtype == np.float64
    assert b.feature_names == [f"S{k}" for k in range(1, 25)]
    assert b.target.tolist() == ["Move-Forward", "Move-Forward", "Sharp-Right-Turn",
                                 "Slight-Left-Turn", "Slight-Right-Turn"]
    assert b.target_names.tolist() == ACTIONS
    assert b.frame is None
    np.testing.assert_allclose(b.data[2, :3], [0.52, 0.53, 0.54])
    assert "Wall-Following" in b.DESCR


def test_as_frame(tiny):
    b = load_wall_following(tiny, as_frame=True)
    assert isinstance(b.data, pd.DataFrame) and isinstance(b.target, pd.Series)
    assert list(b.frame.columns) == b.feature_names + ["OUTPUT"]
    assert b.target.tolist()[2] == "Sharp-Right-Turn"
    np.testing.assert_array_equal(b.data.to_numpy(), load_wall_following(tiny).data)


def test_file_without_header_is_read(tmp_path, tiny):
    bare = tmp_path / "bare.data"
    bare.write_text("".join(tiny.read_text().splitlines(keepends=True)[1:]))
    np.testing.assert_array_equal(load_wall_following(bare).data, load_wall_following(tiny).data)


@pytest.mark.parametrize("content, match", [
    ("", "line 1: no data rows"),
    (HEADER, "line 1: no data rows"),
    ("\n\n", "no data rows"),
    (HEADER + _line(0, "Move-Forward") + "0.1,0.2,Move-Forward\n",
     "line 3: expected 25 columns .* got 3"),
    (HEADER + _line(0, "Move-Forward").replace("0.510", "far", 1),
     "line 2: range S2 is not a number: 'far'"),
    (HEADER + _line(0, "Move-Forward").replace("0.500", "", 1),
     "line 2: range S1 is not a number"),
    (HEADER + _line(0, ""), "line 2: empty action"),
    ("A,B,C\n" + _line(0, "Move-Forward"), "line 1: expected the header"),
])
def test_bad_files(tmp_path, content, match):
    file = tmp_path / "bad.data"
    file.write_text(content)
    with pytest.raises(ValueError, match=match) as info:
        load_wall_following(file)
    assert "bad.data" in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(ValueError, match="not found.*sensor_readings_24.data"):
        load_wall_following(tmp_path)
    with pytest.raises(ValueError, match="not found.*nothing.data"):
        load_wall_following(tmp_path / "nothing.data")


def test_docstring_example_runs():
    result = doctest.testmod(_wall_following, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def test_real_file():
    """The packaged copy: no data folder needed."""
    b = load_wall_following()
    assert b.data.shape == (5456, 24)
    assert np.all(np.isfinite(b.data)) and b.data.min() > 0
    assert b.target_names.tolist() == ACTIONS
    # rows in time order: the action changes 395 times (data README)
    assert np.count_nonzero(b.target[1:] != b.target[:-1]) == 395
    assert b.target[0] == "Slight-Right-Turn"
