"""Offline methods (they see the whole test sequence) are reported beside each other and the
causal reference, never among the causal methods; the field decides, not the name."""

import numpy as np
import pytest
import sklearn
from sklearn.tree import DecisionTreeClassifier

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.benchmark import (Method, SmoothedClassifier, make_methods, markdown_summary,
                                  offline_table, run_benchmark)
from skautomata.benchmark._report import inputs_table
from skautomata.datasets import make_quantisation_demo


@pytest.fixture(scope="module")
def data():
    X, y = make_quantisation_demo(300, random_state=3)
    return X, y, np.repeat(np.arange(5), 60)


def test_smoothed_classifier_is_the_automatons_smoother(data):
    X, y, ids = data
    with sklearn.config_context(enable_metadata_routing=True):
        sac = StochasticAutomatonClassifier().set_fit_request(sequence_ids=True)
        pipe = sklearn.pipeline.make_pipeline(OptimisedQuantiser(), sac)
        model = SmoothedClassifier(pipe).fit(X[:240], y[:240], sequence_ids=ids[:240])
        fitted = sklearn.base.clone(pipe).fit(X[:240], y[:240], sequence_ids=ids[:240])
    expected = fitted[-1].predict_proba_smoothed(fitted[0].transform(X[240:]),
                                                 sequence_ids=ids[240:])
    np.testing.assert_allclose(model.predict_proba(X[240:], sequence_ids=ids[240:]), expected)
    assert (model.predict(X[240:], ids[240:]) == model.classes_[expected.argmax(axis=1)]).all()


def test_offline_methods_in_their_own_table(data):
    X, y, ids = data
    # an offline method with a causal-looking name, and a causal one: the fields decide
    looks_causal = Method("automaton_filter", DecisionTreeClassifier(max_depth=3,
                                                                     random_state=0),
                          offline=True)
    methods = make_methods(["automaton", "automaton_smoother", "adaboost"]) + [looks_causal]
    res = run_benchmark(X, y, ids, methods=methods, n_repeats=1, verbose=False)
    table = offline_table(res)
    assert set(table["method"]) == {"automaton_smoother", "automaton_filter"}
    assert set(table["reference"]) == {"automaton"}
    ok = res.folds[res.folds["error"] == ""]
    for _, r in table.iterrows():
        acc = ok[ok["protocol"] == r["protocol"]].pivot_table(
            index=["repeat", "fold"], columns="method", values="accuracy")
        assert r["gain_mean"] == pytest.approx((acc[r["method"]] - acc["automaton"]).mean())
    text = markdown_summary(res)
    for protocol in ("paper", "sequence"):
        section = text.split(f"## Protocol `{protocol}`")[1].split("## ")[0]
        causal, offline = section.split("Offline methods")
        for m in ("automaton_smoother", "automaton_filter"):
            assert f"| {m} |" not in causal and f"| {m} |" in offline
        assert "| adaboost |" in causal and "| adaboost |" not in offline
    significance = text.split("## Significance")[1].split("## ")[0]
    assert "automaton_smoother" not in significance and "adaboost" in significance
    assert "### Offline methods" in text
    lines = "\n".join(inputs_table(res))
    assert "| automaton_filter | — | — | the whole test sequence (offline: looks ahead) |" \
        in lines


def test_no_offline_table_without_offline_methods(data):
    X, y, ids = data
    res = run_benchmark(X, y, ids, methods=["adaboost"], protocol="paper", n_repeats=1,
                        verbose=False)
    assert not len(offline_table(res))
    assert "Offline methods" not in markdown_summary(res)
