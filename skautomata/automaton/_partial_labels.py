"""Identification from partially labelled sequences by expectation-maximisation.

The automaton is identified by counting, which is the M-step of EM: the
expected counts of the steps nobody labelled are added to the counts of the
labelled ones. Each iteration

1. (E-step) runs the forward-backward recursion of the current automaton
   over every sequence with an unlabelled step, the labelled steps clamped
   to their state (:func:`skautomata._core.expectation.expected_pairs`): the
   smoothed state of each unlabelled step and the posterior of each pair
   (k, k + 1) with an unlabelled end;
2. (M-step) identifies the automaton from the labelled counts plus
   ``unlabelled_weight`` times the expected ones (:class:`StepCounts` add up,
   so this is :func:`identify_counts` on a sum), with the same inputs,
   transition mask, ``transition_bias``, class weights and initial state as
   a labelled fit.

The E-step uses the generative model (output weight 1, temporal strength 1);
the observer's output weight and the other ``"auto"`` choices are made on
labelled held-out steps afterwards. The objective, recorded before each M-step
and tested by the stopping rule, is log P(outputs, labelled states) of all
training sequences: the sequences with an unlabelled step from the E-step's
forward pass, the fully labelled ones from a forward pass of their own (every
state clamped; they change with the model too). At ``unlabelled_weight=1``
with exact counting (no pseudo-counts, no bias, a given initial distribution)
it never decreases; the pseudo-counts and back-off of the default models
change it by little.

Output models that do not count (estimators) are refitted in each M-step on
the labelled rows plus the unlabelled rows weighted by their smoothed states
(:meth:`OutputModel.fit_expected`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning

from .._warnings import warn
from .._core.expectation import clamped_log_likelihood, expected_pairs
from .._sequences import sequence_folds
from ._identification import StepCounts, _behaviour, count_sequences, identify_counts
from ._steps import LabelledSteps, run_of_steps, run_starts
from ._tuning import held_out_scores
from .output_models import ExpectedCounter, is_counting


def _runs(starts: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows kept, and the boundaries of their runs: a run ends where a sequence ends or a
    dropped row interrupts it."""
    rows = np.flatnonzero(keep)
    seq = run_of_steps(starts)
    if rows.size == 0:
        return rows, np.zeros(1, dtype=np.int64)
    new = np.ones(rows.size, dtype=bool)
    new[1:] = (np.diff(rows) > 1) | (seq[rows[1:]] != seq[rows[:-1]])
    return rows, np.concatenate([np.flatnonzero(new), [rows.size]]).astype(np.int64)


@dataclass
class PartialLabels(LabelledSteps):
    """Training steps of which some are unlabelled (state -1), with their outputs.

    Attributes
    ----------
    Z : ndarray of int64, shape (n_steps,)
        State codes; -1 for an unlabelled step.
    V, starts, weight, mask
        As in :class:`LabelledSteps`.
    outputs : ndarray of shape (n_steps, n_outputs)
    """

    outputs: np.ndarray = None

    @property
    def labelled(self) -> np.ndarray:
        return self.Z >= 0

    def labelled_steps(self) -> tuple[np.ndarray, LabelledSteps]:
        """The labelled rows and their runs as labelled sequences."""
        rows, starts = _runs(self.starts, self.labelled)
        return rows, LabelledSteps(Z=self.Z[rows], V=self.V[rows], starts=starts,
                                   weight=self.weight, mask=self.mask)

    def subset(self, keep: np.ndarray) -> "PartialLabels":
        """The steps where ``keep``; a sequence is cut where dropped rows interrupt it."""
        rows, starts = _runs(self.starts, keep)
        return PartialLabels(Z=self.Z[rows], V=self.V[rows], starts=starts,
                             weight=self.weight, mask=self.mask, outputs=self.outputs[rows])

    def first_rows(self) -> np.ndarray:
        return self.starts[:-1][self.starts[1:] > self.starts[:-1]]

    def labelled_sequences(self) -> int:
        """How many sequences hold a labelled step."""
        return int(np.unique(run_of_steps(self.starts)[self.labelled]).size)

    def folds_hold_out_whole_sequences(self, n_folds: int) -> bool:
        """Whether ``n_folds`` folds can hold out whole sequences with a labelled step
        (:class:`PartialLabelFolds`): at least that many sequences hold one."""
        return self.labelled_sequences() >= n_folds


def labelled_counts(spec, data: PartialLabels) -> StepCounts:
    """The counts of the labelled steps: transitions inside labelled runs, and the starts of
    sequences whose first step is labelled. ``output`` is None for a model that does not
    count."""
    rows, steps = data.labelled_steps()
    N, M = data.n_states, data.mask.shape[0]
    no_codes = np.zeros((rows.size, 0), dtype=np.int64)
    trans, _, state, _ = count_sequences(steps.Z, steps.V, no_codes, steps.starts, np.ones(N),
                                         M, N, 1)
    firsts = data.first_rows()
    firsts = firsts[data.Z[firsts] >= 0]
    start = np.bincount(data.Z[firsts], minlength=N).astype(float)
    output = spec.count(data.outputs[rows], steps) if is_counting(spec) else None
    return StepCounts(trans, state, start, output)


@dataclass
class EStep:
    """What one E-step found: the expected counts and log P(outputs, labelled states)."""

    counts: StepCounts
    gamma: np.ndarray
    rows: np.ndarray
    log_likelihood: float


class Expectation:
    """The E-step over the sequences of ``data`` with an unlabelled step.

    What depends on those rows only -- the output model's
    :class:`ExpectedCounter` (their symbols, the pair groups) -- is made once;
    each call then costs a frame, one forward-backward pass and a few sums.
    """

    def __init__(self, spec, data: PartialLabels, active: np.ndarray):
        self.rows = np.flatnonzero(active)
        self.sub = sub = data.subset(active)
        # a model that does not count gets the pairs grouped by input (the transitions)
        self.counter = spec.expected_counter(sub.outputs, sub.V, sub.mask) if is_counting(spec) \
            else ExpectedCounter(sub.V, np.arange(sub.mask.shape[0], dtype=np.int64))
        # a pair labelled at both ends is counted with the labelled steps
        k = sub.inside()
        known = np.zeros(len(sub.Z), dtype=bool)
        known[k] = (sub.Z[k] >= 0) & (sub.Z[k + 1] >= 0)
        self.group = np.where(known, -1, self.counter.group)

    def __call__(self, behaviour) -> EStep:
        sub, counter = self.sub, self.counter
        N, M = sub.n_states, sub.mask.shape[0]
        frame = behaviour.frame(sub.outputs, sub.V)
        gamma, pairs, log_likelihood, _ = expected_pairs(
            frame, sub.V, sub.starts, behaviour.kernel, sub.Z, self.group,
            len(counter.group_input))
        gamma[sub.Z >= 0] = 0.0
        trans = np.zeros((M, N, N))
        np.add.at(trans, counter.group_input, pairs)
        counts = StepCounts(trans, gamma.sum(axis=0), gamma[sub.first_rows()].sum(axis=0),
                            counter.count(gamma, pairs))
        return EStep(counts, gamma, self.rows, log_likelihood)


class LabelledLikelihood:
    """log P(outputs, states) of the sequences of ``data`` that are labelled at every step.

    Their part of the EM objective: one clamped forward pass per call, no
    backward pass (there is nothing to expect in them).
    """

    def __init__(self, data: PartialLabels, keep: np.ndarray):
        self.sub = data.subset(keep)

    def __call__(self, behaviour) -> float:
        sub = self.sub
        if len(sub.Z) == 0:
            return 0.0
        frame = behaviour.frame(sub.outputs, sub.V)
        return clamped_log_likelihood(frame, sub.V, sub.starts, behaviour.kernel, sub.Z)


@dataclass
class EMResult:
    """The automaton EM identified, and how it got there."""

    behaviour: object
    log_likelihood: list
    n_iter: int
    converged: bool
    counts: object


class PartialLabelEM:
    """Expectation-maximisation over partially labelled sequences for one output model.

    Parameters
    ----------
    spec : OutputModel
        Unfitted; cloned for every model.
    data : PartialLabels
    transition_bias, initial_state
        As in :func:`identify`.
    max_iter : int
    tol : float
        Stop when the objective, log P(outputs, labelled states) of all
        sequences, gains less than this per training step.
    """

    def __init__(self, spec, data: PartialLabels, *, transition_bias, initial_state, max_iter,
                 tol):
        self.spec, self.data = spec, data
        self.options = {"transition_bias": transition_bias, "initial_state": initial_state}
        self.max_iter, self.tol = int(max_iter), float(tol)
        self.hard = labelled_counts(spec, data)
        self.counting = self.hard.output is not None
        seq = run_of_steps(data.starts)
        has_unlabelled = np.bincount(seq[~data.labelled], minlength=len(data.starts) - 1) > 0
        self.active = has_unlabelled[seq]
        self._expectation = None
        self._labelled_likelihood = None

    def expectation(self) -> Expectation:
        if self._expectation is None:
            self._expectation = Expectation(self.spec, self.data, self.active)
        return self._expectation

    def objective(self, behaviour, expected: EStep) -> float:
        """log P(outputs, labelled states) of all sequences: the E-step's part (the sequences
        with an unlabelled step) plus that of the fully labelled sequences."""
        if self._labelled_likelihood is None:
            self._labelled_likelihood = LabelledLikelihood(self.data, ~self.active)
        return expected.log_likelihood + self._labelled_likelihood(behaviour)

    def identify(self, weight: float, expected: EStep = None):
        """The automaton of the labelled counts plus ``weight`` x the expected ones."""
        d, w = self.data, self.data.weight
        if expected is None or weight == 0:
            total = self.hard
        else:
            total = self.hard + expected.counts.scaled(weight)
        if self.counting:
            return identify_counts(clone(self.spec), total, w, d.mask, **self.options), total
        rows, steps = d.labelled_steps()
        extra = (np.zeros((0,) + d.outputs.shape[1:], d.outputs.dtype), np.zeros((0, d.n_states))) \
            if expected is None or weight == 0 else \
            (d.outputs[expected.rows], weight * expected.gamma)
        output_model = clone(self.spec).fit_expected(d.outputs[rows], steps, *extra)
        behaviour = _behaviour(output_model, total.trans * w[None, :, None], total.state * w,
                               total.start * w, d.mask, output_weight=1.0, **self.options)
        return behaviour, None

    def fit(self, weight: float) -> EMResult:
        """EM from the labelled-only automaton, the unlabelled evidence at ``weight``."""
        behaviour, counts = self.identify(0.0)
        if weight == 0 or not self.active.any():
            return EMResult(behaviour, [], 0, True, counts)
        n_steps = max(len(self.data.Z), 1)
        history, converged = [], False
        for _ in range(self.max_iter):
            behaviour.set_output_weight(1.0)
            expected = self.expectation()(behaviour)
            history.append(self.objective(behaviour, expected))
            behaviour, counts = self.identify(weight, expected)
            if len(history) >= 2 and (history[-1] - history[-2]) / n_steps < self.tol:
                converged = True
                break
        if not converged:
            warn(f"EM over the unlabelled steps stopped at max_iter={self.max_iter} "
                 f"before the log-likelihood per step gained less than tol="
                 f"{self.tol:g}", ConvergenceWarning)
        return EMResult(behaviour, history, len(history), converged, counts)


class PartialLabelFolds:
    """Fold models for the held-out choices: EM without one fold's labelled steps.

    With at least ``n_folds`` sequences that hold a labelled step, the folds
    are whole training sequences (:func:`sequence_folds` over them, balanced
    by their labelled steps): a fold holds out the labelled steps of its
    sequences, and its model is EM on the other sequences only, those
    sequences dropped entirely (their unlabelled steps too), so no tour is
    ever both in a fold's training and in its held-out part. Sequences
    without a label are in every fold's training. With fewer such
    sequences, the folds are whole labelled runs, or contiguous pieces of
    them when there are fewer runs than folds, and a fold's model is EM on
    everything but that fold's labelled rows: the rest of the same tour
    stays in its training. Those folds make the output weight's and the other
    ``"auto"`` choices of a fixed unlabelled weight only: the unlabelled
    weight's own choice keeps 0 without them
    (:func:`~skautomata.automaton._tuning.choose_unlabelled_weight`). The
    held-out steps are scored run by run (a run of labelled steps is one
    sequence to the observer). Duck-types :class:`FoldModels` for
    :func:`held_out_log_loss`.

    Attributes
    ----------
    whole_sequences : bool
        Whether the folds are whole training sequences.
    """

    def __init__(self, em: PartialLabelEM, n_folds: int, weight: float):
        self.em, self.weight = em, float(weight)
        data = em.data
        rows, steps = data.labelled_steps()
        self.rows, self.steps, self.outputs = rows, steps, data.outputs[rows]
        self.n_folds = n_folds
        self.fold_counts = None  # EM does not count: each fold is refitted
        self.sequence = run_of_steps(data.starts)
        labelled_sequence = self.sequence[rows]  # ascending: rows are in sequence order
        self.whole_sequences = data.folds_hold_out_whole_sequences(n_folds)
        if self.whole_sequences:
            # every labelled row of one sequence goes to that sequence's fold; the pieces
            # scored are the labelled runs
            self.fold, _ = sequence_folds(run_starts(labelled_sequence), n_folds)
            self.piece = run_of_steps(steps.starts)
        else:
            self.fold, self.piece = sequence_folds(steps.starts, n_folds)
        self.piece_starts = run_starts(self.piece)
        self._models = {}

    def training_rows(self, f: int) -> np.ndarray:
        """Which training rows fold ``f``'s EM keeps (a mask over the rows of ``em.data``)."""
        if self.whole_sequences:
            held_out = np.unique(self.sequence[self.rows[self.fold == f]])
            return ~np.isin(self.sequence, held_out)
        keep = np.ones(len(self.em.data.Z), dtype=bool)
        keep[self.rows[self.fold == f]] = False
        return keep

    def held_out_rows(self, f: int) -> np.ndarray:
        """The rows of ``em.data`` whose labels fold ``f`` is scored on."""
        return self.rows[self.fold == f]

    def train_model(self, f: int, kernel: bool = True, without=None):
        """EM without fold ``f``'s held-out rows (its automaton keeps the kernel EM used,
        whatever ``kernel`` asks). Run once per fold: :meth:`held_out_accuracy` reuses it.
        ``without`` (a second fold left out, :meth:`FoldModels.train_model`): these folds
        are not nested, so only None."""
        if without is not None:
            raise ValueError("partial-label folds make no nested choices: without must be None")
        if f not in self._models:
            em = self.em
            inner = PartialLabelEM(em.spec, em.data.subset(self.training_rows(f)),
                                   max_iter=em.max_iter, tol=em.tol, **em.options)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                self._models[f] = inner.fit(self.weight).behaviour
        return self._models[f]

    def held_out_accuracy(self, choice) -> tuple[float, np.ndarray]:
        """The accuracy of the causal observer on the held-out labelled steps, each fold's
        model at ``choice`` (a :class:`~skautomata.automaton._tuning.Choice`: output weight,
        temporal strength, output-model parameter), each labelled run filtered from the
        initial distribution.

        Returns the accuracy over all held-out steps (NaN without any) and that of every
        fold with a held-out step.
        """
        _, accuracy, n_steps = held_out_scores(self, choice)
        scored = n_steps > 0
        pooled = float(np.sum(accuracy[scored] * n_steps[scored]) / n_steps.sum()) \
            if scored.any() else float("nan")
        return pooled, accuracy[scored]
