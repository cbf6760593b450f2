"""Quick runs decimate the table; the input's "still" value decides the interval rule."""

import numpy as np
import pandas as pd
import pytest

from skautomata.benchmark import _runner
from skautomata.benchmark._data import BenchmarkData, UserDataError, decimate
from skautomata.cli import main


def _data(inputs, sequence_ids=None):
    n = len(inputs)
    rng = np.random.default_rng(0)
    # two classes alternating in pairs: every-other-row and every-10th-row samples keep both
    return BenchmarkData(X=rng.normal(size=(n, 2)), y=np.arange(n) // 2 % 2,
                         sequence_ids=sequence_ids, input_values=np.asarray(inputs),
                         feature_names=["a", "b"], name="t")


def _brute_force(inputs, idx, still, sequence_ids):
    """Input of each kept row: still only if every row of its interval is still."""
    out = []
    ends = list(idx[1:]) + [len(inputs)]
    for start, end in zip(idx, ends):
        if sequence_ids is not None:  # the interval stops where the sequence changes
            same = sequence_ids[start:end] == sequence_ids[start]
            end = start + int(np.argmin(same)) if not same.all() else end
        interval = inputs[start:end]
        moving = interval[interval != still]
        out.append(inputs[start] if inputs[start] != still or moving.size == 0 else moving[0])
    return np.array(out)


@pytest.mark.parametrize("with_sequences", [False, True])
def test_recoding_the_input_gives_identical_decimated_data(with_sequences):
    rng = np.random.default_rng(1)
    moving = (rng.random(2000) < 0.1).astype(int)     # mostly still, brief moves
    seq = np.repeat([0, 1, 2, 3], 500) if with_sequences else None
    coded_0 = decimate(_data(moving, seq), 200, still=0)          # still = 0, moving = 1
    coded_1 = decimate(_data(1 - moving, seq), 200, still=1)      # still = 1, moving = 0
    np.testing.assert_array_equal(coded_0.X, coded_1.X)
    np.testing.assert_array_equal(coded_0.y, coded_1.y)
    np.testing.assert_array_equal(coded_0.input_values, 1 - coded_1.input_values)
    # moving if moved at all, still only if still throughout
    kept = np.flatnonzero(np.isin(_data(moving).X[:, 0], coded_0.X[:, 0]))
    np.testing.assert_array_equal(coded_0.input_values, _brute_force(moving, kept, 0, seq))
    assert coded_0.input_values.mean() > moving.mean() * 3   # brief moves are not lost


def test_string_and_multi_level_inputs():
    values = np.array(["stop", "slow", "stop", "stop", "fast", "stop", "stop", "stop"])
    out = decimate(_data(values), 4, still="stop")   # intervals of 2 rows
    assert out.input_values.tolist() == ["slow", "stop", "fast", "stop"]
    with pytest.raises(UserDataError, match="still value 'halt' is not a value"):
        decimate(_data(values), 4, still="halt")


def test_cli_passes_still_through_to_the_decimation(tmp_path, monkeypatch):
    rng = np.random.default_rng(2)
    n = 3000
    moving = (rng.random(n) < 0.1).astype(int)
    frame = pd.DataFrame({"s": rng.normal(size=n), "zone": np.arange(n) // 300 % 3,
                          "moving": moving, "still_is_1": 1 - moving})
    path = tmp_path / "t.csv"
    frame.to_csv(path, index=False)
    seen = {}

    def fake_run_benchmark(X, y, sequence_ids, *, input_values, still_level, **kwargs):
        seen[still_level] = (X.copy(), np.asarray(input_values).copy())
        raise ValueError("stop here")

    monkeypatch.setattr(_runner, "run_benchmark", fake_run_benchmark)
    common = ["benchmark", "--data", str(path), "--target", "zone", "--quick", "--quiet",
              "--out", str(tmp_path / "out")]
    assert main(common + ["--input", "moving", "--drop", "still_is_1", "--still", "0"]) == 2
    assert main(common + ["--input", "still_is_1", "--drop", "moving", "--still", "1"]) == 2
    (X0, in0), (X1, in1) = seen[0], seen[1]
    np.testing.assert_array_equal(X0, X1)
    np.testing.assert_array_equal(in0, 1 - in1)
