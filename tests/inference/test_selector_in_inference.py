"""A fitted model selector goes to the model file and the observer as the model it chose."""

import numpy as np
import pandas as pd
import pytest
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import make_quantisation_demo
from skautomata.inference import RecursiveObserver, load_model, replay_log, save_model
from skautomata.model_selection import SequenceModelSelector


@pytest.fixture(scope="module")
def selected():
    X, y = make_quantisation_demo(900, random_state=0)
    ids = np.repeat(np.arange(6), 150)
    candidates = {"joint": make_pipeline(OptimisedQuantiser(),
                                         StochasticAutomatonClassifier(output_weight=1.0)),
                  "independent": make_pipeline(
                      OptimisedQuantiser(),
                      StochasticAutomatonClassifier(output_model="independent",
                                                    output_weight=1.0))}
    selector = SequenceModelSelector(candidates).fit(X, y, sequence_ids=ids)
    return selector, X


def _online(observer, rows):
    return np.array([observer.update(row).copy() for row in rows])


def test_the_observer_of_a_selector_is_that_of_its_chosen_model(selected):
    selector, X = selected
    expected = selector.best_estimator_.predict_proba(X[:50])
    observer = RecursiveObserver(selector)
    assert observer.model is selector.best_estimator_
    np.testing.assert_allclose(_online(observer, X[:50]), expected, atol=1e-12)
    table = replay_log(selector, pd.DataFrame(X[:50]))
    np.testing.assert_allclose(table.filter(regex="^p_").to_numpy(), expected, atol=1e-12)


def test_a_selector_saves_its_chosen_model(selected, tmp_path):
    selector, X = selected
    path = save_model(selector, tmp_path / "chosen.npz")
    np.testing.assert_allclose(_online(load_model(path), X[:50]),
                               selector.best_estimator_.predict_proba(X[:50]), atol=1e-12)


def test_an_unfitted_selector_is_refused(tmp_path):
    with pytest.raises(TypeError, match="SequenceModelSelector"):
        RecursiveObserver(SequenceModelSelector())
    with pytest.raises(ValueError, match="fitted"):
        save_model(SequenceModelSelector(), tmp_path / "x.npz")
