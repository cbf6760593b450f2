"""The mark of an unlabelled sample in y, as the semi-supervised estimators read it."""

from __future__ import annotations

import numpy as np


def unlabelled_labels(y) -> np.ndarray:
    """Which labels mark an unlabelled step: -1 among numbers (scikit-learn's convention for
    semi-supervised learning), None (or NaN) among strings and other objects.

    Examples
    --------
    >>> unlabelled_labels([0, -1, 2]).tolist(), unlabelled_labels(["a", None]).tolist()
    ([False, True, False], [False, True])
    """
    y = np.asarray(y)
    if y.dtype.kind in "iuf":
        return y == -1
    if y.dtype.kind == "O":
        return np.array([v is None or (isinstance(v, float) and np.isnan(v))
                         or (isinstance(v, (int, np.integer)) and not isinstance(v, bool)
                             and v == -1) for v in y.ravel()], dtype=bool)
    return np.zeros(y.shape, dtype=bool)
