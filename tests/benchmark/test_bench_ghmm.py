"""The supervised GHMM against brute force, hmmlearn and scikit-learn's checks."""

import itertools

import numpy as np
import pytest
import sklearn
from hmmlearn.hmm import GMMHMM
from scipy.stats import multivariate_normal
from sklearn.model_selection import GroupKFold, cross_validate
from sklearn.utils.estimator_checks import parametrize_with_checks

from skautomata.benchmark import GaussianMixtureHMMClassifier
from skautomata.datasets import make_quantisation_demo

EXPECTED_FAILED = {
    "check_methods_subset_invariance": (
        "a sequence model: the posterior of a row depends on the rows before it, so "
        "predicting a subset of the rows changes the result"),
    "check_methods_sample_order_invariance": (
        "a sequence model: without sequence_ids the rows are one sequence in row order, so "
        "shuffling them changes the sequence being decoded"),
}


@parametrize_with_checks([GaussianMixtureHMMClassifier(random_state=0)],
                         expected_failed_checks=lambda est: EXPECTED_FAILED)
def test_sklearn_compatible(estimator, check):
    check(estimator)


@pytest.fixture(scope="module")
def fitted():
    X, y = make_quantisation_demo(600, random_state=3)
    return GaussianMixtureHMMClassifier(random_state=0).fit(X[:400], y[:400]), X[400:], y[400:]


def _brute_force(est, X):
    """Filtered and smoothed posteriors by enumerating every state path."""
    n, k = X.shape[0], len(est.classes_)
    L = np.column_stack([
        np.log(sum(w * multivariate_normal(m, c).pdf(X) for w, m, c in
                   zip(gm.weights_, gm.means_, gm.covariances_)))
        for gm in est.mixtures_])
    joint = {}
    for path in itertools.product(range(k), repeat=n):
        lp = np.log(est.startprob_[path[0]]) + L[0, path[0]]
        for t in range(1, n):
            lp += np.log(est.transmat_[path[t - 1], path[t]]) + L[t, path[t]]
        joint[path] = np.exp(lp)
    smoothed = np.zeros((n, k))
    for path, p in joint.items():
        smoothed[np.arange(n), path] += p
    smoothed /= smoothed.sum(axis=1, keepdims=True)
    filtered = np.zeros((n, k))
    for t in range(n):  # p(z_t | x_1..x_t): marginalise the paths of the prefix
        for prefix in itertools.product(range(k), repeat=t + 1):
            lp = np.log(est.startprob_[prefix[0]]) + L[0, prefix[0]]
            for s in range(1, t + 1):
                lp += np.log(est.transmat_[prefix[s - 1], prefix[s]]) + L[s, prefix[s]]
            filtered[t, prefix[-1]] += np.exp(lp)
    filtered /= filtered.sum(axis=1, keepdims=True)
    best = max(joint, key=joint.get)
    return filtered, smoothed, np.array(best)


def test_posteriors_match_brute_force(fitted):
    est, X, _ = fitted
    Xs = X[95:100]  # a stretch with a state change nearby
    filtered, smoothed, viterbi = _brute_force(est, Xs)
    np.testing.assert_allclose(est.predict_proba_filtered(Xs), filtered, atol=1e-10)
    np.testing.assert_allclose(est.predict_proba_smoothed(Xs), smoothed, atol=1e-10)
    np.testing.assert_array_equal(est.predict_viterbi(Xs), est.classes_[viterbi])


def test_filter_is_causal(fitted):
    est, X, _ = fitted
    full = est.predict_proba_filtered(X[:80])
    np.testing.assert_allclose(full[:50], est.predict_proba_filtered(X[:50]), atol=1e-12)
    smooth = est.predict_proba_smoothed(X[:80])
    assert not np.allclose(smooth[:50], est.predict_proba_smoothed(X[:50]))


def test_same_as_hmmlearn_gmmhmm_with_these_parameters(fitted):
    est, X, _ = fitted
    model = GMMHMM(n_components=3, n_mix=2, covariance_type="full", init_params="", params="")
    model.startprob_ = est.startprob_
    model.transmat_ = est.transmat_
    model.weights_ = np.array([gm.weights_ for gm in est.mixtures_])
    model.means_ = np.array([gm.means_ for gm in est.mixtures_])
    model.covars_ = np.array([gm.covariances_ for gm in est.mixtures_])
    model.n_features = X.shape[1]
    np.testing.assert_allclose(est.predict_proba_smoothed(X), model.predict_proba(X), atol=1e-8)
    np.testing.assert_array_equal(est.predict_viterbi(X), est.classes_[model.predict(X)])


def test_transitions_counted_inside_sequences_only():
    rng = np.random.RandomState(0)
    X = rng.randn(8, 2)
    y = np.array([0, 0, 1, 1, 1, 0, 0, 0])
    ids = np.array([7, 7, 7, 9, 9, 9, 9, 7])  # sequence 7: 0 0 1 0 ; 9: 1 1 0 0
    est = GaussianMixtureHMMClassifier(n_components=1, alpha=1.0).fit(X, y, sequence_ids=ids)
    # seq 7: 0->0, 0->1, 1->0 ; seq 9: 1->1, 1->0, 0->0: every transition seen, no alpha
    counts = np.array([[2, 1], [2, 1]], dtype=float)
    np.testing.assert_allclose(est.transmat_, counts / counts.sum(axis=1, keepdims=True))
    np.testing.assert_allclose(est.startprob_, np.array([1 + 1, 1 + 1]) / 4)


def test_sequence_ids_make_row_order_irrelevant(fitted):
    est, X, _ = fitted
    ids = np.repeat([0, 1], 100)
    ref = est.predict_proba(X, sequence_ids=ids)
    inter = np.empty(200, dtype=int)  # interleave the two sequences, each kept in order
    inter[0::2], inter[1::2] = np.arange(100), np.arange(100, 200)
    np.testing.assert_allclose(est.predict_proba(X[inter], sequence_ids=ids[inter]), ref[inter])


def test_metadata_routing_in_cross_validate():
    X, y = make_quantisation_demo(600, random_state=0)
    ids = np.repeat(np.arange(6), 100)
    with sklearn.config_context(enable_metadata_routing=True):
        est = GaussianMixtureHMMClassifier(random_state=0).set_fit_request(sequence_ids=True)
        est = est.set_score_request(sequence_ids=True)
        res = cross_validate(est, X, y, cv=GroupKFold(2), scoring=None,
                             params={"groups": ids, "sequence_ids": ids})
    manual = []
    for tr, te in GroupKFold(2).split(X, y, ids):
        e = GaussianMixtureHMMClassifier(random_state=0).fit(X[tr], y[tr], sequence_ids=ids[tr])
        manual.append(e.score(X[te], y[te], sequence_ids=ids[te]))
    np.testing.assert_allclose(res["test_score"], manual)


def test_smooth_decoding_option(fitted):
    est, X, _ = fitted
    smooth = sklearn.base.clone(est).set_params(decoding="smooth")
    X0, y0 = make_quantisation_demo(600, random_state=3)
    smooth.fit(X0[:400], y0[:400])
    np.testing.assert_allclose(smooth.predict_proba(X), est.predict_proba_smoothed(X))
    np.testing.assert_array_equal(smooth.predict(X),
                                  est.classes_[est.predict_proba_smoothed(X).argmax(axis=1)])
