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

Scoring is bounded: each fold is scored on at most :data:`MAX_SCORED_STEPS`
(20,000) of its held-out steps (:func:`scored_steps`): every step of a
smaller fold; in a larger one, whole held-out sequences (contiguous pieces
of 2,500 steps of longer ones) spread evenly over the fold, the same ones
for every candidate and on every fit (no randomness). The per-fold
log-losses are then means over those steps, and the pooled mean weighs the
folds by the steps scored. Without the bound the candidate filter passes
(up to 84 per fold) over every held-out row cost four times the fit itself
at a million rows. The bound leaves every choice as it was on the orchard,
the shared real data (at most 7,000 held-out steps per fold) and the tests;
on the orchard table tiled to 1.37 M rows (the 5 signals) the choice is
the same, its held-out log-loss 0.256 against 0.246 over all rows, and on
a synthetic 1.37 M-row table 0.0856 against 0.0864. All the candidates of
a fold (back-off, temporal strength, weight) are filtered in one compiled
call (:func:`~skautomata._core.scoring.held_out_losses`), the joint model's
step blocks given as their factors, only those of the pairs its scored
steps use.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from joblib import effective_n_jobs
from sklearn.base import clone

from .._core import powers
from .._core.scoring import held_out_losses
from .._sequences import sequence_folds
from ._identification import (count_step_parts, count_steps, identify, identify_counts,
                              mix_with_initial)
from ._steps import LabelledSteps, run_starts

#: Temporal strengths s tried by ``temporal_strength="auto"``: 1 is the automaton, 0 the frame
#: model (every step predicted from P(z_0)); s = 1 gives way only to a clearly better one.
TEMPORAL_STRENGTH_GRID = (0.0, 0.5, 1.0)
#: Output weights g tried by ``output_weight="auto"`` (1 is the paper's automaton; ties go to
#: the weight nearest 1).
OUTPUT_WEIGHT_GRID = (0.01, 0.015, 0.02, 0.03, 0.05, 0.08, 0.12, 0.18, 0.25, 0.35, 0.5, 0.7, 1.0,
                      1.4)
_LOG_LOSS_FLOOR = 1e-15
#: Held-out steps of each fold that ``output_weight="auto"`` scores (:func:`scored_steps`).
MAX_SCORED_STEPS = 20_000


class FoldModels:
    """The automaton of each cross-validation fold, identified on the other folds.

    The training steps are split by :func:`~skautomata._sequences.sequence_folds`
    (whole sequences, or contiguous pieces of them when there are fewer than
    folds). A counting output model (:meth:`OutputModel.count`) counts each
    fold once; a fold's model is then the sum of the other folds' counts, and
    the counts of all steps their total, with no refit. Any other output model
    is refitted on each fold's training rows.

    Parameters
    ----------
    spec : OutputModel
        Unfitted; cloned for every model.
    outputs : ndarray of shape (n_steps, n_outputs)
    steps : LabelledSteps
    n_folds : int
    transition_bias, initial_state
        As in :func:`identify`.

    Attributes
    ----------
    fold, piece : ndarray of shape (n_steps,)
        The fold and the piece (contiguous run of one fold) of every step.
    piece_starts : ndarray
        The pieces' boundaries.
    fold_counts : list of StepCounts or None
        The counts of each fold; None for a model that does not count.
    """

    def __init__(self, spec, outputs, steps: LabelledSteps, n_folds: int, *, transition_bias,
                 initial_state):
        self.spec, self.outputs, self.steps = spec, outputs, steps
        self.options = {"transition_bias": transition_bias, "initial_state": initial_state}
        self.fold, self.piece = sequence_folds(steps.starts, n_folds)
        self.piece_starts = run_starts(self.piece)
        self.n_folds = n_folds
        # every fold counted in one pass, its pieces as sequences; None for a model that
        # does not count: it is refitted per fold
        pieces = LabelledSteps(Z=steps.Z, V=steps.V, starts=self.piece_starts,
                               weight=steps.weight, mask=steps.mask)
        self.fold_counts = count_step_parts(spec, outputs, pieces, self.fold, n_folds)

    def _part(self, rows) -> LabelledSteps:
        return self.steps.of_rows(rows, self.piece)

    def _from_counts(self, counts, kernel=True):
        return identify_counts(clone(self.spec), counts, self.steps.weight, self.steps.mask,
                               **self.options, kernel=kernel)

    def train_model(self, f: int, kernel: bool = True):
        """The model identified on every fold but ``f``.

        ``kernel=False``: a counting model's comes without its
        :attr:`~BehaviouralModel.kernel` (None), for a caller that makes its own
        (:func:`held_out_log_loss`).
        """
        if self.fold_counts is not None:
            counts = sum_counts(c for g, c in enumerate(self.fold_counts) if g != f)
            self._last_train = (f, counts)  # full_counts then needs one sum, not n_folds - 1
            return self._from_counts(counts, kernel)
        train = np.flatnonzero(self.fold != f)
        return identify(clone(self.spec), self.outputs[train], self._part(train),
                        **self.options)

    def full_counts(self):
        """The counts of all steps (their sequences whole), or None for a model that does
        not count."""
        if self.fold_counts is None:
            return None
        if np.array_equal(self.piece_starts, self.steps.starts):
            last = self.__dict__.get("_last_train")
            if last is not None:
                return last[1] + self.fold_counts[last[0]]
            return sum_counts(self.fold_counts)
        # sequences were cut into pieces: count the transitions across the cuts too
        return count_steps(self.spec, self.outputs, self.steps)


def scored_steps(starts: np.ndarray, max_steps: int = MAX_SCORED_STEPS):
    """The held-out steps a fold is scored on: all of them, or at most ``max_steps``.

    ``starts``: the boundaries of the fold's held-out sequences (pieces).
    Up to ``max_steps`` steps every step is scored. Beyond, sequences longer
    than ``max_steps // 8`` are cut into contiguous pieces of that length,
    every k-th piece is kept (k the ratio of the fold's steps to
    ``max_steps``, rounded up), and they are taken in order up to
    ``max_steps`` steps (the last one shortened to fit): whole sequences, or
    long contiguous pieces, spread over the whole fold, and the same ones on
    every call. Each kept piece is filtered from the initial distribution.

    Returns ``(rows, starts)``: the kept rows (indices into the fold's held-out
    steps, increasing) and their piece boundaries.

    Examples
    --------
    >>> import numpy as np
    >>> rows, starts = scored_steps(np.array([0, 5, 9]), max_steps=100)
    >>> rows.tolist(), starts.tolist()
    ([0, 1, 2, 3, 4, 5, 6, 7, 8], [0, 5, 9])
    >>> rows, starts = scored_steps(np.array([0, 40, 80]), max_steps=16)
    >>> starts.tolist()   # pieces of 2 steps, every 5th
    [0, 2, 4, 6, 8, 10, 12, 14, 16]
    >>> rows.tolist()
    [0, 1, 10, 11, 20, 21, 30, 31, 40, 41, 50, 51, 60, 61, 70, 71]
    """
    starts = np.asarray(starts, dtype=np.int64)
    n = int(starts[-1])
    if n <= max_steps:
        return np.arange(n), starts
    size = max(max_steps // 8, 1)
    lengths = np.diff(starts)
    n_cut = -(-lengths // size)  # pieces of each sequence (none for an empty one)
    first = np.repeat(starts[:-1], n_cut)
    offset = np.arange(n_cut.sum()) - np.repeat(np.cumsum(n_cut) - n_cut, n_cut)
    lo = first + offset * size
    hi = np.minimum(lo + size, np.repeat(starts[1:], n_cut))
    keep = slice(None, None, -(-n // max_steps))
    lo, hi = lo[keep], hi[keep]
    # in order, up to max_steps steps
    end = np.cumsum(hi - lo)
    m = min(int(np.searchsorted(end, max_steps)) + 1, len(end))
    lo, hi = lo[:m], hi[:m]
    hi[-1] -= max(int(end[m - 1]) - max_steps, 0)
    length = hi - lo
    out = np.concatenate([[0], np.cumsum(length)]).astype(np.int64)
    rows = np.repeat(lo - out[:-1], length) + np.arange(out[-1])
    return rows, out


def sum_counts(parts):
    """The sum of an iterable of counts (:class:`StepCounts`)."""
    total = None
    for part in parts:
        total = part if total is None else total + part
    return total


def held_out_log_loss(folds: FoldModels, grid=OUTPUT_WEIGHT_GRID, tuning_grid=None,
                      temporal_grid=None, per_fold=False, max_steps=MAX_SCORED_STEPS,
                      n_jobs=None):
    """Mean held-out log-loss of the causal observer for each output weight in ``grid``.

    ``folds`` gives the model of each fold, identified on the training part
    of that fold (:class:`FoldModels`). Folds whose training part lacks a state are
    kept (that state then has no data there); a fold with fewer than two
    states in training is skipped. Returns NaN for every weight when no fold
    could be used.

    With ``tuning_grid`` (an output model's :meth:`~OutputModel.tuning_grid`),
    every fold model is also set to each candidate in it
    (:meth:`~OutputModel.set_tuning`, no refit); with ``temporal_grid``, to
    each temporal strength in it (:meth:`BehaviouralModel.set_temporal_strength`).
    The result has an axis for each grid given, in the order (tuning,
    temporal, weight): shape ``(len(grid),)`` with neither. ``per_fold=True``
    returns also the mean log-loss of every scored fold (the same shape after
    a leading fold axis). Each fold is scored on :func:`scored_steps` of its
    held-out steps, at most ``max_steps`` of them. ``n_jobs`` (as in joblib;
    None: 1): threads over the folds of a counting output model, each
    identifying and scoring its own (the compiled scoring releases the GIL);
    the result is the one of a single thread, bit for bit. Folds that refit
    a model (estimator output models, EM) stay in one thread: a refit may
    run threads of its own, and EM silences its convergence warnings, which
    Python's warning filters do not do per thread.
    """
    steps, outputs, fold = folds.steps, folds.outputs, folds.fold
    candidates = (None,) if tuning_grid is None else tuple(tuning_grid)
    strengths = (None,) if temporal_grid is None else tuple(temporal_grid)
    grid = np.asarray(grid, dtype=float)
    n_states = steps.n_states
    # the states met in each fold: from its counts, else a bincount (np.unique would sort
    # all the rows)
    if folds.fold_counts is not None:
        per_fold_states = np.array([c.state for c in folds.fold_counts])
    else:
        per_fold_states = np.bincount(fold * n_states + steps.Z,
                                      minlength=folds.n_folds * n_states).reshape(-1, n_states)
    # a fold's rows from its pieces (contiguous runs), without a pass over all rows
    piece_starts = folds.piece_starts
    piece_fold = fold[piece_starts[:-1]]

    def score(f):
        """(summed log-loss of every candidate on fold f, steps scored), or None."""
        in_training = per_fold_states.sum(axis=0) - per_fold_states[f]
        mine = piece_fold == f
        lo = piece_starts[:-1][mine]
        lengths = piece_starts[1:][mine] - lo
        if lengths.sum() == 0 or np.count_nonzero(in_training) < 2:
            return None
        model = folds.train_model(f, kernel=False)  # the kernels are made below
        held_out_starts = np.concatenate([[0], np.cumsum(lengths)])
        rows, test_starts = scored_steps(held_out_starts, max_steps)
        at = np.searchsorted(held_out_starts, rows, side="right") - 1
        test = lo[at] + (rows - held_out_starts[at])
        test_outputs, test_inputs, z_test = outputs[test], steps.V[test], steps.Z[test]
        # the kernels are made here from the output model and each strength's transitions,
        # as BehaviouralModel.set_temporal_strength and set_output_weight would make them, but
        # only once per (candidate, strength, weight), with the blocks of the steps scored
        output_model, P0 = model.output_model, model.initial
        transitions = [model.transition if s is None else
                       mix_with_initial(model.identified_transition(), P0, model.mask, s)
                       for s in strengths]
        output_model.set_weight(1.0)
        if tuning_grid is None:
            frames = [(None, output_model.frame(test_outputs, test_inputs))]
        else:
            frames = output_model.tuned_frames(test_outputs, test_inputs, candidates)
        # each frame is made at output weight 1 (the candidate set), then weighted; every
        # (strength, weight) of a frame is filtered in one compiled call
        summed = np.zeros((len(candidates), len(strengths), len(grid)))
        for r, (_, frame) in enumerate(frames):
            frame = frame.compacted()  # only the rows the scored steps use are weighted
            T, W, Td, blocks = output_model.stacked_kernels(transitions, P0, grid, frame.W)
            O = powers(frame.O, grid)  # as Frame.weighted
            scored = held_out_losses(W, test_inputs, test_starts, z_test, O, T, Td, P0, blocks,
                                     _LOG_LOSS_FLOOR)
            summed[r] = scored.reshape(len(transitions), len(grid))
            output_model.set_weight(1.0)
        return summed, test.size

    n_threads = min(effective_n_jobs(n_jobs), folds.n_folds) \
        if folds.fold_counts is not None else 1
    if n_threads > 1:
        with ThreadPoolExecutor(n_threads) as pool:
            scored_folds = list(pool.map(score, range(folds.n_folds)))
    else:
        scored_folds = [score(f) for f in range(folds.n_folds)]
    scored_folds = [result for result in scored_folds if result is not None]
    # added in fold order whichever thread scored them
    total = np.zeros((len(candidates), len(strengths), len(grid)))
    for summed, _ in scored_folds:
        total += summed
    n_scored = sum(size for _, size in scored_folds)
    if n_scored == 0:
        total[:] = np.nan
    else:
        total /= n_scored
    losses = np.array([summed / size for summed, size in scored_folds]).reshape(
        len(scored_folds), *total.shape)
    squeeze = tuple(axis for axis, given in ((0, tuning_grid), (1, temporal_grid))
                    if given is None)
    total, losses = total.squeeze(axis=squeeze), losses.squeeze(
        axis=tuple(a + 1 for a in squeeze))
    return (total, losses) if per_fold else total


def clearly_better(reference_folds: np.ndarray, candidate_folds: np.ndarray,
                   mean_gain=None) -> bool:
    """Whether a candidate's held-out log-loss beats the reference's by more than one
    standard error of the per-fold differences (with fewer than two folds: any gain).

    ``mean_gain``: the gain to test (default: the mean of the per-fold gains;
    the pooled means' difference weighs folds by their rows).

    Examples
    --------
    >>> import numpy as np
    >>> clearly_better(np.array([0.5, 0.6, 0.55]), np.array([0.4, 0.5, 0.45]))
    True
    >>> clearly_better(np.array([0.5, 0.6, 0.55]), np.array([0.3, 0.7, 0.6]))
    False
    """
    gain = np.asarray(reference_folds, float) - np.asarray(candidate_folds, float)
    if not np.all(np.isfinite(gain)) or gain.size == 0:
        return False
    mean_gain = gain.mean() if mean_gain is None else mean_gain
    if gain.size < 2:
        return bool(mean_gain > 0)
    return bool(mean_gain > gain.std(ddof=1) / np.sqrt(gain.size))


def best_weight(scores: np.ndarray, grid=OUTPUT_WEIGHT_GRID) -> float:
    """The weight of least held-out log-loss; ties (within 1e-9) go to the one nearest 1."""
    if not np.isfinite(scores).any():
        return 1.0
    best = np.nanmin(scores)
    candidates = [g for g, s in zip(grid, scores) if s <= best + 1e-9]
    return float(min(candidates, key=lambda g: abs(np.log(g))))
