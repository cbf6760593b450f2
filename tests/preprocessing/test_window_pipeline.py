"""WindowFeatures inside a Pipeline: the sequence ids reach it by metadata routing.

The classifiers are scikit-learn's trees, which take the NaN of a sequence's first rows.
"""

import numpy as np
import pytest
import sklearn
from sklearn.pipeline import make_pipeline
from sklearn.tree import DecisionTreeClassifier

from skautomata import StochasticAutomatonClassifier
from skautomata.preprocessing import WindowFeatures


def noisy_states(rng, n_sequences=8, length=120):
    """A state that a single reading barely shows but the mean of the last few does."""
    y = np.concatenate([np.repeat(rng.integers(0, 2, length // 30), 30)
                        for _ in range(n_sequences)])
    X = (y[:, None] * 0.8 + rng.normal(scale=1.5, size=(len(y), 2)))
    ids = np.repeat(np.arange(n_sequences), length)
    return X, y, ids


@pytest.fixture
def routing():
    with sklearn.config_context(enable_metadata_routing=True):
        yield


def test_a_classifier_after_window_features(rng, routing):
    X, y, ids = noisy_states(rng)
    train, test = ids < 6, ids >= 6
    wf = WindowFeatures(windows=(5, 15)).set_transform_request(sequence_ids=True)
    pipe = make_pipeline(wf, DecisionTreeClassifier(max_depth=4, random_state=0))
    pipe.fit(X[train], y[train], sequence_ids=ids[train])
    # the ids arrived: the pipeline predicts as the steps do by hand
    by_hand = DecisionTreeClassifier(max_depth=4, random_state=0).fit(
        WindowFeatures().fit_transform(X[train], sequence_ids=ids[train]), y[train])
    expected = by_hand.predict(WindowFeatures().fit(X[train]).transform(
        X[test], sequence_ids=ids[test]))
    predicted = pipe.predict(X[test], sequence_ids=ids[test])
    np.testing.assert_array_equal(predicted, expected)
    # the test sequences interleaved row by row (each in its own time order): the same
    # predictions, row for row
    rows = np.flatnonzero(test)
    position = rows - np.searchsorted(ids, ids[rows])
    interleaved = rows[np.lexsort((ids[rows], position))]
    assert not np.all(np.diff(ids[interleaved]) >= 0)
    by_row = dict(zip(rows, predicted))
    np.testing.assert_array_equal(pipe.predict(X[interleaved], sequence_ids=ids[interleaved]),
                                  [by_row[r] for r in interleaved])
    # the window means tell the state better than the raw readings do
    raw = DecisionTreeClassifier(max_depth=4, random_state=0).fit(X[train], y[train])
    assert pipe.score(X[test], y[test], sequence_ids=ids[test]) > raw.score(X[test], y[test])


def test_reversed_sequences_are_still_causal(rng, routing):
    X, y, ids = noisy_states(rng, n_sequences=3, length=60)
    pipe = make_pipeline(WindowFeatures(windows=4), DecisionTreeClassifier(
        max_depth=4, random_state=0)).fit(X, y, sequence_ids=ids)
    # rows given in the order sequence 2, 1, 0: each sequence's predictions are unchanged
    order = np.concatenate([np.flatnonzero(ids == s) for s in (2, 1, 0)])
    np.testing.assert_array_equal(pipe.predict(X[order], sequence_ids=ids[order]),
                                  pipe.predict(X, sequence_ids=ids)[order])


def test_the_automaton_after_window_features(rng, routing):
    X, y, ids = noisy_states(rng, n_sequences=6, length=90)
    train, test = ids < 4, ids >= 4
    pipe = make_pipeline(
        WindowFeatures(windows=(5,), statistics=("mean", "ewm")),
        StochasticAutomatonClassifier(output_model=DecisionTreeClassifier(
            max_depth=4, random_state=0)))
    pipe.fit(X[train], y[train], sequence_ids=ids[train])
    proba = pipe.predict_proba(X[test], sequence_ids=ids[test])
    assert proba.shape == (test.sum(), 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    assert pipe.score(X[test], y[test], sequence_ids=ids[test]) > 0.7


def test_without_routing_the_ids_go_by_step_name(rng):
    X, y, ids = noisy_states(rng, n_sequences=3, length=60)
    pipe = make_pipeline(WindowFeatures(windows=4), DecisionTreeClassifier(
        max_depth=4, random_state=0))
    pipe.fit(X, y, windowfeatures__sequence_ids=ids)
    expected = DecisionTreeClassifier(max_depth=4, random_state=0).fit(
        WindowFeatures(windows=4).fit_transform(X, sequence_ids=ids), y)
    np.testing.assert_array_equal(pipe[-1].predict(pipe[0].transform(X, sequence_ids=ids)),
                                  expected.predict(pipe[0].transform(X, sequence_ids=ids)))
