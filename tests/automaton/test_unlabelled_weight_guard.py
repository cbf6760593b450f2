"""The unlabelled weight gives way from 0 only to a weight better on held-out labels in both
log-loss and accuracy: unlabelled tours that cannot help leave the labelled-only fit."""

import warnings

import numpy as np
import pytest

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton._tuning import choose_unlabelled_weight

T = np.array([[0.9, 0.08, 0.02], [0.05, 0.9, 0.05], [0.1, 0.1, 0.8]])
E = np.array([[0.7, 0.2, 0.1], [0.1, 0.7, 0.2], [0.2, 0.1, 0.7]])


def _tours(rng, n_tours, length, emission=E):
    Z = np.empty(n_tours * length, dtype=np.int64)
    for s in range(n_tours):
        z = rng.integers(0, 3)
        for k in range(length):
            Z[s * length + k] = z
            z = rng.choice(3, p=T[z])
    W = (rng.random(len(Z))[:, None] > np.cumsum(emission[Z], axis=1)).sum(axis=1)[:, None]
    return W, Z, np.repeat(np.arange(n_tours), length)


def _fit(W, y, ids, **params):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # EM may stop at max_iter: not what is tested here
        return StochasticAutomatonClassifier(output_model="independent", unlabelled=-1,
                                             max_iter=30, **params).fit(W, y, ids)


def _scored(fold_losses):
    """score_choices' (means, per-fold) for candidates of one output weight each."""
    return [(np.array([f.mean()]), f[:, None]) for f in fold_losses]


def test_a_weight_better_in_log_loss_is_kept_only_if_clearly_more_accurate():
    folds = [np.array([0.50, 0.60, 0.55]), np.array([0.40, 0.50, 0.45]),
             np.array([0.45, 0.55, 0.50])]
    accuracy = {0: (0.80, np.array([0.78, 0.80, 0.82])),
                1: (0.79, np.array([0.77, 0.79, 0.81]))}
    best, published = choose_unlabelled_weight(_scored(folds), (0.0, 0.25, 1.0),
                                               accuracy=accuracy.__getitem__)
    assert best == 0  # 0.25 is clearly better in log-loss, and less accurate
    assert published["unlabelled_weight_accuracy_"].tolist() == [0.80, 0.79]
    # more accurate in the mean, but one fold of three less: within one standard error
    accuracy[1] = (0.81, np.array([0.70, 0.85, 0.88]))
    assert choose_unlabelled_weight(_scored(folds), (0.0, 0.25, 1.0),
                                    accuracy=accuracy.__getitem__)[0] == 0
    accuracy[1] = (0.82, np.array([0.80, 0.81, 0.85]))  # more accurate in every fold
    assert choose_unlabelled_weight(_scored(folds), (0.0, 0.25, 1.0),
                                    accuracy=accuracy.__getitem__)[0] == 1
    # without the accuracy, the log-loss alone decides
    assert choose_unlabelled_weight(_scored(folds), (0.0, 0.25, 1.0))[0] == 1


def test_accuracy_is_not_asked_when_the_log_loss_keeps_weight_zero():
    folds = [np.array([0.50, 0.60, 0.55]), np.array([0.30, 0.70, 0.60])]

    def never(i):
        raise AssertionError("accuracy asked although weight 0 was kept")
    best, published = choose_unlabelled_weight(_scored(folds), (0.0, 1.0), accuracy=never)
    assert best == 0 and "unlabelled_weight_accuracy_" not in published


@pytest.mark.parametrize("unlabelled_kind", ["noise", "other automaton"])
def test_unlabelled_tours_that_cannot_help_leave_the_labelled_only_fit(rng, unlabelled_kind):
    W, Z, ids = _tours(rng, 4, 300)
    if unlabelled_kind == "noise":
        W_u = rng.integers(0, 3, size=(6 * 300, 1))
    else:  # the outputs of each state are those of another state
        W_u, _, _ = _tours(rng, 6, 300, emission=E[[2, 0, 1]])
    X = np.vstack([W, W_u])
    y = np.r_[Z, np.full(len(W_u), -1)]
    seq = np.r_[ids, 4 + np.repeat(np.arange(6), 300)]
    partial = _fit(X, y, seq)
    labelled = _fit(W, Z, ids)
    assert partial.unlabelled_weight_ == 0.0
    assert partial.unlabelled_weight_grid_.tolist() == [0.0, 0.25, 1.0]
    W_test, _, ids_test = _tours(rng, 3, 300)
    np.testing.assert_array_equal(partial.predict_proba(W_test, ids_test),
                                  labelled.predict_proba(W_test, ids_test))
    np.testing.assert_array_equal(partial.transition_matrix_, labelled.transition_matrix_)
    assert partial.output_weight_ == labelled.output_weight_


def test_unlabelled_tours_of_the_same_automaton_are_no_worse_on_new_tours():
    rng = np.random.default_rng(2)  # a draw where the unlabelled tours are clearly useful
    W, Z, ids = _tours(rng, 30, 250)
    y = np.where(ids < 3, Z, -1)  # three labelled tours: the folds are whole tours
    partial = _fit(W, y, ids)
    labelled = _fit(W[ids < 3], Z[ids < 3], ids[ids < 3])
    W_test, Z_test, ids_test = _tours(rng, 10, 250)
    assert partial.unlabelled_weight_ > 0
    reference, chosen = partial.unlabelled_weight_accuracy_
    assert chosen > reference
    assert partial.score(W_test, Z_test, ids_test) >= labelled.score(W_test, Z_test, ids_test)
