"""EM's objective is log P(outputs, labelled states) of all training sequences, the fully
labelled ones included: checked against enumeration of the unlabelled steps' state paths."""

import itertools
import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import IndependentOutputModel

N_STATES = 3


def _tiny_tours(seed):
    """Short sequences from a sticky 3-state chain with two noisy output columns: some fully
    labelled, some with a few unlabelled steps, one with none labelled."""
    rng = np.random.default_rng(seed)
    T = np.array([[0.8, 0.15, 0.05], [0.1, 0.8, 0.1], [0.1, 0.2, 0.7]])
    lengths = rng.integers(4, 8, size=9)
    Z, ids = [], []
    for s, n in enumerate(lengths):
        z = rng.integers(N_STATES)
        for _ in range(n):
            Z.append(z)
            ids.append(s)
            z = rng.choice(N_STATES, p=T[z])
    Z, ids = np.array(Z), np.array(ids)
    X = np.column_stack([np.where(rng.random(Z.size) < 0.7, Z, rng.integers(0, 3, Z.size)),
                         np.where(rng.random(Z.size) < 0.5, Z % 2, rng.integers(0, 2, Z.size))])
    y = Z.copy()
    for s in range(4, 8):                 # a few unlabelled steps in four sequences
        rows = np.flatnonzero(ids == s)
        y[rng.choice(rows, size=min(4, rows.size - 1), replace=False)] = -1
    y[ids == 8] = -1                      # one sequence nobody labelled
    # a labelled sequence with every output value in every state, so that every model EM
    # meets (the labelled-only one too) can produce every step: the objective is finite
    every = np.array([(z, a, b) for z in range(N_STATES) for a in range(3) for b in range(2)])
    X = np.vstack([X, every[:, 1:]])
    y = np.concatenate([y, every[:, 0]])
    ids = np.concatenate([ids, np.full(len(every), 9)])
    return X, y, ids


def _em(max_iter, weight=1.0):
    return StochasticAutomatonClassifier(
        output_model=IndependentOutputModel(pseudocount=0.0), output_weight=1.0,
        temporal_strength=1.0, unlabelled=-1, unlabelled_weight=weight, transition_bias=1e-3,
        initial_state=np.full(N_STATES, 1 / N_STATES), max_iter=max_iter, tol=0.0)


def _fit(X, y, ids, max_iter, weight=1.0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return _em(max_iter, weight).fit(X, y, sequence_ids=ids)


def _enumerated_log_likelihood(model, X, y, ids):
    """log P(outputs, labelled states) of every sequence, summed: every state path that agrees
    with the labels, P(z_0) prod T(z_k+1 | z_k) prod_k prod_j P(w_kj | z_k), from the fitted
    automaton's published tables."""
    T, P0 = model.transition_matrix_[0], model.initial_distribution_
    emission = np.ones((len(X), N_STATES))
    for j, (values, table) in enumerate(zip(model.output_values_,
                                            model.emission_probabilities_)):
        emission *= table[np.searchsorted(values, X[:, j])]
    total = 0.0
    for s in np.unique(ids):
        rows = np.flatnonzero(ids == s)
        labels = y[rows]
        free = np.flatnonzero(labels < 0)
        p = 0.0
        for fill in itertools.product(range(N_STATES), repeat=free.size):
            path = labels.copy()
            path[free] = fill
            q = P0[path[0]] * np.prod(emission[rows, path])
            q *= np.prod(T[path[:-1], path[1:]])
            p += q
        total += np.log(p)
    return total


@pytest.mark.parametrize("seed", [0, 1])
def test_the_recorded_objective_is_that_of_all_sequences_at_every_iteration(seed):
    """The value recorded before the i-th M-step is the enumerated log-likelihood of the model
    after i - 1 M-steps (EM stopped there by ``max_iter``; the labelled-only model first)."""
    X, y, ids = _tiny_tours(seed)
    n_iter = 4
    history = _fit(X, y, ids, n_iter).em_log_likelihood_
    assert history.size == n_iter
    labelled_only = _em(1, weight=0.0).fit(X, y, sequence_ids=ids)
    models = [labelled_only] + [_fit(X, y, ids, i) for i in range(1, n_iter)]
    expected = [_enumerated_log_likelihood(model, X, y, ids) for model in models]
    np.testing.assert_allclose(history, expected, rtol=1e-10)


@pytest.mark.parametrize("seed", range(10))
def test_with_exact_counting_the_objective_never_decreases(seed):
    X, y, ids = _tiny_tours(seed)
    history = _fit(X, y, ids, 40).em_log_likelihood_
    assert history.size >= 3
    assert np.all(np.diff(history) >= -1e-9 * len(y))
