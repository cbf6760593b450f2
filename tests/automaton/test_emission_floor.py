"""A classifier's emission floor is a likelihood ratio: P'(z | x) / P'(z), both floored alike,
with expectation 1 under the classifier's own training distribution."""

import numpy as np
import pytest
from sklearn.dummy import DummyClassifier
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.tree import DecisionTreeClassifier

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import ClassifierOutputModel
from skautomata.inference import RecursiveObserver

FLOORS = [0.0, 0.01, 0.05, 0.2, 0.6]


@pytest.fixture(scope="module")
def rare_state():
    """Three states in sticky runs, the last one rare (about 5 % of the steps); one discrete
    signal with four values that says something about the state."""
    rng = np.random.default_rng(4)
    runs = rng.choice(3, size=120, p=[0.6, 0.35, 0.05])
    y = np.repeat(runs, 12)
    signal = np.where(rng.random(y.size) < 0.6, y, rng.integers(0, 4, y.size))
    return signal[:, None].astype(float), y


def _ratios(model, x):
    """The emission ratio P'(z | x) / P'(z) of the fitted automaton's output model at rows x."""
    output_model = model.behaviour_.output_model
    return np.exp(output_model.log_likelihood(x, np.zeros(len(x), dtype=np.int64)))


@pytest.mark.parametrize("floor", FLOORS)
@pytest.mark.parametrize("class_weight", [None, {0: 1.0, 1: 2.0, 2: 5.0}])
def test_the_expected_ratio_is_one_in_every_state(rare_state, floor, class_weight):
    """A tree grown to purity on a discrete signal gives the (weighted) training frequencies
    P(z | x); over the (weighted) training distribution of x the expectation of the floored
    ratio is a finite sum, and it is 1 in every state whatever the floor."""
    X, y = rare_state
    tree = DecisionTreeClassifier(class_weight=class_weight, random_state=0)
    model = StochasticAutomatonClassifier(
        output_model=ClassifierOutputModel(tree, floor=floor), output_weight=1.0,
        temporal_strength=1.0).fit(X, y)
    values = np.unique(X[:, 0])
    row_weight = np.ones(y.size) if class_weight is None else \
        np.array([class_weight[z] for z in y])
    # the classifier's training distribution of x: the (weighted) frequency of each value
    p_x = np.array([row_weight[X[:, 0] == v].sum() for v in values]) / row_weight.sum()
    expected = p_x @ _ratios(model, values[:, None])
    np.testing.assert_allclose(expected, np.ones(3), rtol=0, atol=1e-12)


def _markov_chain(model, n_steps):
    """P(z_k) of the automaton's Markov chain alone: P(z_0) T^k, in plain NumPy."""
    T = model.transition_matrix_[0]
    belief = model.initial_distribution_.copy()
    out = np.empty((n_steps, belief.size))
    for k in range(n_steps):
        if k:
            belief = belief @ T
        out[k] = belief
    return out


@pytest.mark.parametrize("floor", FLOORS)
def test_an_uninformative_classifier_leaves_the_belief_on_the_markov_chain(rare_state, floor):
    X, y = rare_state
    model = StochasticAutomatonClassifier(
        output_model=ClassifierOutputModel(DummyClassifier(strategy="prior"), floor=floor),
        output_weight=1.0, temporal_strength=1.0, initial_state=[0.2, 0.3, 0.5]).fit(X, y)
    test = X[:300]
    np.testing.assert_allclose(model.predict_proba(test), _markov_chain(model, len(test)),
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("inner", [LogisticRegression(),
                                   HistGradientBoostingClassifier(max_iter=5, random_state=0)])
def test_the_online_observer_floors_the_prior_as_the_batch_path_does(rare_state, inner):
    X, y = rare_state
    rng = np.random.default_rng(1)
    Xc = X + rng.normal(0.0, 0.3, X.shape)
    model = StochasticAutomatonClassifier(
        output_model=ClassifierOutputModel(inner, floor=0.2), output_weight=0.7,
        temporal_strength=1.0).fit(Xc[:1000], y[:1000])
    observer = RecursiveObserver(model)
    assert observer._encoder.evaluator is not None       # the compiled row, not predict_proba
    online = np.array([observer.update(row).copy() for row in Xc[1000:]])
    np.testing.assert_allclose(online, model.predict_proba(Xc[1000:]), rtol=0, atol=1e-12)
