"""Sequence folds and fitting with ids: one implementation for the selector, diagnosis, "auto"."""

import numpy as np
import pytest
import sklearn
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata._sequences import (fit_with_sequences, held_out_folds, predict_with_sequences,
                                   takes_sequence_ids)
from skautomata.datasets import make_quantisation_demo
from skautomata.preprocessing import WindowFeatures


def test_held_out_folds_keep_interleaved_sequences_whole():
    ids = np.tile(np.arange(6), 50)                       # six interleaved sequences
    folds, pieces = held_out_folds(ids, len(ids), 3)
    assert len(folds) == 3
    seen = np.zeros(len(ids), dtype=int)
    for train, test in folds:
        assert not set(ids[train]) & set(ids[test])
        seen[test] += 1
    assert np.all(seen == 1)
    np.testing.assert_array_equal(pieces, ids)           # whole sequences: the pieces are them


def test_one_sequence_is_cut_into_contiguous_pieces():
    folds, pieces = held_out_folds(None, 90, 3)
    assert [test.tolist() for _, test in folds] == [list(range(0, 30)), list(range(30, 60)),
                                                    list(range(60, 90))]
    assert len(np.unique(pieces)) == 3


@pytest.mark.parametrize("routing", [False, True])
def test_fit_and_predict_with_ids_in_either_routing_mode(routing):
    X, y = make_quantisation_demo(600, random_state=0)
    ids = np.tile(np.arange(4), 150)
    pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier(output_weight=1.0))
    reference = make_pipeline(OptimisedQuantiser(),
                              StochasticAutomatonClassifier(output_weight=1.0))
    reference.fit(X, y, stochasticautomatonclassifier__sequence_ids=ids)
    expected = reference[-1].predict_proba(reference[0].transform(X), sequence_ids=ids)
    with sklearn.config_context(enable_metadata_routing=routing):
        fit_with_sequences(pipe, X, y, ids)
        proba = predict_with_sequences(pipe, "predict_proba", X, ids)
    np.testing.assert_allclose(proba, expected, atol=1e-12)


@pytest.mark.parametrize("nested", [False, True])
@pytest.mark.parametrize("routing", [False, True])
@pytest.mark.parametrize("method", ["predict_proba", "predict_proba_smoothed"])
def test_a_per_sequence_transformer_in_a_pipeline_gets_the_ids_too(routing, method, nested):
    """Window features over interleaved sequences: each window inside its own sequence,
    whether the ids are routed or given step by step."""
    rng = np.random.default_rng(1)
    ids = np.tile(np.arange(3), 200)
    y = (np.arange(600) // 60) % 2
    X = rng.normal(y, 1.0)[:, None]
    features = WindowFeatures(windows=4, statistics="mean")
    expected_features = features.fit_transform(X, sequence_ids=ids)
    automaton = StochasticAutomatonClassifier(output_model=LogisticRegression(),
                                              output_weight=1.0)
    reference = clone(automaton).fit(expected_features, y, sequence_ids=ids)
    expected = getattr(reference, method)(expected_features, sequence_ids=ids)
    pipe = make_pipeline(clone(features), clone(automaton))
    if nested:   # a Pipeline inside a Pipeline: the ids still reach both steps
        pipe = make_pipeline(FunctionTransformer(), pipe)
    with sklearn.config_context(enable_metadata_routing=routing):
        fit_with_sequences(pipe, X, y, ids)
        proba = predict_with_sequences(pipe, method, X, ids)
    np.testing.assert_allclose(proba, expected, atol=1e-12)


def test_a_frame_classifier_takes_no_ids():
    X, y = make_quantisation_demo(300, random_state=0)
    assert not takes_sequence_ids(LogisticRegression())
    model = fit_with_sequences(LogisticRegression(), X, y, np.zeros(300))
    np.testing.assert_allclose(predict_with_sequences(model, "predict_proba", X, np.zeros(300)),
                               model.predict_proba(X))
