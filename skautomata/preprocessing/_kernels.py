"""Compiled kernels of the causal window features, in batch and one row at a time.

The batch kernel runs along each sequence column by column, with the whole
sequence at hand (x_{t-k} is a plain index); the stream step keeps the same
state for one row at a time in ring buffers. Both update every statistic
through the same small functions in the same order, so they give the same
numbers, bit for bit.

Per column and window:

* mean and std: the count of non-missing values in the window, their mean
  and their sum of squared deviations, by Welford's update (one value in,
  one out per step). Every k steps, when the window is a fresh block of k
  rows, the three are recomputed from the block in two passes, so the
  rounding of the updates never builds up over a long sequence (O(k) every k
  steps: O(1) amortised).
* a run: the last observed value and how many consecutive observations
  equal it. When the run covers the window's observations the window is
  constant: its mean is that value and its spread exactly zero (the updates
  would leave a residue of 1e-17, whose square root is 3e-9), as pandas does.
* min and max: a monotonic deque of row numbers.
* ewm: pandas' ``ewm(span=k, adjust=False)`` recursion: the weighted mean,
  the weight of the old mean and the count of observations.

Stream state of one sequence (``p`` columns, ``m`` windows, ``K`` the largest window):
``values`` (p, K + 1) the ring of the last K + 1 raw values, row t at
``t % (K + 1)``; ``moments`` (p, m, 3); ``ewm`` (p, m, 3); ``runs`` (p, 2);
``deques`` (p, m, 2, K + 3): for min (slot 0) and max (slot 1), head, size
and the window's count of non-missing values, then a ring of row numbers.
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
    moments = np.zeros((n_columns, n_windows, 3))
    ewm = np.zeros((n_columns, n_windows, 3))
    runs = np.zeros((n_columns, 2))
    deques = np.zeros((n_columns, n_windows, 2, largest + 3), dtype=np.int64)
    return values, moments, ewm, runs, deques


# -- the updates both paths share ------------------------------------------------------------

@njit(cache=True, inline="always")
def _add(n, mean, squares, v):
    n += 1.0
    delta = v - mean
    mean += delta / n
    squares += delta * (v - mean)
    return n, mean, squares


@njit(cache=True, inline="always")
def _remove(n, mean, squares, old):
    n -= 1.0
    if n > 0:
        delta = old - mean
        mean -= delta / n
        squares -= delta * (old - mean)
    else:
        mean = 0.0
        squares = 0.0
    return n, mean, squares


@njit(cache=True)
def _block(x):
    """Exact count, mean and squared deviations of the non-missing values of ``x``."""
    n = 0
    total = 0.0
    for v in x:
        if v == v:
            n += 1
            total += v
    if n == 0:
        return 0.0, 0.0, 0.0
    mean = total / n
    squares = 0.0
    for v in x:
        if v == v:
            squares += (v - mean) * (v - mean)
    return float(n), mean, squares


@njit(cache=True, inline="always")
def _run(run_value, run_count, v):
    if v == v:
        if run_count > 0 and v == run_value:
            return run_value, run_count + 1.0
        return v, 1.0
    return run_value, run_count


@njit(cache=True, inline="always")
def _mean(n, mean, run_value, run_count, minp):
    if n < minp or n <= 0:
        return np.nan
    return run_value if run_count >= n else mean


@njit(cache=True, inline="always")
def _std(n, squares, run_count, minp, ddof):
    if n < minp or n <= 0 or n <= ddof:
        return np.nan
    return 0.0 if run_count >= n else math.sqrt(max(squares, 0.0) / (n - ddof))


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
def _moment_features(x, run_value, run_count, k, minp, ddof, mean_out, std_out):
    n, mean, squares = 0.0, 0.0, 0.0
    for t in range(x.shape[0]):
        if t >= k:
            old = x[t - k]
            if old == old:
                n, mean, squares = _remove(n, mean, squares, old)
        v = x[t]
        if v == v:
            n, mean, squares = _add(n, mean, squares, v)
        if (t + 1) % k == 0:
            n, mean, squares = _block(x[t - k + 1:t + 1])
        mean_out[t] = _mean(n, mean, run_value[t], run_count[t], minp)
        std_out[t] = _std(n, squares, run_count[t], minp, ddof)


@njit(cache=True)
def _extreme_features(x, k, minp, is_max, out, deque):
    """Sliding min or max of the non-missing values (a monotonic deque of row numbers)."""
    head, tail, n = 0, 0, 0
    for t in range(x.shape[0]):
        if t >= k and x[t - k] == x[t - k]:
            n -= 1
        while head < tail and deque[head] <= t - k:
            head += 1
        v = x[t]
        if v == v:
            n += 1
            while head < tail and ((x[deque[tail - 1]] <= v) if is_max
                                   else (x[deque[tail - 1]] >= v)):
                tail -= 1
            deque[tail] = t
            tail += 1
        out[t] = x[deque[head]] if n >= minp and n > 0 else np.nan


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
    run_value_all = np.empty(longest)
    run_count_all = np.empty(longest)
    first_all = np.empty(longest)
    second_all = np.empty(longest)
    deque = np.empty(longest, dtype=np.int64)
    for s in range(starts.shape[0] - 1):
        a = starts[s]
        length = starts[s + 1] - a
        rows = order[a:a + length]
        x = x_all[:length]
        run_value = run_value_all[:length]
        run_count = run_count_all[:length]
        first = first_all[:length]
        second = second_all[:length]
        for j in range(n_columns):
            value, count = 0.0, 0.0
            for t in range(length):
                x[t] = X[rows[t], j]
                value, count = _run(value, count, x[t])
                run_value[t] = value
                run_count[t] = count
            for w in range(windows.shape[0]):
                k = windows[w]
                minp = min_periods[w]
                target = targets[j, w]
                if target[MEAN] >= 0 or target[STD] >= 0:
                    _moment_features(x, run_value, run_count, k, minp, ddof, first, second)
                    for slot, feature in ((MEAN, first), (STD, second)):
                        if target[slot] >= 0:
                            row_out = out_t[target[slot]]
                            for t in range(length):
                                row_out[rows[t]] = feature[t]
                for slot in (MIN, MAX):
                    if target[slot] >= 0:
                        _extreme_features(x, k, minp, slot == MAX, first, deque)
                        row_out = out_t[target[slot]]
                        for t in range(length):
                            row_out[rows[t]] = first[t]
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
def _slide_extreme(values, deque, t, k, v, is_max):
    """Slide one column's monotonic deque to row t; the extreme's row, or -1 if too few values.

    ``deque``: head, size, the window's count of non-missing values, then a
    ring of k row numbers. ``values`` is the column's ring of raw values,
    row t already in it.
    """
    size = values.shape[0]
    capacity = deque.shape[0] - 3
    head = deque[0]
    count = deque[1]
    if t >= k and values[(t - k) % size] == values[(t - k) % size]:
        deque[2] -= 1
    while count > 0 and deque[3 + head] <= t - k:
        head = (head + 1) % capacity
        count -= 1
    if v == v:
        deque[2] += 1
        while count > 0:
            old = values[deque[3 + (head + count - 1) % capacity] % size]
            if (old <= v) if is_max else (old >= v):
                count -= 1
            else:
                break
        deque[3 + (head + count) % capacity] = t
        count += 1
    deque[0] = head
    deque[1] = count
    return deque[3 + head] if count > 0 else -1


@njit(cache=True)
def window_step(x, t, values, moments, ewm, runs, deques, windows, alphas, min_periods,
                ddof, targets, out):
    """Features of row ``t`` (0-based within its sequence) of raw values ``x``, into ``out``.

    ``targets[j, w, s]`` is the index in ``out`` of statistic ``s`` of column
    ``j`` over window ``w``, or -1 when it is not asked for.
    """
    size = values.shape[1]
    for j in range(x.shape[0]):
        v = x[j]
        values[j, t % size] = v
        runs[j, 0], runs[j, 1] = _run(runs[j, 0], runs[j, 1], v)
        for w in range(windows.shape[0]):
            k = windows[w]
            minp = min_periods[w]
            target = targets[j, w]
            moment = moments[j, w]
            if target[MEAN] >= 0 or target[STD] >= 0:
                n, mean, squares = moment[0], moment[1], moment[2]
                if t >= k:
                    old = values[j, (t - k) % size]
                    if old == old:
                        n, mean, squares = _remove(n, mean, squares, old)
                if v == v:
                    n, mean, squares = _add(n, mean, squares, v)
                if (t + 1) % k == 0:
                    block = np.empty(k)
                    for i in range(k):
                        block[i] = values[j, (t - k + 1 + i) % size]
                    n, mean, squares = _block(block)
                moment[0], moment[1], moment[2] = n, mean, squares
                if target[MEAN] >= 0:
                    out[target[MEAN]] = _mean(n, mean, runs[j, 0], runs[j, 1], minp)
                if target[STD] >= 0:
                    out[target[STD]] = _std(n, squares, runs[j, 1], minp, ddof)
            for slot in (MIN, MAX):
                if target[slot] >= 0:
                    deque = deques[j, w, slot - MIN, :k + 3]
                    row = _slide_extreme(values[j], deque, t, k, v, slot == MAX)
                    enough = deque[2] >= minp and row >= 0
                    out[target[slot]] = values[j, row % size] if enough else np.nan
            if target[DIFF] >= 0:
                out[target[DIFF]] = v - values[j, (t - k) % size] if t >= k else np.nan
            if target[EWM] >= 0:
                state = ewm[j, w]
                state[0], state[1], state[2] = _ewm(state[0], state[1], state[2], v, t,
                                                    alphas[w])
                out[target[EWM]] = state[0] if state[2] >= minp else np.nan
