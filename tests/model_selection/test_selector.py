"""SequenceModelSelector: the choice is made out of fold, and the refit is the chosen candidate."""

import numpy as np
import pytest
import sklearn
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold, cross_validate
from sklearn.pipeline import make_pipeline
from sklearn.tree import DecisionTreeClassifier

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata._sequences import fit_with_sequences, held_out_folds
from skautomata.datasets import make_quantisation_demo
from skautomata.metrics import sequence_scorer
from skautomata.model_selection import SequenceModelSelector


@pytest.fixture(scope="module")
def noisy():
    """Three sticky states, one noisy signal, 25 % of the labels flipped at random."""
    rng = np.random.default_rng(5)
    y = np.repeat(rng.integers(0, 3, 80), 15)
    X = rng.normal(y, 0.8)[:, None]
    flip = rng.random(len(y)) < 0.25
    y = np.where(flip, rng.integers(0, 3, len(y)), y)
    return X, y, np.repeat(np.arange(8), 150)


def _quick():
    return {"automaton": make_pipeline(OptimisedQuantiser(),
                                       StochasticAutomatonClassifier(output_weight=0.5)),
            "logistic": LogisticRegression()}


def test_a_candidate_that_memorises_its_training_rows_is_not_chosen(noisy):
    X, y, ids = noisy
    memoriser = DecisionTreeClassifier(random_state=0)       # in-sample log-loss 0
    assert memoriser.fit(X, y).score(X, y) == 1.0
    selector = SequenceModelSelector({"tree": memoriser, "logistic": LogisticRegression()})
    selector.fit(X, y, sequence_ids=ids)
    assert selector.best_name_ == "logistic"
    results = selector.cv_results_
    assert results["rank_test_score"][list(results["candidate"]).index("tree")] == 2


def test_scores_are_the_held_out_log_loss_of_each_fold(noisy):
    X, y, ids = noisy
    selector = SequenceModelSelector(_quick(), cv=3).fit(X, y, sequence_ids=ids)
    folds, pieces = held_out_folds(ids, len(y), 3)
    for c, name in enumerate(selector.cv_results_["candidate"]):
        for f, (train, test) in enumerate(folds):
            model = fit_with_sequences(clone(_quick()[name]), X[train], y[train], pieces[train])
            if name == "automaton":
                proba = model.predict_proba(X[test], sequence_ids=pieces[test])
            else:
                proba = model.predict_proba(X[test])
            expected = np.mean(np.log(proba[np.arange(len(test)), y[test]]))
            assert selector.cv_results_[f"split{f}_test_score"][c] == pytest.approx(
                expected, abs=1e-12)


def test_the_refit_is_the_chosen_candidate_fitted_on_all_rows(noisy):
    X, y, ids = noisy
    selector = SequenceModelSelector(_quick()).fit(X, y, sequence_ids=ids)
    chosen = fit_with_sequences(clone(_quick()[selector.best_name_]), X, y, ids)
    kwargs = {"sequence_ids": ids} if selector.best_name_ == "automaton" else {}
    np.testing.assert_allclose(selector.predict_proba(X, sequence_ids=ids),
                               chosen.predict_proba(X, **kwargs), atol=1e-12)
    assert selector.score(X, y, sequence_ids=ids) == pytest.approx(
        np.mean(chosen.predict(X, **kwargs) == y))


def test_offline_choice_scores_the_smoothed_probabilities(noisy):
    X, y, ids = noisy
    causal = SequenceModelSelector(_quick()).fit(X, y, sequence_ids=ids)
    offline = SequenceModelSelector(_quick(), offline=True).fit(X, y, sequence_ids=ids)
    row = list(causal.cv_results_["candidate"]).index("automaton")
    # the smoother sees the whole sequence: its held-out log-loss is lower
    assert offline.cv_results_["mean_test_score"][row] > causal.cv_results_["mean_test_score"][row]
    other = list(causal.cv_results_["candidate"]).index("logistic")
    assert offline.cv_results_["mean_test_score"][other] == pytest.approx(
        causal.cv_results_["mean_test_score"][other])


def test_default_candidates_with_an_input_column_and_filter():
    X, y = make_quantisation_demo(900, random_state=1)
    moving = (np.arange(900) % 7 > 0).astype(float)
    Xi = np.column_stack([X, moving])
    ids = np.repeat(np.arange(3), 300)
    selector = SequenceModelSelector(input_features=[2], cv=3).fit(Xi, y, sequence_ids=ids)
    assert set(selector.cv_results_["candidate"]) == {
        "paper_joint", "paper_independent", "over_gradient_boosting", "over_logistic"}
    assert np.isfinite(selector.cv_results_["mean_test_score"]).all()
    result = selector.filter(Xi[:50], sequence_ids=ids[:50])
    np.testing.assert_allclose(result.proba, selector.predict_proba(Xi[:50], ids[:50]),
                               atol=1e-12)


def test_the_selector_in_cross_validate_with_a_sequence_scorer(noisy):
    X, y, ids = noisy
    with sklearn.config_context(enable_metadata_routing=True):
        result = cross_validate(SequenceModelSelector(_quick(), cv=2), X, y, cv=GroupKFold(2),
                                scoring=sequence_scorer("neg_log_loss"),
                                params={"sequence_ids": ids, "groups": ids},
                                return_estimator=True)
    assert np.isfinite(result["test_score"]).all()
    assert {est.best_name_ for est in result["estimator"]} <= {"automaton", "logistic"}


def test_bad_input_is_a_clear_error(noisy):
    X, y, ids = noisy
    with pytest.raises(ValueError, match="candidates is empty"):
        SequenceModelSelector({}).fit(X, y, sequence_ids=ids)
    with pytest.raises(ValueError, match="input_features"):
        SequenceModelSelector(input_features=[7]).fit(X, y, sequence_ids=ids)
    with pytest.raises(ValueError, match="rows"):
        SequenceModelSelector(_quick()).fit(X[:10], y, sequence_ids=ids)


def test_a_candidate_that_fails_is_left_out_with_a_warning(noisy):
    X, y, ids = noisy
    broken = StochasticAutomatonClassifier()     # raw floats where it wants levels
    with pytest.warns(UserWarning, match="'broken' was left out"):
        selector = SequenceModelSelector({"broken": broken, "logistic": LogisticRegression()})
        selector.fit(X, y, sequence_ids=ids)
    assert selector.best_name_ == "logistic" and "broken" in selector.errors_
    assert np.isnan(selector.cv_results_["mean_test_score"][0])


def test_n_jobs_changes_nothing_but_the_time(noisy):
    X, y, ids = noisy
    one = SequenceModelSelector(_quick(), cv=3).fit(X, y, sequence_ids=ids)
    two = SequenceModelSelector(_quick(), cv=3, n_jobs=2).fit(X, y, sequence_ids=ids)
    assert one.best_name_ == two.best_name_
    for key in ("mean_test_score", "std_test_score", "mean_test_accuracy", "rank_test_score",
                "split0_test_score", "split2_test_score"):
        np.testing.assert_array_equal(one.cv_results_[key], two.cv_results_[key])
    np.testing.assert_array_equal(one.predict_proba(X, sequence_ids=ids),
                                  two.predict_proba(X, sequence_ids=ids))


def test_a_fold_without_some_state_gets_the_mask_of_the_states_it_has():
    """Default candidates with a transition mask over all states: a training fold that
    lacks a state fits on the mask restricted to the states it has."""
    rng = np.random.default_rng(2)
    y = np.concatenate([np.repeat([0, 1, 0, 1], 60), np.repeat([2, 1, 2, 1], 60)])
    X = rng.normal(y, 0.5)[:, None]
    ids = np.repeat([0, 1], 240)  # the first sequence has no state 2
    mask = np.ones((3, 3), dtype=bool)
    mask[0, 2] = mask[2, 0] = False
    selector = SequenceModelSelector(transition_mask=mask, cv=2)
    selector.fit(X, y, sequence_ids=ids)
    assert not selector.errors_ or all("transition_mask" not in e
                                       for e in selector.errors_.values())
    assert np.isfinite(selector.cv_results_["mean_test_score"]).any()
    np.testing.assert_allclose(selector.predict_proba(X, sequence_ids=ids).sum(axis=1), 1.0)
