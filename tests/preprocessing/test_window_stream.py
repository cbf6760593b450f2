"""WindowStream gives the batch transform's features, one raw row at a time."""

import numpy as np
import pandas as pd
import pytest

from skautomata.preprocessing import WindowFeatures, WindowStream

ALL = ("mean", "std", "min", "max", "diff", "ewm")


@pytest.mark.parametrize("kw", [
    dict(windows=(1, 3, 8, 40), statistics=ALL),
    dict(windows=(5, 15), min_periods=None),
    dict(windows=4, statistics=("std", "max"), ddof=0, keep_original=False),
])
def test_stream_equals_batch(rng, kw):
    X = rng.normal(size=(1200, 3)) * [1, 1e3, 1] + [0, 1e6, 0]
    X[rng.random(X.shape) < 0.15] = np.nan
    X[300:340, 2] = 0.1
    ids = rng.integers(0, 4, len(X))
    wf = WindowFeatures(**kw).fit(X)
    batch = wf.transform(X, sequence_ids=ids)
    streams = {}
    rows = np.empty_like(batch)
    for i, x in enumerate(X):
        rows[i] = streams.setdefault(ids[i], wf.stream()).update(x)
    np.testing.assert_array_equal(np.isnan(rows), np.isnan(batch))
    np.testing.assert_allclose(rows, batch, rtol=1e-12, atol=1e-12)


def test_reset_starts_a_new_sequence(rng):
    X = rng.normal(size=(60, 2))
    wf = WindowFeatures((2, 9), statistics=ALL).fit(X)
    stream = wf.stream()
    first = np.vstack([stream.update(x) for x in X[:30]])
    assert stream.n_seen == 30
    stream.reset()
    assert stream.n_seen == 0
    second = np.vstack([stream.update(x) for x in X[30:]])
    expected = wf.transform(X, sequence_ids=np.repeat([0, 1], 30))
    np.testing.assert_allclose(np.vstack([first, second]), expected, rtol=1e-12, atol=1e-12)


def test_a_series_row_is_taken_by_the_fitted_names(rng):
    X = pd.DataFrame(rng.normal(size=(20, 2)), columns=["speed", "range"])
    wf = WindowFeatures(3).fit(X)
    stream = wf.stream()
    out = [stream.update(X.iloc[i][["range", "speed"]]) for i in range(len(X))]
    np.testing.assert_allclose(np.vstack(out), wf.transform(X), rtol=1e-12)
    assert list(stream.get_feature_names_out()) == list(wf.get_feature_names_out())
    with pytest.raises(ValueError, match="lacks the fitted column"):
        stream.update(pd.Series({"speed": 1.0}))


def test_a_stream_keeps_the_parameters_it_was_made_with(rng):
    X = rng.normal(size=(10, 1))
    wf = WindowFeatures(3, statistics=("mean",)).fit(X)
    stream = wf.stream()
    wf.set_params(windows=5)
    assert len(stream.update(X[0])) == 2


def test_bad_rows_are_errors(rng):
    wf = WindowFeatures(3).fit(rng.normal(size=(10, 2)))
    stream = wf.stream()
    with pytest.raises(ValueError, match="row of 2 values"):
        stream.update([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="infinite"):
        stream.update([1.0, np.inf])
    with pytest.raises(ValueError, match="2 numbers"):
        stream.update(["a", "b"])
    assert stream.n_seen == 0   # a rejected row is not counted
    with pytest.raises(Exception, match="not fitted"):
        WindowStream(WindowFeatures())
