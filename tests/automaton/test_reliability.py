"""Faults found by attacking the automaton: each gives a clear error or a copy."""

import warnings

import numpy as np
import pytest

from skautomata.inference import RecursiveObserver
from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import JointOutputModel

from sequence_data import random_sequences


@pytest.fixture
def data(rng):
    return random_sequences(rng, 300)


@pytest.mark.parametrize("params, match", [
    (dict(initial_state=[np.nan, 1, 1]), "initial_state"),
    (dict(initial_state=[0, 0, 0]), "initial_state"),
    (dict(class_weight={0: np.inf}), "class_weight"),
    (dict(transition_bias=np.inf), "transition_bias"),
    (dict(output_model=JointOutputModel(pseudocount=np.inf)), "pseudocount"),
    (dict(input_features=[True]), "input_features"),
])
def test_bad_parameters_are_named(data, params, match):
    X, y = data
    with pytest.raises(ValueError, match=match):
        StochasticAutomatonClassifier(**params).fit(X, y)


def test_tiny_pseudocounts_give_finite_beliefs_and_no_false_alarm(data):
    X, y = data
    clf = StochasticAutomatonClassifier(
        output_model=JointOutputModel(pseudocount=1e-300, smoothing=1e-300),
        output_weight=1.0).fit(X, y)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        proba = clf.predict_proba(X[:50])
    assert np.all(np.isfinite(proba)) and np.allclose(proba.sum(axis=1), 1)


def test_integral_floats_beyond_int64_are_an_error(data):
    X, y = data
    X = X.astype(float)
    X[7, 1] = 1e20
    with pytest.raises(ValueError, match=r"X\[7, 1\].*int64"):
        StochasticAutomatonClassifier().fit(X, y)


def test_huge_input_values_are_refused_before_allocating(data):
    X, y = data
    Xi = np.column_stack([np.zeros(len(y), dtype=np.int64), X])
    Xi[3, 0] = 2**40
    with pytest.raises(ValueError, match="input values"):
        StochasticAutomatonClassifier(input_features=[0]).fit(Xi, y)


def test_mixed_label_types_are_a_clear_error(data):
    X, y = data
    labels = np.array(y, dtype=object)
    labels[0] = "a"
    with pytest.raises(ValueError, match="(?i)mix|type"):
        StochasticAutomatonClassifier().fit(X, labels)


def test_observer_detects_a_refit(rng):
    X, y = random_sequences(rng, 300, n_states=2)
    clf = StochasticAutomatonClassifier().fit(X, y)
    obs = RecursiveObserver(clf)
    X3, y3 = random_sequences(rng, 300, n_states=3)
    clf.fit(X3, y3)
    with pytest.raises(RuntimeError, match="refitted"):
        obs.update(X3[0])
    fresh = RecursiveObserver(clf)
    np.testing.assert_allclose(fresh.update(X3[0]), clf.predict_proba(X3[:1])[0])


def test_behavioural_function_checks_lengths_and_fitted_arrays_are_copies(data):
    X, y = data
    clf = StochasticAutomatonClassifier().fit(X, y)
    with pytest.raises(ValueError, match="2 values"):
        clf.behavioural_function([0])
    with pytest.raises(ValueError, match="2 values"):
        clf.behavioural_function([0, 1, 2])
    with pytest.raises(ValueError, match="not an integer"):
        clf.behavioural_function([0.5, 1])
    before = clf.predict_proba(X[:20])
    clf.initial_distribution_[:] = [1, 0, 0]
    clf.transition_matrix_[:] = 0
    np.testing.assert_array_equal(clf.predict_proba(X[:20]), before)


def test_joint_tables_do_not_grow_with_input_values_times_symbols(rng):
    X, y = random_sequences(rng, 2000, n_outputs=3, n_levels=4)
    inputs = rng.integers(0, 1000, size=2000)
    clf = StochasticAutomatonClassifier(input_features=[0], output_weight=1.0)
    clf.fit(np.column_stack([inputs, X]), y)
    kernel = clf.behaviour_.kernel
    # one step matrix per observed (input, symbol) pair (not per possible pair), plus one
    # per input value, as many as the transition matrix has
    assert kernel.blocks.shape[0] <= 2000 + clf.n_inputs_
    assert clf.symbol_probabilities_.shape[0] <= 4 ** 3


@pytest.mark.parametrize("prior", [[np.nan, 1, 1], [np.inf, 1, 1]])
def test_quantiser_refuses_non_finite_class_priors(prior):
    from skautomata import OptimisedQuantiser
    from skautomata.datasets import make_quantisation_demo

    X, y = make_quantisation_demo(300, random_state=0)
    with pytest.raises(ValueError, match="class_prior"):
        OptimisedQuantiser(class_prior=prior).fit(X, y)
