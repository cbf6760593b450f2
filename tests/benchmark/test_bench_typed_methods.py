"""No behaviour depends on a method's name: scheduling, pairs and the report read typed fields."""

import dataclasses

import numpy as np
import pandas as pd
import pytest
from sklearn.tree import DecisionTreeClassifier

from skautomata.benchmark import (BenchmarkResult, Method, make_methods, markdown_summary,
                                  run_benchmark, temporal_pairs)
from skautomata.benchmark._report import inputs_table, temporal_table
from skautomata.datasets import make_quantisation_demo

pytest.importorskip("skautomata.automaton")

BUILT_IN = ["automaton", "automaton_per_frame", "hgb", "hgb_over_time"]


@pytest.fixture(scope="module")
def data():
    X, y = make_quantisation_demo(240, random_state=2)
    X = X.copy()
    X[::7, 1] = np.nan  # every method says how it reads NaN
    return X, y, np.repeat(np.arange(4), 60)


def _renamed(methods):
    """The same methods under other names, pairs following the new names."""
    new = {m.name: f"method_{k}" for k, m in enumerate(methods)}
    return [dataclasses.replace(m, name=new[m.name],
                                pair_of=None if m.pair_of is None else new[m.pair_of])
            for m in methods], new


def _run(data, methods):
    X, y, ids = data
    return run_benchmark(X, y, ids, methods=methods, protocol="paper", n_repeats=1, quick=True,
                         verbose=False)


def test_renamed_methods_score_and_report_alike(data):
    methods = make_methods(BUILT_IN, has_nan=True, quick=True)
    renamed, new = _renamed(methods)
    a, b = _run(data, methods), _run(data, renamed)
    stable = ["accuracy", "log_loss", "ece", "brier", "n_test"]
    pd.testing.assert_frame_equal(a.folds[stable], b.folds[stable])
    assert list(b.folds["method"]) == [new[m] for m in a.folds["method"]]
    ta, tb = temporal_table(a), temporal_table(b)
    assert len(ta) == 2
    for col in ("method", "per_frame", "over_time"):
        assert list(tb[col]) == [new[m] for m in ta[col]]
    pd.testing.assert_frame_equal(ta.drop(columns=["method", "per_frame", "over_time"]),
                                  tb.drop(columns=["method", "per_frame", "over_time"]))
    lines_a, lines_b = inputs_table(a), inputs_table(b)
    for la, lb, m in zip(lines_a[2:], lines_b[2:], a.methods):
        assert la.replace(f"| {m} |", f"| {new[m]} |") == lb
    assert a.significance()["method"].map(new).tolist() == b.significance()["method"].tolist()


def test_names_that_look_built_in_decide_nothing(data):
    impostor = Method("svm_rbf_over_time", DecisionTreeClassifier(max_depth=2, random_state=0),
                      description="a shallow tree")
    reference = Method("my_reference", DecisionTreeClassifier(max_depth=4, random_state=0),
                       reference=True, over_time=True, pair_of="svm_rbf_over_time")
    assert temporal_pairs([impostor]) == []
    res = _run(data, [impostor, reference])
    table = "\n".join(inputs_table(res))
    assert "| svm_rbf_over_time | as the estimator does | — | each row on its own |" in table
    assert "| my_reference | as the estimator does | — | over the test sequence" in table
    assert res.reference() == "my_reference"
    assert res.significance()["reference"].unique().tolist() == ["my_reference"]
    assert temporal_table(res)[["per_frame", "over_time"]].values.tolist() == \
        [["svm_rbf_over_time", "my_reference"]]


def test_paper_findings_only_on_data_marked_as_the_orchard(data):
    res = _run(data, make_methods(["automaton", "svm_linear", "adaboost"], quick=True))
    assert "### The paper's findings" not in markdown_summary(res)
    orchard = BenchmarkResult(res.folds, res.labels, res.methods, {**res.meta, "orchard": True})
    text = markdown_summary(orchard)
    assert "### The paper's findings" in text and "**reproduced**" in text


def test_longest_tasks_start_first(data, monkeypatch):
    from skautomata.benchmark import _runner

    order = []
    real = _runner._run_one

    def recording(method, *args, **kwargs):
        order.append(method.name)
        return real(method, *args, **kwargs)

    monkeypatch.setattr(_runner, "_run_one", recording)
    slow = Method("quick_name", DecisionTreeClassifier(random_state=0), cost_rank=0)
    fast = Method("slow_name", DecisionTreeClassifier(random_state=0), cost_rank=3)
    _run(data, [fast, slow])
    assert order == ["quick_name", "quick_name", "slow_name", "slow_name"]
