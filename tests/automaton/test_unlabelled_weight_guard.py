"""The unlabelled weight gives way from 0 only to a weight better on held-out labelled sequences
in both log-loss and accuracy: unlabelled tours that cannot help, or that cannot be shown to
help on a labelled sequence held out whole, leave the labelled-only fit."""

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


def _same_model(a, b, rng):
    W_test, _, ids_test = _tours(rng, 3, 300)
    np.testing.assert_array_equal(a.predict_proba(W_test, ids_test),
                                  b.predict_proba(W_test, ids_test))
    np.testing.assert_array_equal(a.transition_matrix_, b.transition_matrix_)
    assert a.output_weight_ == b.output_weight_
    assert a.temporal_strength_ == b.temporal_strength_


@pytest.mark.parametrize("n_labelled, cv", [(1, 3), (2, 3), (3, 4)])
def test_with_fewer_labelled_tours_than_folds_auto_is_the_labelled_only_fit(rng, n_labelled,
                                                                           cv):
    """Unlabelled tours of the very automaton of the labelled ones (they may well help): with
    fewer labelled tours than folds no labelled tour can be held out whole, so no weight but
    0 is scored and the fit is the labelled-only one, bit for bit, without EM."""
    W, Z, ids = _tours(rng, n_labelled + 6, 300)
    y = np.where(ids < n_labelled, Z, -1)
    partial = _fit(W, y, ids, cv=cv)
    with pytest.warns(UserWarning, match="ignores the unlabelled steps"):   # and says so
        StochasticAutomatonClassifier(output_model="independent", unlabelled=-1,
                                      cv=cv).fit(W, y, ids)
    labelled = _fit(W[ids < n_labelled], Z[ids < n_labelled], ids[ids < n_labelled], cv=cv)
    assert partial.unlabelled_weight_ == 0.0
    assert partial.n_iter_ == 1 and partial.em_log_likelihood_.size == 0
    assert partial.unlabelled_weight_grid_.tolist() == [0.0, 0.25, 1.0]
    log_loss = partial.unlabelled_weight_log_loss_
    assert np.isfinite(log_loss[0]) and np.all(np.isnan(log_loss[1:]))
    assert not hasattr(partial, "unlabelled_weight_accuracy_")
    _same_model(partial, labelled, rng)
    # a weight given is used whatever the number of labelled tours
    forced = _fit(W, y, ids, cv=cv, unlabelled_weight=0.25)
    assert forced.unlabelled_weight_ == 0.25 and forced.n_iter_ > 1


def test_as_many_labelled_tours_as_folds_score_every_weight(rng):
    """Two labelled tours and ``cv=2``: each is held out whole, so every weight is scored
    (the same data with ``cv=3`` scores weight 0 alone)."""
    W, Z, ids = _tours(rng, 8, 300)
    y = np.where(ids < 2, Z, -1)
    assert np.all(np.isfinite(_fit(W, y, ids, cv=2).unlabelled_weight_log_loss_))
    assert np.isnan(_fit(W, y, ids, cv=3).unlabelled_weight_log_loss_[1:]).all()


def test_fold_pieces_of_one_tour_are_never_enough_for_a_weight():
    """choose_unlabelled_weight with folds that are pieces of too few sequences keeps weight
    0 even when every fold shows a large gain in log-loss and accuracy."""
    folds = [np.array([0.9, 1.0, 0.95]), np.array([0.3, 0.4, 0.35])]
    accuracy = {0: (0.6, np.array([0.5, 0.6, 0.7])), 1: (0.9, np.array([0.9, 0.9, 0.9]))}
    kwargs = {"accuracy": accuracy.__getitem__}
    assert choose_unlabelled_weight(_scored(folds), (0.0, 1.0), **kwargs)[0] == 1
    best, published = choose_unlabelled_weight(_scored(folds), (0.0, 1.0),
                                               whole_sequences=False, **kwargs)
    assert best == 0 and "unlabelled_weight_accuracy_" not in published
    # a weight not scored (None) is no candidate, and its log-loss is NaN
    best, published = choose_unlabelled_weight([_scored(folds)[0], None], (0.0, 1.0))
    assert best == 0
    assert np.isnan(published["unlabelled_weight_log_loss_"][1])
