"""Proper scores of predicted class probabilities."""

from __future__ import annotations

import numpy as np


def _onehot(y_true, labels):
    return (np.asarray(y_true)[:, None] == np.asarray(labels)[None, :]).astype(float)


def brier_score(y_true, proba, labels) -> float:
    """Multi-class Brier score: mean squared distance to the one-hot truth.

    Parameters
    ----------
    y_true : array-like of shape (n_samples,)
        Actual labels.
    proba : ndarray of shape (n_samples, n_classes)
        Predicted probabilities, columns in the order of ``labels``.
    labels : array-like of shape (n_classes,)
        Class of each column.

    Returns
    -------
    brier : float
        ``mean_i sum_k (p_ik - [y_i = k])**2`` (0 is perfect, 2 the worst).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.metrics import brier_score
    >>> brier_score([0, 1], np.array([[1.0, 0.0], [0.5, 0.5]]), [0, 1])
    0.25
    """
    proba = np.asarray(proba, dtype=float)
    return float(np.mean(np.sum((proba - _onehot(y_true, labels)) ** 2, axis=1)))


def multiclass_log_loss(y_true, proba, labels, eps=1e-15) -> float:
    """Mean negative log-probability of the actual class (clipped at ``eps``).

    Parameters
    ----------
    y_true : array-like of shape (n_samples,)
        Actual labels.
    proba : ndarray of shape (n_samples, n_classes)
        Predicted probabilities, columns in the order of ``labels``.
    labels : array-like of shape (n_classes,)
        Class of each column, sorted.
    eps : float, default=1e-15
        Floor of the probability of the actual class.

    Returns
    -------
    log_loss : float

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.metrics import multiclass_log_loss
    >>> round(multiclass_log_loss([0, 1], np.array([[0.5, 0.5], [0.5, 0.5]]), [0, 1]), 4)
    0.6931
    """
    y_true = np.asarray(y_true)
    proba = np.asarray(proba, dtype=float)
    idx = np.searchsorted(np.asarray(labels), y_true)
    p = proba[np.arange(len(y_true)), idx]
    return float(-np.mean(np.log(np.clip(p, eps, 1.0))))
