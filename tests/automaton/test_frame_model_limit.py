"""Temporal strength 0 over a classifier (output weight 1, floor 0): the classifier's
posteriors re-weighted by P(z_0) / P_c(z), P_c the prior the classifier was trained under --
its own predict_proba exactly when the two priors agree and no transition is forbidden."""

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import ClassifierOutputModel


@pytest.fixture(scope="module")
def unbalanced():
    rng = np.random.default_rng(7)
    y = np.repeat(rng.choice(3, size=60, p=[0.6, 0.3, 0.1]), 10)
    X = rng.normal(y, 1.0)[:, None]
    return X, y


def _frame_model(X, y, inner=None, **params):
    inner = LogisticRegression() if inner is None else inner
    return StochasticAutomatonClassifier(
        output_model=ClassifierOutputModel(inner, floor=0.0), output_weight=1.0,
        temporal_strength=0.0, **params).fit(X, y)


def _reweighted(posteriors, p0, prior):
    """The classifier's posteriors with their prior swapped for P(z_0), in plain NumPy."""
    p = posteriors * p0 / prior
    return p / p.sum(axis=1, keepdims=True)


@pytest.mark.parametrize("params", [{}, {"initial_state": "uniform"},
                                    {"initial_state": "start"},
                                    {"initial_state": [0.1, 0.2, 0.7]},
                                    {"class_weight": "balanced"},
                                    {"class_weight": {0: 1.0, 1: 1.0, 2: 4.0}}])
def test_without_a_mask_it_is_the_classifier_with_its_prior_swapped(unbalanced, params):
    X, y = unbalanced
    model = _frame_model(X, y, **params)
    alone = LogisticRegression().fit(X, y)
    prior = np.bincount(y) / len(y)                      # what the classifier was trained under
    expected = _reweighted(alone.predict_proba(X), model.initial_distribution_, prior)
    np.testing.assert_allclose(model.predict_proba(X), expected, rtol=0, atol=1e-10)


def test_with_the_same_class_weight_on_both_it_is_the_classifiers_own(unbalanced):
    X, y = unbalanced
    inner = LogisticRegression(class_weight="balanced")
    model = _frame_model(X, y, inner=inner, class_weight="balanced")
    own = LogisticRegression(class_weight="balanced").fit(X, y).predict_proba(X)
    np.testing.assert_allclose(model.predict_proba(X), own, rtol=0, atol=1e-10)
    plain = _frame_model(X, y)                           # the defaults: frequencies on both
    np.testing.assert_allclose(plain.predict_proba(X), LogisticRegression().fit(X, y)
                               .predict_proba(X), rtol=0, atol=1e-10)


@pytest.mark.filterwarnings("ignore:transition_mask forbids")
def test_a_mask_restricts_each_prediction_to_the_feasible_successors(unbalanced):
    """With a mask the frame model's prediction at k is P(z_0) restricted to the successors of
    each state, weighted by the belief at k - 1: a filter written here in NumPy."""
    X, y = unbalanced
    mask = np.ones((3, 3), dtype=bool)
    mask[0, 2] = mask[2, 0] = False
    model = _frame_model(X, y, transition_mask=mask)
    ratio = LogisticRegression().fit(X, y).predict_proba(X) / (np.bincount(y) / len(y))
    p0 = model.initial_distribution_
    rows = np.where(mask, p0, 0.0)
    rows /= rows.sum(axis=1, keepdims=True)
    belief, out = p0, np.empty_like(ratio)
    for k in range(len(X)):
        predicted = p0 if k == 0 else belief @ rows
        belief = predicted * ratio[k]
        belief /= belief.sum()
        out[k] = belief
    np.testing.assert_allclose(model.predict_proba(X), out, rtol=0, atol=1e-10)
    assert np.abs(out - LogisticRegression().fit(X, y).predict_proba(X)).max() > 0.01
