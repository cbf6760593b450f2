"""Counts keyed by observed values: the sparse sufficient statistics that add up over parts."""

from __future__ import annotations

import numpy as np


def merge_keyed(keys_a: np.ndarray, counts_a: np.ndarray, keys_b: np.ndarray,
                counts_b: np.ndarray):
    """The union of two keyed count tables, counts of equal keys added.

    Parameters
    ----------
    keys_a, keys_b : ndarray of shape (n_a,) or (n_a, m), and (n_b,) or (n_b, m)
        Keys (values, or rows of values), each table's keys distinct.
    counts_a, counts_b : ndarray of shape (n_a, ...) and (n_b, ...)
        Counts per key.

    Returns
    -------
    keys : ndarray
        The sorted union (rows sorted lexicographically); ``keys_a`` itself when both
        tables are one array of keys.
    counts : ndarray
        The summed counts per key.
    where_a, where_b : ndarray of int64
        Position in ``keys`` of each key of a and of b.

    Examples
    --------
    >>> import numpy as np
    >>> keys, counts, wa, wb = merge_keyed(np.array([3, 5]), np.array([1.0, 2.0]),
    ...                                    np.array([5, 4]), np.array([10.0, 20.0]))
    >>> keys.tolist(), counts.tolist(), wa.tolist(), wb.tolist()
    ([3, 4, 5], [1.0, 20.0, 12.0], [0, 2], [2, 1])
    """
    if keys_a is keys_b or (keys_a.ndim == 1 and keys_a.shape == keys_b.shape
                            and np.array_equal(keys_a, keys_b)
                            and np.all(keys_a[1:] > keys_a[:-1])):
        # one table of keys (the parts counted in one pass), or the same sorted keys (a
        # column's levels in every fold): the counts add
        same = np.arange(len(keys_a), dtype=np.int64)
        return keys_a, counts_a + counts_b, same, same
    both = np.concatenate([keys_a, keys_b])
    if both.ndim == 2:
        flat = _row_codes(both)
        if flat is None:
            keys, inverse = np.unique(both, axis=0, return_inverse=True)
        else:  # integer rows as one int64 each, in lexicographic order: a 1-D unique
            _, first, inverse = np.unique(flat, return_index=True, return_inverse=True)
            keys = both[first]
        inverse = inverse.ravel().astype(np.int64)
        where_a, where_b = inverse[:len(keys_a)], inverse[len(keys_a):]
    else:
        # a stable sort merges two sorted runs (the tables' keys, as counted) in one pass;
        # each key's place in the union is then the running count of new keys
        order = np.argsort(both, kind="stable")
        keys, rank = sorted_unique(both[order])
        where = np.empty(len(both), dtype=np.int64)
        where[order] = rank
        where_a, where_b = where[:len(keys_a)], where[len(keys_a):]
    # the keys of each table are distinct: two indexed adds, no unbuffered np.add.at
    counts = np.zeros((len(keys),) + counts_a.shape[1:])
    counts[where_a] = counts_a
    counts[where_b] += counts_b
    return keys, counts, where_a, where_b


def sorted_unique(ordered: np.ndarray):
    """``np.unique(ordered, return_inverse=True)`` of an array already sorted, without
    sorting it again: its distinct values and the place of each value among them.

    Examples
    --------
    >>> import numpy as np
    >>> keys, inverse = sorted_unique(np.array([2, 2, 5, 9, 9]))
    >>> keys.tolist(), inverse.tolist()
    ([2, 5, 9], [0, 0, 1, 2, 2])
    """
    new = np.empty(len(ordered), dtype=bool)
    new[:1] = True
    np.not_equal(ordered[1:], ordered[:-1], out=new[1:])
    return ordered[new], np.cumsum(new) - 1


def _row_codes(rows: np.ndarray):
    """One int64 per row of integers, ordered as the rows are lexicographically; None for
    other rows, or when their ranges do not fit in 63 bits."""
    if rows.dtype.kind not in "iu" or rows.shape[0] == 0:
        return None
    low, high = rows.min(axis=0), rows.max(axis=0)
    spans = [int(h) - int(lo) + 1 for lo, h in zip(low.tolist(), high.tolist())]
    radix = 1
    for span in spans:
        radix *= span
    if radix >= 2**62:
        return None
    codes = np.zeros(rows.shape[0], dtype=np.int64)
    for j, span in enumerate(spans):
        codes *= span
        codes += rows[:, j] - low[j]
    return codes
