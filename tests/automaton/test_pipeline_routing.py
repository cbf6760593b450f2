"""Quantiser -> automaton in Pipeline, cross_val_score and GridSearchCV, sequence ids routed."""

import numpy as np
import pytest
import sklearn
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV, GroupKFold, cross_val_score, cross_validate
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import make_quantisation_demo


@pytest.fixture
def tours():
    parts = [make_quantisation_demo(400, random_state=s) for s in range(6)]
    X = np.vstack([p[0] for p in parts])
    y = np.concatenate([p[1] for p in parts])
    ids = np.repeat(np.arange(6), 400)
    return X, y, ids


def _pipeline(**params):
    automaton = StochasticAutomatonClassifier(**params)
    automaton.set_fit_request(sequence_ids=True).set_score_request(sequence_ids=True)
    automaton.set_predict_request(sequence_ids=True).set_predict_proba_request(sequence_ids=True)
    return make_pipeline(OptimisedQuantiser(), automaton)


def test_cross_val_score_with_group_kfold_routes_sequence_ids(tours):
    X, y, ids = tours
    with sklearn.config_context(enable_metadata_routing=True):
        pipe = _pipeline()
        cv = GroupKFold(n_splits=3)
        scores = cross_val_score(pipe, X, y, cv=cv, params={"groups": ids, "sequence_ids": ids})
        manual, as_one_sequence = [], []
        for train, test in cv.split(X, y, groups=ids):
            model = clone(pipe).fit(X[train], y[train], sequence_ids=ids[train])
            manual.append(model.score(X[test], y[test], sequence_ids=ids[test]))
            as_one_sequence.append(model.score(X[test], y[test]))
    np.testing.assert_allclose(scores, manual)
    # the scores a scorer that drops the ids would give differ (scikit-learn 1.6 and 1.7 did)
    assert not np.allclose(scores, as_one_sequence)
    assert scores.mean() > 0.9
    # the ids matter: treating the test fold as one sequence changes the beliefs
    with sklearn.config_context(enable_metadata_routing=True):
        train, test = next(cv.split(X, y, groups=ids))
        model = clone(pipe).fit(X[train], y[train], sequence_ids=ids[train])
        apart = model.predict_proba(X[test], sequence_ids=ids[test])
        together = model.predict_proba(X[test], sequence_ids=np.zeros(len(test)))
    assert not np.allclose(apart, together)


def test_cross_validate_and_grid_search(tours):
    X, y, ids = tours
    with sklearn.config_context(enable_metadata_routing=True):
        res = cross_validate(_pipeline(), X, y, cv=GroupKFold(2),
                             params={"groups": ids, "sequence_ids": ids})
        assert res["test_score"].shape == (2,)
        search = GridSearchCV(
            _pipeline(), {"stochasticautomatonclassifier__output_model": ["joint", "independent"],
                          "optimisedquantiser__min_confidence": [None, 0.6]},
            cv=GroupKFold(2))
        search.fit(X, y, groups=ids, sequence_ids=ids)
    assert len(search.cv_results_["mean_test_score"]) == 4
    assert search.best_score_ > 0.9


def test_grid_search_scores_each_candidate_with_the_routed_ids(tours):
    """The estimator's own score (scoring=None) gets the test folds' ids, on every release."""
    X, y, ids = tours
    cv = GroupKFold(n_splits=3)
    with sklearn.config_context(enable_metadata_routing=True):
        search = GridSearchCV(_pipeline(), {"stochasticautomatonclassifier__output_weight": [1.0]},
                              cv=cv, refit=False).fit(X, y, groups=ids, sequence_ids=ids)
        manual = []
        for train, test in cv.split(X, y, groups=ids):
            model = clone(_pipeline()).fit(X[train], y[train], sequence_ids=ids[train])
            manual.append(model.score(X[test], y[test], sequence_ids=ids[test]))
    found = [search.cv_results_[f"split{k}_test_score"][0] for k in range(3)]
    np.testing.assert_allclose(found, manual)


def test_string_scorer_sees_one_sequence_in_row_order(tours):
    """Documented: scorers call predict(X) without metadata."""
    X, y, ids = tours
    pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier())
    scores = cross_val_score(pipe, X, y, cv=GroupKFold(2), groups=ids, scoring="accuracy")
    assert np.all(scores > 0.8)
