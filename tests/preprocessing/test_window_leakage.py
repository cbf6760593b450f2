"""No feature sees the future or another sequence, and the order of the ids does not matter."""

import numpy as np
import pytest

from skautomata.preprocessing import WindowFeatures

ALL = ("mean", "std", "min", "max", "diff", "ewm")


@pytest.fixture
def data(rng):
    X = rng.normal(size=(500, 2))
    X[rng.random(X.shape) < 0.1] = np.nan
    return X, rng.integers(0, 3, len(X))


def test_changing_a_future_row_never_changes_a_past_feature(rng, data):
    X, ids = data
    wf = WindowFeatures((1, 4, 13), statistics=ALL).fit(X)
    before = wf.transform(X, sequence_ids=ids)
    for t in rng.choice(len(X), size=10, replace=False):
        changed = X.copy()
        changed[t + 1:] = rng.normal(size=changed[t + 1:].shape) * 1e6
        after = wf.transform(changed, sequence_ids=ids)
        np.testing.assert_array_equal(after[:t + 1], before[:t + 1])
        # the change did reach the features of later rows
        assert not np.array_equal(after[t + 1:], before[t + 1:], equal_nan=True)


def test_another_sequence_never_enters(rng, data):
    X, ids = data
    wf = WindowFeatures((1, 4, 13), statistics=ALL).fit(X)
    before = wf.transform(X, sequence_ids=ids)
    changed = X.copy()
    changed[ids == 1] = 1e9
    after = wf.transform(changed, sequence_ids=ids)
    np.testing.assert_array_equal(after[ids != 1], before[ids != 1])
    # each sequence alone gives its rows' features
    for s in range(3):
        alone = wf.transform(X[ids == s])
        np.testing.assert_array_equal(before[ids == s], alone)


def test_interleaved_ids_give_the_features_of_contiguous_sequences(rng, data):
    X, ids = data
    contiguous = np.argsort(ids, kind="stable")
    wf = WindowFeatures((2, 7), statistics=ALL).fit(X)
    interleaved = wf.transform(X, sequence_ids=ids)
    laid_out = wf.transform(X[contiguous], sequence_ids=ids[contiguous])
    np.testing.assert_array_equal(interleaved[contiguous], laid_out)
    # string ids, and ids that return after a break, are the same sequences
    names = np.array(["a", "b", "c"])[ids]
    np.testing.assert_array_equal(wf.transform(X, sequence_ids=names), interleaved)


def test_without_ids_the_rows_are_one_sequence(rng, data):
    X, _ = data
    wf = WindowFeatures((3,), statistics=("mean",), keep_original=False).fit(X)
    np.testing.assert_array_equal(wf.transform(X), wf.transform(X, sequence_ids=np.zeros(500)))
    assert wf.transform(X)[10, 0] == pytest.approx(np.nanmean(X[8:11, 0]))
