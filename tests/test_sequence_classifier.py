"""The sequence classifiers' predict and score: the arg-max of predict_proba over the sequences."""

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.exceptions import NotFittedError

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata._sequence_classifier import SequenceClassifierMixin
from skautomata.benchmark import (GaussianMixtureHMMClassifier, PerFrameClassifier,
                                  SmoothedClassifier, TunedOnceClassifier)
from skautomata.datasets import make_quantisation_demo
from skautomata.model_selection import SequenceModelSelector


class _SequenceMajority(SequenceClassifierMixin, ClassifierMixin, BaseEstimator):
    """Every row gets the share of each class among the rows of its sequence (X: labels)."""

    def fit(self, X, y, sequence_ids=None):
        self.classes_ = np.unique(y)
        return self

    def predict_proba(self, X, sequence_ids=None):
        if not hasattr(self, "classes_"):
            raise NotFittedError("not fitted")
        labels = np.asarray(X)[:, 0]
        ids = np.zeros(len(labels)) if sequence_ids is None else np.asarray(sequence_ids)
        proba = np.zeros((len(labels), len(self.classes_)))
        for i in np.unique(ids):
            rows = ids == i
            proba[rows] = [np.mean(labels[rows] == c) for c in self.classes_]
        return proba


def test_predict_is_the_most_probable_class_of_each_sequence():
    X = np.array([["a"], ["a"], ["b"], ["b"], ["b"], ["a"]])
    model = _SequenceMajority().fit(X, ["a", "b"])
    assert model.predict(X, sequence_ids=[0, 0, 0, 1, 1, 1]).tolist() == ["a"] * 3 + ["b"] * 3
    assert model.predict(X).tolist() == ["a"] * 6  # one sequence: a tie, the first class


def test_score_is_the_weighted_accuracy_over_the_sequences():
    X = np.array([["a"], ["a"], ["b"], ["b"], ["b"], ["a"]])
    y = ["a", "b", "a", "b", "b", "b"]
    model = _SequenceMajority().fit(X, y)
    ids = [0, 0, 0, 1, 1, 1]
    # predictions a a a b b b: rows 0, 2, 3, 4 and 5 right
    assert model.score(X, y, sequence_ids=ids) == pytest.approx(5 / 6)
    weights = [1, 4, 1, 1, 1, 1]  # the wrong row weighs four
    assert model.score(X, y, ids, weights) == pytest.approx(5 / 9)


def test_an_unfitted_model_says_so_before_reading_its_classes():
    with pytest.raises(NotFittedError):
        _SequenceMajority().predict(np.array([["a"]]))


@pytest.fixture(scope="module")
def data():
    """Signals, their quantiser levels (what an automaton reads), states and four tours."""
    X, y = make_quantisation_demo(400, random_state=0)
    return X, OptimisedQuantiser().fit_transform(X, y), y, np.repeat(np.arange(4), 100)


@pytest.mark.parametrize("make, levels", [
    (lambda: PerFrameClassifier(StochasticAutomatonClassifier()), True),
    (lambda: SmoothedClassifier(StochasticAutomatonClassifier()), True),
    (lambda: TunedOnceClassifier(StochasticAutomatonClassifier()), True),
    (lambda: GaussianMixtureHMMClassifier(n_components=1, random_state=0), False),
], ids=["per_frame", "smoothed", "tuned_once", "ghmm"])
def test_the_sequence_models_predict_and_score_from_their_probabilities(data, make, levels):
    signals, quantised, y, ids = data
    X = quantised if levels else signals
    with pytest.raises(NotFittedError):
        make().predict(X, sequence_ids=ids)
    model = make().fit(X, y, sequence_ids=ids)
    proba = model.predict_proba(X, sequence_ids=ids)
    expected = model.classes_[proba.argmax(axis=1)]
    np.testing.assert_array_equal(model.predict(X, sequence_ids=ids), expected)
    assert model.score(X, y, sequence_ids=ids) == pytest.approx(np.mean(expected == y))


def test_the_selector_scores_its_chosen_models_own_prediction(data):
    _, X, y, ids = data
    selector = SequenceModelSelector(candidates={"automaton": StochasticAutomatonClassifier()},
                                     cv=2).fit(X, y, sequence_ids=ids)
    chosen = selector.best_estimator_.predict(X, sequence_ids=ids)
    assert selector.score(X, y, sequence_ids=ids) == pytest.approx(np.mean(chosen == y))
