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
        The sorted union (rows sorted lexicographically).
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
    both = np.concatenate([keys_a, keys_b])
    if both.ndim == 2:
        keys, inverse = np.unique(both, axis=0, return_inverse=True)
    else:
        keys, inverse = np.unique(both, return_inverse=True)
    inverse = inverse.ravel().astype(np.int64)
    counts = np.zeros((len(keys),) + counts_a.shape[1:])
    np.add.at(counts, inverse, np.concatenate([counts_a, counts_b]))
    return keys, counts, inverse[:len(keys_a)], inverse[len(keys_a):]
