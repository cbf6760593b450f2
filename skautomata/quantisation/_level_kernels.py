"""The levels of one feature from its class densities, compiled (Eq. 10, 12, 13).

:func:`feature_levels` computes in one call what
:func:`~skautomata.quantisation._levels.initial_cut_points`,
:func:`~skautomata.quantisation._levels.interval_masses`,
:func:`~skautomata.quantisation._levels.posteriors` and
:func:`~skautomata.quantisation._levels.merge_dominated` compute with
:class:`~skautomata.quantisation._kde.DensityStack`, with the same
floating-point operations in the same order (numpy's pairwise sums
included), so that the levels are the same bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kde_kernels import _pairwise_sum
from ._levels import _TIE_TOLERANCE


@njit(cache=True, nogil=True)
def _quantile(grid, pdf, cdf, a, size, p):
    """``DensityStack.quantile`` of the density on nodes ``a .. a + size - 1`` at ``p``."""
    # np.searchsorted(side="left"): the first node with cdf >= p
    lo, hi = a, a + size
    while lo < hi:
        mid = (lo + hi) // 2
        if cdf[mid] < p:
            lo = mid + 1
        else:
            hi = mid
    i = min(max(lo - a, 1), size - 1) + a - 1
    c0 = cdf[i]
    span = cdf[i + 1] - c0
    u = (p - c0) / span if span > 0 else 0.0
    u = min(max(u, 0.0), 1.0)
    f0, f1 = pdf[i], pdf[i + 1]
    total = f0 + f1
    t = u
    if total > 0:
        alpha, beta = (f1 - f0) / total, 2.0 * f0 / total
        denom = beta + math.sqrt(max(beta * beta + 4.0 * alpha * u, 0.0))
        if denom > 0:
            t = 2.0 * u / denom
    g0 = grid[i]
    return g0 + min(max(t, 0.0), 1.0) * (grid[i + 1] - g0)


@njit(cache=True, nogil=True)
def _cdf(grid, pdf, cdf, a, size, x):
    """``DensityStack.cdf`` of the density on nodes ``a .. a + size - 1`` at ``x``."""
    start, stop = grid[a], grid[a + size - 1]
    if x <= start:
        return 0.0
    if x >= stop:
        return 1.0
    step = grid[a + 1] - start
    pos = math.floor((x - start) / step)
    i = int(min(max(pos, 0.0), size - 2.0)) + a
    t = min(max((x - grid[i]) / step, 0.0), 1.0)
    f0, f1 = pdf[i], pdf[i + 1]
    total = f0 + f1
    g = (2.0 * f0 * t + (f1 - f0) * t * t) / total if total > 0 else t
    c0 = cdf[i]
    return c0 + (cdf[i + 1] - c0) * g


@njit(cache=True, nogil=True)
def _posteriors(mass, prior):
    """``_levels.posteriors``: P(z | level), the prior where a level has no mass."""
    n_levels, n_classes = mass.shape
    joint = mass * prior
    out = np.empty_like(joint)
    for i in range(n_levels):
        total = _pairwise_sum(joint[i], 0, n_classes)
        for z in range(n_classes):
            out[i, z] = joint[i, z] / total if total > 0 else prior[z]
    return out, joint


@njit(cache=True, nogil=True)
def _levels(grid, pdf, cdf, first, size, members, probabilities, finite_share, prior, merge):
    n_members, n_p = members.shape[0], probabilities.shape[0]
    points = np.empty(n_members * n_p)
    for m in range(n_members):
        for k in range(n_p):
            points[m * n_p + k] = _quantile(grid, pdf, cdf, first[m], size[m], probabilities[k])
    points.sort()
    keep = np.ones(points.shape[0], dtype=np.bool_)
    for k in range(1, points.shape[0]):
        keep[k] = points[k] != points[k - 1]
    cuts = points[keep]
    n_levels, n_classes = cuts.shape[0] + 1, prior.shape[0]
    mass = np.zeros((n_levels, n_classes))
    for m in range(n_members):
        z = members[m]
        below = 0.0  # F at -inf
        for i in range(n_levels):
            above = _cdf(grid, pdf, cdf, first[m], size[m], cuts[i]) if i < n_levels - 1 \
                else 1.0
            mass[i, z] = max((above - below) * finite_share[z], 0.0)
            below = above
    initial, joint = _posteriors(mass, prior)
    if not merge:
        return cuts, mass, initial, cuts, mass
    # merge_dominated, step for step
    prior_dominant = np.argmax(prior)
    starts = np.empty(n_levels, dtype=np.int64)
    starts[0] = 0
    n_starts = 1
    run = np.empty(n_classes)
    merged = False  # whether `run` holds a merged level
    dominant = _dominant_alone(joint[0], prior_dominant)
    for i in range(1, n_levels):
        row = initial[i]
        best = row[0]
        for z in range(1, n_classes):
            best = max(best, row[z])
        if row[dominant] >= best - _TIE_TOLERANCE:
            if not merged:
                run[:] = joint[starts[n_starts - 1]]
                merged = True
            total, dominant = 0.0, 0
            for z in range(n_classes):
                run[z] = run[z] + joint[i, z]
                total += run[z]
                if run[z] > run[dominant]:
                    dominant = z
            if not total > 0:
                dominant = prior_dominant
        else:
            starts[n_starts] = i
            n_starts += 1
            merged = False
            dominant = _dominant_alone(joint[i], prior_dominant)
    if n_starts == n_levels:
        return cuts, mass, initial, cuts, mass
    kept = np.empty(n_starts - 1)
    merged_mass = np.empty((n_starts, n_classes))
    rest = np.empty(n_levels)
    for s in range(n_starts):
        if s:
            kept[s - 1] = cuts[starts[s] - 1]
        a = starts[s]
        end = starts[s + 1] if s + 1 < n_starts else n_levels
        for z in range(n_classes):
            # np.add.reduceat: the first row plus the pairwise sum of the others
            for i in range(a + 1, end):
                rest[i - a - 1] = mass[i, z]
            merged_mass[s, z] = mass[a, z] + _pairwise_sum(rest, 0, end - a - 1) \
                if end - a > 1 else mass[a, z]
    return cuts, mass, initial, kept, merged_mass


@njit(cache=True, nogil=True)
def _dominant_alone(joint_row, prior_dominant):
    """The first arg-max of a level's prior-weighted masses; the prior's without mass."""
    best = 0
    positive = False
    for z in range(joint_row.shape[0]):
        positive |= joint_row[z] > 0
        if joint_row[z] > joint_row[best]:
            best = z
    return best if positive else prior_dominant


def feature_levels(grid, pdf, cdf, first, size, members, probabilities, finite_share, prior,
                   merge):
    """The initial and (with ``merge``) the Eq. 13-merged levels of one feature.

    Parameters
    ----------
    grid, pdf, cdf : ndarray
        The nodes of every fitted class's density, end to end.
    first, size : ndarray of int64
        Per fitted class, its first node and number of nodes.
    members : ndarray of int64
        The class of each fitted density (classes without finite values have none).
    probabilities : ndarray
        The probability grid p_j, sorted.
    finite_share, prior : ndarray of shape (n_classes,)
        Each class's share of finite values, and P(z).
    merge : bool
        Apply Eq. 13.

    Returns
    -------
    cuts, mass, posteriors, merged_cuts, merged_mass
        The initial cut points, interval masses and posteriors; the cut
        points and masses after merging (the initial ones without ``merge``).
    """
    return _levels(grid, pdf, cdf, first, size, members, probabilities,
                   np.asarray(finite_share, dtype=float), prior, bool(merge))
