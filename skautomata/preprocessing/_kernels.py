"""Compiled kernels of the causal window features, in batch and one row at a time.

The statistics of a sliding window are combined from two parts, never
updated by taking the leaving value out: a sequence is cut into blocks of k
rows, and the window ending at row t = qk + r is the tail of block q - 1
(rows from (q - 1)k + r + 1 on) joined to the head of block q (up to row t).
Each block's tails are accumulated backwards once it is complete, its heads
forwards as rows arrive: O(1) amortised per row and per window, whatever k
(van Herk and Gil-Werman's scheme for min and max, Chan's pairwise update for
the mean and spread). No value is ever subtracted, so a window's spread has
the rounding of its own values: a jump to 1e6 that has left the window leaves
no residue in it (a running sum keeps one of 1e-10 relative to 1e6, whose
square root in the spread is 1e-5), and a constant window has exactly its
value as mean and exactly zero spread.

The batch kernel has the whole sequence at hand; the stream step keeps the
last K + 1 raw values in a ring and the previous block's tails. Both
accumulate through the same small functions in the same order, so they give
the same numbers, bit for bit.

Stream state of one sequence (``p`` columns, ``m`` windows, ``K`` the largest
window): ``values`` (p, K + 1), row t at ``t % (K + 1)``; ``heads`` (p, m, 5):
count, mean, squared deviations, min and max of the current block's rows so
far; ``tails`` (p, m, 5, K): the same of each tail of the previous block;
``ewm`` (p, m, 3): pandas' ``ewm(span=k, adjust=False)`` recursion, the
weighted mean, the weight of the old mean and the count of observations.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Statistic codes: the index of each statistic in ``targets[j, w, :]``.
STATISTICS = ("mean", "std", "min", "max", "diff", "ewm")
MEAN, STD, MIN, MAX, DIFF, EWM = range(len(STATISTICS))


def new_state(n_columns: int, n_windows: int, largest: int):
    """Fresh stream state arrays of one sequence (the start of a sequence)."""
    values = np.full((n_columns, largest + 1), np.nan)
    heads = np.zeros((n_columns, n_windows, 5))
    tails = np.zeros((n_columns, n_windows, 5, largest))
    ewm = np.zeros((n_columns, n_windows, 3))
    return values, heads, tails, ewm


# -- the updates both paths share ------------------------------------------------------------

@njit(cache=True, inline="always")
def _lower(a, b):
    """The smaller of two values, a missing one (NaN) giving way to the other."""
    if a != a:
        return b
    if b != b:
        return a
    return min(a, b)


@njit(cache=True, inline="always")
def _upper(a, b):
    if a != a:
        return b
    if b != b:
        return a
    return max(a, b)


@njit(cache=True, inline="always")
def _add(n, mean, squares, low, high, v):
    """Welford's update of a part by one value; a missing value changes nothing."""
    if v != v:
        return n, mean, squares, low, high
    n += 1.0
    delta = v - mean
    mean += delta / n
    squares += delta * (v - mean)
    return n, mean, squares, _lower(low, v), _upper(high, v)


@njit(cache=True, inline="always")
def _join(na, ma, sa, nb, mb, sb):
    """Count, mean and squared deviations of two disjoint parts (Chan et al.)."""
    if na == 0:
        return nb, mb, sb
    if nb == 0:
        return na, ma, sa
    n = na + nb
    delta = mb - ma
    return n, ma + delta * (nb / n), sa + sb + delta * delta * (na * nb / n)


@njit(cache=True, inline="always")
def _mean(n, mean, minp):
    return mean if n >= minp and n > 0 else np.nan


@njit(cache=True, inline="always")
def _std(n, squares, minp, ddof):
    if n < minp or n <= 0 or n <= ddof:
        return np.nan
    return math.sqrt(max(squares, 0.0) / (n - ddof))


@njit(cache=True, inline="always")
def _ewm(weighted, old_weight, count, v, t, alpha):
    """pandas' ewm(adjust=False, ignore_na=False): a missing row still ages the mean."""
    observed = v == v
    if t == 0:
        return v, 1.0, 1.0 if observed else 0.0
    if observed:
        count += 1.0
    if weighted == weighted:
        old_weight *= 1.0 - alpha
        if observed:
            if weighted != v:
                weighted = (old_weight * weighted + alpha * v) / (old_weight + alpha)
            old_weight = 1.0
    elif observed:
        weighted = v
    return weighted, old_weight, count


# -- batch -------------------------------------------------------------------------------------

@njit(cache=True)
def _window_features(x, k, minp, ddof, tails, mean_out, std_out, min_out, max_out):
    """Mean, std, min and max of the windows of k rows of one sequence's column ``x``."""
    length = x.shape[0]
    for b in range(0, length, k):
        n, mean, squares, low, high = 0.0, 0.0, 0.0, np.nan, np.nan
        for i in range(min(b + k, length) - 1, b - 1, -1):
            n, mean, squares, low, high = _add(n, mean, squares, low, high, x[i])
            tails[0, i] = n
            tails[1, i] = mean
            tails[2, i] = squares
            tails[3, i] = low
            tails[4, i] = high
    r = 0
    n, mean, squares, low, high = 0.0, 0.0, 0.0, np.nan, np.nan
    for t in range(length):
        if r == 0:
            n, mean, squares, low, high = 0.0, 0.0, 0.0, np.nan, np.nan
        n, mean, squares, low, high = _add(n, mean, squares, low, high, x[t])
        if t >= k and r < k - 1:
            i = t - k + 1
            wn, wmean, wsquares = _join(tails[0, i], tails[1, i], tails[2, i], n, mean, squares)
            wlow, whigh = _lower(tails[3, i], low), _upper(tails[4, i], high)
        else:
            wn, wmean, wsquares, wlow, whigh = n, mean, squares, low, high
        enough = wn >= minp and wn > 0
        mean_out[t] = _mean(wn, wmean, minp)
        std_out[t] = _std(wn, wsquares, minp, ddof)
        min_out[t] = wlow if enough else np.nan
        max_out[t] = whigh if enough else np.nan
        r = 0 if r == k - 1 else r + 1


@njit(cache=True)
def window_batch(X, order, starts, windows, alphas, min_periods, ddof, targets, out_t):
    """The features of every sequence, rows ``order[starts[s]:starts[s + 1]]`` of ``X``.

    ``out_t`` is the transposed output, (n_features_out, n_samples): each
    feature is written to a contiguous row, at the sequence's own row numbers
    (interleaved sequences need no scatter of the whole array).
    ``targets[j, w, s]`` is the output row of statistic ``s`` of column ``j``
    over window ``w``, or -1 when it is not asked for.
    """
    n_columns = X.shape[1]
    longest = 0
    for s in range(starts.shape[0] - 1):
        longest = max(longest, starts[s + 1] - starts[s])
    x_all = np.empty(longest)
    tails_all = np.empty((5, longest))
    parts_all = np.empty((4, longest))
    for s in range(starts.shape[0] - 1):
        a = starts[s]
        length = starts[s + 1] - a
        rows = order[a:a + length]
        x = x_all[:length]
        tails = tails_all[:, :length]
        parts = parts_all[:, :length]
        for j in range(n_columns):
            for t in range(length):
                x[t] = X[rows[t], j]
            for w in range(windows.shape[0]):
                k = windows[w]
                minp = min_periods[w]
                target = targets[j, w]
                if target[MEAN] >= 0 or target[STD] >= 0 or target[MIN] >= 0 \
                        or target[MAX] >= 0:
                    _window_features(x, k, minp, ddof, tails, parts[0], parts[1], parts[2],
                                     parts[3])
                    for slot in (MEAN, STD, MIN, MAX):
                        if target[slot] >= 0:
                            row_out = out_t[target[slot]]
                            feature = parts[slot - MEAN]
                            for t in range(length):
                                row_out[rows[t]] = feature[t]
                if target[DIFF] >= 0:
                    row_out = out_t[target[DIFF]]
                    for t in range(length):
                        row_out[rows[t]] = x[t] - x[t - k] if t >= k else np.nan
                if target[EWM] >= 0:
                    row_out = out_t[target[EWM]]
                    weighted, old_weight, seen = 0.0, 0.0, 0.0
                    for t in range(length):
                        weighted, old_weight, seen = _ewm(weighted, old_weight, seen, x[t], t,
                                                          alphas[w])
                        row_out[rows[t]] = weighted if seen >= minp else np.nan


# -- stream ------------------------------------------------------------------------------------

@njit(cache=True)
def window_step(x, t, values, heads, tails, ewm, windows, alphas, min_periods, ddof,
                targets, out):
    """Features of row ``t`` (0-based within its sequence) of raw values ``x``, into ``out``.

    ``targets[j, w, s]`` is the index in ``out`` of statistic ``s`` of column
    ``j`` over window ``w``, or -1 when it is not asked for.
    """
    size = values.shape[1]
    for j in range(x.shape[0]):
        v = x[j]
        values[j, t % size] = v
        for w in range(windows.shape[0]):
            k = windows[w]
            minp = min_periods[w]
            target = targets[j, w]
            if target[MEAN] >= 0 or target[STD] >= 0 or target[MIN] >= 0 or target[MAX] >= 0:
                r = t % k
                head = heads[j, w]
                tail = tails[j, w]
                if r == 0:
                    head[0], head[1], head[2], head[3], head[4] = 0.0, 0.0, 0.0, np.nan, np.nan
                head[0], head[1], head[2], head[3], head[4] = _add(
                    head[0], head[1], head[2], head[3], head[4], v)
                if t >= k and r < k - 1:
                    i = r + 1
                    wn, wmean, wsquares = _join(tail[0, i], tail[1, i], tail[2, i],
                                                head[0], head[1], head[2])
                    wlow, whigh = _lower(tail[3, i], head[3]), _upper(tail[4, i], head[4])
                else:
                    wn, wmean, wsquares, wlow, whigh = head[0], head[1], head[2], head[3], head[4]
                enough = wn >= minp and wn > 0
                if target[MEAN] >= 0:
                    out[target[MEAN]] = _mean(wn, wmean, minp)
                if target[STD] >= 0:
                    out[target[STD]] = _std(wn, wsquares, minp, ddof)
                if target[MIN] >= 0:
                    out[target[MIN]] = wlow if enough else np.nan
                if target[MAX] >= 0:
                    out[target[MAX]] = whigh if enough else np.nan
                if r == k - 1:
                    # the block is complete: its tails, for the next k rows
                    n, mean, squares, low, high = 0.0, 0.0, 0.0, np.nan, np.nan
                    for i in range(k - 1, -1, -1):
                        n, mean, squares, low, high = _add(
                            n, mean, squares, low, high, values[j, (t - k + 1 + i) % size])
                        tail[0, i] = n
                        tail[1, i] = mean
                        tail[2, i] = squares
                        tail[3, i] = low
                        tail[4, i] = high
            if target[DIFF] >= 0:
                out[target[DIFF]] = v - values[j, (t - k) % size] if t >= k else np.nan
            if target[EWM] >= 0:
                state = ewm[j, w]
                state[0], state[1], state[2] = _ewm(state[0], state[1], state[2], v, t,
                                                    alphas[w])
                out[target[EWM]] = state[0] if state[2] >= minp else np.nan
