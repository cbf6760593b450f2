"""What scikit-learn's own scorers do with routed ``sequence_ids``, on the installed release.

Measured on every supported release, 1.6 to 1.10.0: with metadata routing on and the
automaton requesting ``sequence_ids`` for ``predict_proba`` (its default), a scorer made by
``get_scorer``/``make_scorer`` still calls ``predict_proba(X)`` alone, so each test fold is
scored as one sequence in row order; only :func:`~skautomata.metrics.sequence_scorer` (and
the estimator's own ``score``, ``scoring=None``) score with the fold's ids. If a release
passes the ids to the response method, the first test fails: the sequence scorer's
documentation then has to say what changed.
"""

import numpy as np
import pytest
import sklearn
from sklearn.base import clone
from sklearn.metrics import get_scorer, log_loss, make_scorer
from sklearn.model_selection import GridSearchCV, GroupKFold, cross_validate
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import make_quantisation_demo
from skautomata.metrics import sequence_scorer

CV = GroupKFold(3)


@pytest.fixture(scope="module")
def interleaved():
    X, y = make_quantisation_demo(600, random_state=0)
    ids = np.tile(np.arange(6), 100)     # six interleaved sequences
    return X, y, ids


def _model():
    return make_pipeline(OptimisedQuantiser(),
                         StochasticAutomatonClassifier(output_model="independent"))


def _fold_log_losses(X, y, ids, with_ids):
    """-log-loss of every test fold, predicted with its ids or as one sequence."""
    scores = []
    for train, test in CV.split(X, y, ids):
        fitted = clone(_model()).fit(X[train], y[train],
                                     stochasticautomatonclassifier__sequence_ids=ids[train])
        proba = fitted[-1].predict_proba(fitted[0].transform(X[test]),
                                         sequence_ids=ids[test] if with_ids else None)
        scores.append(-log_loss(y[test], proba, labels=fitted.classes_))
    return np.array(scores)


@pytest.mark.parametrize("scoring", ["neg_log_loss", get_scorer("neg_log_loss"),
                                     make_scorer(log_loss, response_method="predict_proba",
                                                 greater_is_better=False)],
                         ids=["name", "get_scorer", "make_scorer"])
def test_scikit_learns_scorers_predict_without_the_routed_ids(interleaved, scoring):
    X, y, ids = interleaved
    with sklearn.config_context(enable_metadata_routing=True):
        plain = cross_validate(_model(), X, y, cv=CV, scoring=scoring,
                               params={"sequence_ids": ids, "groups": ids})["test_score"]
        ours = cross_validate(_model(), X, y, cv=CV, scoring=sequence_scorer(scoring),
                              params={"sequence_ids": ids, "groups": ids})["test_score"]
    with_ids = _fold_log_losses(X, y, ids, with_ids=True)
    as_one_sequence = _fold_log_losses(X, y, ids, with_ids=False)
    assert not np.allclose(with_ids, as_one_sequence)        # the ids matter here
    np.testing.assert_allclose(plain, as_one_sequence, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours, with_ids, rtol=0, atol=1e-12)


def test_a_search_ranks_by_the_scores_with_ids_only_with_the_sequence_scorer(interleaved):
    X, y, ids = interleaved
    grid = {"stochasticautomatonclassifier__output_weight": [1.0]}
    with sklearn.config_context(enable_metadata_routing=True):
        found = {
            name: GridSearchCV(_model(), grid, cv=CV, scoring=scoring, refit=False).fit(
                X, y, groups=ids, sequence_ids=ids).cv_results_
            for name, scoring in [("plain", "neg_log_loss"),
                                  ("ours", sequence_scorer("neg_log_loss"))]}
    model = _model().set_params(**{k: v[0] for k, v in grid.items()})
    scores = {}
    for train, test in CV.split(X, y, ids):
        fitted = clone(model).fit(X[train], y[train],
                                  stochasticautomatonclassifier__sequence_ids=ids[train])
        for name, test_ids in [("plain", None), ("ours", ids[test])]:
            proba = fitted[-1].predict_proba(fitted[0].transform(X[test]), sequence_ids=test_ids)
            scores.setdefault(name, []).append(-log_loss(y[test], proba, labels=fitted.classes_))
    for name, results in found.items():
        np.testing.assert_allclose([results[f"split{k}_test_score"][0] for k in range(3)],
                                   scores[name], rtol=0, atol=1e-12)
