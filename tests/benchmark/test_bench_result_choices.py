"""Choices counted from a results table whose ``chosen`` column holds missing values (rows
built without the key), without a pandas warning."""

import warnings
from collections import Counter

import numpy as np
import pandas as pd

from skautomata.benchmark import BenchmarkResult, MethodInfo
from skautomata.benchmark._result import RESULT_COLUMNS, TIME_COLUMNS


def _result(chosen, methods=("selector", "svm_rbf")):
    rows = []
    k = 0
    for protocol in ("paper", "sequence"):
        for repeat in range(2):
            for fold in range(2):
                for m in methods:
                    rows.append(dict(protocol=protocol, repeat=repeat, fold=fold, method=m,
                                     n_train=10, n_test=10, accuracy=0.5, log_loss=0.7,
                                     ece=0.1, brier=0.3, error="", chosen=chosen(m, k),
                                     fit_time=0.01, predict_time=0.001))
                    k += 1
    folds = pd.DataFrame(rows, columns=RESULT_COLUMNS + TIME_COLUMNS)
    return BenchmarkResult(folds=folds, labels=[0, 1],
                           methods={m: MethodInfo(m) for m in methods}, meta={})


def _counts(table):
    return {(r["protocol"], r["method"], r["chosen"]): r["n_folds"]
            for _, r in table.iterrows()}


def test_missing_choices_are_no_choice_and_raise_no_warning():
    names = ["levels", "logistic", "levels", "levels"]
    res = _result(lambda m, k: names[k // 2 % 4] if m == "selector" else None)
    assert (res.folds["chosen"] == "").sum() == 8        # a missing choice is no choice
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        counts = res.choices()
    expected = Counter((r.protocol, r.method, r.chosen)
                       for r in res.folds.itertuples() if r.chosen)
    assert _counts(counts) == dict(expected)
    assert expected[("paper", "selector", "levels")] == 3
    # the most chosen first within a protocol
    assert counts["chosen"].tolist() == ["levels", "logistic"] * 2


def test_a_column_of_no_choices_at_all_gives_an_empty_table():
    res = _result(lambda m, k: np.nan)
    res.folds["chosen"] = np.nan              # a column of no value at all, set after reading
    assert res.folds["chosen"].dtype == float
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        counts = res.choices()
    assert counts.empty and counts.columns.tolist() == ["protocol", "method", "chosen",
                                                          "n_folds"]


def test_a_table_read_back_from_csv_keeps_its_folds(tmp_path):
    """Empty error cells read as NaN: the folds still succeeded."""
    res = _result(lambda m, k: "levels" if m == "selector" else "")
    res.folds.to_csv(tmp_path / "results.csv", index=False)
    read = pd.read_csv(tmp_path / "results.csv")
    assert read["error"].isna().all()
    again = BenchmarkResult(folds=read, labels=[0, 1], methods=res.methods, meta={})
    pd.testing.assert_frame_equal(again.summary(), res.summary())
    assert _counts(again.choices()) == _counts(res.choices())
