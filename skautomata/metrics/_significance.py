"""The 5x2cv paired tests of two classifiers scored on the same splits."""

from __future__ import annotations

import numpy as np
from scipy import stats


def paired_ttest_5x2cv(scores_a, scores_b) -> dict:
    """Dietterich's (1998) 5x2cv paired t-test and Alpaydin's (1999) F-test.

    Parameters
    ----------
    scores_a, scores_b : array-like of shape (n_repeats, 2)
        Score of each method on fold ``j`` of repetition ``i``, both on the
        same splits (5 repetitions in the original test).

    Returns
    -------
    result : dict
        ``t`` and ``p_t`` (two-sided, ``n_repeats`` degrees of freedom):
        ``t = p_11 / sqrt(mean_i s_i**2)`` with ``p_ij`` the difference
        ``a - b`` and ``s_i**2 = sum_j (p_ij - mean_j p_ij)**2``;
        ``F`` and ``p_F`` of the combined test
        ``F = sum_ij p_ij**2 / (2 sum_i s_i**2)`` with
        (``2 n_repeats``, ``n_repeats``) degrees of freedom; ``mean_diff``
        and ``n_repeats``. Statistics are NaN when every ``s_i**2`` is zero.

    Raises
    ------
    ValueError
        If the two score arrays are not both of shape ``(n_repeats, 2)``.

    Examples
    --------
    >>> from skautomata.metrics import paired_ttest_5x2cv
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
