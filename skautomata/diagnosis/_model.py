"""How the diagnosis tools talk to a model: only through its public API.

A *model* is a fitted :class:`~skautomata.StochasticAutomatonClassifier` or a
fitted :class:`~sklearn.pipeline.Pipeline` whose last step is one (e.g. the
README's quantiser + automaton). The helpers below run its ``filter()`` on raw
rows, fit clones of it on whole sequences, and collect out-of-fold results.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import clone
from sklearn.utils import Bunch, _safe_indexing


def split_model(model):
    """``(transform, automaton)`` of a fitted automaton or of a Pipeline ending in one.

    ``transform(X)`` applies every step before the automaton (identity for a
    bare automaton).
    """
    steps = getattr(model, "steps", None)
    automaton = model[-1] if steps else model
    if not hasattr(automaton, "filter"):
        raise TypeError("the model must be a StochasticAutomatonClassifier or a Pipeline "
                        f"ending in one, got {type(automaton).__name__} as the last step")
    if steps and len(steps) > 1:
        head = model[:-1]
        return head.transform, automaton
    return (lambda X: X), automaton


def run_filter(model, X, sequence_ids=None):
    """``filter()`` of the model's automaton on raw rows X (a Bunch, see the automaton)."""
    transform, automaton = split_model(model)
    kwargs = {} if sequence_ids is None else {"sequence_ids": np.asarray(sequence_ids)}
    return automaton.filter(transform(X), **kwargs)


def fit_model(model, X, y, sequence_ids=None):
    """Fit ``model`` (automaton or Pipeline) on labelled sequences; returns it."""
    if sequence_ids is None:
        return model.fit(X, y)
    steps = getattr(model, "steps", None)
    key = f"{steps[-1][0]}__sequence_ids" if steps else "sequence_ids"
    return model.fit(X, y, **{key: np.asarray(sequence_ids)})


def sequence_folds(sequence_ids, cv=None):
    """Folds of whole sequences: ``cv=None`` leaves one sequence out at a time.

    Yields ``(train_rows, test_rows)`` index arrays.
    """
    ids = np.asarray(sequence_ids)
    labels = np.unique(ids)
    if labels.size < 2:
        raise ValueError("out-of-fold results need at least two sequences, got "
                         f"{labels.size}")
    n_folds = labels.size if cv is None else int(cv)
    if not 2 <= n_folds <= labels.size:
        raise ValueError(f"cv must be between 2 and the number of sequences ({labels.size}), "
                         f"got {cv}")
    for part in np.array_split(labels, n_folds):
        test = np.isin(ids, part)
        yield np.flatnonzero(~test), np.flatnonzero(test)


def held_out_filter(estimator, X, y, sequence_ids, cv=None):
    """``filter()`` results of each sequence from a clone fitted on the other sequences.

    Parameters
    ----------
    estimator : automaton or Pipeline
        Unfitted or fitted; clones are fitted, ``estimator`` is left alone.
    X : array-like or DataFrame of shape (n_samples, n_features)
    y : array-like of shape (n_samples,)
    sequence_ids : array-like of shape (n_samples,)
    cv : int, default=None
        Number of folds of whole sequences; ``None``: leave one sequence out.

    Returns
    -------
    result : Bunch
        ``proba``, ``log_likelihood``, ``recovered`` in the rows of X, ``classes``
        (those of the first fold's model, checked equal in every fold) and
        ``fold`` (the fold of each row).
    """
    y = np.asarray(y)
    ids = np.asarray(sequence_ids)
    n = len(y)
    proba = loglik = recovered = classes = None
    fold_of = np.full(n, -1)
    for k, (train, test) in enumerate(sequence_folds(ids, cv)):
        fitted = fit_model(clone(estimator), _safe_indexing(X, train), y[train], ids[train])
        result = run_filter(fitted, _safe_indexing(X, test), ids[test])
        automaton = split_model(fitted)[1]
        if classes is None:
            classes = automaton.classes_
            proba = np.zeros((n, classes.size))
            loglik = np.zeros(n)
            recovered = np.zeros(n, dtype=bool)
        elif not np.array_equal(classes, automaton.classes_):
            raise ValueError("every fold must see every state: fold "
                             f"{k} has states {automaton.classes_.tolist()}, fold 0 has "
                             f"{classes.tolist()}")
        proba[test] = result.proba
        loglik[test] = result.log_likelihood
        recovered[test] = result.recovered
        fold_of[test] = k
    return Bunch(proba=proba, log_likelihood=loglik, recovered=recovered, classes=classes,
                 fold=fold_of)


def sequence_starts(sequence_ids, n):
    """Bool mask of the first row of each sequence run (rows in time order)."""
    start = np.zeros(n, dtype=bool)
    if n:
        start[0] = True
        if sequence_ids is not None:
            ids = np.asarray(sequence_ids)
            start[1:] = ids[1:] != ids[:-1]
    return start
