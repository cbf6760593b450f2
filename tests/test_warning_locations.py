"""A warning names the caller's line, not a line of the library, however deep it is raised,
and reaches the caller's filters from a worker process as from its own."""

import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer, StandardScaler

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata._warnings import run_in_processes
from skautomata.automaton import UnseenSymbolWarning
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


def _selector_over_folds(X, y, ids, n_jobs):
    """Behind a step of its own the candidate is fitted fold by fold, on the selector's
    workers; each fit stops its logistic regression early."""
    model = make_pipeline(StandardScaler(), StochasticAutomatonClassifier(
        output_model=LogisticRegression(max_iter=1)))
    SequenceModelSelector({"early": model}, n_jobs=n_jobs).fit(X, y, sequence_ids=ids)


def _automaton_refits(X, y, ids, n_jobs):
    """The automaton's own "auto" choices refit its classifier on every fold."""
    StochasticAutomatonClassifier(output_model=LogisticRegression(max_iter=1),
                                  n_jobs=n_jobs).fit(X, y, sequence_ids=ids)


def _unseen_on_held_out_folds(X, y, ids, n_jobs):
    """Levels of four columns drawn at random: most of a held-out fold's tuples were never
    seen in its training part, which the library itself warns about."""
    levels = np.random.default_rng(1).integers(0, 8, (len(y), 4))
    model = make_pipeline(FunctionTransformer(), StochasticAutomatonClassifier(output_weight=1.0))
    SequenceModelSelector({"unseen": model}, n_jobs=n_jobs).fit(levels, y, sequence_ids=ids)


def _caught(call, *args):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        call(*args)
    return caught


def _where(caught):
    return sorted((w.category.__name__, str(w.message), w.filename, w.lineno) for w in caught)


@pytest.mark.parametrize("call, category", [(_selector_over_folds, ConvergenceWarning),
                                            (_automaton_refits, ConvergenceWarning),
                                            (_unseen_on_held_out_folds, UnseenSymbolWarning)])
def test_warnings_of_worker_processes_reach_the_caller_as_on_one_core(data, call, category):
    one_core = _caught(call, *data, 1)
    two_cores = _caught(call, *data, 2)
    assert any(w.category is category for w in one_core)
    # the same warnings at the same lines: scikit-learn's at its own, the library's at ours
    assert _where(two_cores) == _where(one_core)
    assert all(w.filename == __file__ for w in two_cores if w.category is UnseenSymbolWarning)


def test_the_callers_filters_decide_for_warnings_raised_on_workers(data):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.simplefilter("ignore", ConvergenceWarning)
        _automaton_refits(*data, 2)
    assert not [w for w in caught if w.category is ConvergenceWarning]


def test_processes_return_in_order_and_send_back_every_warning():
    class Local(UserWarning):
        """Defined here: it cannot be sent between processes."""

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = run_in_processes(divmod, [(7, 2), (9, 4)], n_jobs=2)
        run_in_processes(warnings.warn, [("first", RuntimeWarning), ("second", Local)],
                         n_jobs=2)
    assert out == [(3, 1), (2, 1)]
    assert [(w.category, str(w.message)) for w in caught] == \
        [(RuntimeWarning, "first"), (UserWarning, "second")]
    assert all(w.filename == __file__ for w in caught)
