"""Sequence scorers in scikit-learn's model selection equal a hand loop over the test folds.

The rows of twelve sequences are interleaved, so a fold scored without its
ids (as one sequence in row order) gives another answer: the reference is a
loop that fits each training fold and predicts each test fold with its ids.
"""

import numpy as np
import pytest
import sklearn
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import accuracy_score, f1_score, log_loss
from sklearn.model_selection import GridSearchCV, GroupKFold, cross_val_score, cross_validate
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import make_quantisation_demo
from skautomata.metrics import SequenceIdsMissingError, sequence_scorer


@pytest.fixture(scope="module")
def interleaved():
    X, y = make_quantisation_demo(1200, random_state=0)
    ids = np.repeat(np.arange(12), 100)
    order = np.random.default_rng(0).permutation(1200)
    return X[order], y[order], ids[order]


@pytest.fixture
def routing():
    with sklearn.config_context(enable_metadata_routing=True):
        yield


def _model(**params):
    return make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier(**params))


def _hand_loop(model, X, y, ids, metric, proba):
    scores = []
    for train, test in GroupKFold(3).split(X, y, ids):
        with sklearn.config_context(enable_metadata_routing=False):
            fitted = clone(model).fit(X[train], y[train],
                                      stochasticautomatonclassifier__sequence_ids=ids[train])
        if proba:
            p = fitted[-1].predict_proba(fitted[0].transform(X[test]), sequence_ids=ids[test])
            scores.append(-log_loss(y[test], p, labels=fitted.classes_))
        else:
            labels = fitted[-1].predict(fitted[0].transform(X[test]), sequence_ids=ids[test])
            scores.append(metric(y[test], labels))
    return np.array(scores)


@pytest.mark.parametrize("name, metric, proba", [("neg_log_loss", None, True),
                                                 ("accuracy", accuracy_score, False)])
def test_cross_validate_equals_a_hand_loop_with_the_fold_ids(interleaved, routing, name,
                                                             metric, proba):
    X, y, ids = interleaved
    model = _model(output_weight=0.5)
    result = cross_validate(model, X, y, cv=GroupKFold(3), scoring=sequence_scorer(name),
                            params={"sequence_ids": ids, "groups": ids})
    expected = _hand_loop(model, X, y, ids, metric, proba)
    np.testing.assert_allclose(result["test_score"], expected, rtol=0, atol=1e-12)
    # without the ids each fold is one sequence in row order: another (worse) answer
    plain = cross_validate(model, X, y, cv=GroupKFold(3), scoring=name,
                           params={"sequence_ids": ids, "groups": ids})
    assert not np.allclose(plain["test_score"], expected)


def test_a_metric_function_and_cross_val_score(interleaved, routing):
    X, y, ids = interleaved
    model = _model(output_weight=0.5)
    scorer = sequence_scorer(f1_score, average="macro")
    scores = cross_val_score(model, X, y, cv=GroupKFold(3), scoring=scorer,
                             params={"sequence_ids": ids, "groups": ids})

    def macro_f1(y_true, y_pred):
        return f1_score(y_true, y_pred, average="macro")

    np.testing.assert_allclose(scores, _hand_loop(model, X, y, ids, macro_f1, False),
                               atol=1e-12)


def test_grid_search_picks_what_the_hand_loop_picks(interleaved, routing):
    X, y, ids = interleaved
    grid = [0.05, 0.3, 1.0]
    search = GridSearchCV(_model(), {"stochasticautomatonclassifier__output_weight": grid},
                          scoring=sequence_scorer("neg_log_loss"), cv=GroupKFold(3))
    search.fit(X, y, sequence_ids=ids, groups=ids)
    by_hand = [_hand_loop(_model(output_weight=g), X, y, ids, None, True).mean() for g in grid]
    np.testing.assert_allclose(search.cv_results_["mean_test_score"], by_hand, atol=1e-12)
    assert search.best_params_["stochasticautomatonclassifier__output_weight"] == \
        grid[int(np.argmax(by_hand))]


def test_the_automaton_requests_sequence_ids_without_set_request(interleaved, routing):
    X, y, ids = interleaved
    routing_info = StochasticAutomatonClassifier().get_metadata_routing()
    for method in ("fit", "predict", "predict_proba", "score"):
        assert routing_info.consumes(method, ["sequence_ids"]) == {"sequence_ids"}
    # an estimator output model over raw signals, through a pipeline-free model
    over_lr = StochasticAutomatonClassifier(output_model=LogisticRegression(),
                                            output_weight=1.0)
    result = cross_validate(over_lr, X, y, cv=GroupKFold(2), scoring=sequence_scorer(),
                            params={"sequence_ids": ids, "groups": ids})
    assert np.all(np.isfinite(result["test_score"]))


def test_a_scorer_without_ids_is_an_error_not_one_long_sequence(interleaved):
    X, y, ids = interleaved
    model = _model().fit(X, y, stochasticautomatonclassifier__sequence_ids=ids)
    with pytest.raises(SequenceIdsMissingError, match="enable_metadata_routing"):
        sequence_scorer("accuracy")(model, X, y)
    with pytest.raises(ValueError, match="entries for"):
        sequence_scorer("accuracy")(model, X, y, sequence_ids=ids[:10])
    with pytest.raises(TypeError, match="scorer name"):
        sequence_scorer(3)


def _searches(X, y, ids, scoring, routed):
    """The ways a sequence scorer reaches scikit-learn's scoring, without the ids for it (the
    fits get them when routing is off, as a user without routing would pass them)."""
    if routed:
        split, fit = {"params": {"groups": ids}}, {"groups": ids}
    else:
        fit = {"stochasticautomatonclassifier__sequence_ids": ids}
        split = {"groups": ids, "params": fit}
        fit = {"groups": ids, **fit}
    search = GridSearchCV(_model(), {"stochasticautomatonclassifier__output_weight": [0.5, 1.0]},
                          cv=GroupKFold(3), scoring=scoring)
    return {
        "GridSearchCV": lambda: search.fit(X, y, **fit),
        "cross_val_score": lambda: cross_val_score(_model(), X, y, cv=GroupKFold(3),
                                                   scoring=scoring, **split),
        "cross_validate": lambda: cross_validate(_model(), X, y, cv=GroupKFold(3),
                                                 scoring={"ll": scoring, "acc": "accuracy"},
                                                 **split),
    }


@pytest.mark.parametrize("routed", [False, True], ids=["routing-off", "routing-on-no-ids"])
@pytest.mark.parametrize("how", ["GridSearchCV", "cross_val_score", "cross_validate"])
def test_a_search_without_ids_stops_with_the_remedy_instead_of_nan_scores(interleaved, routed,
                                                                         how):
    """Under the default error_score=nan, scikit-learn turns an Exception raised while
    scoring into NaN scores and a search still refits a "best" candidate: the scorer's error
    must get through instead, saying what to do."""
    X, y, ids = interleaved
    remedy = "no sequence_ids were passed" if routed else "enable_metadata_routing=True"
    with sklearn.config_context(enable_metadata_routing=routed):
        run = _searches(X, y, ids, sequence_scorer("neg_log_loss"), routed)[how]
        with pytest.raises(SequenceIdsMissingError, match=remedy) as raised:
            run()
    assert "params={'sequence_ids': ids}" in str(raised.value)
    assert not isinstance(raised.value, Exception)  # what error_score would swallow


def test_the_error_gets_through_worker_processes(interleaved):
    """joblib's process workers send the error back to the search as it was raised."""
    X, y, ids = interleaved
    search = GridSearchCV(_model(), {"stochasticautomatonclassifier__output_weight": [0.5, 1.0]},
                          cv=GroupKFold(3), scoring=sequence_scorer(), n_jobs=2)
    with pytest.raises(SequenceIdsMissingError, match="enable_metadata_routing=True"):
        search.fit(X, y, groups=ids, stochasticautomatonclassifier__sequence_ids=ids)


def test_error_score_nan_is_what_a_plain_error_would_have_given(interleaved):
    """The property the dedicated error protects against: an ordinary scoring error in the
    same search is NaN scores and a refitted "best" candidate, with a warning only."""
    X, y, ids = interleaved

    def failing(estimator, X, y):
        raise ValueError("scoring failed")

    with pytest.warns(UserWarning, match="Scoring failed"):
        search = _searches(X, y, ids, failing, routed=False)["GridSearchCV"]()
    assert np.isnan(search.cv_results_["mean_test_score"]).all()
    assert hasattr(search, "best_estimator_")


def test_one_scorer_scores_a_frame_classifier_and_an_automaton_in_one_search(interleaved,
                                                                            routing):
    """A frame classifier takes no sequence_ids: it is scored without them, as by plain
    scikit-learn; the automaton in the same search gets each fold's ids."""
    X, y, ids = interleaved
    frame = make_pipeline(OptimisedQuantiser(encode="onehot"), LogisticRegression())
    scorer = sequence_scorer("neg_log_loss")
    ours = cross_val_score(frame, X, y, cv=GroupKFold(3), scoring=scorer,
                           params={"sequence_ids": ids, "groups": ids})
    plain = cross_val_score(frame, X, y, cv=GroupKFold(3), scoring="neg_log_loss",
                            params={"groups": ids})
    np.testing.assert_allclose(ours, plain, rtol=0, atol=1e-12)
    search = GridSearchCV(frame, {"logisticregression__C": [0.1, 1.0]}, cv=GroupKFold(3),
                          scoring=scorer).fit(X, y, sequence_ids=ids, groups=ids)
    assert np.isfinite(search.cv_results_["mean_test_score"]).all()
