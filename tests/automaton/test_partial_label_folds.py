"""The unlabelled weight's folds: whole training sequences whenever there are enough labelled
ones, so that no tour is both trained on and held out."""

import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import IndependentOutputModel
from skautomata.automaton._partial_labels import PartialLabelEM, PartialLabelFolds, PartialLabels

N_STATES = 3


def _tours(seed, n_tours, length=30):
    """Sticky tours; in the labelled ones, stretches of unlabelled steps cut the labels into
    several runs; the last two tours are not labelled at all."""
    rng = np.random.default_rng(seed)
    Z = np.repeat(rng.integers(0, N_STATES, n_tours * length // 5), 5)
    ids = np.repeat(np.arange(n_tours), length)
    X = np.where(rng.random(Z.size) < 0.7, Z, rng.integers(0, 3, Z.size))[:, None]
    y = Z.copy()
    position = np.arange(Z.size) % length
    y[(position % 10) >= 7] = -1                  # every tour: three unlabelled stretches
    y[ids >= n_tours - 2] = -1
    return X, y, ids


def _data(X, y, ids):
    starts = np.concatenate([[0], np.flatnonzero(np.diff(ids)) + 1, [len(ids)]])
    return PartialLabels(Z=y.astype(np.int64), V=np.zeros(len(y), dtype=np.int64),
                         starts=starts.astype(np.int64), weight=np.ones(N_STATES),
                         mask=np.ones((1, N_STATES, N_STATES), dtype=bool),
                         outputs=X.astype(np.int64))


def _folds(X, y, ids, cv):
    em = PartialLabelEM(IndependentOutputModel(), _data(X, y, ids), transition_bias=1.0,
                        initial_state="frequency", max_iter=20, tol=1e-5)
    return PartialLabelFolds(em, cv, 1.0)


@pytest.mark.parametrize("n_tours, cv", [(5, 3), (8, 3), (6, 4), (5, 2)])
def test_no_tour_is_in_both_a_folds_training_and_its_held_out_part(n_tours, cv):
    X, y, ids = _tours(n_tours, n_tours)
    folds = _folds(X, y, ids, cv)
    assert folds.whole_sequences
    held_out_anywhere = []
    for f in range(cv):
        training = np.unique(ids[folds.training_rows(f)])
        held_out = np.unique(ids[folds.held_out_rows(f)])
        assert held_out.size > 0
        assert np.intersect1d(training, held_out).size == 0
        # a held-out tour's labelled steps are all held out, and nothing else is dropped
        assert np.array_equal(np.sort(folds.held_out_rows(f)),
                              np.flatnonzero(np.isin(ids, held_out) & (y >= 0)))
        assert np.array_equal(training, np.setdiff1d(np.unique(ids), held_out))
        held_out_anywhere.append(held_out)
    # every labelled tour is held out exactly once; the unlabelled ones never
    every = np.concatenate(held_out_anywhere)
    assert np.array_equal(np.sort(every), np.arange(n_tours - 2))


def test_a_folds_model_is_em_on_the_other_tours_alone():
    """A fold's model equals the automaton fitted (with the same fixed weight) on the tours
    left after dropping that fold's: a fit that never saw them."""
    X, y, ids = _tours(0, 6)
    folds = _folds(X, y, ids, 3)
    for f in range(3):
        keep = folds.training_rows(f)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            model = folds.train_model(f)
            alone = StochasticAutomatonClassifier(
                output_model=IndependentOutputModel(), output_weight=1.0, temporal_strength=1.0,
                unlabelled=-1, unlabelled_weight=1.0, max_iter=20, tol=1e-5).fit(
                X[keep], y[keep], sequence_ids=ids[keep])
        np.testing.assert_allclose(model.identified_transition(),
                                   alone.transition_matrix_, atol=1e-12)


def test_with_fewer_labelled_tours_than_folds_the_folds_cut_the_labelled_runs():
    """One labelled tour: its labelled runs go to the folds (the documented fallback), and
    only the held-out labels leave a fold's training."""
    X, y, ids = _tours(1, 4)
    y[(ids > 0) & (ids < 2)] = -1
    y[ids == 2] = -1                                   # only tour 0 keeps labels
    folds = _folds(X, y, ids, 3)
    assert not folds.whole_sequences
    for f in range(3):
        held = folds.held_out_rows(f)
        assert held.size > 0 and np.all(ids[held] == 0)
        keep = folds.training_rows(f)
        assert not keep[held].any() and keep.sum() == len(y) - held.size
