"""Sequence boundaries as a per-sample id (never as ``lengths``).

A *sequence* is the set of rows sharing one ``sequence_ids`` value, taken in row
order. Rows of one sequence need not be contiguous: they are gathered in a
stable way, so a cross-validation fold that keeps whole sequences works
whatever the order of its rows.
"""

from __future__ import annotations

import functools
import inspect
from dataclasses import dataclass

import numpy as np
import pandas as pd
import sklearn


@dataclass(frozen=True)
class SequenceLayout:
    """Where each sequence lies once rows are put in sequence-major order.

    Attributes
    ----------
    order : ndarray of shape (n_samples,)
        Row indices, sequence after sequence, each sequence in time (row) order.
    starts : ndarray of shape (n_sequences + 1,)
        Sequence ``s`` occupies ``order[starts[s]:starts[s + 1]]``.
    labels : ndarray of shape (n_sequences,)
        The id of each sequence, in order of first appearance.
    is_identity : bool
        Whether ``order`` is ``0, 1, ..., n - 1`` (nothing to gather or scatter).
    """

    order: np.ndarray
    starts: np.ndarray
    labels: np.ndarray
    is_identity: bool = False

    @property
    def n_sequences(self) -> int:
        return len(self.labels)

    def gather(self, array):
        """Rows of ``array`` in sequence-major order."""
        return array if self.is_identity else array[self.order]

    def scatter(self, array_sorted):
        """Inverse of :meth:`gather`: back to the caller's row order."""
        if self.is_identity:
            return array_sorted
        out = np.empty_like(array_sorted)
        out[self.order] = array_sorted
        return out


@functools.lru_cache(maxsize=4)
def _identity_order(n_samples: int) -> np.ndarray:
    order = np.arange(n_samples, dtype=np.int64)
    order.flags.writeable = False
    return order


def _check_no_missing(ids: np.ndarray) -> None:
    """Reject None, NaN and pandas' NA in an object array of ids, naming the first row."""
    missing = np.flatnonzero(pd.isna(ids))
    if missing.size:
        raise ValueError(
            f"sequence_ids contains {missing.size} missing value(s) (None or NaN), first at "
            f"row {int(missing[0])}; every row needs a sequence id")


def sequence_layout(sequence_ids, n_samples: int) -> SequenceLayout:
    """Validate ``sequence_ids`` and compute the :class:`SequenceLayout`.

    Parameters
    ----------
    sequence_ids : array-like of shape (n_samples,) or None
        Per-row sequence id (any hashable, sortable values: int or str).
        ``None`` means all rows form one sequence in row order. A missing
        id (None, NaN, ``pd.NA``) or an infinite one is a ``ValueError``
        naming the first such row.
    n_samples : int
        Number of rows of ``X``.

    Returns
    -------
    SequenceLayout

    Examples
    --------
    >>> from skautomata._sequences import sequence_layout
    >>> lay = sequence_layout(["a", "b", "a", "b"], 4)
    >>> lay.order.tolist(), lay.starts.tolist(), lay.labels.tolist()
    ([0, 2, 1, 3], [0, 2, 4], ['a', 'b'])
    """
    if sequence_ids is None:
        return SequenceLayout(order=_identity_order(n_samples),
                              starts=np.array([0, n_samples], dtype=np.int64),
                              labels=np.array([0]), is_identity=True)
    ids = np.asarray(sequence_ids)
    if ids.ndim != 1:
        raise ValueError(f"sequence_ids must be 1-D, got shape {ids.shape}")
    if ids.shape[0] != n_samples:
        raise ValueError(
            f"sequence_ids has {ids.shape[0]} entries but X has {n_samples} rows; "
            "pass one sequence id per sample")
    if ids.dtype.kind == "O":
        _check_no_missing(ids)
        try:
            ids = ids.astype(str) if all(isinstance(v, str) for v in ids) else ids.astype(float)
        except (TypeError, ValueError) as exc:
            raise ValueError("sequence_ids must be all numbers or all strings") from exc
    if ids.dtype.kind == "f" and not np.all(np.isfinite(ids)):
        bad = int(np.flatnonzero(~np.isfinite(ids))[0])
        raise ValueError(f"sequence_ids contains NaN or infinite values (first at row {bad}, "
                         f"{ids[bad]!r}); every row needs a sequence id")
    if n_samples == 0:
        return SequenceLayout(order=np.arange(0, dtype=np.int64),
                              starts=np.array([0], dtype=np.int64),
                              labels=ids[:0], is_identity=True)
    change = np.flatnonzero(ids[1:] != ids[:-1]) + 1
    run_labels = ids[np.concatenate([[0], change])]
    if len(np.unique(run_labels)) == len(run_labels):
        # each sequence one contiguous run (the usual case): no sort of the rows
        return SequenceLayout(order=_identity_order(n_samples),
                              starts=np.concatenate([[0], change, [n_samples]]).astype(np.int64),
                              labels=run_labels, is_identity=True)
    uniques, first, inverse = np.unique(ids, return_index=True, return_inverse=True)
    # number sequences by first appearance so results read in the caller's order
    rank = np.empty(len(uniques), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(uniques))
    code = rank[inverse.ravel()]
    order = np.argsort(code, kind="stable").astype(np.int64)
    counts = np.bincount(code, minlength=len(uniques))
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    labels = uniques[np.argsort(first, kind="stable")]
    identity = bool(np.all(order[1:] > order[:-1]))
    return SequenceLayout(order=order, starts=starts, labels=labels, is_identity=identity)


def sequence_folds(starts: np.ndarray, n_folds: int) -> tuple[np.ndarray, np.ndarray]:
    """Fold and piece of every row (sequence-major order).

    With at least ``n_folds`` sequences, whole sequences go to folds
    (largest first, each to the fold with fewest rows); otherwise every
    sequence is cut into ``n_folds`` contiguous pieces and piece c goes to
    fold c. ``piece`` numbers the contiguous runs that stay one sequence.

    Examples
    --------
    >>> import numpy as np
    >>> fold, piece = sequence_folds(np.array([0, 6]), 3)
    >>> fold.tolist(), piece.tolist()
    ([0, 0, 1, 1, 2, 2], [0, 0, 1, 1, 2, 2])
    """
    lengths = np.diff(starts)
    n = int(starts[-1])
    seq = np.repeat(np.arange(len(lengths)), lengths)
    if len(lengths) >= n_folds:
        fold_of_seq = np.empty(len(lengths), dtype=np.int64)
        load = np.zeros(n_folds)
        for s in np.argsort(-lengths, kind="stable"):
            f = int(np.argmin(load))
            fold_of_seq[s] = f
            load[f] += lengths[s]
        return np.repeat(fold_of_seq, lengths), seq
    position = np.arange(n) - starts[seq]
    fold = (position * n_folds) // np.maximum(lengths[seq], 1)
    return fold.astype(np.int64), seq * n_folds + fold


def held_out_folds(sequence_ids, n_samples: int, n_folds: int):
    """Train and test rows of ``n_folds`` folds that keep sequences whole (:func:`sequence_folds`).

    Returns
    -------
    folds : list of (train_rows, test_rows)
        Row indices in the caller's order.
    pieces : ndarray of shape (n_samples,)
        The sequence (or the contiguous piece of one) each row belongs to in
        the folds: what to pass as ``sequence_ids`` to models fitted on them.
    """
    layout = sequence_layout(sequence_ids, n_samples)
    fold_sorted, piece_sorted = sequence_folds(layout.starts, n_folds)
    fold, piece = layout.scatter(fold_sorted), layout.scatter(piece_sorted)
    folds = [(np.flatnonzero(fold != f), np.flatnonzero(fold == f)) for f in range(n_folds)]
    return [(train, test) for train, test in folds if test.size and train.size], piece


def _flat_steps(estimator, prefix: str = "") -> list:
    """(routing-off parameter name prefix, step) of every fitted step, nested Pipelines
    flattened: the last is the final estimator (an estimator alone: ``("", estimator)``)."""
    steps = getattr(estimator, "steps", None)
    if not steps:
        return [(prefix, estimator)]
    flat = []
    for name, step in steps:
        if step is None or isinstance(step, str):  # "passthrough"
            continue
        flat += _flat_steps(step, f"{prefix}{name}__")
    return flat


def _last_step(estimator):
    return _flat_steps(estimator)[-1]


def _takes_ids(step, method: str) -> bool:
    function = getattr(step, method, None)
    return function is not None and "sequence_ids" in inspect.signature(function).parameters


def _inner_steps(estimator, method: str):
    """The (prefix, step) of a Pipeline's fitted steps before the final estimator (nested
    Pipelines flattened), and whether their ``method`` takes ``sequence_ids`` (a
    transformer that works per sequence)."""
    return [(prefix, step, _takes_ids(step, method))
            for prefix, step in _flat_steps(estimator)[:-1]]


def takes_sequence_ids(estimator, method: str = "fit") -> bool:
    """Whether the estimator (or a Pipeline's last step) takes ``sequence_ids`` in ``method``."""
    return _takes_ids(_last_step(estimator)[1], method)


def _routing() -> bool:
    return bool(sklearn.get_config().get("enable_metadata_routing", False))


def fit_with_sequences(estimator, X, y, sequence_ids):
    """``estimator.fit`` with the sequence ids where the estimator takes them.

    A Pipeline gets them through metadata routing when it is on, else as
    ``<step>__sequence_ids`` for every step whose ``fit`` takes them (the final
    estimator, and a per-sequence transformer such as
    :class:`~skautomata.preprocessing.WindowFeatures`), through nested
    Pipelines too; an estimator that takes no ids is fitted without them (a
    frame classifier).
    """
    prefix, _ = _last_step(estimator)
    inner = [p for p, _, takes in _inner_steps(estimator, "fit") if takes]
    if sequence_ids is None or not (takes_sequence_ids(estimator) or inner):
        return estimator.fit(X, y)
    if not prefix or _routing():
        return estimator.fit(X, y, sequence_ids=sequence_ids)
    prefixes = inner + ([prefix] if takes_sequence_ids(estimator) else [])
    return estimator.fit(X, y, **{f"{p}sequence_ids": sequence_ids for p in prefixes})


def fit_steps_before_last(estimator, X, sequence_ids):
    """Fit a Pipeline's steps before its final estimator (nested Pipelines flattened), each
    transforming the rows for the next, with the sequence ids where a step's ``fit`` takes
    them, as :func:`fit_with_sequences` gives them; an estimator alone has none.

    Returns
    -------
    X : the rows the final estimator is fitted on
    final : the final estimator (unfitted)
    """
    for _, step, takes in _inner_steps(estimator, "fit"):
        X = step.fit_transform(X, sequence_ids=sequence_ids) \
            if takes and sequence_ids is not None else step.fit_transform(X)
    return X, _last_step(estimator)[1]


def predict_with_sequences(estimator, method: str, X, sequence_ids):
    """``estimator.<method>(X)`` with the sequence ids where the estimator takes them.

    A Pipeline passes them to its last step in either routing mode, and to the
    steps before it whose ``transform`` takes them (with routing off, those
    steps are run here one by one); a method the Pipeline itself lacks
    (``predict_proba_smoothed``, ``filter``) is called on its last step after
    the other steps transform X.
    """
    prefix, last = _last_step(estimator)
    function = getattr(estimator, method, None)
    inner = _inner_steps(estimator, "transform")
    by_hand = bool(prefix) and (function is None or (
        sequence_ids is not None and not _routing() and any(t for _, _, t in inner)))
    if by_hand:
        for _, step, takes in inner:
            X = step.transform(X, sequence_ids=sequence_ids) \
                if takes and sequence_ids is not None else step.transform(X)
        estimator, function = last, getattr(last, method)
    elif function is None:
        raise AttributeError(f"{type(estimator).__name__} has no {method}")
    if sequence_ids is None or not takes_sequence_ids(estimator, method):
        return function(X)
    return function(X, sequence_ids=sequence_ids)
