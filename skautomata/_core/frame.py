"""What the kernels take for one call besides the fixed model: indices W, table O, scale."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np


#: Exponents that numpy's scalar power computes otherwise than its power ufunc.
_SCALAR_POWERS = (-1.0, 0.0, 0.5, 1.0, 2.0)


@dataclass
class Frame:
    """The per-call kernel inputs an output model makes from output rows.

    Attributes
    ----------
    W : ndarray of int64, shape (n_steps, n_tables + has_sparse)
        Per step, a row index into each emission table (and, for a model with
        dense step blocks, the block index last).
    O : ndarray of shape (n_tables, n_rows, n_states)
        The emission tables: E_k[z] = prod_j O[j, W[k, j], z].
    log_scale : ndarray of shape (n_steps,) or None
        log of a per-step factor taken out of O's rows (rows rescaled to a
        peak of 1 against underflow); ``None``: no factor.
    unseen : float
        Share of the steps whose output was never seen in training (0 when
        the model has no such notion).
    """

    W: np.ndarray
    O: np.ndarray
    log_scale: Optional[np.ndarray] = None
    unseen: float = 0.0

    def weighted(self, weight: float) -> "Frame":
        """This frame (made at output weight 1) at another output weight.

        Every model's per-step likelihood is a product of entries of O, so
        raising O to the power ``weight`` is the weighted model.
        """
        log_scale = None if self.log_scale is None else weight * self.log_scale
        return Frame(W=self.W, O=self.O ** weight, log_scale=log_scale, unseen=self.unseen)

    def compacted(self) -> "Frame":
        """This frame with only the rows of O that W uses, renumbered in W.

        For a caller that transforms every row, as held-out scoring raises O
        to every output weight: a joint model's table has a row for each
        symbol seen in training, of which a few thousand scored steps use
        few. Returns this frame itself when every row is used.

        Examples
        --------
        >>> import numpy as np
        >>> O = np.arange(12.0).reshape(1, 6, 2)
        >>> small = Frame(W=np.array([[4], [1], [4]]), O=O).compacted()
        >>> small.W.ravel().tolist(), small.O[0].tolist()
        ([1, 0, 1], [[2.0, 3.0], [8.0, 9.0]])
        """
        n_tables, n_rows = self.O.shape[:2]
        used = np.zeros((n_tables, n_rows), dtype=bool)
        for j in range(n_tables):
            used[j, self.W[:, j]] = True
        width = int(used.sum(axis=1).max(initial=0))
        if width == n_rows:
            return self
        W = self.W.copy()
        O = np.zeros((n_tables, width, self.O.shape[2]))  # the rows past a table's own: unused
        renumber = np.empty(n_rows, dtype=np.int64)
        for j in range(n_tables):
            rows = np.flatnonzero(used[j])
            renumber[rows] = np.arange(len(rows))
            W[:, j] = renumber[W[:, j]]
            O[j, :len(rows)] = self.O[j, rows]
        return Frame(W=W, O=O, log_scale=self.log_scale, unseen=self.unseen)


def powers(values: np.ndarray, exponents, exact: bool = True) -> np.ndarray:
    """``values ** g`` for every exponent g, stacked along a new first axis.

    Equal to ``np.stack([values ** float(g) for g in exponents])``, the
    output weights of :meth:`Frame.weighted`, in a few calls: one power of
    all exponents, and numpy's own scalar path for the exponents it treats
    apart (0.5 is a square root, 1 a copy, ...).

    ``exact=False``: ``exp(g log values)`` of non-negative values and
    positive exponents, about three times faster (a log of each value, then
    an exp per exponent), with a relative error of at most
    ``(1 + |g log value|)`` units in the last place (7e-14 at 1e-300): for
    held-out scoring, whose candidates need not agree bit for bit with the
    model an output model's ``kernel_model`` makes.

    Examples
    --------
    >>> import numpy as np
    >>> powers(np.array([4.0, 9.0]), (0.5, 1.0, 3.0)).tolist()
    [[2.0, 3.0], [4.0, 9.0], [64.0, 729.0]]
    >>> fast = powers(np.array([0.0, 0.25, 1.0]), (0.5, 2.0), exact=False)
    >>> np.allclose(fast, [[0.0, 0.5, 1.0], [0.0, 0.0625, 1.0]], rtol=1e-14, atol=0)
    True
    """
    values = np.asarray(values, dtype=float)
    exponents = [float(g) for g in exponents]
    shape = (-1,) + (1,) * values.ndim
    if not exact:
        with np.errstate(divide="ignore"):  # log 0 = -inf: exp(-inf g) = 0
            log_values = np.log(values)
        out = np.multiply(np.reshape(exponents, shape), log_values[None])
        return np.exp(out, out=out)
    out = np.power(values[None], np.reshape(exponents, shape))
    for i, g in enumerate(exponents):
        if g in _SCALAR_POWERS:
            out[i] = values ** g
    return out
