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

from ._kde import DensityStack

# Posterior comparisons (Eq. 13) tolerate this much rounding.
_TIE_TOLERANCE = 1e-12


def initial_cut_points(stack: DensityStack | None, probabilities) -> np.ndarray:
    """Sorted distinct x with F_z(x) = p_j for every class z and grid probability p_j.

    ``stack`` holds the fitted density of every class with finite samples
    (``None`` when no class has one: no cut point).
    """
    if stack is None:
        return np.empty(0)
    points = np.sort(stack.quantile(probabilities), axis=None)
    return points[np.concatenate([[True], points[1:] != points[:-1]])]  # np.unique, unwrapped


def interval_masses(stack: DensityStack | None, finite_share, cut_points) -> np.ndarray:
    """``mass[i, z]`` for the intervals (-inf, c_0], (c_0, c_1], ..., (c_last, inf).

    ``finite_share[z]``: the share of finite values in class z; classes
    outside ``stack.members`` get no mass.
    """
    edges = np.concatenate([[-np.inf], cut_points, [np.inf]])
    mass = np.zeros((len(edges) - 1, len(finite_share)))
    if stack is not None:
        members = stack.members
        share = np.asarray(finite_share, dtype=float)[members, None]
        cdf = stack.cdf(edges)
        mass[:, members] = ((cdf[:, 1:] - cdf[:, :-1]) * share).T
    return np.maximum(mass, 0.0)


def posteriors(mass: np.ndarray, prior: np.ndarray) -> np.ndarray:
    """Eq. 10: P(z | level) from masses and the class prior; the prior where a level has no mass."""
    joint = mass * prior
    total = joint.sum(axis=1, keepdims=True)
    safe = np.where(total > 0, total, 1.0)
    return np.where(total > 0, joint / safe, prior)


def merge_dominated(cut_points: np.ndarray, mass: np.ndarray, prior: np.ndarray, post=None):
    """Eq. 13, left to right: absorb the next level while the current level's class dominates it.

    The merged level's posterior is re-evaluated (from the summed masses)
    before the comparison with the level after it. Returns the remaining cut
    points and masses. ``mass`` and ``prior`` are finite and non-negative;
    ``post``: ``posteriors(mass, prior)``, when already computed.
    """
    if post is None:
        post = posteriors(mass, prior)
    joint = mass * prior
    # a few dozen levels of a few classes: Python floats cost less than numpy calls on rows
    threshold = (np.maximum.reduce(post, axis=1) - _TIE_TOLERANCE).tolist()
    post_rows, joint_rows = post.tolist(), joint.tolist()
    prior_dominant = int(np.argmax(prior))
    # the dominant class of each level alone (joint >= 0: a positive sum is a positive entry)
    alone = np.where((joint > 0).any(axis=1), np.argmax(joint, axis=1), prior_dominant).tolist()
    starts = [0]  # the levels that start a new level
    run = None  # the prior-weighted masses of a merged level, None while it is one level
    dominant = alone[0]
    for i in range(1, mass.shape[0]):
        if post_rows[i][dominant] >= threshold[i]:
            base = joint_rows[starts[-1]] if run is None else run
            run = [a + b for a, b in zip(base, joint_rows[i])]
            # the first arg-max of the merged level's posterior; the prior's without mass
            dominant = run.index(max(run)) if sum(run) > 0 else prior_dominant
        else:
            starts.append(i)
            run, dominant = None, alone[i]
    if len(starts) == mass.shape[0]:
        return cut_points, mass
    starts = np.array(starts)
    return cut_points[starts[1:] - 1], np.add.reduceat(mass, starts, axis=0)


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
