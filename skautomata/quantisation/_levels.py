"""Quantisation levels of one signal: initial cut points (Eq. 12) and merging (Eq. 13).

A quantiser of one feature is held as its sorted interior cut points and an
interval *mass* matrix ``mass[i, z] = P(x in Q(i), x finite | z)``. The
posterior of a level (Eq. 10) is the mass weighted by the class prior and
normalised; merging two adjacent levels adds their masses, so the posterior
of a merged level is always re-evaluated from the union (as the paper asks)
and never averaged.
"""

from __future__ import annotations

import numpy as np

# Posterior comparisons (Eq. 13) tolerate this much rounding.
_TIE_TOLERANCE = 1e-12


def initial_cut_points(densities, probabilities) -> np.ndarray:
    """Sorted distinct x with F_z(x) = p_j for every class z and grid probability p_j.

    ``densities`` holds one fitted density per class, or ``None`` for a class
    without finite samples (it contributes no cut point).
    """
    points = [d.quantile(probabilities) for d in densities if d is not None]
    if not points:
        return np.empty(0)
    return np.unique(np.concatenate(points))


def interval_masses(densities, finite_share, cut_points) -> np.ndarray:
    """``mass[i, z]`` for the intervals (-inf, c_0], (c_0, c_1], ..., (c_last, inf)."""
    edges = np.concatenate([[-np.inf], cut_points, [np.inf]])
    mass = np.zeros((len(edges) - 1, len(densities)))
    for z, density in enumerate(densities):
        if density is None:
            continue
        cdf = density.cdf_at(edges)
        mass[:, z] = np.diff(cdf) * finite_share[z]
    return np.maximum(mass, 0.0)


def posteriors(mass: np.ndarray, prior: np.ndarray) -> np.ndarray:
    """Eq. 10: P(z | level) from masses and the class prior; the prior where a level has no mass."""
    joint = mass * prior
    total = joint.sum(axis=1, keepdims=True)
    safe = np.where(total > 0, total, 1.0)
    return np.where(total > 0, joint / safe, prior)


def merge_dominated(cut_points: np.ndarray, mass: np.ndarray, prior: np.ndarray):
    """Eq. 13, left to right: absorb the next level while the current level's class dominates it.

    The merged level's posterior is re-evaluated (from the summed masses)
    before the comparison with the level after it. Returns the remaining cut
    points and masses. ``mass`` and ``prior`` are finite and non-negative.
    """
    post = posteriors(mass, prior)
    # a few dozen levels of a few classes: Python floats cost less than numpy calls on rows
    threshold = (post.max(axis=1) - _TIE_TOLERANCE).tolist()
    post_rows, joint_rows = post.tolist(), (mass * prior).tolist()
    prior_dominant = int(np.argmax(prior))
    keep = np.ones(mass.shape[0], dtype=bool)  # keep[i]: level i starts a new level
    run = joint_rows[0]
    dominant = _dominant(run, prior_dominant)
    for i in range(1, mass.shape[0]):
        if post_rows[i][dominant] >= threshold[i]:
            keep[i] = False
            run = [a + b for a, b in zip(run, joint_rows[i])]
        else:
            run = joint_rows[i]
        dominant = _dominant(run, prior_dominant)
    starts = np.flatnonzero(keep)
    return cut_points[starts[1:] - 1], np.add.reduceat(mass, starts, axis=0)


def _dominant(joint_row: list, prior_dominant: int) -> int:
    """Arg-max (the first) of the posterior of a level given its prior-weighted masses; the
    prior's when the level has no mass."""
    if not sum(joint_row) > 0:
        return prior_dominant
    return max(range(len(joint_row)), key=joint_row.__getitem__)


def merge_uninformative(cut_points: np.ndarray, mass: np.ndarray, prior: np.ndarray,
                        min_confidence: float):
    """Merge levels whose largest posterior is below ``min_confidence`` into a neighbour.

    The least confident level goes first, into the adjacent level holding
    more probability mass (the "confining" one); Eq. 13 is applied again
    after each merge, until every level is confident enough or one is left.
    """
    cut_points, mass = merge_dominated(cut_points, mass, prior)
    while mass.shape[0] > 1:
        confidence = posteriors(mass, prior).max(axis=1)
        worst = int(np.argmin(confidence))
        if confidence[worst] >= min_confidence:
            break
        weight = (mass * prior).sum(axis=1)
        if worst == 0:
            into = 1
        elif worst == mass.shape[0] - 1:
            into = worst - 1
        else:
            into = worst - 1 if weight[worst - 1] >= weight[worst + 1] else worst + 1
        lo, hi = min(worst, into), max(worst, into)
        mass = np.vstack([mass[:lo], mass[lo] + mass[hi], mass[hi + 1:]])
        cut_points = np.delete(cut_points, lo)
        cut_points, mass = merge_dominated(cut_points, mass, prior)
    return cut_points, mass
