"""Filter, smoother and Viterbi against enumeration of every state path on tiny models."""

import itertools
import warnings

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.mixture import GaussianMixture

from skautomata.inference import RecursiveObserver
from skautomata import ImpossibleObservationWarning, StochasticAutomatonClassifier
from skautomata.automaton import JointOutputModel

from sequence_data import random_sequences


def _step_matrices(clf, X):
    L = []
    for row in X:
        inputs = row[clf.input_columns_] if clf.input_columns_.size else None
        L.append(clf.behavioural_function(row[clf.output_columns_], inputs))
    return L


def _path_probability(path, L, p0):
    p = p0[path[0]]
    for k in range(len(path) - 1):
        p *= L[k][path[k], path[k + 1]]
    return p * L[-1][path[-1]].sum()


def brute_force(clf, X):
    """Filtered, smoothed, Viterbi path and per-step log-likelihood by enumeration."""
    n_states = len(clf.classes_)
    L = _step_matrices(clf, X)
    p0 = clf.initial_distribution_
    n = len(X)
    filtered = np.zeros((n, n_states))
    prefix_prob = np.zeros(n)
    for k in range(n):
        for path in itertools.product(range(n_states), repeat=k + 1):
            p = _path_probability(path, L[:k + 1], p0)
            filtered[k, path[-1]] += p
        prefix_prob[k] = filtered[k].sum()
        filtered[k] /= prefix_prob[k]
    smoothed = np.zeros((n, n_states))
    best, best_path = -1.0, None
    for path in itertools.product(range(n_states), repeat=n):
        p = _path_probability(path, L, p0)
        smoothed[np.arange(n), path] += p
        if p > best:
            best, best_path = p, path
    smoothed /= smoothed.sum(axis=1, keepdims=True)
    loglik = np.diff(np.log(np.r_[1.0, prefix_prob]))
    return filtered, smoothed, np.array(best_path), loglik


MODELS = {
    "joint, inputs and stand-still mask": dict(
        input_features=[0], transition_mask=np.stack([np.eye(3, dtype=bool),
                                                      np.ones((3, 3), bool)]),
        output_model=JointOutputModel(smoothing=0.5)),
    "joint, pure counts with topology": dict(
        transition_mask=np.array([[1, 1, 0], [1, 1, 1], [0, 1, 1]], bool),
        output_model=JointOutputModel(smoothing=0.0), transition_bias=0.1),
    "independent with inputs": dict(input_features=[0], output_model="independent"),
    "joint, tempered outputs": dict(output_weight=0.4),
    "classifier outputs with inputs and mask": dict(
        input_features=[0], output_model=LogisticRegression(), output_weight=0.7,
        transition_mask=np.stack([np.eye(3, dtype=bool), np.ones((3, 3), bool)])),
    "density outputs": dict(output_model=GaussianMixture(1, random_state=0), output_weight=1.0),
}


@pytest.mark.parametrize("params", MODELS.values(), ids=MODELS.keys())
def test_against_enumeration(rng, params):
    with_inputs = "input_features" in params
    X, y = random_sequences(rng, 400, n_states=3, n_outputs=2, n_levels=3,
                            n_inputs=2 if with_inputs else 0)
    output_model = params.get("output_model", "joint")
    if not (isinstance(output_model, str) or getattr(output_model, "takes_levels", False)):
        # an estimator takes raw signals, not levels
        X = X + np.column_stack([np.zeros(400)] * with_inputs
                                + [rng.normal(0, 0.3, 400) for _ in range(2)])
    if "transition_mask" in params and params["transition_mask"].ndim == 3:
        # make the labels obey "no state change while standing still"
        for k in range(1, len(y)):
            if X[k - 1, 0] == 0:
                y[k] = y[k - 1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # masked counts, if any
        clf = StochasticAutomatonClassifier(**params).fit(X, y)
    X_test = X[37:44]
    filtered, smoothed, path, loglik = brute_force(clf, X_test)
    np.testing.assert_allclose(clf.predict_proba(X_test), filtered, atol=1e-12)
    np.testing.assert_allclose(clf.predict_proba_smoothed(X_test), smoothed, atol=1e-12)
    np.testing.assert_array_equal(clf.predict_viterbi(X_test), clf.classes_[path])
    np.testing.assert_allclose(clf.score_samples(X_test), loglik, atol=1e-10)
    # two sequences at once equal the two runs apart, and the online observer agrees
    both = np.vstack([X_test, X_test[::-1]])
    ids = np.repeat([1, 0], len(X_test))
    np.testing.assert_allclose(clf.predict_proba(both, sequence_ids=ids)[:len(X_test)], filtered,
                               atol=1e-12)
    obs = RecursiveObserver(clf)
    np.testing.assert_allclose(np.vstack([obs.update(r) for r in X_test]), filtered, atol=1e-12)


def _deterministic_automaton():
    """Two states that never change, each emitting only its own symbol."""
    X = np.array([[0]] * 5 + [[1]] * 5)
    y = np.array([0] * 5 + [1] * 5)
    ids = np.repeat([0, 1], 5)
    return StochasticAutomatonClassifier(
        transition_mask=np.eye(2, dtype=bool), transition_bias=0.0,
        output_model=JointOutputModel(pseudocount=0.0, smoothing=0.0)).fit(X, y, sequence_ids=ids)


def test_impossible_observation_restarts_and_is_reported():
    clf = _deterministic_automaton()
    X = np.array([[0], [0], [1], [1]])
    with pytest.warns(ImpossibleObservationWarning, match="first at row 2"):
        result = clf.filter(X)
    np.testing.assert_allclose(result.proba, [[1, 0], [1, 0], [0, 1], [0, 1]])
    assert result.recovered.tolist() == [False, False, True, False]
    assert result.mode.tolist() == [0, 0, 1, 0]
    assert np.isneginf(result.log_likelihood[2]) and np.isfinite(result.log_likelihood[3])
    with pytest.warns(ImpossibleObservationWarning):
        np.testing.assert_array_equal(clf.predict_viterbi(X), [0, 0, 1, 1])
    with pytest.warns(ImpossibleObservationWarning):
        np.testing.assert_allclose(clf.predict_proba_smoothed(X), result.proba)
    obs = RecursiveObserver(clf)
    [obs.update(r) for r in X[:3]]
    assert obs.last_mode == 1


def test_observation_no_state_can_produce_is_ignored():
    clf = _deterministic_automaton()
    X = np.array([[0], [5], [0]])  # 5 never seen, no pseudo-count: zero in every state
    with pytest.warns(ImpossibleObservationWarning):
        result = clf.filter(X)
    assert result.mode.tolist() == [0, 2, 0]
    np.testing.assert_allclose(result.proba, [[1, 0], [1, 0], [1, 0]])
    assert not np.isnan(result.proba).any()
    with pytest.warns(ImpossibleObservationWarning):
        np.testing.assert_allclose(clf.predict_proba_smoothed(X), result.proba)


def test_unseen_symbol_with_pseudocount_keeps_belief_defined(rng):
    X, y = random_sequences(rng, 300)
    clf = StochasticAutomatonClassifier().fit(X, y)
    X_new = X[:20].copy()
    X_new[5] = [42, 42]
    with warnings.catch_warnings():
        warnings.simplefilter("error", ImpossibleObservationWarning)
        proba = clf.predict_proba(X_new)
    assert np.all(np.isfinite(proba)) and np.allclose(proba.sum(axis=1), 1)
    assert np.all(proba[5] > 0)


def test_possible_states_are_the_nonzero_ones():
    clf = _deterministic_automaton()
    possible = clf.possible_states(np.array([[0], [0]]))
    assert possible.tolist() == [[True, False], [True, False]]
