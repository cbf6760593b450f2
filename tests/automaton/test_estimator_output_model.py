"""A classifier output model: divided by the prior it was trained under, never fooled by
posteriors that are empty or malformed."""

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import ClassifierOutputModel


@pytest.fixture(scope="module")
def rare():
    """A 9 % minority state in sticky runs, one informative signal."""
    rng = np.random.default_rng(2)
    y = np.repeat((rng.random(200) < 0.09).astype(int), 15)
    X = rng.normal(1.5 * y, 1.0)[:, None]
    return X, y


@pytest.mark.parametrize("inner", [LogisticRegression(class_weight="balanced"),
                                   make_pipeline(StandardScaler(),
                                                 LogisticRegression(class_weight="balanced"))])
def test_a_class_weighted_classifier_is_divided_by_its_own_prior(rare, inner):
    """At temporal strength 0, weight 1, no floor, the automaton is the classifier with its
    prior swapped for the state frequencies: P(z | x) / P_w(z) * P(z), normalised."""
    X, y = rare
    over = StochasticAutomatonClassifier(output_model=ClassifierOutputModel(inner, floor=0.0),
                                         output_weight=1.0, temporal_strength=0.0).fit(X, y)
    alone = LogisticRegression().fit(X, y)               # trained under the frequencies
    np.testing.assert_allclose(over.predict_proba(X), alone.predict_proba(X), atol=0.02)
    assert over.score(X, y) > 0.85


class _Empty(ClassifierMixin, BaseEstimator):
    """Gives every row probability zero in every class."""

    def fit(self, X, y):
        self.classes_ = np.unique(y)
        return self

    def predict_proba(self, X):
        return np.zeros((len(X), len(self.classes_)))


class _Relabelling(_Empty):
    """Reports classes that are not the state codes it was fitted on."""

    def fit(self, X, y):
        self.classes_ = np.array(["a", "b"])
        return self


class _Short(_Empty):
    """Gives one probability column too few."""

    def predict_proba(self, X):
        return np.full((len(X), len(self.classes_) - 1), 0.5)


def test_empty_posteriors_are_uninformative_not_a_vote_for_rare_states(rare):
    X, y = rare
    over = StochasticAutomatonClassifier(output_model=ClassifierOutputModel(_Empty(), floor=0.0),
                                         output_weight=1.0, temporal_strength=0.0).fit(X, y)
    np.testing.assert_allclose(over.predict_proba(X), np.tile(over.initial_distribution_,
                                                              (len(X), 1)), atol=1e-12)
    assert over.score(X, y) == pytest.approx(np.mean(y == 0))


@pytest.mark.parametrize("inner, match", [(_Relabelling(), "classes_"),
                                          (_Short(), "predict_proba gave shape")])
def test_malformed_classifiers_are_clear_errors(rare, inner, match):
    X, y = rare
    with pytest.raises(ValueError, match=match):
        StochasticAutomatonClassifier(output_model=inner, output_weight=1.0).fit(
            X, y).predict_proba(X)
