"""An automaton scored from its own cross-fit: the same held-out scores as fitting each fold's
model on the other folds, with no fold's loss in the choice it is scored at."""

import numpy as np
import pandas as pd
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from skautomata import StochasticAutomatonClassifier
from skautomata._sequences import held_out_folds
from skautomata.automaton import OUTPUT_WEIGHT_GRID, ClassifierOutputModel
from skautomata.model_selection import SequenceModelSelector
from skautomata.preprocessing import WindowFeatures


@pytest.fixture(scope="module")
def sticky():
    """Three sticky states seen through two noisy signals, nine sequences."""
    rng = np.random.default_rng(3)
    y = np.repeat(rng.integers(0, 3, 90), 12)
    X = rng.normal(y[:, None] * [1.0, 0.5], 1.0, size=(len(y), 2))
    return X, y, np.repeat(np.arange(9), 120)


def _least(losses):
    """The weight of least loss, near-ties going to the weight nearest 1."""
    near = [g for g, loss in zip(OUTPUT_WEIGHT_GRID, losses) if loss <= losses.min() + 1e-9]
    return min(near, key=lambda g: abs(np.log(g)))


def _log_loss(model, X, y, rows, pieces):
    proba = model.predict_proba(X[rows], sequence_ids=pieces[rows])
    return -np.mean(np.log(np.maximum(proba[np.arange(len(rows)), y[rows]], 1e-15)))


def _fold_losses(X, y, ids, make, weights):
    """Brute force through the public API, over the 3 folds of whole sequences:
    ``table[f, g]``, fold f's held-out log-loss at weight g of the model fitted on the other
    folds; ``nested[k, f, g]``, the same with fold k left out of the training rows too."""
    folds, pieces = held_out_folds(ids, len(y), 3)
    fold = np.empty(len(y), dtype=int)
    for f, (_, test) in enumerate(folds):
        fold[test] = f
    table = np.empty((3, len(weights)))
    nested = np.full((3, 3, len(weights)), np.nan)
    for f in range(3):
        for g, weight in enumerate(weights):
            model = make(weight)
            train = np.flatnonzero(fold != f)
            model.fit(X[train], y[train], sequence_ids=pieces[train])
            table[f, g] = _log_loss(model, X, y, np.flatnonzero(fold == f), pieces)
            for k in set(range(3)) - {f}:
                train = np.flatnonzero((fold != f) & (fold != k))
                model.fit(X[train], y[train], sequence_ids=pieces[train])
                nested[k, f, g] = _log_loss(model, X, y, np.flatnonzero(fold == f), pieces)
    return table, nested


@pytest.mark.parametrize("counted", [True, False], ids=["counted", "refitted"])
def test_each_fold_is_scored_at_the_weight_chosen_without_it(sticky, counted):
    """A nested cross-validation: fold k is scored at the weight the automaton fitted on the
    other folds chooses, on those folds' held-out losses with fold k left out of every
    training part (a counting model sums counts, a classifier is refitted)."""
    X, y, ids = sticky
    if counted:
        X, outputs = np.digitize(X, [-0.5, 0.5, 1.5, 2.5]), "independent"
    else:
        outputs = ClassifierOutputModel(LogisticRegression(), floor=0.01)

    def make(weight):
        return StochasticAutomatonClassifier(output_model=outputs if counted else clone(outputs),
                                             output_weight=weight,
                                             temporal_strength=1.0)

    auto = make("auto").set_params(cv_scores=True).fit(X, y, sequence_ids=ids)
    table, nested = _fold_losses(X, y, ids, make, OUTPUT_WEIGHT_GRID)
    # the weights chosen on all folds are those of least mean loss
    assert auto.output_weight_ == _least(table.mean(axis=0))
    chosen = []
    for k in range(3):
        chosen.append(list(OUTPUT_WEIGHT_GRID).index(_least(np.nanmean(nested[k], axis=0))))
        assert auto.cv_log_loss_[k] == pytest.approx(table[k, chosen[-1]], abs=1e-9)
    # with the counted model, choosing on the other folds' losses of models that saw fold k
    # would choose otherwise for some fold: the test tells the two apart
    if not counted:
        return
    leaky = [list(OUTPUT_WEIGHT_GRID).index(_least(np.delete(table, k, axis=0).mean(axis=0)))
             for k in range(3)]
    assert chosen != leaky


def test_an_estimator_output_model_is_scored_and_refitted_from_one_cross_fit(sticky):
    X, y, ids = sticky
    candidate = StochasticAutomatonClassifier(output_model=LogisticRegression())
    selector = SequenceModelSelector({"over_logistic": candidate,
                                      "refitted": make_pipeline(FunctionTransformer(),
                                                                candidate)}, n_jobs=1)
    selector.fit(X, y, sequence_ids=ids)
    alone = clone(candidate).set_params(cv_scores=True).fit(X, y, sequence_ids=ids)
    scores = [selector.cv_results_[f"split{f}_test_score"][0] for f in range(3)]
    np.testing.assert_allclose(scores, -alone.cv_log_loss_, atol=1e-12)
    # the pipeline with a step of its own is fitted fold by fold, its choices made inside
    # each fold; on these data they are those the other folds choose, so the two ways of
    # scoring give the same held-out log-loss
    for f in range(3):
        assert selector.cv_results_[f"split{f}_test_score"][1] == pytest.approx(scores[f],
                                                                              abs=1e-12)
    if selector.best_name_ == "over_logistic":   # no refit: the scored fit answers
        np.testing.assert_allclose(selector.predict_proba(X, sequence_ids=ids),
                                   alone.predict_proba(X, sequence_ids=ids), atol=1e-12)


def test_behind_window_features_the_cross_fit_is_used_too(sticky):
    X, y, ids = sticky
    candidate = make_pipeline(WindowFeatures(windows=3, statistics="mean"),
                              StochasticAutomatonClassifier(output_model=LogisticRegression()))
    selector = SequenceModelSelector({"windows": candidate}, n_jobs=1).fit(
        X, y, sequence_ids=ids)
    # the ids reach the window features too: no window runs across two sequences
    alone = clone(candidate).set_params(stochasticautomatonclassifier__cv_scores=True)
    alone.fit(X, y, windowfeatures__sequence_ids=ids,
              stochasticautomatonclassifier__sequence_ids=ids)
    np.testing.assert_allclose(selector.cv_results_["mean_test_score"][0],
                               -alone[-1].cv_log_loss_.mean(), atol=1e-12)
    features = alone[0].transform(X, sequence_ids=ids)
    np.testing.assert_allclose(selector.predict_proba(X, sequence_ids=ids),
                               alone[-1].predict_proba(features, sequence_ids=ids), atol=1e-12)


def test_parallel_refits_give_the_same_automaton(sticky):
    X, y, ids = sticky
    one = StochasticAutomatonClassifier(output_model=LogisticRegression(), cv_scores=True).fit(
        X, y, sequence_ids=ids)
    two = StochasticAutomatonClassifier(output_model=LogisticRegression(), cv_scores=True,
                                        n_jobs=2).fit(X, y, sequence_ids=ids)
    np.testing.assert_array_equal(one.cv_log_loss_, two.cv_log_loss_)
    np.testing.assert_array_equal(one.predict_proba(X, sequence_ids=ids),
                                  two.predict_proba(X, sequence_ids=ids))


def test_window_features_add_a_candidate_that_reads_the_recent_past():
    """Two states with the same marginal N(0, 1): white noise, or a slow AR(1) drift. One
    frame cannot tell them; the spread and change over a few rows can."""
    rng = np.random.default_rng(0)
    y = np.repeat(rng.integers(0, 2, 60), 25)
    x = np.empty(len(y))
    x[0] = rng.normal()
    for t in range(1, len(y)):
        x[t] = 0.95 * x[t - 1] + np.sqrt(1 - 0.95 ** 2) * rng.normal() if y[t] else rng.normal()
    X = pd.DataFrame({"signal": x, "moving": rng.integers(0, 2, len(y))})
    ids = np.repeat(np.arange(6), 250)
    selector = SequenceModelSelector(input_features=["moving"], n_jobs=1,
                                     window_features=WindowFeatures(windows=(5,),
                                                                    statistics=("std", "diff")))
    selector.fit(X, y, sequence_ids=ids)
    names = list(selector.cv_results_["candidate"])
    score = dict(zip(names, selector.cv_results_["mean_test_score"]))
    assert score["over_gradient_boosting_windows"] > score["over_gradient_boosting"] + 0.1
    assert selector.best_name_ == "over_gradient_boosting_windows"
    windowed = selector.best_estimator_[-1]
    assert windowed.input_columns_.tolist() == [1]     # "moving", found by its name


def test_auto_n_jobs_runs_in_parallel_only_on_large_tables(sticky, monkeypatch):
    from skautomata.model_selection import _selector

    X, y, ids = sticky
    small = SequenceModelSelector()._candidates(X)
    assert small["over_gradient_boosting"].n_jobs is None           # one process
    monkeypatch.setattr(_selector, "PARALLEL_FROM_ROWS", len(y))
    large = SequenceModelSelector()._candidates(X)
    assert large["over_gradient_boosting"].n_jobs == -1             # every core
    assert SequenceModelSelector(n_jobs=None)._candidates(X)[
        "over_gradient_boosting"].n_jobs is None


def test_with_two_folds_each_candidate_is_fitted_fold_by_fold(sticky):
    """Two folds leave no inner fold once both are out: the automaton publishes no nested
    scores, and the selector fits it on each fold's training rows, as any other candidate."""
    X, y, ids = sticky
    candidate = StochasticAutomatonClassifier(output_model=LogisticRegression(), cv=2)
    alone = clone(candidate).set_params(cv_scores=True).fit(X, y, sequence_ids=ids)
    assert np.isnan(alone.cv_log_loss_).all() and alone.cv_log_loss_.shape == (2,)
    selector = SequenceModelSelector({"shared": candidate,
                                      "refitted": make_pipeline(FunctionTransformer(),
                                                                candidate)}, cv=2, n_jobs=1)
    with pytest.warns(UserWarning):   # the two cannot be told apart
        selector.fit(X, y, sequence_ids=ids)
    for f in range(2):
        shared, refitted = selector.cv_results_[f"split{f}_test_score"]
        assert np.isfinite(shared) and shared == pytest.approx(refitted, abs=1e-12)


class _RecordedLogistic(ClassifierMixin, BaseEstimator):
    """A logistic regression that records the rows of every fit, by its tag."""

    fits: list = []

    def __init__(self, tag=""):
        self.tag = tag

    def fit(self, X, y):
        _RecordedLogistic.fits.append((self.tag, len(X)))
        self.model_ = LogisticRegression().fit(X, y)
        self.classes_ = self.model_.classes_
        return self

    def predict_proba(self, X):
        return self.model_.predict_proba(X)


@pytest.mark.parametrize("windows", [False, True], ids=["alone", "behind_windows"])
def test_only_the_chosen_automaton_refits_its_classifier_on_all_rows(sticky, windows):
    """Both candidates are scored from their cross-fits (3 fold fits, 3 fits with a pair of
    folds left out); the final fit on all rows is made for the chosen one only, and it is the
    model that ``fit`` makes (behind window features: the Pipeline's)."""
    X, y, ids = sticky
    _RecordedLogistic.fits.clear()

    def make(tag):
        automaton = StochasticAutomatonClassifier(output_model=_RecordedLogistic(tag))
        return make_pipeline(WindowFeatures(windows=3, statistics="mean"), automaton) \
            if windows else automaton
    candidates = {tag: make(tag) for tag in ("first", "second")}
    selector = SequenceModelSelector(candidates, n_jobs=1)
    with pytest.warns(UserWarning):   # the same model twice: the folds cannot tell
        selector.fit(X, y, sequence_ids=ids)
    assert selector.best_name_ == "first"   # the reference, not clearly beaten
    rows = {tag: [n for t, n in _RecordedLogistic.fits if t == tag] for tag in candidates}
    assert len(rows["second"]) == 6 and len(y) not in rows["second"]
    assert len(rows["first"]) == 7 and rows["first"].count(len(y)) == 1
    np.testing.assert_array_equal(selector.cv_results_["split0_test_score"][0],
                                  selector.cv_results_["split0_test_score"][1])
    alone = clone(candidates["first"])
    if windows:
        alone.fit(X, y, windowfeatures__sequence_ids=ids,
                  stochasticautomatonclassifier__sequence_ids=ids)
    else:
        alone.fit(X, y, sequence_ids=ids)
    proba = selector.predict_proba(X, sequence_ids=ids)
    if windows:
        features = alone[0].transform(X, sequence_ids=ids)
        np.testing.assert_array_equal(proba, alone[-1].predict_proba(features, sequence_ids=ids))
    else:
        np.testing.assert_array_equal(proba, alone.predict_proba(X, sequence_ids=ids))
    last = selector.best_estimator_[-1] if windows else selector.best_estimator_
    assert last.output_weight_ == (alone[-1] if windows else alone).output_weight_


class _FailsOnAllRows(_RecordedLogistic):
    """Fits any part of the rows, but not all of them (``tag``: their number)."""

    def fit(self, X, y):
        if len(X) == int(self.tag):
            raise ValueError("not on all rows")
        return super().fit(X, y)


def test_a_selector_whose_refit_fails_keeps_its_previous_fit(sticky):
    """The chosen automaton is scored from its cross-fit, then fails to refit on all rows:
    the error reaches the caller and the selector fitted before is unchanged."""
    X, y, ids = sticky
    selector = SequenceModelSelector(n_jobs=1).fit(X, y, sequence_ids=ids)
    before, attributes = selector.predict_proba(X, sequence_ids=ids), dict(vars(selector))
    failing = StochasticAutomatonClassifier(output_model=_FailsOnAllRows(str(len(y))))
    selector.set_params(candidates={"failing": failing})
    with pytest.raises(ValueError, match="not on all rows"):
        selector.fit(X, y, sequence_ids=ids)
    selector.set_params(candidates=None)
    with pytest.raises(ValueError, match="reference"):
        selector.set_params(reference="nowhere").fit(X, y, sequence_ids=ids)
    assert vars(selector).keys() == attributes.keys()
    assert all(vars(selector)[k] is v for k, v in attributes.items()
               if k not in ("candidates", "reference"))
    np.testing.assert_array_equal(selector.predict_proba(X, sequence_ids=ids), before)
