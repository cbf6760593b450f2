"""An automaton whose L factorises as A[z, z'] B[z, w] is an HMM: compare with hmmlearn."""

import numpy as np
import pytest
from hmmlearn.hmm import CategoricalHMM

from skautomata import StochasticAutomatonClassifier

from sequence_data import random_sequences


@pytest.fixture
def pair(rng):
    X, y = random_sequences(rng, 600, n_states=4, n_outputs=1, n_levels=6, dwell=0.7)
    clf = StochasticAutomatonClassifier(output_model="independent", output_weight=1.0).fit(X, y)
    R = len(clf.output_values_[0])
    assert np.array_equal(clf.output_values_[0], np.arange(R))
    hmm = CategoricalHMM(n_components=4, n_features=R + 1)  # symbol R: "unseen"
    hmm.startprob_ = clf.initial_distribution_
    hmm.transmat_ = clf.transition_matrix_[0]
    hmm.emissionprob_ = clf.emission_probabilities_[0].T
    X_test, _ = random_sequences(np.random.default_rng(7), 80, n_states=4, n_outputs=1,
                                 n_levels=6, dwell=0.7)
    X_test[[10, 50]] = 77  # never seen in training: hmmlearn's symbol R
    hmm_test = np.where(X_test == 77, R, X_test)
    return clf, hmm, X_test, hmm_test


def test_filter_matches_hmmlearn_forward(pair):
    clf, hmm, X, Xh = pair
    ours = clf.predict_proba(X)
    # the smoothed posterior of the last step of a prefix is the filtered one
    theirs = np.vstack([hmm.predict_proba(Xh[:k + 1])[-1] for k in range(len(X))])
    np.testing.assert_allclose(ours, theirs, atol=1e-10)
    step = clf.score_samples(X)
    prefix = np.array([hmm.score(Xh[:k + 1]) for k in range(len(X))])
    np.testing.assert_allclose(np.cumsum(step), prefix, atol=1e-9)


def test_smoother_and_viterbi_match_hmmlearn(pair):
    clf, hmm, X, Xh = pair
    np.testing.assert_allclose(clf.predict_proba_smoothed(X), hmm.predict_proba(Xh), atol=1e-10)
    np.testing.assert_array_equal(clf.predict_viterbi(X), hmm.decode(Xh, algorithm="viterbi")[1])


def test_several_sequences_match_hmmlearn_lengths(pair):
    clf, hmm, X, Xh = pair
    ids = np.repeat([5, 2, 8], [30, 20, 30])
    lengths = [30, 20, 30]
    np.testing.assert_allclose(clf.predict_proba_smoothed(X, sequence_ids=ids),
                               hmm.predict_proba(Xh, lengths), atol=1e-10)
    np.testing.assert_array_equal(clf.predict_viterbi(X, sequence_ids=ids),
                                  hmm.decode(Xh, lengths, algorithm="viterbi")[1])
    assert np.sum(clf.score_samples(X, sequence_ids=ids)) == pytest.approx(
        hmm.score(Xh, lengths), abs=1e-9)
