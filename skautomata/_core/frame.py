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


def powers(values: np.ndarray, exponents) -> np.ndarray:
    """``values ** g`` for every exponent g, stacked along a new first axis.

    Equal to ``np.stack([values ** float(g) for g in exponents])``, the
    output weights of :meth:`Frame.weighted`, in a few calls: one power of
    all exponents, and numpy's own scalar path for the exponents it treats
    apart (0.5 is a square root, 1 a copy, ...).

    Examples
    --------
    >>> import numpy as np
    >>> powers(np.array([4.0, 9.0]), (0.5, 1.0, 3.0)).tolist()
    [[2.0, 3.0], [4.0, 9.0], [64.0, 729.0]]
    """
    values = np.asarray(values, dtype=float)
    exponents = [float(g) for g in exponents]
    out = np.power(values[None], np.reshape(exponents, (-1,) + (1,) * values.ndim))
    for i, g in enumerate(exponents):
        if g in _SCALAR_POWERS:
            out[i] = values ** g
    return out
