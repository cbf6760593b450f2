"""Every frame method can be given the same window features; the report pairs them."""

import numpy as np
import pandas as pd
import pytest
import sklearn
from sklearn.base import clone
from sklearn.ensemble import AdaBoostClassifier, HistGradientBoostingClassifier
from sklearn.tree import DecisionTreeClassifier

from skautomata.benchmark import (WINDOWED_METHODS, WindowFeaturesClassifier, make_methods,
                                  run_benchmark, temporal_pairs, window_table)
from skautomata.cli import main
from skautomata.datasets import make_quantisation_demo
from skautomata.preprocessing import WindowFeatures


@pytest.fixture(autouse=True, scope="module")
def _one_thread():
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield


@pytest.fixture(scope="module")
def demo():
    X, y = make_quantisation_demo(400, random_state=0)
    return X, y, np.repeat(np.arange(4), 100)


def _hgb():
    return HistGradientBoostingClassifier(max_iter=10, random_state=0)


def test_the_wrapper_is_the_classifier_on_the_window_features_of_each_part(demo):
    X, y, ids = demo
    train, test = ids < 2, ids >= 2
    window = WindowFeatures(windows=(3, 9), statistics=("mean", "max"))
    model = WindowFeaturesClassifier(_hgb(), window).fit(X[train], y[train],
                                                         sequence_ids=ids[train])
    # by hand: the features of the training sequences, then of the test sequences alone
    by_hand = _hgb().fit(window.fit_transform(X[train], sequence_ids=ids[train]), y[train])
    expected = by_hand.predict_proba(window.transform(X[test], sequence_ids=ids[test]))
    np.testing.assert_array_equal(model.predict_proba(X[test], sequence_ids=ids[test]),
                                  expected)


def test_no_window_runs_across_a_sequence(demo):
    X, y, ids = demo
    model = WindowFeaturesClassifier(_hgb()).fit(X, y, sequence_ids=ids)
    before = model.predict_proba(X, sequence_ids=ids)
    changed = X.copy()
    changed[ids == 1] = changed[ids == 1][::-1] + 3.0   # another sequence 1
    after = model.predict_proba(changed, sequence_ids=ids)
    np.testing.assert_array_equal(after[ids != 1], before[ids != 1])
    assert not np.allclose(after[ids == 1], before[ids == 1])


def test_a_sequence_model_inside_gets_the_ids_and_a_frame_model_without_routing(demo):
    X, y, ids = demo
    from skautomata import StochasticAutomatonClassifier

    automaton = StochasticAutomatonClassifier(output_model=_hgb(), output_weight=1.0)
    model = WindowFeaturesClassifier(automaton).fit(X, y, sequence_ids=ids)
    Xt = WindowFeatures().fit_transform(X, sequence_ids=ids)
    by_hand = clone(automaton).fit(Xt, y, sequence_ids=ids)
    np.testing.assert_allclose(model.predict_proba(X, sequence_ids=ids),
                               by_hand.predict_proba(Xt, sequence_ids=ids), atol=1e-12)
    # AdaBoost does not implement metadata routing: fitted with it off, even when it is on
    # (the means of 1 to 5 rows are never NaN)
    ada = WindowFeaturesClassifier(AdaBoostClassifier(DecisionTreeClassifier(max_depth=1),
                                                      n_estimators=5, random_state=0),
                                   WindowFeatures(windows=5, statistics="mean"))
    with sklearn.config_context(enable_metadata_routing=True):
        proba = ada.fit(np.nan_to_num(X), y, sequence_ids=ids).predict_proba(
            np.nan_to_num(X), sequence_ids=ids)
    assert proba.shape == (len(y), len(np.unique(y)))


def test_every_frame_method_gets_its_windowed_version_beside_it():
    names = ["automaton", "svm_rbf", "adaboost", "hgb", "hgb_over_time", "ghmm"]
    methods = make_methods(names, window_features=True, quick=True)
    assert [m.name for m in methods] == [
        "automaton", "svm_rbf", "svm_rbf_windows", "adaboost", "adaboost_windows", "hgb",
        "hgb_windows", "hgb_over_time", "hgb_over_time_windows", "ghmm"]
    info = {m.name: m for m in methods}
    # the same estimator inside, only fed the window features (whose first rows are NaN:
    # the one built for data with NaN)
    with_nan = {m.name: m for m in make_methods(names, has_nan=True, quick=True)}
    for name in ("svm_rbf", "adaboost", "hgb", "hgb_over_time"):
        windowed = info[f"{name}_windows"]
        assert windowed.window_of == name and windowed.sequence
        assert windowed.uses_input == info[name].uses_input
        assert repr(windowed.estimator.estimator) == repr(with_nan[name].estimator)
    # the window statistics of the first rows are NaN: the SVM and AdaBoost get the imputer
    assert "indicator" not in str(info["adaboost"].estimator)
    assert "add_indicator=True" in str(info["adaboost_windows"].estimator)
    assert ("hgb_windows", "hgb_windows", "hgb_over_time_windows") in temporal_pairs(methods)
    assert set(WINDOWED_METHODS) >= {"svm_linear", "hgb", "adaboost_over_time"}
    # a windowed method by name, without the option
    assert [m.name for m in make_methods(["svm_linear_windows"], quick=True)] == [
        "svm_linear_windows"]


def test_window_table_pairs_on_the_same_folds(demo):
    X, y, ids = demo
    res = run_benchmark(X, y, ids, methods=["adaboost", "hgb"], window_features=True,
                        quick=True, n_repeats=1, protocol="sequence", verbose=False)
    assert (res.folds["error"] == "").all(), res.folds["error"].unique()
    table = window_table(res)
    assert table[["method", "windowed"]].values.tolist() == [["adaboost", "adaboost_windows"],
                                                             ["hgb", "hgb_windows"]]
    acc = res.folds.pivot_table(index="fold", columns="method", values="accuracy")
    for _, r in table.iterrows():
        np.testing.assert_allclose(r["acc_windows_mean"], acc[r["windowed"]].mean())
        np.testing.assert_allclose(r["gain_mean"],
                                   (acc[r["windowed"]] - acc[r["method"]]).mean())
    assert res.meta["window_features"] is True


def test_quick_command_run_shows_them_beside_the_plain_ones(tmp_path):
    frame = make_quantisation_demo(400, random_state=1, return_X_y=False, as_frame=True).frame
    frame["tour"] = np.repeat(["a", "b", "c", "d"], 100)
    csv = tmp_path / "table.csv"
    frame.to_csv(csv, index=False)
    out = tmp_path / "report"
    assert main(["benchmark", "--data", str(csv), "--target", "state", "--sequence", "tour",
                 "--quick", "--repeats", "1", "--n-jobs", "1", "--no-scaling", "--quiet",
                 "--protocol", "sequence", "--methods", "hgb,hgb_over_time",
                 "--window-features", "--out", str(out)]) == 0
    folds = pd.read_csv(out / "results.csv")
    assert set(folds["method"]) == {"hgb", "hgb_windows", "hgb_over_time",
                                    "hgb_over_time_windows"}
    assert folds["error"].isna().all()
    text = (out / "summary.md").read_text()
    mean = folds.groupby("method")["accuracy"].mean()
    row = next(line for line in text.splitlines() if line.startswith("| hgb | ")
               and "hgb_windows" in line)
    assert f"{mean['hgb']:.3f}" in row and f"{mean['hgb_windows']:.3f}" in row
    assert "Window features (`sequence` protocol)" in text
    assert "| hgb_windows | hgb_windows |" in text     # the automaton over window features
