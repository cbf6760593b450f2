"""Sequence boundaries as a per-sample id (never as ``lengths``).

A *sequence* is the set of rows sharing one ``sequence_ids`` value, taken in row
order. Rows of one sequence need not be contiguous: they are gathered in a
stable way, so a cross-validation fold that keeps whole sequences works
whatever the order of its rows.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pandas as pd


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
