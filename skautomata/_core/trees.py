"""Compiled evaluators of a frame classifier's plain arrays: tree ensembles, linear models.

What a gradient-boosted or linear frame classifier computes for one row, from
the arrays a model file holds, with no scikit-learn object: the raw scores
(the sum of tree leaves, or ``coef @ x + intercept``), the link that turns
them into posteriors, and the scaled likelihood row the automaton takes.
Written to give scikit-learn's numbers: the same comparisons (a value equal
to a threshold goes left, NaN goes where the node says), the same order of
additions (the baseline first, then the trees in boosting order), the same
link formulas. No ``fastmath``: reassociation would change the sums.

Tree arrays (all trees concatenated; tree ``t`` holds the nodes
``starts[t]:starts[t + 1]``, children are indices within their tree):
``feature``, ``threshold``, ``left``, ``right``, ``is_leaf``, ``value``,
``nan_left`` (NaN goes to the left child), packed for the walk by
:func:`pack_trees`. Tree ``t`` adds to raw score ``t % n_per_iteration``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: links from raw scores to class posteriors
SIGMOID, SOFTMAX, OVR = 0, 1, 2
LINKS = {"sigmoid": SIGMOID, "softmax": SOFTMAX, "ovr": OVR}


def pack_trees(starts, feature, threshold, left, right, is_leaf, value, nan_left):
    """The node arrays packed for the walk: (roots, ints, floats).

    ``ints[i] = (feature or -1 on a leaf, left, right, the child NaN goes to)``
    (int32, children as absolute node indices) and ``floats[i]`` the
    threshold of an inner node or the value of a leaf: one node's fields side
    by side, 24 bytes a node, so a large ensemble stays in cache.
    """
    n = feature.shape[0]
    if n >= 2**31:  # pragma: no cover - far beyond any model file's bound
        raise ValueError("too many tree nodes")
    offset = np.repeat(starts[:-1], np.diff(starts))
    ints = np.empty((n, 4), dtype=np.int32)
    leaf = is_leaf.astype(bool)
    ints[:, 0] = np.where(leaf, -1, feature)
    ints[:, 1] = np.where(leaf, -1, offset + left)
    ints[:, 2] = np.where(leaf, -1, offset + right)
    ints[:, 3] = np.where(nan_left.astype(bool), ints[:, 1], ints[:, 2])
    floats = np.ascontiguousarray(np.where(leaf, value, threshold), dtype=np.float64)
    return np.ascontiguousarray(starts[:-1], dtype=np.int64), ints, floats


@njit(cache=True)
def _leaf(x, node, ints, floats):
    while True:
        f = ints[node, 0]
        if f < 0:
            return floats[node]
        v = x[f]
        if v <= floats[node]:
            node = ints[node, 1]
        elif v != v:
            node = ints[node, 3]
        else:
            node = ints[node, 2]


@njit(cache=True)
def tree_raw_row(x, roots, ints, floats, baseline, raw):
    """raw[k] = baseline[k] + the leaves of the trees of score k, in boosting order
    (tree ``t`` adds to score ``t % K``)."""
    K = baseline.shape[0]
    for k in range(K):
        raw[k] = baseline[k]
    for t in range(roots.shape[0]):
        raw[t % K] += _leaf(x, roots[t], ints, floats)


@njit(cache=True)
def tree_raw(X, roots, ints, floats, baseline):
    """:func:`tree_raw_row` for every row of X: shape (n, n_per_iteration)."""
    out = np.empty((X.shape[0], baseline.shape[0]))
    for i in range(X.shape[0]):
        tree_raw_row(X[i], roots, ints, floats, baseline, out[i])
    return out


@njit(cache=True)
def tree_emission_row(x, roots, ints, floats, baseline, link, classes, prior, floor, weight,
                      raw, given, out):
    """:func:`tree_raw_row`, :func:`link_row` and :func:`scaled_likelihood_row` in one call."""
    tree_raw_row(x, roots, ints, floats, baseline, raw)
    link_row(raw, link, given)
    return scaled_likelihood_row(given, classes, prior, floor, weight, out)


@njit(cache=True)
def linear_emission_row(x, coef, intercept, link, classes, prior, floor, weight, raw, given,
                        out):
    """:func:`linear_raw_row`, :func:`link_row` and :func:`scaled_likelihood_row` in one call."""
    linear_raw_row(x, coef, intercept, raw)
    link_row(raw, link, given)
    return scaled_likelihood_row(given, classes, prior, floor, weight, out)


@njit(cache=True)
def linear_raw_row(x, coef, intercept, raw):
    """raw[k] = sum_j coef[k, j] x[j] + intercept[k]."""
    for k in range(coef.shape[0]):
        s = 0.0
        for j in range(coef.shape[1]):
            s += coef[k, j] * x[j]
        raw[k] = s + intercept[k]


@njit(cache=True)
def _expit(r):
    return 1.0 / (1.0 + math.exp(-r))


@njit(cache=True)
def link_row(raw, link, proba):
    """Class posteriors of one row's raw scores (sigmoid: one score, two classes)."""
    if link == SIGMOID:
        p = _expit(raw[0])
        proba[1] = p
        proba[0] = 1.0 - p
    elif link == SOFTMAX:
        peak = raw[0]
        for k in range(1, raw.shape[0]):
            if raw[k] > peak:
                peak = raw[k]
        total = 0.0
        for k in range(raw.shape[0]):
            proba[k] = math.exp(raw[k] - peak)
            total += proba[k]
        for k in range(raw.shape[0]):
            proba[k] /= total
    else:  # one-vs-rest sigmoids, normalised (uniform if all are zero)
        total = 0.0
        for k in range(raw.shape[0]):
            proba[k] = _expit(raw[k])
            total += proba[k]
        if total == 0.0:
            for k in range(raw.shape[0]):
                proba[k] = 1.0
            total = raw.shape[0]
        for k in range(raw.shape[0]):
            proba[k] /= total


def link_rows(raw: np.ndarray, link: int) -> np.ndarray:
    """:func:`link_row` for every row, with numpy (the batch path, as scikit-learn does it)."""
    from scipy.special import expit

    if link == SIGMOID:
        p = expit(raw[:, 0])
        return np.column_stack([1 - p, p])
    if link == SOFTMAX:
        e = np.exp(raw - raw.max(axis=1, keepdims=True))
        return e / e.sum(axis=1, keepdims=True)
    p = expit(raw)
    total = p.sum(axis=1, keepdims=True)
    zero = total[:, 0] == 0
    p[zero] = 1.0
    total[zero] = raw.shape[1]
    return p / total


@njit(cache=True)
def scaled_likelihood_row(given, classes, prior, floor, weight, out):
    """One row of an automaton's classifier emission, as the batch path computes it.

    ``given``: the classifier's posteriors over its ``classes``; ``out[z]``
    becomes exp(g (log P'(z | x) - log P'(z)) - peak), P' = (1 - f) P + f / N
    the floored posterior and prior, and the peak is returned (the step's log
    scale). A row of zero posteriors is uninformative (the prior).
    """
    N = prior.shape[0]
    for z in range(N):
        out[z] = 0.0
    for c in range(classes.shape[0]):
        out[classes[c]] = given[c]
    total = 0.0
    for z in range(N):
        total += out[z]
    peak = -np.inf
    for z in range(N):
        p = out[z] / total if total > 0 else prior[z]
        p = (1 - floor) * p + floor / N
        floored = (1 - floor) * prior[z] + floor / N
        lp = weight * (math.log(p) - math.log(floored)) if p > 0 else -np.inf
        out[z] = lp
        if lp > peak:
            peak = lp
    if not math.isfinite(peak):
        peak = 0.0
    for z in range(N):
        out[z] = math.exp(out[z] - peak)
    return peak
