"""Per-fold metrics and the 5x2cv significance tests."""

from __future__ import annotations

import numpy as np
from scipy import stats
from sklearn.metrics import confusion_matrix


def confusion_predicted_by_actual(y_true, y_pred, labels):
    """Confusion counts with the paper's orientation (Fig. 14).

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
        class is ``labels[j]`` (rows predicted, columns actual: the transpose
        of :func:`sklearn.metrics.confusion_matrix`).

    Examples
    --------
    >>> from skautomata.benchmark import confusion_predicted_by_actual
    >>> confusion_predicted_by_actual([0, 0, 1], [0, 1, 1], [0, 1]).tolist()
    [[1, 0], [1, 1]]
    """
    return confusion_matrix(y_true, y_pred, labels=labels).T


def expected_calibration_error(y_true, proba, labels, n_bins=10):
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
        Number of confidence bins on [0, 1].

    Returns
    -------
    ece : float
        ``sum_b (n_b / n) * |accuracy_b - mean confidence_b|``.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.benchmark import expected_calibration_error
    >>> p = np.array([[0.9, 0.1], [0.8, 0.2], [0.3, 0.7], [0.6, 0.4]])
    >>> round(expected_calibration_error([0, 0, 1, 1], p, [0, 1], n_bins=5), 3)
    0.3
    """
    if len(np.asarray(y_true)) == 0:
        return 0.0
    return pooled_reliability(reliability_bins(y_true, proba, labels, n_bins))[3]


def brier_score(y_true, proba, labels):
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
    >>> from skautomata.benchmark import brier_score
    >>> brier_score([0, 1], np.array([[1.0, 0.0], [0.5, 0.5]]), [0, 1])
    0.25
    """
    onehot = (np.asarray(y_true)[:, None] == np.asarray(labels)[None, :]).astype(float)
    return float(np.mean(np.sum((proba - onehot) ** 2, axis=1)))


def multiclass_log_loss(y_true, proba, labels, eps=1e-15):
    """Mean negative log-probability of the actual class (clipped at ``eps``).

    Parameters
    ----------
    y_true : array-like of shape (n_samples,)
        Actual labels.
    proba : ndarray of shape (n_samples, n_classes)
        Predicted probabilities, columns in the order of ``labels``.
    labels : array-like of shape (n_classes,)
        Class of each column.
    eps : float, default=1e-15
        Floor of the probability of the actual class.

    Returns
    -------
    log_loss : float

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.benchmark import multiclass_log_loss
    >>> round(multiclass_log_loss([0, 1], np.array([[0.5, 0.5], [0.5, 0.5]]), [0, 1]), 4)
    0.6931
    """
    y_true = np.asarray(y_true)
    idx = np.searchsorted(np.asarray(labels), y_true)
    p = proba[np.arange(len(y_true)), idx]
    return float(-np.mean(np.log(np.clip(p, eps, 1.0))))


def paired_ttest_5x2cv(scores_a, scores_b):
    """Dietterich's (1998) 5x2cv paired t-test and Alpaydin's (1999) F-test.

    Parameters
    ----------
    scores_a, scores_b : array-like of shape (n_repeats, 2)
        Score of each method on fold ``j`` of repetition ``i``, both on the
        same splits (the paper's protocol has ``n_repeats=5``).

    Returns
    -------
    result : dict
        ``t`` and ``p_t`` (two-sided, ``n_repeats`` degrees of freedom):
        ``t = p_11 / sqrt(mean_i s_i**2)`` with ``p_ij`` the difference
        ``a - b`` and ``s_i**2 = sum_j (p_ij - mean_j p_ij)**2``;
        ``F`` and ``p_F`` of the combined test
        ``F = sum_ij p_ij**2 / (2 sum_i s_i**2)`` with
        (``2 n_repeats``, ``n_repeats``) degrees of freedom; ``mean_diff``.
        Statistics are NaN when every ``s_i**2`` is zero.

    Examples
    --------
    >>> from skautomata.benchmark import paired_ttest_5x2cv
    >>> a = [[0.9, 0.8], [0.85, 0.9], [0.8, 0.9], [0.9, 0.9], [0.8, 0.85]]
    >>> b = [[0.8, 0.8], [0.8, 0.8], [0.8, 0.8], [0.8, 0.8], [0.8, 0.8]]
    >>> r = paired_ttest_5x2cv(a, b)
    >>> round(r["t"], 3), round(r["F"], 3)
    (2.0, 2.2)
    """
    a = np.asarray(scores_a, dtype=float)
    b = np.asarray(scores_b, dtype=float)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"scores must both have shape (n_repeats, 2), got {a.shape} and {b.shape}")
    d = a - b
    n = d.shape[0]
    s2 = np.sum((d - d.mean(axis=1, keepdims=True)) ** 2, axis=1)
    out = {"mean_diff": float(d.mean()), "n_repeats": int(n), "t": np.nan, "p_t": np.nan,
           "F": np.nan, "p_F": np.nan}
    if np.sum(s2) > 0:
        t = d[0, 0] / np.sqrt(np.mean(s2))
        F = np.sum(d ** 2) / (2.0 * np.sum(s2))
        out.update(t=float(t), p_t=float(2 * stats.t.sf(abs(t), df=n)),
                   F=float(F), p_F=float(stats.f.sf(F, 2 * n, n)))
    return out


def reliability_bins(y_true, proba, labels, n_bins=10):
    """Per-bin sums of a reliability diagram, to pool over folds.

    Rows are binned like :func:`expected_calibration_error` and
    :class:`skautomata.plotting.ReliabilityDisplay` (equal-width bins of the
    largest probability). Summing these arrays over folds gives exactly the
    bins of the pooled test rows, without keeping the probabilities.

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
    >>> from skautomata.benchmark import reliability_bins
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
    >>> from skautomata.benchmark import pooled_reliability, reliability_bins
    >>> p = np.array([[0.9, 0.1], [0.8, 0.2], [0.3, 0.7], [0.6, 0.4]])
    >>> round(pooled_reliability(reliability_bins([0, 0, 1, 1], p, [0, 1], 5))[3], 3)
    0.3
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
