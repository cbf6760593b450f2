"""Every ``"auto"`` choice of the automaton, made in one place by one rule.

The choices: the output weight g (an exponent on the output likelihood; 1 is
the paper), the temporal strength s (how much the transition model counts),
a tunable output model's parameter (the joint model's back-off strength, a
classifier's emission floor) and, with unlabelled steps, the weight of their
evidence. All are scored on the same held-out log-loss of the causal
observer: the training sequences are split into folds (whole sequences, or
contiguous pieces of them when there are too few), every fold's model is
identified on the other folds only -- a counting model from the sum of the
other folds' counts, any other model refitted there, so its posteriors are
out-of-fold -- and each candidate filters the held-out fold
(:func:`held_out_log_loss`). The output weight is an argument of that
scoring: no output model holds it.

The rule (:func:`keep_reference_unless_clearly_better`): each choice has a
reference -- the automaton (s = 1), the joint counts (a = 1), the least
floor, the labelled steps alone (weight 0) -- which gives way only to a
candidate whose held-out log-loss is lower by more than one standard error
of the per-fold differences, so that a gain resting on the noise of a few
folds does not move the model. Each candidate is compared at its own best
output weight (the weight of least held-out log-loss, ties to the one
nearest 1: :func:`best_weight`); the output weight itself has no neutral
reference inside its grid and is that least-loss weight. The choices are
made in the order strength, output-model parameter, weight
(:func:`choose`), the unlabelled weight before them. The unlabelled weight
must be clearly better by the same rule in held-out accuracy too (the error
rate of the observer's arg-max, :func:`choose_unlabelled_weight`): EM fits
the outputs of every step, the labels of none of the unlabelled ones, so a
lower log-loss alone is not enough to leave the labels. And it leaves 0 only
on folds of whole held-out sequences: with fewer labelled sequences than
folds, the held-out steps are pieces of the sequences the fold models train
on, a fold's labelled-only model misses the states of its piece (which the
final labelled-only model has, and the unlabelled steps fill in), and no
held-out step comes from a sequence the model never met; such folds measure
neither the model that is fitted nor how it carries over, so 0 is kept.

Scoring is bounded: each fold is scored on at most :data:`MAX_SCORED_STEPS`
(20,000) of its held-out steps (:func:`scored_steps`): every step of a
smaller fold; in a larger one, whole held-out sequences (contiguous pieces
of 2,500 steps of longer ones) spread evenly over the fold, the same ones
for every candidate and on every fit (no randomness). The per-fold
log-losses are then means over those steps, and the pooled mean weighs the
folds by the steps scored. All the candidates of a fold (back-off, temporal
strength, weight) are filtered in one compiled call
(:func:`~skautomata._core.scoring.held_out_losses`), the joint model's step
blocks given as their factors, only those of the pairs its scored steps use.
"""

from __future__ import annotations

import copy
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from joblib import effective_n_jobs
from sklearn.base import clone

from .._warnings import run_in_processes, warn
from .._core import powers
from .._core.kernels import forward_filter
from .._core.scoring import held_out_losses
from .._sequences import sequence_folds
from ._identification import (count_step_parts, count_steps, identify, identify_counts,
                              mix_with_initial)
from ._steps import LabelledSteps, run_starts
# the output models' own grids, beside the automaton's: every grid of an "auto" choice here
from .output_models import EMISSION_FLOOR_GRID, JOINT_SMOOTHING_GRID

__all__ = ["Choice", "EMISSION_FLOOR_GRID", "FoldModels", "JOINT_SMOOTHING_GRID",
           "MAX_SCORED_STEPS", "OUTPUT_WEIGHT_GRID", "TEMPORAL_STRENGTH_GRID",
           "UNLABELLED_WEIGHT_GRID", "best_weight", "choices_without_each_fold", "choose",
           "choose_unlabelled_weight",
           "clearly_better", "held_out_log_loss", "held_out_scores",
           "keep_reference_unless_clearly_better", "score_choices", "scored_steps", "sum_counts"]

#: Temporal strengths s tried by ``temporal_strength="auto"``: 1 is the automaton, 0 the frame
#: model (every step predicted from P(z_0)); s = 1 gives way only to a clearly better one.
TEMPORAL_STRENGTH_GRID = (0.0, 0.5, 1.0)
#: Weights of the unlabelled evidence tried by ``unlabelled_weight="auto"``: 0 ignores it (the
#: labelled-only automaton), which is kept unless another is clearly better on held-out labelled
#: sequences (held out whole: with fewer labelled sequences than folds, 0 is kept).
UNLABELLED_WEIGHT_GRID = (0.0, 0.25, 1.0)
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
        self._models = {}  # refitted models by fold (-1: all rows; a pair: both left out)

    def _part(self, rows) -> LabelledSteps:
        return self.steps.of_rows(rows, self.piece)

    @staticmethod
    def _key(f: int, without=None):
        """The key of a refitted model: its held-out fold, or the pair of folds left out."""
        return f if without is None else (min(f, without), max(f, without))

    def _refit(self, key):
        """The automaton of the rows outside the fold (or pair of folds) ``key``; ``-1``:
        all rows, refitted."""
        if key == -1:
            return identify(clone(self.spec), self.outputs, self.steps, **self.options)
        rows = np.flatnonzero(~np.isin(self.fold, key))
        return identify(clone(self.spec), self.outputs[rows], self._part(rows), **self.options)

    def refit_all(self, n_jobs=None, pairs: bool = False, full: bool = True):
        """Refit the fold models of a model that does not count, and the model of all
        rows, on ``n_jobs`` joblib processes (None: 1), each kept for
        :meth:`train_model` and :meth:`full_model`; one at a time they are the same fits.
        ``pairs=True``: also the model of every pair of folds left out, which
        :func:`choices_without_each_fold` scores. ``full=False``: not the model of all
        rows (:meth:`full_model` is then None).
        Processes, not threads: an estimator's fit may run threads of its own (joblib
        gives each worker its share of the cores), and holds the GIL in Python code."""
        if self.fold_counts is not None:
            return self
        wanted = [-1] * full + trainable_folds(self)
        if pairs:
            wanted += sorted({self._key(f, k) for k in range(self.n_folds)
                              for f in trainable_folds(self, without=k)})
        wanted = [key for key in wanted if key not in self._models]
        fitted = run_in_processes(self._refit, [(key,) for key in wanted],
                                  n_jobs=n_jobs if len(wanted) > 1 else None)
        self._models.update(zip(wanted, fitted))
        return self

    def full_model(self):
        """The model of all rows made by :meth:`refit_all`, or None."""
        return self._models.get(-1)

    def _from_counts(self, counts, kernel=True):
        return identify_counts(clone(self.spec), counts, self.steps.weight, self.steps.mask,
                               **self.options, kernel=kernel)

    def train_model(self, f: int, kernel: bool = True, without=None):
        """The model identified on every fold but ``f`` (and but ``without``, a second
        fold left out, for the choices made without that fold).

        ``kernel=False``: a counting model's comes without its
        :attr:`~BehaviouralModel.kernel` (None), for a caller that makes its own
        (:func:`held_out_log_loss`).
        """
        if self.fold_counts is not None:
            counts = sum_counts(c for g, c in enumerate(self.fold_counts)
                                if g != f and g != without)
            if without is None:  # full_counts then needs one sum, not n_folds - 1
                self._last_train = (f, counts)
            return self._from_counts(counts, kernel)
        key = self._key(f, without)
        if key not in self._models:  # refitted once: the scores of every choice reuse it
            self._models[key] = self._refit(key)
        return self._models[key]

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


def fold_states(folds) -> np.ndarray:
    """The steps of every state in each fold, shape (n_folds, n_states): from the folds'
    counts, else a bincount (np.unique would sort all the rows)."""
    if folds.fold_counts is not None:
        return np.array([c.state for c in folds.fold_counts])
    n_states = folds.steps.n_states
    return np.bincount(folds.fold * n_states + folds.steps.Z,
                       minlength=folds.n_folds * n_states).reshape(-1, n_states)


def trainable_folds(folds, without=None) -> list:
    """The folds with held-out steps whose training part holds at least two states: those
    :func:`held_out_log_loss` scores (``without``: a fold left out of every training part,
    and not scored)."""
    states = fold_states(folds)
    total = states.sum(axis=0) - (0 if without is None else states[without])
    return [f for f in range(folds.n_folds)
            if f != without and states[f].sum() and np.count_nonzero(total - states[f]) >= 2]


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
                      n_jobs=None, without=None):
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

    ``without``: a fold left out of every training part and not scored, each
    other fold's model identified on the folds but it and ``without``
    (:meth:`FoldModels.train_model`): the scores the automaton fitted on the
    rows outside ``without`` would make on those folds.
    """
    steps, outputs, fold = folds.steps, folds.outputs, folds.fold
    candidates = (None,) if tuning_grid is None else tuple(tuning_grid)
    strengths = (None,) if temporal_grid is None else tuple(temporal_grid)
    grid = np.asarray(grid, dtype=float)
    per_fold_states = fold_states(folds)
    # a fold's rows from its pieces (contiguous runs), without a pass over all rows
    piece_starts = folds.piece_starts
    piece_fold = fold[piece_starts[:-1]]

    def score(f):
        """(summed log-loss of every candidate on fold f, steps scored), or None."""
        if f == without:
            return None
        in_training = per_fold_states.sum(axis=0) - per_fold_states[f]
        if without is not None:
            in_training = in_training - per_fold_states[without]
        mine = piece_fold == f
        lo = piece_starts[:-1][mine]
        lengths = piece_starts[1:][mine] - lo
        if lengths.sum() == 0 or np.count_nonzero(in_training) < 2:
            return None
        model = folds.train_model(f, kernel=False, without=without)  # kernels made below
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
        if tuning_grid is None:
            frames = [(None, output_model.frame(test_outputs, test_inputs, 1.0))]
        else:
            frames = output_model.tuned_frames(test_outputs, test_inputs, candidates)
        # each frame is made at output weight 1 (the candidate set), then weighted; every
        # (strength, weight) of a frame is filtered in one compiled call
        summed = np.zeros((len(candidates), len(strengths), len(grid)))
        for r, (_, frame) in enumerate(frames):
            frame = frame.compacted()  # only the rows the scored steps use are weighted
            T, W, Td, blocks = output_model.scoring_kernels(transitions, P0, grid, frame.W)
            O = powers(frame.O, grid)  # as Frame.weighted
            scored = held_out_losses(W, test_inputs, test_starts, z_test, O, T, Td, P0, blocks,
                                     _LOG_LOSS_FLOOR)
            summed[r] = scored.reshape(len(transitions), len(grid))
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


def choices_without_each_fold(scored, n_folds: int, score_without, choose_one):
    """For every fold, the choice made without it: ``choose_one`` (a function of
    :func:`score_choices`' ``(scores, per-fold scores)``, as :func:`choose`) given
    ``score_without(k)``, the scores of the other folds with fold ``k`` left out of their
    training parts too (:func:`score_choices` with ``without=k``). None unless all
    ``n_folds`` folds were scored in ``scored``, the scores of every fold, and every fold's
    choice could be scored on some other fold (never with 2 folds: the one other fold has
    no training part once both are left out).

    This is a nested cross-validation whose inner folds are the other outer folds: the
    settings fold ``k`` is scored at are those the automaton fitted on the rows outside it
    chooses, so neither a row of fold ``k`` nor its held-out loss reaches them. A counting
    model sums the other folds' counts; a model that is refitted costs one more fit per
    pair of folds (:meth:`FoldModels.refit_all` with ``pairs=True``).
    """
    if n_folds < 3 or len(scored[1]) != n_folds:
        return None
    choices = []
    for k in range(n_folds):
        inner = score_without(k)
        if not np.isfinite(inner[0]).any():
            return None
        choices.append(choose_one(inner))
    return choices


def held_out_scores(folds, choice) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The causal observer's mean log-loss and accuracy on every fold's held-out steps, each
    fold's model (identified on the other folds, as :func:`held_out_log_loss` scores it) at
    ``choice``: its output weight, temporal strength and output-model parameter (a
    :class:`Choice`, or a list of one per fold).

    Every held-out step is scored (each run of a fold filtered from the initial
    distribution), a step's probability floored at 1e-15 as scikit-learn's ``log_loss``
    clips. ``folds``: a :class:`FoldModels` or what duck-types it.

    Returns
    -------
    log_loss, accuracy, n_steps : ndarray of shape (n_folds,)
        NaN log-loss and accuracy for a fold without held-out steps or with fewer
        than two states in its training part.
    """
    log_loss = np.full(folds.n_folds, np.nan)
    accuracy = np.full(folds.n_folds, np.nan)
    n_steps = np.zeros(folds.n_folds, dtype=np.int64)
    for f in trainable_folds(folds):
        held = np.flatnonzero(folds.fold == f)
        # a refitted fold model is kept by its folds: the choice is set on a copy
        model = copy.deepcopy(folds.train_model(f))
        chosen = choice[f] if isinstance(choice, list) else choice
        if chosen.candidate is not None:
            model.output_model.set_tuning(chosen.candidate)
        model.set_temporal_strength(chosen.strength, output_weight=chosen.weight)
        V, Z = folds.steps.V[held], folds.steps.Z[held]
        frame = model.frame(folds.outputs[held], V)
        filtered = forward_filter(frame.W, V, run_starts(folds.piece[held]), frame.O,
                                  model.kernel)[0]
        truth = filtered[np.arange(held.size), Z]
        log_loss[f] = -np.mean(np.log(np.maximum(truth, _LOG_LOSS_FLOOR)))
        accuracy[f] = np.count_nonzero(filtered.argmax(axis=1) == Z) / held.size
        n_steps[f] = held.size
    return log_loss, accuracy, n_steps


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


def keep_reference_unless_clearly_better(means, per_fold, reference: int = 0) -> int:
    """The index of the candidate to use: ``reference`` unless the candidate of least mean
    held-out log-loss is lower by more than one standard error of the per-fold differences
    (:func:`clearly_better`). The rule of every ``"auto"`` choice.

    ``means``: the mean held-out log-loss of each candidate (NaN or inf: not scored);
    ``per_fold``: shape ``(n_folds, n_candidates)``. A reference that could not be scored
    gives way to the best scored candidate; nothing scored keeps the reference.

    Examples
    --------
    >>> import numpy as np
    >>> folds = np.array([[0.50, 0.40], [0.60, 0.50], [0.55, 0.45]])
    >>> keep_reference_unless_clearly_better(folds.mean(axis=0), folds)
    1
    >>> noisy = np.array([[0.50, 0.30], [0.60, 0.70], [0.55, 0.60]])
    >>> keep_reference_unless_clearly_better(noisy.mean(axis=0), noisy)
    0
    """
    means = np.asarray(means, dtype=float)
    means = np.where(np.isfinite(means), means, np.inf)
    best = int(np.argmin(means))
    if best == reference or not np.isfinite(means[best]):
        return reference
    if not np.isfinite(means[reference]):
        return best
    per_fold = np.asarray(per_fold, dtype=float)
    better = clearly_better(per_fold[:, reference], per_fold[:, best],
                            mean_gain=means[reference] - means[best])
    return best if better else reference


@dataclass
class Choice:
    """What the held-out choices chose, and the tables that show why.

    Attributes
    ----------
    weight, strength : float
        The output weight and the temporal strength.
    candidate : float or None
        The output model's tuned parameter (None: nothing tuned).
    published : dict
        Fitted attributes of the choice (name -> value): the grids and their
        held-out log-loss.
    """

    weight: float
    strength: float
    candidate: Optional[float] = None
    published: dict = field(default_factory=dict)


def score_choices(folds, *, candidates, output_weight, temporal_strength, n_jobs=None,
                  without=None):
    """(scores, per-fold scores) of the held-out log-loss of every ``"auto"`` choice.

    ``candidates``: the output model's tuning grid (None: nothing to tune);
    with a fixed ``output_weight`` only that weight is scored (the unlabelled
    weight's choice needs the scores still). ``without``: a fold left out, as in
    :func:`held_out_log_loss`.
    """
    if output_weight != "auto":
        return held_out_log_loss(folds, grid=(float(output_weight),), per_fold=True,
                                 n_jobs=n_jobs, without=without)
    strengths = TEMPORAL_STRENGTH_GRID if temporal_strength == "auto" else None
    return held_out_log_loss(folds, tuning_grid=candidates, temporal_grid=strengths,
                             per_fold=True, n_jobs=n_jobs, without=without)


def choose(scored, *, candidates, reference, tuning_name, temporal_strength,
           weights=OUTPUT_WEIGHT_GRID) -> Choice:
    """The temporal strength, the output model's parameter and the output weight, in this
    order, from :func:`score_choices` made with ``output_weight="auto"``.

    Each of the first two keeps its reference (s = 1; ``reference``, the model's
    ``tuning_reference``) unless another is clearly better, every candidate at its
    own best weight and best of the other choice; the weight is the best one at the
    chosen pair. ``weights``: the output weights the scores were made at.

    Examples
    --------
    >>> import numpy as np
    >>> scores = np.array([[0.30, 0.32], [0.29, 0.31]])  # a = inf lower by 0.01 on average,
    >>> noisy = np.array([[[0.30, 0.3], [0.20, 0.3]], [[0.30, 0.3], [0.38, 0.3]]])  # one fold
    >>> choice = choose((scores, noisy), candidates=(1.0, np.inf), reference=1.0,
    ...                 tuning_name="joint_smoothing", temporal_strength=1.0, weights=(0.5, 1.0))
    >>> choice.candidate, choice.weight
    (1.0, 0.5)
    """
    scores, per_fold = scored
    if not np.isfinite(scores).any():
        warn(
            "output_weight='auto' could not score any held-out fold (too few rows, "
            "sequences or states in the training folds): the paper's automaton is used "
            "(output weight 1, temporal strength 1, default back-off and floor)",
            UserWarning)
    strengths = TEMPORAL_STRENGTH_GRID if temporal_strength == "auto" else None
    # as (candidate, strength, weight), with a fold axis in front for per_fold
    if candidates is None:
        scores, per_fold = scores[None], per_fold[:, None]
    if strengths is None:
        scores, per_fold = scores[:, None], per_fold[:, :, None]
    finite = np.where(np.isfinite(scores), scores, np.inf)
    published = {"output_weight_grid_": np.array(weights)}
    t = 0
    if strengths is not None:
        # each strength at its best (candidate, weight)
        flat = finite.transpose(1, 0, 2).reshape(len(strengths), -1)
        at = flat.argmin(axis=1)
        least = flat[np.arange(len(strengths)), at]
        folds = per_fold.transpose(0, 2, 1, 3).reshape(len(per_fold), len(strengths),
                                                       flat.shape[1])
        t = keep_reference_unless_clearly_better(
            least, folds[:, np.arange(len(strengths)), at], list(strengths).index(1.0))
        published["temporal_strength_grid_"] = np.array(strengths)
        published["temporal_strength_log_loss_"] = np.where(np.isfinite(least), least, np.nan)
    strength = strengths[t] if strengths is not None else float(temporal_strength)
    scores, per_fold = scores[:, t], per_fold[:, :, t]
    if candidates is None:
        published["output_weight_log_loss_"] = scores[0]
        return Choice(best_weight(scores[0], weights), strength, None, published)
    # each candidate at its best weight
    cols = [list(weights).index(best_weight(row, weights)) for row in scores]
    rows = np.arange(len(candidates))
    r = keep_reference_unless_clearly_better(scores[rows, cols], per_fold[:, rows, cols],
                                             list(candidates).index(reference))
    if not np.isfinite(scores).any():
        r = list(candidates).index(reference)
    published[f"{tuning_name}_grid_"] = np.array(candidates)
    published[f"{tuning_name}_log_loss_"] = scores
    published["output_weight_log_loss_"] = scores[r]
    weight = float(weights[cols[r]]) if np.isfinite(scores[r]).any() else 1.0
    return Choice(weight, strength, float(candidates[r]), published)


def choose_unlabelled_weight(scored: list, weights, accuracy=None,
                             whole_sequences=True) -> tuple[int, dict]:
    """The index of the unlabelled weight to use (the labelled steps alone, weight 0,
    unless another is clearly better) from each weight's :func:`score_choices`, and the
    fitted attributes of the choice. Each weight is compared at its best other choices.

    ``accuracy(i)``: (pooled, per-fold) held-out accuracy of weight ``i`` at its choices.
    Given, the weight clearly better in log-loss is kept only if it is clearly better in
    accuracy too (its error rate lower than weight 0's by more than one standard error of
    the per-fold differences, :func:`clearly_better`); else weight 0.

    ``whole_sequences``: whether the folds held out whole training sequences. False (fewer
    sequences hold labels than there are folds, so the held-out steps are pieces of the
    sequences the fold models train on): weight 0, whatever the scores. A fold's
    labelled-only model then misses the states of its held-out piece, which the final
    labelled-only model has, and no held-out step comes from a sequence the model has not
    seen: the check measures neither the model that is fitted nor a new sequence. An entry
    of ``scored`` may be None (not scored): that weight is not a candidate.

    Examples
    --------
    >>> import numpy as np
    >>> folds = [np.array([0.50, 0.60, 0.55]), np.array([0.40, 0.50, 0.45])]
    >>> scored = [(f.mean()[None], f[:, None]) for f in folds]
    >>> choose_unlabelled_weight(scored, (0.0, 1.0))[0]   # clearly better log-loss
    1
    >>> same = lambda i: (0.8, np.array([0.78, 0.80, 0.82]))   # no more accurate
    >>> choose_unlabelled_weight(scored, (0.0, 1.0), accuracy=same)[0]
    0
    >>> choose_unlabelled_weight(scored, (0.0, 1.0), whole_sequences=False)[0]   # pieces
    0
    """
    n_folds = next((len(s[1]) for s in scored if s is not None), 0)
    least, folds = [], []
    for entry in scored:
        if entry is not None and np.isfinite(entry[0]).any():
            scores, per_fold = entry
            at = int(np.nanargmin(scores))
            least.append(np.ravel(scores)[at])
            folds.append(per_fold.reshape(len(per_fold), -1)[:, at])
        else:
            least.append(np.inf)
            folds.append(np.full(n_folds, np.nan))
    least = np.asarray(least)
    best = keep_reference_unless_clearly_better(least, np.column_stack(folds), 0) \
        if whole_sequences else 0
    published = {}
    if best != 0 and accuracy is not None:
        (reference, reference_folds), (candidate, candidate_folds) = accuracy(0), accuracy(best)
        published["unlabelled_weight_accuracy_"] = np.array([reference, candidate])
        if not clearly_better(1.0 - reference_folds, 1.0 - candidate_folds,
                              mean_gain=candidate - reference):
            best = 0
    return best, {**published, "unlabelled_weight_grid_": np.array(weights),
                  "unlabelled_weight_log_loss_": np.where(np.isfinite(least), least, np.nan)}
