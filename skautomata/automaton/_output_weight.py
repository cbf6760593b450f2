"""Choosing the output weight (and the joint back-off) by cross-validation over whole sequences.

The output weight g is an exponent on the output likelihood (1 = the paper).
A product of many per-column likelihoods, joint counts read as certain, or a
classifier's in-sample posteriors make the observer over-confident; g < 1
tempers them. ``output_weight="auto"`` picks g from :data:`OUTPUT_WEIGHT_GRID`
by the held-out log-loss of the causal observer: the training sequences are
split into folds (whole sequences, or contiguous pieces of them when there
are too few), every fold's model is identified on the other folds only —
an estimator output model is refitted there too, so its posteriors are
out-of-fold — and each candidate g filters the held-out fold.

For the joint model with ``joint_smoothing="auto"`` the same held-out
log-loss chooses g together with the back-off strength a from
:data:`JOINT_SMOOTHING_GRID`: a = 1 (the joint tuple counts with
Witten-Bell back-off) or a = inf (no joint counts: the factorised model).
A tempered g shrinks every likelihood ratio alike; it cannot tell tuple
counts that carry over to new sequences from counts of a coincidence of the
training period (an interaction between columns that a shift between
recordings breaks), which the joint model then trusts as much as the
per-column evidence, so that the belief goes wrong with confidence.
Sequences the counts never saw decide whether the joint model earns its
extra parameters: the factorised model replaces it when its held-out
log-loss is lower by more than one standard error of the per-fold
differences (a gain within the noise of the folds keeps the paper's
counts). The fold models are counted once; each a only re-weights the
stored counts. Intermediate strengths and a plain arg-min were tried on the
orchard and the shared real data: they moved the choice from fold to fold
on noise, and cost accuracy there.
"""

from __future__ import annotations

import numpy as np

from .._core import forward_filter
from ._steps import LabelledSteps

OUTPUT_WEIGHT_GRID = (0.01, 0.015, 0.02, 0.03, 0.05, 0.08, 0.12, 0.18, 0.25, 0.35, 0.5, 0.7, 1.0,
                      1.4)
_LOG_LOSS_FLOOR = 1e-15


def sequence_folds(starts: np.ndarray, n_folds: int) -> tuple[np.ndarray, np.ndarray]:
    """Fold and piece of every row (sequence-major order).

    With at least ``n_folds`` sequences, whole sequences go to folds
    (largest first, each to the fold with fewest rows); otherwise every
    sequence is cut into ``n_folds`` contiguous pieces and piece c goes to
    fold c. ``piece`` numbers the contiguous runs that stay one sequence.

    Examples
    --------
    >>> import numpy as np
    >>> fold, piece = sequence_folds(np.array([0, 6]), 3)
    >>> fold.tolist(), piece.tolist()
    ([0, 0, 1, 1, 2, 2], [0, 0, 1, 1, 2, 2])
    """
    lengths = np.diff(starts)
    n = int(starts[-1])
    seq = np.repeat(np.arange(len(lengths)), lengths)
    if len(lengths) >= n_folds:
        fold_of_seq = np.empty(len(lengths), dtype=np.int64)
        load = np.zeros(n_folds)
        for s in np.argsort(-lengths, kind="stable"):
            f = int(np.argmin(load))
            fold_of_seq[s] = f
            load[f] += lengths[s]
        return fold_of_seq[seq], seq
    position = np.arange(n) - starts[seq]
    fold = (position * n_folds) // np.maximum(lengths[seq], 1)
    return fold.astype(np.int64), seq * n_folds + fold


def _starts_of(piece: np.ndarray) -> np.ndarray:
    change = np.flatnonzero(piece[1:] != piece[:-1]) + 1
    return np.concatenate([[0], change, [len(piece)]]).astype(np.int64)


def held_out_log_loss(fit_fold, outputs, steps: LabelledSteps, n_folds: int,
                      grid=OUTPUT_WEIGHT_GRID, tuning_grid=None, per_fold=False):
    """Mean held-out log-loss of the causal observer for each output weight in ``grid``.

    ``fit_fold(outputs, steps)`` identifies a :class:`BehaviouralModel` from
    the training part of a fold. Folds whose training part lacks a state are
    kept (that state then has no data there); a fold with fewer than two
    states in training is skipped. Returns NaN for every weight when no fold
    could be used.

    With ``tuning_grid`` (an output model's :meth:`~OutputModel.tuning_grid`),
    every fold model is also set to each candidate in it
    (:meth:`~OutputModel.set_tuning`, no refit) and the result has shape
    ``(len(tuning_grid), len(grid))``; otherwise
    shape ``(len(grid),)``. ``per_fold=True`` returns also the mean
    log-loss of every scored fold (the same shape after a leading fold axis).
    """
    fold, piece = sequence_folds(steps.starts, n_folds)
    candidates = (None,) if tuning_grid is None else tuple(tuning_grid)
    total = np.zeros((len(candidates), len(grid)))
    n_scored = 0
    folds = []
    for f in range(n_folds):
        train, test = np.flatnonzero(fold != f), np.flatnonzero(fold == f)
        if test.size == 0 or np.unique(steps.Z[train]).size < 2:
            continue
        part = LabelledSteps(Z=steps.Z[train], V=steps.V[train],
                             starts=_starts_of(piece[train]), weight=steps.weight,
                             mask=steps.mask)
        model = fit_fold(outputs[train], part)
        test_starts = _starts_of(piece[test])
        z_test = steps.Z[test]
        rows = np.arange(test.size)
        before = total.copy()
        for r, candidate in enumerate(candidates):
            if candidate is not None:
                model.output_model.set_tuning(candidate)
            model.set_output_weight(1.0)
            frame = model.output_model.frame(outputs[test], steps.V[test])
            for i, g in enumerate(grid):
                model.set_output_weight(g)
                weighted = frame.weighted(g)
                filtered = forward_filter(weighted.W, steps.V[test], test_starts, weighted.O,
                                          model.kernel)[0]
                p = filtered[rows, z_test]
                total[r, i] -= np.log(np.maximum(p, _LOG_LOSS_FLOOR)).sum()
        n_scored += test.size
        folds.append((total - before) / test.size)
    if n_scored == 0:
        total[:] = np.nan
    else:
        total /= n_scored
    folds = np.array(folds).reshape(len(folds), *total.shape)
    if tuning_grid is None:
        total, folds = total[0], folds[:, 0]
    return (total, folds) if per_fold else total


def best_weight(scores: np.ndarray, grid=OUTPUT_WEIGHT_GRID) -> float:
    """The weight of least held-out log-loss; ties (within 1e-9) go to the one nearest 1."""
    if not np.isfinite(scores).any():
        return 1.0
    best = np.nanmin(scores)
    candidates = [g for g, s in zip(grid, scores) if s <= best + 1e-9]
    return float(min(candidates, key=lambda g: abs(np.log(g))))
