"""Discrete symbols: integer-coded columns to dense codes, and rows of codes to joint symbols.

The joint output w of the paper is the tuple of all output columns. Its
value set is held as a table of the tuples actually observed, never as a
dense array over the product space, so 15 columns of 5 levels (3e10
possible tuples) cost as much as the rows seen. Everything is vectorised:
no Python loop over rows. The compiled encoders release the GIL, so that threads encode
their own steps at once (``n_jobs``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_MAX_KEY = 2**62
# Up to this many possible tuples (or keys) a dense lookup table is used (32 MB of int64).
_DENSE_SPAN = 2**22


class ColumnCodes:
    """Per column, the sorted values seen in training, as codes 0..S_j-1.

    A value not seen in training gets the code ``S_j`` (the "unseen" code).

    Examples
    --------
    >>> import numpy as np
    >>> codes = ColumnCodes(np.array([[5, 0], [7, 0], [5, 1]]))
    >>> codes.sizes.tolist()
    [2, 2]
    >>> codes.encode(np.array([[7, 1], [6, 0]])).tolist()
    [[1, 1], [2, 0]]
    """

    def __init__(self, X: np.ndarray):
        self.values = [np.unique(X[:, j]) for j in range(X.shape[1])]
        self.sizes = np.array([len(v) for v in self.values], dtype=np.int64)
        # Levels are usually a short run of integers: then a direct table is
        # ten times faster than a binary search per row.
        self._tables = [_dense_table(v) for v in self.values]

    @classmethod
    def from_values(cls, values) -> "ColumnCodes":
        """The codes of given per-column sorted value arrays (as read from a model file)."""
        codes = cls.__new__(cls)
        codes.values = [np.asarray(v) for v in values]
        codes.sizes = np.array([len(v) for v in codes.values], dtype=np.int64)
        codes._tables = [_dense_table(v) for v in codes.values]
        return codes

    def flat_tables(self):
        """All columns' direct tables as one array, for compiled encoders.

        Returns ``(first, offset, span, sizes, table)`` (code of value x in column j:
        ``table[offset[j] + x - first[j]]`` when ``0 <= x - first[j] < span[j]``,
        else the unseen code ``sizes[j]``), or None when a column has no direct table.
        The per-column numbers are tuples: a compiled loop keeps them in registers
        (read from arrays, they were reloaded at every row, since every store into
        the output array might have changed them).
        """
        if any(t is None for t in self._tables):
            return None
        span = [len(t) for t in self._tables]
        offset = np.concatenate([[0], np.cumsum(span)[:-1]]).astype(int).tolist()
        first = [int(v[0]) for v in self.values]
        table = np.concatenate(self._tables) if self._tables else np.zeros(0, np.int64)
        return (tuple(first), tuple(offset), tuple(span), tuple(int(z) for z in self.sizes),
                table.astype(np.int64))

    def encode_row(self, row) -> list:
        """Codes of one row of values (a sequence of numbers), without numpy: the online path.

        Raises ValueError for a value that is not an integer (NaN included).
        """
        maps = self.__dict__.get("_maps")
        if maps is None:
            maps = self._maps = [{int(v): c for c, v in enumerate(values)}
                                 for values in self.values]
        codes = []
        for j, value in enumerate(row):
            if not (value == value and abs(value) < _MAX_KEY and value == int(value)):
                raise ValueError("X must hold integer-coded symbols (quantise first); "
                                 f"output {j} has {value!r}")
            codes.append(maps[j].get(int(value), len(maps[j])))
        return codes

    def encode(self, X: np.ndarray) -> np.ndarray:
        out = np.empty(X.shape, dtype=np.int64)
        for j, values in enumerate(self.values):
            table = self._tables[j]
            if table is None:
                out[:, j] = _lookup(values, X[:, j])
            else:
                _encode_dense(X, j, values[0], table, len(values), out)
        return out


@njit(cache=True, nogil=True)
def _encode_dense(X, j, first, table, unseen, out):
    # whole 2-d arrays and a column index: one compiled signature for any number of
    # columns (a column view of a wider array would be a second one)
    for i in range(X.shape[0]):
        offset = X[i, j] - first
        out[i, j] = table[offset] if 0 <= offset < table.shape[0] else unseen


def _dense_table(values: np.ndarray):
    """code = table[value - values[0]] when the values span a small integer range."""
    if len(values) == 0 or values.dtype.kind not in "iu":
        return None
    span = int(values[-1]) - int(values[0]) + 1
    if span > 4 * len(values) + 1024:
        return None
    table = np.full(span, len(values), dtype=np.int64)
    table[values - values[0]] = np.arange(len(values))
    return table


def _lookup(sorted_keys: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """Index of each key in ``sorted_keys``; ``len(sorted_keys)`` when absent."""
    n = len(sorted_keys)
    if n == 0:
        return np.zeros(len(keys), dtype=np.int64)
    pos = np.searchsorted(sorted_keys, keys)
    found = pos < n
    found[found] = sorted_keys[pos[found]] == keys[found]
    return np.where(found, pos, n).astype(np.int64)


def _groups(radices: np.ndarray):
    """Split columns into consecutive groups whose mixed-radix keys fit in int64."""
    groups, current, product = [], [], 1
    for j, r in enumerate(radices):
        r = max(int(r), 1)
        if current and product * r >= _MAX_KEY:
            groups.append(current)
            current, product = [], 1
        current.append(j)
        product *= r
    groups.append(current)
    return groups


def _keys(codes: np.ndarray, columns, radices) -> np.ndarray:
    key = np.zeros(codes.shape[0], dtype=np.int64)
    for j in columns:
        key = key * np.int64(max(int(radices[j]), 1)) + codes[:, j]
    return key


class SymbolTable:
    """Rows of codes to joint symbols 0..R-1 (observed rows) or R (unseen).

    Parameters
    ----------
    codes : ndarray of int of shape (n, m)
        Training rows, code ``c`` of column ``j`` in ``[0, radices[j])``.
    radices : ndarray of int of shape (m,)
        Number of possible codes per column (a code equal to or above the
        radix at encoding time is treated as unseen).

    Examples
    --------
    >>> import numpy as np
    >>> table = SymbolTable(np.array([[0, 1], [1, 1], [0, 1]]), np.array([2, 2]))
    >>> table.n_symbols
    2
    >>> table.encode(np.array([[1, 1], [1, 0], [0, 1]])).tolist()
    [1, 2, 0]
    """

    def __init__(self, codes: np.ndarray, radices: np.ndarray):
        self._build(codes, radices)

    @classmethod
    def of_rows(cls, codes: np.ndarray, radices: np.ndarray):
        """The table of the rows ``codes`` and the symbol of each row (:meth:`encode` of
        the same rows, without computing their keys twice)."""
        table = cls.__new__(cls)
        return table, table._build(codes, radices)

    def _build(self, codes, radices):
        """Make the table; returns the symbol of each row of ``codes``."""
        self.radices = np.asarray(radices, dtype=np.int64)
        self.groups = _groups(self.radices)
        keys = [_keys(codes, g, self.radices) for g in self.groups]
        self.dense = None
        if len(self.groups) == 1:
            self.child = None
            self.group_uniques = None
            span = int(np.prod(np.maximum(self.radices, 1).astype(float)))
            if span <= _DENSE_SPAN:  # few possible tuples: a direct table beats a search
                self.uniques = np.flatnonzero(np.bincount(keys[0], minlength=span))
                self.dense = np.full(span, len(self.uniques), dtype=np.int64)
                self.dense[self.uniques] = np.arange(len(self.uniques))
                symbols = self.dense[keys[0]]
            else:
                self.uniques, symbols = np.unique(keys[0], return_inverse=True)
            self.n_symbols = len(self.uniques)
            return symbols.ravel().astype(np.int64, copy=False)
        # compress each group to dense ids and combine those, recursively
        self.group_uniques = [np.unique(k) for k in keys]
        sub = np.column_stack([_lookup(u, k) for u, k in zip(self.group_uniques, keys)])
        self.child, symbols = SymbolTable.of_rows(sub, np.array([len(u) + 1
                                                                 for u in self.group_uniques]))
        self.uniques = None
        self.n_symbols = self.child.n_symbols
        return symbols

    def encode(self, codes: np.ndarray) -> np.ndarray:
        codes = np.asarray(codes, dtype=np.int64)
        out_of_range = np.any(codes >= self.radices, axis=1) if codes.shape[1] else \
            np.zeros(codes.shape[0], dtype=bool)
        codes = np.minimum(codes, self.radices - 1) if codes.shape[1] else codes
        keys = [_keys(codes, g, self.radices) for g in self.groups]
        if self.dense is not None:
            symbols = self.dense[keys[0]]
        elif self.child is None:
            symbols = _lookup(self.uniques, keys[0])
        else:
            sub = np.column_stack([_lookup(u, k) for u, k in zip(self.group_uniques, keys)])
            symbols = self.child.encode(sub)
        symbols[out_of_range] = self.n_symbols
        return symbols


@njit(cache=True, nogil=True)
def encode_joint_pairs(outputs, first, offset, span, sizes, table, dense_symbols, R, V,
                       pair_table, n_pairs, W):
    """Rows of output values to joint symbols and (input, symbol) pairs, in one pass.

    ``first, offset, span, sizes`` come from :meth:`ColumnCodes.flat_tables` (tuples,
    so one compiled signature per number of columns; 30 % faster than arrays).

    For the common case where every lookup is a direct table (few levels):
    ``W[i] = (R, pair)`` for an observed (input, symbol) pair, ``(symbol,
    n_pairs + V[i])`` for a seen symbol in an unobserved pair, and ``(-1,
    n_pairs + V[i])`` for a tuple never seen in training (its row of the
    emission table is added by the caller). ``R`` (the number of symbols) is
    the unseen entry of ``dense_symbols``, ``n_pairs`` that of ``pair_table``.
    Returns the number of rows with an unseen tuple.
    """
    n, m = outputs.shape[0], len(first)
    last = pair_table.shape[0] - 1
    n_unseen = 0
    for i in range(n):
        key = 0
        for j in range(m):
            # unsigned offsets: one comparison for both bounds, and no wraparound
            # handling of negative indices in the loads
            off = np.uint64(outputs[i, j] - first[j])
            code = table[offset[j] + off] if off < np.uint64(span[j]) else sizes[j]
            key = key * (sizes[j] + 1) + code
        s = dense_symbols[np.uint64(key)]
        v = V[i]
        seen = s < R
        # selects, not branches: whether a pair was observed is data-dependent
        p = pair_table[np.uint64(min(v * R + s, last) if seen else last)]
        found = p < n_pairs
        W[i, 0] = R if found else (s if seen else -1)
        W[i, 1] = p if found else n_pairs + v
        n_unseen += not seen
    return n_unseen
