"""The model selector as a compared method: built from typed fields, its choice per fold
recorded in the results and counted in the report."""

import json

import numpy as np
import pandas as pd
import pytest
import sklearn
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.benchmark import (DEFAULT_METHODS, BenchmarkResult, Method, make_methods,
                                  markdown_summary, run_benchmark, write_report)
from skautomata.benchmark._report import choices_lines, inputs_table
from skautomata.datasets import make_quantisation_demo
from skautomata.model_selection import SequenceModelSelector


@pytest.fixture(scope="module")
def data():
    X, y = make_quantisation_demo(360, random_state=1)
    return X, y, np.repeat(np.arange(6), 60)


def _small_selector():
    """Two cheap candidates: an automaton over levels and a logistic frame classifier."""
    return SequenceModelSelector({"levels": make_pipeline(OptimisedQuantiser(),
                                                          StochasticAutomatonClassifier()),
                                  "logistic": LogisticRegression()}, cv=2)


def test_selector_is_a_default_sequence_method():
    assert "selector" in DEFAULT_METHODS
    (m,) = make_methods(["selector"], n_signals=3)
    assert isinstance(m.estimator, SequenceModelSelector)
    assert m.sequence and m.over_time and not m.offline and not m.uses_input
    assert m.choice_attribute == "best_name_" and m.estimator.input_features is None


def test_selector_gets_the_input_column_and_the_mask_of_the_topology_automaton():
    classes = np.array([1, 2, 3, 4])
    kw = {"classes": classes, "n_signals": 5, "n_inputs": 2, "still_level": 0}
    selector, topology = make_methods(["selector", "automaton_topology"], **kw)
    assert selector.uses_input and selector.input_drives_transitions
    assert selector.estimator.input_features == [5]  # the input is appended after 5 signals
    mask = topology.estimator.named_steps["automaton"].transition_mask
    np.testing.assert_array_equal(selector.estimator.transition_mask, mask)
    assert not mask[0].all()  # standing still forbids changes
    # the scaling study widens the signals: the input column moves after them
    with sklearn.config_context(enable_metadata_routing=True):  # as the scaling study builds
        wide = selector.build(10)
    assert wide.input_features == [10]
    np.testing.assert_array_equal(wide.transition_mask, mask)
    assert wide.cv == selector.estimator.cv


def test_every_built_in_method_can_be_hashed_by_the_runners_memory():
    """joblib.Memory keys every fold by its method: a method (its build included) must pickle."""
    import joblib

    from skautomata.benchmark import BUILTIN_METHODS

    kw = {"classes": np.array([1, 2, 3, 4]), "n_signals": 5, "n_inputs": 2, "still_level": 0}
    with sklearn.config_context(enable_metadata_routing=True):
        methods = make_methods(list(BUILTIN_METHODS), **kw)
    for method in methods:
        assert joblib.hash(method), method.name


def test_choice_per_fold_in_results_and_report(data, tmp_path):
    X, y, ids = data
    chooser = Method("my_choice", _small_selector(), sequence=True, over_time=True,
                     choice_attribute="best_name_", jit=False)
    same_without = Method("no_choice", _small_selector(), sequence=True, over_time=True,
                          jit=False)
    res = run_benchmark(X, y, ids, methods=[chooser, same_without], n_repeats=2,
                        verbose=False)
    folds = res.folds
    mine = folds[folds["method"] == "my_choice"]
    assert set(mine["chosen"]) <= {"levels", "logistic"} and (mine["chosen"] != "").all()
    assert (folds.loc[folds["method"] == "no_choice", "chosen"] == "").all()
    counts = res.choices()
    assert set(counts["method"]) == {"my_choice"}
    for protocol, g in counts.groupby("protocol"):
        assert g["n_folds"].sum() == 4  # 2 repeats x 2 folds
        expected = mine[mine["protocol"] == protocol]["chosen"].value_counts()
        assert dict(zip(g["chosen"], g["n_folds"])) == expected.to_dict()
    paths = write_report(res, tmp_path)
    csv = pd.read_csv(paths["results.csv"], keep_default_na=False)
    assert csv["chosen"].tolist() == folds["chosen"].tolist()
    doc = json.loads(paths["results.json"].read_text())
    assert [r["chosen"] for r in doc["folds"]] == folds["chosen"].tolist()
    assert sum(r["n_folds"] for r in doc["choices"]) == 8
    again = BenchmarkResult.from_json(paths["results.json"])
    assert again.folds["chosen"].tolist() == folds["chosen"].tolist()
    assert again.methods["my_choice"].choice_attribute == "best_name_"
    text = markdown_summary(res)
    for protocol in ("paper", "sequence"):
        lines = choices_lines(res, protocol)
        assert lines and all(line in text for line in lines)
        g = counts[counts["protocol"] == protocol]
        for _, r in g.iterrows():
            assert f"| my_choice | {r['chosen']} | {r['n_folds']} |" in lines


def test_built_in_selector_runs_a_fold(data):
    X, y, ids = data
    res = run_benchmark(X, y, ids, methods=["selector"], protocol="sequence", n_repeats=1,
                        quick=True, verbose=False)
    assert (res.folds["error"] == "").all()
    assert res.folds["chosen"].isin(list(SequenceModelSelector()._candidates(X))).all()
    assert "| selector | — | — | over the test sequence (causal filter) |" in inputs_table(res)


def test_results_without_the_column_read_back(data, tmp_path):
    X, y, ids = data
    res = run_benchmark(X, y, ids, methods=["adaboost"], protocol="paper", n_repeats=1,
                        verbose=False)
    paths = write_report(res, tmp_path)
    doc = json.loads(paths["results.json"].read_text())
    for row in doc["folds"]:
        del row["chosen"]
    paths["results.json"].write_text(json.dumps(doc))
    again = BenchmarkResult.from_json(paths["results.json"])
    assert (again.folds["chosen"] == "").all() and not len(again.choices())
