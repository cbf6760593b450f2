"""Emission models of the automaton: joint back-off, estimator outputs, output weight."""

import warnings

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import log_loss
from sklearn.mixture import GaussianMixture
from sklearn.neighbors import KNeighborsClassifier
from sklearn.preprocessing import StandardScaler
from sklearn.utils._param_validation import InvalidParameterError

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import UnseenSymbolWarning
from skautomata.automaton import JointOutputModel
from skautomata.benchmark import GaussianMixtureHMMClassifier
from skautomata.datasets import make_quantisation_demo


def _known_model(rng, n, n_columns, n_levels=5, n_states=3, dwell=0.9):
    """A sticky chain whose output columns are independent given the state."""
    tables = rng.dirichlet(np.full(n_levels, 0.7), size=(n_states, n_columns))
    y = np.empty(n, dtype=np.int64)
    y[0] = 0
    for k in range(1, n):
        y[k] = y[k - 1] if rng.random() < dwell else rng.integers(n_states)
    u = rng.random((n, n_columns, 1))
    X = (u > np.cumsum(tables[y], axis=2)).sum(axis=2)
    return X, y


@pytest.mark.parametrize("output_weight", [1.0, "auto"])
def test_joint_backs_off_to_the_factorised_model_on_many_columns(output_weight):
    rng = np.random.default_rng(0)
    X, y = _known_model(rng, 4000, 20)
    results = {}
    for model in ("joint", "independent"):
        clf = StochasticAutomatonClassifier(output_model=model, output_weight=output_weight)
        clf.fit(X[:3000], y[:3000])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            proba = clf.predict_proba(X[3000:])
        unseen = [w for w in caught if issubclass(w.category, UnseenSymbolWarning)]
        assert bool(unseen) == (model == "joint")  # nearly every 20-column tuple is new
        results[model] = ((clf.classes_[proba.argmax(1)] == y[3000:]).mean(),
                          log_loss(y[3000:], proba, labels=clf.classes_))
    assert results["independent"][0] > 0.9
    assert results["joint"][0] >= results["independent"][0] - 0.01
    assert results["joint"][1] <= results["independent"][1] * 1.1 + 0.01


def test_joint_and_independent_share_the_transitions_and_the_bias():
    rng = np.random.default_rng(1)
    X, y = _known_model(rng, 600, 2, n_levels=3)
    y[y == 2] = 1  # state 2 appears only after ... nothing: 0 <-> 1 only, plus one visit
    y[300:310] = 2
    for smoothing in (1.0, 0.0):
        joint = StochasticAutomatonClassifier(output_model=JointOutputModel(smoothing=smoothing),
                                              transition_bias=0.5, output_weight=1.0).fit(X, y)
        indep = StochasticAutomatonClassifier(output_model="independent", transition_bias=0.5,
                                              output_weight=1.0).fit(X, y)
        np.testing.assert_allclose(joint.transition_matrix_, indep.transition_matrix_)
        T = joint.transition_matrix_[0]
        assert T[2, 0] > 0  # 2 -> 0 never seen: the bias
        # the bias acts in L itself, even with the pure counts (smoothing 0)
        w = X[5]
        assert joint.behavioural_function(w)[2, 0] > 0


def _filter_by_hand(b, T, P0):
    """Plain forward recursion over per-step likelihoods b (n, N)."""
    out = np.empty_like(b)
    loglik = np.empty(len(b))
    pred = P0.copy()
    for k in range(len(b)):
        joint = pred * b[k]
        loglik[k] = np.log(joint.sum())
        out[k] = joint / joint.sum()
        pred = out[k] @ T
    return out, loglik


def test_classifier_output_model_is_a_forward_pass_over_scaled_posteriors():
    X, y = make_quantisation_demo(1500, random_state=2)
    g = 0.6
    clf = StochasticAutomatonClassifier(output_model=LogisticRegression(), output_weight=g)
    clf.fit(X[:1000], y[:1000])
    lr = clf.output_estimator_
    posterior = (1 - 1e-6) * lr.predict_proba(X[1000:]) + 1e-6 / 3
    prior = (1 - 1e-6) * np.bincount(y[:1000]) / 1000 + 1e-6 / 3  # floored as the posterior
    b = (posterior / prior) ** g
    expected, loglik = _filter_by_hand(b, clf.transition_matrix_[0], clf.initial_distribution_)
    np.testing.assert_allclose(clf.predict_proba(X[1000:]), expected, atol=1e-10)
    np.testing.assert_allclose(clf.score_samples(X[1000:]), loglik, atol=1e-9)
    # the smoother and Viterbi run on the same likelihoods: on this easy data they agree
    assert (clf.predict_viterbi(X[1000:]) == y[1000:]).mean() > 0.9


def test_density_output_model_is_the_supervised_ghmm():
    X, y = make_quantisation_demo(900, random_state=4)
    ids = np.repeat([0, 1, 2], 300)
    ghmm = GaussianMixtureHMMClassifier(n_components=2, random_state=0).fit(X, y,
                                                                           sequence_ids=ids)
    automaton = StochasticAutomatonClassifier(
        output_model=GaussianMixture(2, random_state=0), initial_state="start",
        output_weight=1.0).fit(X, y, sequence_ids=ids)
    np.testing.assert_allclose(automaton.predict_proba(X[:200]), ghmm.predict_proba(X[:200]),
                               atol=1e-12)
    # and by hand: per-state mixture densities, counted transitions
    b = np.column_stack([np.exp(gm.score_samples(X[:200])) for gm in ghmm.mixtures_])
    expected, _ = _filter_by_hand(b, ghmm.transmat_, ghmm.startprob_)
    np.testing.assert_allclose(ghmm.predict_proba(X[:200]), expected, atol=1e-10)


def test_output_weight_is_chosen_out_of_fold():
    # a 1-nearest-neighbour classifier memorises its training rows: in-sample its
    # posteriors are certain and right, out of fold they are often wrong
    X, y = make_quantisation_demo(1200, random_state=5)
    ids = np.repeat(np.arange(6), 200)
    knn = KNeighborsClassifier(n_neighbors=1)
    clf = StochasticAutomatonClassifier(output_model=knn).fit(X, y, sequence_ids=ids)
    assert clf.output_weight_log_loss_.shape == clf.output_weight_grid_.shape
    in_sample = StochasticAutomatonClassifier(output_model=knn, output_weight=1.0)
    in_sample.fit(X, y, sequence_ids=ids)
    p = in_sample.predict_proba(X, sequence_ids=ids)[np.arange(len(y)), y]
    assert -np.log(p).mean() < 0.01  # what an in-sample choice would have seen
    at_one = clf.output_weight_log_loss_[list(clf.output_weight_grid_).index(1.0)]
    assert at_one > 0.1
    assert clf.output_weight_ < 1.0  # tempered: the held-out fold saw the over-confidence
    assert clf.output_weight_log_loss_.min() == pytest.approx(
        clf.output_weight_log_loss_[list(clf.output_weight_grid_).index(clf.output_weight_)])


def test_auto_weight_calibrates_an_over_confident_product_of_columns():
    rng = np.random.default_rng(3)
    X, y = _known_model(rng, 3000, 12)
    X = np.repeat(X, 2, axis=1)  # every column twice: the product double-counts evidence
    ids = np.repeat(np.arange(6), 500)
    fixed = StochasticAutomatonClassifier(output_model="independent", output_weight=1.0)
    auto = StochasticAutomatonClassifier(output_model="independent", output_weight="auto")
    losses = []
    for clf in (fixed, auto):
        clf.fit(X[:2000], y[:2000], sequence_ids=ids[:2000])
        losses.append(log_loss(y[2000:], clf.predict_proba(X[2000:], ids[2000:]),
                               labels=clf.classes_))
    assert auto.output_weight_ < 1.0
    assert losses[1] < losses[0]


def test_estimator_output_models_validate_their_inputs():
    X, y = make_quantisation_demo(300, random_state=0)
    with pytest.raises(InvalidParameterError, match="output_model"):
        StochasticAutomatonClassifier(output_model=StandardScaler()).fit(X, y)
    moving = (np.arange(300) % 7 > 0).astype(float)
    Xi = np.column_stack([X, moving])
    clf = StochasticAutomatonClassifier(output_model=LogisticRegression(), input_features=[2],
                                        output_weight=1.0).fit(Xi, y)
    bad = Xi[:10].copy()
    bad[3, 2] = 0.5
    with pytest.raises(ValueError, match="input columns must hold non-negative integers"):
        clf.predict_proba(bad)
    bad[3, 2] = np.nan
    with pytest.raises(ValueError, match=r"X\[3, 2\]"):
        clf.predict_proba(bad)
    with pytest.raises(ValueError, match="Input X contains NaN"):
        clf.predict_proba(np.column_stack([np.full((5, 2), np.nan), np.ones(5)]))


@pytest.mark.parametrize("seed", range(4))
def test_compiled_joint_encoding_equals_the_general_path(seed, monkeypatch):
    """The one-pass compiled encoder of the joint model gives the numpy path's (row, block)."""
    rng = np.random.default_rng(seed)
    X, y = _known_model(rng, 600, n_columns=3, n_levels=4)
    X = np.column_stack([rng.integers(0, 2, len(X)), X])  # an input column
    clf = StochasticAutomatonClassifier(input_features=[0], output_weight=1.0).fit(X, y)
    test = np.column_stack([rng.integers(0, 2, 400), rng.integers(-1, 6, (400, 3))])
    emission = clf.behaviour_.output_model
    fast = clf._prepare(test, None)[0]
    assert 0 < fast.unseen < 1  # seen and unseen tuples both present
    # without direct tables the general numpy path runs
    monkeypatch.setattr(type(emission.factorised.codes), "flat_tables", lambda self: None)
    slow = clf._prepare(test, None)[0]
    np.testing.assert_array_equal(fast.W, slow.W)
    np.testing.assert_array_equal(fast.O, slow.O)
    np.testing.assert_array_equal(fast.log_scale, slow.log_scale)
