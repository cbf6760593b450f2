"""Confusion counts in the orientation of the paper's figures."""

from __future__ import annotations

import numpy as np
from sklearn.metrics import confusion_matrix


def confusion_predicted_by_actual(y_true, y_pred, labels) -> np.ndarray:
    """Confusion counts with rows predicted and columns actual.

    Parameters
    ----------
    y_true, y_pred : array-like of shape (n_samples,)
        Actual and predicted labels.
    labels : array-like of shape (n_classes,)
        Class order of rows and columns.

    Returns
    -------
    cm : ndarray of shape (n_classes, n_classes)
        ``cm[i, j]`` counts rows *predicted* as ``labels[i]`` whose *actual*
        class is ``labels[j]``: the transpose of
        :func:`sklearn.metrics.confusion_matrix`.

    Examples
    --------
    >>> from skautomata.metrics import confusion_predicted_by_actual
    >>> confusion_predicted_by_actual([0, 0, 1], [0, 1, 1], [0, 1]).tolist()
    [[1, 0], [1, 1]]
    """
    return confusion_matrix(y_true, y_pred, labels=labels).T
