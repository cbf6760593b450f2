"""The UCI Occupancy loader, on a hand-written copy and on the real files (shipped)."""

import numpy as np
import pandas as pd
import pytest

from skautomata.datasets import load_occupancy

HEADER = '"Date","Temperature","Humidity","Light","CO2","HumidityRatio","Occupancy"\n'


@pytest.fixture
def tiny(tmp_path):
    rows = {"datatraining.txt": 5, "datatest.txt": 3, "datatest2.txt": 4}
    for k, (name, n) in enumerate(rows.items()):
        lines = [f'"2015-02-0{k + 1} 10:{m:02d}:00",{20 + m},{30 + m},{400 * (m % 2)},'
                 f'{700 + m},0.004,{m % 2}\n' for m in range(n)]
        (tmp_path / name).write_text(HEADER + "".join(lines))
    return tmp_path


def test_bunch_from_a_copy(tiny):
    b = load_occupancy(tiny)
    assert b.data.shape == (5, 5)
    assert b.feature_names == ["Temperature", "Humidity", "Light", "CO2", "HumidityRatio"]
    assert b.target.tolist() == [0, 1, 0, 1, 0]
    assert b.frame is None
    assert b.time.tolist() == [0.0, 60.0, 120.0, 180.0, 240.0]
    assert set(b.sequence_ids) == {"train"}
    assert b.data[1].tolist() == [21.0, 31.0, 400.0, 701.0, 0.004]


def test_all_subsets_are_separate_sequences(tiny):
    b = load_occupancy(tiny, subset="all", as_frame=True)
    assert len(b.data) == 12
    assert isinstance(b.data, pd.DataFrame) and isinstance(b.target, pd.Series)
    assert b.sequence_ids.tolist() == ["train"] * 5 + ["test"] * 3 + ["test2"] * 4
    # time restarts with each recording
    assert b.time[5] == 0.0 and b.time[8] == 0.0
    assert isinstance(b.frame.index, pd.DatetimeIndex)
    X, y = load_occupancy(tiny, subset="test2", return_X_y=True)
    assert X.shape == (4, 5) and y.shape == (4,)


def test_bad_subset_and_missing_files(tmp_path, tiny):
    with pytest.raises(ValueError, match="subset"):
        load_occupancy(tiny, subset="validation")
    with pytest.raises(ValueError, match="not found"):
        load_occupancy(tmp_path / "empty")


def test_real_occupancy_files():
    """The packaged copies: no data folder needed."""
    sizes = {"train": 8143, "test": 2665, "test2": 9752}
    for subset, n in sizes.items():
        X, y = load_occupancy(subset=subset, return_X_y=True)
        assert X.shape == (n, 5)
        assert set(np.unique(y).tolist()) == {0, 1}
    b = load_occupancy(subset="all")
    assert len(b.target) == sum(sizes.values())
    for name in sizes:
        t = b.time[b.sequence_ids == name]
        assert t[0] == 0 and np.all(np.diff(t) > 0)
        # one row a minute
        assert np.median(np.diff(t)) == pytest.approx(60.0, abs=1.0)
    # long runs of the same label
    y = b.target[b.sequence_ids == "train"]
    assert np.count_nonzero(np.diff(y)) < len(y) / 50
