"""Top-label calibration: reliability bins that pool over folds, and their ECE."""

from __future__ import annotations

import numpy as np


def reliability_bins(y_true, proba, labels, n_bins=10) -> np.ndarray:
    """Per-bin sums of a reliability diagram, to pool over folds.

    Rows go to equal-width bins of their confidence (the largest
    probability; bin ``b`` is ``(edges[b], edges[b + 1]]``, a confidence of 0
    in the first). Summing these arrays over folds gives exactly the bins of
    the pooled test rows, without keeping the probabilities.

    Parameters
    ----------
    y_true : array-like of shape (n_samples,)
        Actual labels.
    proba : ndarray of shape (n_samples, n_classes)
        Predicted probabilities, columns in the order of ``labels``.
    labels : array-like of shape (n_classes,)
        Class of each column.
    n_bins : int, default=10
        Number of confidence bins on [0, 1].

    Returns
    -------
    bins : ndarray of shape (3, n_bins)
        Row 0: rows per bin; row 1: correct arg-max predictions per bin;
        row 2: sum of the confidences per bin.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.metrics import reliability_bins
    >>> p = np.array([[0.9, 0.1], [0.8, 0.2], [0.3, 0.7], [0.6, 0.4]])
    >>> reliability_bins([0, 0, 1, 1], p, [0, 1], n_bins=5)[:2].tolist()
    [[0.0, 0.0, 1.0, 2.0, 1.0], [0.0, 0.0, 0.0, 2.0, 1.0]]
    """
    y_true = np.asarray(y_true)
    labels = np.asarray(labels)
    proba = np.asarray(proba, dtype=float)
    conf = proba.max(axis=1)
    correct = (labels[np.argmax(proba, axis=1)] == y_true).astype(float)
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    which = np.clip(np.searchsorted(edges, conf, side="left") - 1, 0, n_bins - 1)
    return np.vstack([np.bincount(which, minlength=n_bins).astype(float),
                      np.bincount(which, weights=correct, minlength=n_bins),
                      np.bincount(which, weights=conf, minlength=n_bins)])


def pooled_reliability(bins):
    """Accuracy, mean confidence, counts and ECE from summed :func:`reliability_bins`.

    Parameters
    ----------
    bins : array-like of shape (3, n_bins)
        Sum over folds of :func:`reliability_bins`.

    Returns
    -------
    accuracy, confidence : ndarray of shape (n_bins,)
        NaN in empty bins.
    counts : ndarray of int of shape (n_bins,)
    ece : float
        Expected calibration error of the pooled rows (NaN without rows).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.metrics import pooled_reliability, reliability_bins
    >>> p = np.array([[0.9, 0.1], [0.8, 0.2], [0.3, 0.7], [0.6, 0.4]])
    >>> acc, conf, counts, ece = pooled_reliability(reliability_bins([0, 0, 1, 1], p, [0, 1], 5))
    >>> counts.tolist(), round(ece, 3)
    ([0, 0, 1, 2, 1], 0.3)
    """
    b = np.asarray(bins, dtype=float)
    counts = b[0]
    full = counts > 0
    acc = np.full(counts.shape, np.nan)
    conf = np.full(counts.shape, np.nan)
    acc[full] = b[1, full] / counts[full]
    conf[full] = b[2, full] / counts[full]
    total = counts.sum()
    ece = float(np.sum(counts[full] * np.abs(acc[full] - conf[full])) / total) if total else np.nan
    return acc, conf, counts.astype(np.int64), ece


def expected_calibration_error(y_true, proba, labels, n_bins=10) -> float:
    """Top-label expected calibration error (equal-width confidence bins).

    Parameters
    ----------
    y_true : array-like of shape (n_samples,)
        Actual labels.
    proba : ndarray of shape (n_samples, n_classes)
        Predicted probabilities, columns in the order of ``labels``.
    labels : array-like of shape (n_classes,)
        Class of each column.
    n_bins : int, default=10
        Number of confidence bins on [0, 1], as in :func:`reliability_bins`.

    Returns
    -------
    ece : float
        ``sum_b (n_b / n) * |accuracy_b - mean confidence_b|`` (0 without rows).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.metrics import expected_calibration_error
    >>> p = np.array([[0.9, 0.1], [0.8, 0.2], [0.3, 0.7], [0.6, 0.4]])
    >>> round(expected_calibration_error([0, 0, 1, 1], p, [0, 1], n_bins=5), 3)
    0.3
    """
    if len(np.asarray(y_true)) == 0:
        return 0.0
    return pooled_reliability(reliability_bins(y_true, proba, labels, n_bins))[3]
