"""Bad input gets a clear error or the documented behaviour, never NaN or a crash."""

import numpy as np
import pandas as pd
import pytest

from skautomata import StochasticAutomatonClassifier

from sequence_data import random_sequences


@pytest.fixture
def fitted(rng):
    X, y = random_sequences(rng, 200, n_inputs=2)
    return StochasticAutomatonClassifier(input_features=[0]).fit(X, y), X, y


def test_wrong_sequence_ids_length(fitted):
    clf, X, y = fitted
    with pytest.raises(ValueError, match="sequence_ids has 10 entries but X has 200 rows"):
        clf.predict_proba(X, sequence_ids=np.zeros(10))
    with pytest.raises(ValueError, match="sequence_ids has 3 entries"):
        StochasticAutomatonClassifier().fit(X, y, sequence_ids=[0, 1, 2])
    with pytest.raises(ValueError, match="NaN"):
        clf.predict(X, sequence_ids=np.full(200, np.nan))


def test_non_integer_outputs(fitted):
    clf, X, y = fitted
    with pytest.raises(ValueError, match=r"X\[0, 1\] = .*0.5.* is not an integer"):
        clf.predict(X + np.r_[[[0, 0.5, 0]], np.zeros((199, 3))])
    with pytest.raises(ValueError, match="integer-coded symbols"):
        StochasticAutomatonClassifier().fit(X + 0.25, y)
    with pytest.raises(ValueError):
        StochasticAutomatonClassifier().fit(np.array([["a"], ["b"]]), [0, 1])


def test_nan_into_the_automaton(fitted):
    clf, X, y = fitted
    X_nan = X.astype(float)
    X_nan[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        clf.predict_proba(X_nan)
    with pytest.raises(ValueError, match="NaN"):
        StochasticAutomatonClassifier().fit(X_nan, y)


def test_unseen_input_value_and_bad_masks(fitted):
    clf, X, y = fitted
    X_bad = X.copy()
    X_bad[4, 0] = 3
    with pytest.raises(ValueError, match="input column 0 has value 3 at row 4"):
        clf.predict(X_bad)
    with pytest.raises(ValueError, match="transition_mask must have shape"):
        StochasticAutomatonClassifier(transition_mask=np.ones((2, 2), bool)).fit(X, y)
    dead = np.ones((3, 3), bool)
    dead[1] = False
    with pytest.raises(ValueError, match="without any feasible successor"):
        StochasticAutomatonClassifier(transition_mask=dead).fit(X, y)
    with pytest.raises(ValueError, match="booleans"):
        StochasticAutomatonClassifier(transition_mask=np.full((3, 3), 0.5)).fit(X, y)
    with pytest.raises(ValueError, match="not a column of X"):
        StochasticAutomatonClassifier(input_features=["speed"]).fit(
            pd.DataFrame(X, columns=["moving", "a", "b"]), y)


def test_mask_rows_beyond_training_inputs_cover_unseen_input_values(rng):
    X, y = random_sequences(rng, 100, n_inputs=1)  # input always 0 in training
    mask = np.stack([np.ones((3, 3), bool), np.eye(3, dtype=bool)])
    clf = StochasticAutomatonClassifier(input_features=[0], transition_mask=mask).fit(X, y)
    assert clf.n_inputs_ == 2
    np.testing.assert_allclose(clf.transition_matrix_[1], np.eye(3), atol=1e-12)
    X_still = X[:10].copy()
    X_still[:, 0] = 1
    proba = clf.predict_proba(X_still)
    assert np.all(np.isfinite(proba))


def test_one_class_training_set_predicts_that_class(rng):
    X, _ = random_sequences(rng, 50)
    clf = StochasticAutomatonClassifier().fit(X, np.full(50, "road"))
    assert clf.predict(X[:5]).tolist() == ["road"] * 5
    np.testing.assert_allclose(clf.predict_proba(X[:5]), 1.0)


def test_named_input_columns_from_a_dataframe(rng):
    X, y = random_sequences(rng, 200, n_inputs=2)
    frame = pd.DataFrame(X, columns=["moving", "free_space", "obstacles"])
    by_name = StochasticAutomatonClassifier(input_features=["moving"]).fit(frame, y)
    by_index = StochasticAutomatonClassifier(input_features=[0]).fit(X, y)
    np.testing.assert_allclose(by_name.predict_proba(frame), by_index.predict_proba(X))
    assert by_name.output_columns_.tolist() == [1, 2]


def test_nan_given_to_the_automaton_says_quantise_first():
    X = np.array([[np.nan], [1.0], [0.0]])
    with pytest.raises(ValueError, match="quantise first"):
        StochasticAutomatonClassifier().fit(X, [0, 1, 0])
    clf = StochasticAutomatonClassifier().fit(np.array([[0], [1], [0]]), [0, 1, 0])
    with pytest.raises(ValueError, match="quantise first"):
        clf.predict(X)
