"""Fair inputs, per frame against over time, probabilities for every method."""

import numpy as np
import pytest
import sklearn
from sklearn.base import clone
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.experimental import enable_halving_search_cv  # noqa: F401
from sklearn.impute import SimpleImputer
from sklearn.model_selection import GridSearchCV, HalvingGridSearchCV

from skautomata.benchmark import (CalibratedSearchClassifier,
                                  TunedOnceClassifier,
                                  expected_calibration_error, make_methods, pooled_reliability,
                                  reliability_bins, temporal_pairs)
from skautomata.benchmark._methods import OVER_TIME_CV
from skautomata.datasets import make_quantisation_demo

pytest.importorskip("skautomata.automaton")


@pytest.fixture(autouse=True, scope="module")
def _one_thread():
    """OpenMP pools of one thread, as in the runner (HGB on a few rows is slow otherwise)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield


def _parts(est):
    """Every estimator nested in ``est`` (pipelines, searches, wrappers, output models)."""
    out = [est]
    for v in est.get_params(deep=True).values():
        if hasattr(v, "get_params") and not isinstance(v, type):
            out.append(v)
    return out


@pytest.fixture(scope="module")
def nan_methods():
    return {m.name: m for m in make_methods(classes=[1, 2, 3, 4], n_signals=5, n_inputs=2,
                                            has_nan=True, quick=True)}


def test_missing_indicators_where_nan_cannot_be_read(nan_methods):
    needs = [n for n in nan_methods
             if n.startswith(("svm_", "adaboost", "ghmm"))]
    assert {"svm_linear", "svm_rbf", "svm_rbf_over_time", "adaboost", "ghmm",
            "ghmm_per_frame"} <= set(needs)
    for name in needs:
        imputers = [p for p in _parts(nan_methods[name].estimator)
                    if isinstance(p, SimpleImputer)]
        assert imputers, name
        assert all(i.add_indicator and i.strategy == "median" for i in imputers), name
    for name in ("automaton", "automaton_per_frame", "hgb", "hgb_over_time"):
        assert not any(isinstance(p, SimpleImputer)
                       for p in _parts(nan_methods[name].estimator)), name


def test_motion_input_for_every_frame_classifier(nan_methods):
    for name, m in nan_methods.items():
        frame = name.startswith(("svm_", "adaboost", "hgb"))
        # the automata that the input drives: the topology automaton and the selector's
        assert m.uses_input == (frame or name in ("automaton_topology", "selector")), name
        assert m.input_drives_transitions == (name in ("automaton_topology", "selector")), name
    without = make_methods(["svm_rbf", "hgb_over_time"], n_inputs=0)
    assert not any(m.uses_input for m in without)


@pytest.mark.parametrize("full, search", [(False, HalvingGridSearchCV), (True, GridSearchCV)])
def test_halving_by_default_exhaustive_when_full(full, search):
    (m,) = make_methods(["svm_rbf"], full=full)
    est = m.estimator
    assert isinstance(est, CalibratedSearchClassifier)
    assert type(est.search) is search
    assert est.search.param_grid == {"svc__C": [0.1, 1.0, 10.0, 100.0],
                                     "svc__gamma": ["scale", 0.01, 0.1, 1.0]}
    assert est.method == "sigmoid"
    (other,) = make_methods(["svm_rbf"], full=not full)
    assert other.estimator.search.param_grid == est.search.param_grid


def test_default_methods_pair_up(nan_methods):
    pairs = temporal_pairs(nan_methods.values())
    assert ("automaton", "automaton_per_frame", "automaton") in pairs
    assert ("hgb", "hgb", "hgb_over_time") in pairs
    assert ("svm_rbf", "svm_rbf", "svm_rbf_over_time") in pairs
    assert ("ghmm", "ghmm_per_frame", "ghmm") in pairs


@pytest.fixture(scope="module")
def demo():
    X, y = make_quantisation_demo(360, random_state=1)
    ids = np.repeat(np.arange(6), 60)
    return X, y, ids


def test_per_frame_is_the_automaton_with_arange_ids(demo):
    X, y, ids = demo
    (auto,) = make_methods(["automaton"])
    (pf,) = make_methods(["automaton_per_frame"])
    with sklearn.config_context(enable_metadata_routing=True):
        a = clone(auto.estimator).fit(X[:240], y[:240], sequence_ids=ids[:240])
        b = clone(pf.estimator).fit(X[:240], y[:240], sequence_ids=ids[:240])
        want = a.predict_proba(X[240:], sequence_ids=np.arange(120))
        got = b.predict_proba(X[240:], sequence_ids=ids[240:])  # ids ignored
        filtered = a.predict_proba(X[240:], sequence_ids=ids[240:])
    np.testing.assert_allclose(got, want, atol=1e-12)
    np.testing.assert_array_equal(b.predict(X[240:]), a.classes_[np.argmax(want, axis=1)])
    assert not np.allclose(filtered, want)  # filtering does change the belief


def test_over_time_is_the_automaton_over_the_classifier(demo):
    from skautomata import StochasticAutomatonClassifier

    X, y, ids = demo
    (m,) = make_methods(["hgb_over_time"], quick=True)
    by_hand = StochasticAutomatonClassifier(
        output_model=HistGradientBoostingClassifier(max_iter=20, random_state=0),
        cv=OVER_TIME_CV["default"])
    with sklearn.config_context(enable_metadata_routing=True):
        got = clone(m.estimator).fit(X[:240], y[:240], sequence_ids=ids[:240])
        got = got.predict_proba(X[240:], sequence_ids=ids[240:])
    want = by_hand.fit(X[:240], y[:240], sequence_ids=ids[:240]).predict_proba(
        X[240:], sequence_ids=ids[240:])
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_over_time_svm_is_tuned_once_with_the_frame_svms_parameters(demo):
    from skautomata import StochasticAutomatonClassifier

    X, y, ids = demo
    frame, over = make_methods(["svm_rbf", "svm_rbf_over_time"], quick=True)
    assert isinstance(over.estimator, TunedOnceClassifier)
    with sklearn.config_context(enable_metadata_routing=True):
        svm = clone(frame.estimator).fit(X[:240], y[:240])
        got = clone(over.estimator).fit(X[:240], y[:240], sequence_ids=ids[:240])
        proba = got.predict_proba(X[240:], sequence_ids=ids[240:])
    # the same search on the same rows: the frame SVM's parameters, fixed inside
    assert got.best_params_ == svm.best_params_
    inner = got.estimator_.output_model
    assert inner.best_params == svm.best_params_ and inner.search.estimator is not None
    assert got.estimator_.cv == OVER_TIME_CV["default"]
    # = the automaton over the SVM with those parameters given by hand
    by_hand = StochasticAutomatonClassifier(
        output_model=clone(frame.estimator).set_params(best_params=svm.best_params_),
        cv=OVER_TIME_CV["default"]).fit(X[:240], y[:240], sequence_ids=ids[:240])
    np.testing.assert_allclose(proba, by_hand.predict_proba(X[240:], sequence_ids=ids[240:]),
                               atol=1e-12)
    np.testing.assert_array_equal(got.classes_, np.unique(y))


def test_full_run_over_time_svm_searches_in_every_fit():
    (over,) = make_methods(["svm_rbf_over_time"], quick=True, full=True)
    est = over.estimator
    assert not isinstance(est, TunedOnceClassifier)
    assert est.cv == OVER_TIME_CV["full"]
    assert isinstance(est.output_model, CalibratedSearchClassifier)
    assert est.output_model.best_params is None
    assert isinstance(est.output_model.search, GridSearchCV)


def test_given_parameters_skip_the_search(demo):
    X, y, _ = demo
    (m,) = make_methods(["svm_rbf"], quick=True)
    params = {"svc__C": 1.0, "svc__gamma": "scale"}
    est = clone(m.estimator).set_params(best_params=params).fit(X[:240], y[:240])
    assert est.search_ is None and est.best_params_ == params
    np.testing.assert_allclose(est.predict_proba(X[240:]).sum(axis=1), 1.0)


def test_default_svm_search_on_two_inner_folds_full_on_three():
    (default,) = make_methods(["svm_rbf"])
    (full,) = make_methods(["svm_rbf"], full=True)
    assert isinstance(default.estimator.search, HalvingGridSearchCV)
    assert default.estimator.search.cv.get_n_splits() == 2
    assert full.estimator.search.cv.get_n_splits() == 3
    assert default.estimator.cv.get_n_splits() == full.estimator.cv.get_n_splits() == 3


def test_calibrated_svm_fits_inside_the_training_data(demo):
    X, y, _ = demo
    (m,) = make_methods(["svm_rbf"], quick=True)
    est = clone(m.estimator).fit(X[:240], y[:240])
    proba = est.predict_proba(X[240:])
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    assert set(est.best_params_) == {"svc__C", "svc__gamma"}
    np.testing.assert_array_equal(est.classes_, np.unique(y))
    # refitting on the same training rows gives the same probabilities: no test data involved
    again = clone(m.estimator).fit(X[:240], y[:240]).predict_proba(X[240:])
    np.testing.assert_allclose(proba, again)


def test_pooled_reliability_equals_the_pooled_rows():
    rng = np.random.RandomState(0)
    y = rng.randint(0, 3, 200)
    p = rng.dirichlet(np.ones(3), 200)
    halves = [slice(0, 80), slice(80, 200)]
    bins = sum(reliability_bins(y[h], p[h], [0, 1, 2]) for h in halves)
    acc, conf, counts, ece = pooled_reliability(bins)
    assert counts.sum() == 200
    assert ece == pytest.approx(expected_calibration_error(y, p, [0, 1, 2]), abs=1e-12)


def test_per_frame_wrapper_without_ids(demo):
    X, y, _ = demo
    (pf,) = make_methods(["automaton_per_frame"])
    with sklearn.config_context(enable_metadata_routing=True):
        m = clone(pf.estimator).fit(X, y)
    assert m.predict_proba(X).shape == (len(y), 3)


def test_calibration_with_a_class_of_one_row():
    X, y = make_quantisation_demo(200, random_state=0)
    y = y.copy()
    y[0] = 7  # a class seen once
    (m,) = make_methods(["svm_linear"], quick=True)
    est = clone(m.estimator).fit(X, y)
    assert est.calibration_ == "in-sample"
    np.testing.assert_allclose(est.predict_proba(X).sum(axis=1), 1.0)
    y[1] = 7  # twice: two inner folds
    est = clone(m.estimator).fit(X, y)
    assert est.calibration_ == "inner folds"
