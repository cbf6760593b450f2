"""A warning names the caller's line, not a line of the library, however deep it is raised."""

import warnings

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.model_selection import SequenceModelSelector


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    y = np.repeat(rng.integers(0, 3, 60), 20)
    X = rng.normal(y[:, None], 1.0, (len(y), 2))
    return X, y, np.repeat(np.arange(6), 200)


def _one_class(X, y, ids):
    OptimisedQuantiser().fit(X, np.zeros_like(y))


def _unlabelled_auto(X, y, ids):
    partial = np.where(ids == 0, y, -1)
    make_pipeline(OptimisedQuantiser(unlabelled=-1),
                  StochasticAutomatonClassifier(unlabelled=-1)).fit(
        X, partial, stochasticautomatonclassifier__sequence_ids=ids)


def _undecided_selector(X, y, ids):
    model = StochasticAutomatonClassifier(output_model=LogisticRegression())
    SequenceModelSelector({"a": model, "b": model}, n_jobs=1).fit(X, y, sequence_ids=ids)


def _unseen_symbols(X, y, ids):
    """Both columns the state's level in training; at predict time never the same."""
    model = StochasticAutomatonClassifier(output_weight=1.0).fit(np.c_[y, y], y)
    model.predict_proba(np.c_[y[:30], (y[:30] + 1) % 3])


@pytest.mark.parametrize("call", [_one_class, _unlabelled_auto, _undecided_selector,
                                  _unseen_symbols])
def test_the_warning_names_the_line_that_called_the_library(data, call):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        call(*data)
    ours = [w for w in caught if "skautomata" in type(w.message).__module__ or
            w.category is UserWarning]
    assert ours, [str(w.message) for w in caught]
    for w in ours:
        assert w.filename == __file__, (w.filename, str(w.message)[:80])
