"""How the diagnosis tools talk to a model: only through its public API.

A *model* is a fitted :class:`~skautomata.StochasticAutomatonClassifier` or a
fitted :class:`~sklearn.pipeline.Pipeline` whose last step is one (e.g. the
user guide's quantiser + automaton). The helpers below run its ``filter()`` on raw
rows, fit clones of it on whole sequences, and collect out-of-fold results.

A sequence is the set of rows sharing one ``sequence_ids`` value, in row order,
as everywhere in the package: its rows need not be contiguous. Whatever walks
a sequence in time (runs, windows, delays, a plan) takes the rows in
:func:`sequence_rows` order.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import clone
from sklearn.utils import Bunch

from skautomata._sequences import fit_with_sequences, sequence_layout
from skautomata._sklearn_compat import safe_indexing

from ._validation import check_1d, check_int, check_sequence_ids, n_samples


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
    """``filter()`` of a fitted model's automaton on raw rows X.

    Parameters
    ----------
    model : automaton or Pipeline
        A fitted :class:`~skautomata.StochasticAutomatonClassifier` or a
        fitted Pipeline ending in one; the steps before the automaton
        transform X first.
    X : array-like or DataFrame of shape (n_samples, n_features)
        Rows in the model's input format.
    sequence_ids : array-like of shape (n_samples,), default=None
        Sequence of each row (one id per row of X, none missing); ``None``:
        one sequence in row order.

    Returns
    -------
    result : Bunch
        The automaton's ``filter()`` result: ``proba``, ``confidence``,
        ``state``, ``log_likelihood``, ``recovered``, ``mode``.

    Examples
    --------
    >>> from sklearn.pipeline import make_pipeline
    >>> from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.diagnosis import fit_on_sequences, run_filter
    >>> X, y = make_quantisation_demo(600, random_state=0)
    >>> model = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier(output_weight=1))
    >>> model = fit_on_sequences(model, X, y, sequence_ids=[0] * 300 + [1] * 300)
    >>> run_filter(model, X[:5]).proba.shape
    (5, 3)
    """
    transform, automaton = split_model(model)
    ids = check_sequence_ids(sequence_ids, n_samples(X))
    kwargs = {} if ids is None else {"sequence_ids": ids}
    return automaton.filter(transform(X), **kwargs)


def fit_on_sequences(model, X, y, sequence_ids=None):
    """Fit a model (automaton or Pipeline ending in one) on labelled sequences.

    The ids go to the automaton's ``fit``, through a Pipeline by metadata
    routing when it is on, else as its ``<step>__sequence_ids`` parameter.

    Parameters
    ----------
    model : automaton or Pipeline
        Fitted in place.
    X : array-like or DataFrame of shape (n_samples, n_features)
    y : array-like of shape (n_samples,)
        One label per row of X.
    sequence_ids : array-like of shape (n_samples,), default=None
        Sequence of each row (one id per row of X); ``None``: one sequence in
        row order.

    Returns
    -------
    model
        The fitted ``model``.

    Raises
    ------
    ValueError
        If ``y`` or ``sequence_ids`` does not have one entry per row of X.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.diagnosis import fit_on_sequences
    >>> X, y = np.array([[0], [0], [1], [1]]), np.array([0, 0, 1, 1])
    >>> fit_on_sequences(StochasticAutomatonClassifier(), X, y, [0, 0, 1, 1]).classes_.tolist()
    [0, 1]
    """
    n = n_samples(X)
    y = check_1d("y", y, n, "X")
    ids = check_sequence_ids(sequence_ids, n)
    return fit_with_sequences(model, X, y, ids)


def split_by_sequence(sequence_ids, cv=None):
    """Train and test rows that keep every sequence whole: ``cv=None`` holds one out at a time.

    Sequences are taken in sorted order of their ids and dealt into ``cv``
    consecutive groups (:func:`numpy.array_split`); each group is the test
    set once.

    Parameters
    ----------
    sequence_ids : array-like of shape (n_samples,)
        Sequence of each row, none missing; at least two sequences.
    cv : int, default=None
        Number of folds, an integer from 2 to the number of sequences;
        ``None``: one fold per sequence.

    Yields
    ------
    train_rows, test_rows : ndarray of int
        Row indices (increasing).

    Raises
    ------
    ValueError
        If there are fewer than two sequences or ``cv`` is out of range.
    TypeError
        If ``cv`` is not an integer.

    Examples
    --------
    >>> from skautomata.diagnosis import split_by_sequence
    >>> [test.tolist() for _, test in split_by_sequence(["a", "b", "a", "c"], cv=2)]
    [[0, 1, 2], [3]]
    """
    ids = check_1d("sequence_ids", sequence_ids)
    ids = check_sequence_ids(ids, ids.size)
    labels = np.unique(ids)
    if labels.size < 2:
        raise ValueError("out-of-fold results need at least two sequences in sequence_ids, "
                         f"got {labels.size}")
    n_folds = labels.size if cv is None else check_int("cv", cv, min_val=2, max_val=labels.size)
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
        One label per row of X.
    sequence_ids : array-like of shape (n_samples,)
        One id per row of X, none missing; at least two sequences.
    cv : int, default=None
        Number of folds of whole sequences (an integer from 2 to the number
        of sequences); ``None``: leave one sequence out.

    Returns
    -------
    result : Bunch
        ``proba``, ``log_likelihood``, ``recovered`` in the rows of X, ``classes``
        (those of the first fold's model, checked equal in every fold) and
        ``fold`` (the fold of each row).

    Raises
    ------
    ValueError
        If ``y`` or ``sequence_ids`` does not have one entry per row of X,
        there are fewer than two sequences, ``cv`` is out of range, or a fold
        misses a state.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.diagnosis import held_out_filter
    >>> y, ids = np.tile([0, 0, 1, 1], 3), np.repeat([0, 1, 2], 4)
    >>> out = held_out_filter(StochasticAutomatonClassifier(), y[:, None], y, ids)
    >>> out.proba.shape, out.fold.tolist()
    ((12, 2), [0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2])
    """
    n = n_samples(X)
    y = check_1d("y", y, n, "X")
    if sequence_ids is None:
        raise ValueError("held_out_filter needs sequence_ids (one id per row of X)")
    ids = check_sequence_ids(sequence_ids, n)
    proba = loglik = recovered = classes = None
    fold_of = np.full(n, -1)
    for k, (train, test) in enumerate(split_by_sequence(ids, cv)):
        fitted = fit_on_sequences(clone(estimator), safe_indexing(X, train), y[train], ids[train])
        result = run_filter(fitted, safe_indexing(X, test), ids[test])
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


def sequence_rows(sequence_ids, n):
    """Rows sequence after sequence, and where each sequence begins in that order.

    Parameters
    ----------
    sequence_ids : array-like of shape (n,) or None
        Sequence of each row (rows of a sequence need not be contiguous);
        ``None``: one sequence in row order.
    n : int
        Number of rows.

    Returns
    -------
    order : ndarray of int of shape (n,)
        Row indices: the rows of the first sequence (by first appearance) in
        row order, then those of the next, and so on.
    start : ndarray of bool of shape (n,)
        ``start[k]``: row ``order[k]`` is the first row of its sequence.

    Examples
    --------
    >>> order, start = sequence_rows(["a", "b", "a", "b"], 4)
    >>> order.tolist(), start.tolist()
    ([0, 2, 1, 3], [True, False, True, False])
    """
    layout = sequence_layout(sequence_ids, n)
    start = np.zeros(n, dtype=bool)
    first = layout.starts[:-1]
    start[first[first < n]] = True
    return np.asarray(layout.order), start


def in_row_order(order, values):
    """Scatter ``values`` computed on rows taken in ``order`` back to the rows' own order."""
    values = np.asarray(values)
    out = np.empty_like(values)
    out[order] = values
    return out


def rising_edges(flag, sequence_ids=None):
    """Rows where a flag rises within its sequence (a flag on a sequence's first row counts).

    Examples
    --------
    >>> rising_edges([1, 1, 0, 1, 1], sequence_ids=[0, 1, 0, 1, 0]).tolist()
    [0, 1, 4]
    """
    flag = np.asarray(flag, dtype=bool)
    order, start = sequence_rows(sequence_ids, flag.size)
    walked = flag[order]
    before = np.roll(walked, 1)
    before[start] = False
    return np.sort(order[walked & ~before])
