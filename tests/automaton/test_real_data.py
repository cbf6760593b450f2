"""The method on real public data: UCI Occupancy Detection (time-ordered, per-minute)."""

import numpy as np
import pytest
from sklearn.metrics import log_loss
from sklearn.pipeline import make_pipeline
from sklearn.tree import DecisionTreeClassifier

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import load_occupancy


@pytest.fixture(scope="module")
def occupancy():
    """The copies shipped with the package: no data folder needed."""
    train = load_occupancy(subset="train")
    test = load_occupancy(subset="test")
    return (np.asarray(train.data), np.asarray(train.target),
            np.asarray(test.data), np.asarray(test.target))


def test_automaton_trained_on_one_period_predicts_the_next(occupancy):
    X, y, X_test, y_test = occupancy
    paper = StochasticAutomatonClassifier(output_weight=1.0)
    model = make_pipeline(OptimisedQuantiser(), paper).fit(X, y)
    accuracy = model.score(X_test, y_test)
    # a depth-2 tree on the raw signals is a strong per-minute reference here
    tree = DecisionTreeClassifier(max_depth=2, random_state=0).fit(X, y).score(X_test, y_test)
    assert accuracy > 0.9
    assert accuracy > tree - 0.05
    proba = model.predict_proba(X_test)
    assert np.all(np.isfinite(proba)) and np.allclose(proba.sum(axis=1), 1)
    # the belief is confident where it is right more often than where it is wrong
    right = proba.argmax(axis=1) == y_test
    assert proba.max(axis=1)[right].mean() > proba.max(axis=1)[~right].mean()


def test_default_output_weight_is_better_calibrated_on_the_next_period(occupancy):
    X, y, X_test, y_test = occupancy
    losses = {}
    for weight in (1.0, "auto"):
        model = make_pipeline(OptimisedQuantiser(),
                              StochasticAutomatonClassifier(output_weight=weight)).fit(X, y)
        losses[weight] = log_loss(y_test, model.predict_proba(X_test), labels=[0, 1])
        assert model.score(X_test, y_test) > 0.9
    assert losses["auto"] < 0.7 * losses[1.0]  # measured: 0.23 against 0.40
