"""Identification of the transitions and the initial distribution by frequency counts (Sec. 3.4).

Counting happens inside labelled sequences only: the pair (k, k + 1) is a
transition only when both steps belong to the same sequence, never across a
boundary. Each (state, input) row is normalised on its own, with
``transition_bias`` added where a transition is feasible (mask) but unseen:
the paper's bias for physically feasible transitions missing from the data.
The output side is identified by an output model (:mod:`.output_models`);
:func:`identify` puts both together into a :class:`BehaviouralModel`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .._warnings import warn
from .output_models import is_counting


def count_sequences(Z, V, W, starts, weight, n_inputs, n_states, n_codes):
    """Weighted counts of transitions, outputs, states and sequence starts.

    ``trans[v, z, z']`` counts k -> k + 1 inside a sequence with input V[k];
    ``out[j, W[k, j], z]`` and ``state[z]`` count every step. Vectorised
    (``np.bincount``): nothing to compile on a first fit.

    Examples
    --------
    >>> import numpy as np
    >>> Z, V = np.array([0, 0, 1, 1]), np.array([0, 1, 0, 0])
    >>> W, starts = np.array([[0], [1], [1], [1]]), np.array([0, 2, 4])
    >>> trans, out, state, start = count_sequences(Z, V, W, starts, np.ones(2), 2, 2, 2)
    >>> trans[0].tolist()   # 0 -> 0 and 1 -> 1; nothing across the boundary (row 1 -> 2)
    [[1.0, 0.0], [0.0, 1.0]]
    >>> float(trans[1].sum()), state.tolist(), start.tolist()
    (0.0, [2.0, 2.0], [1.0, 1.0])
    """
    Z = np.asarray(Z, dtype=np.int64)
    wt = np.asarray(weight, dtype=float)[Z]
    n = len(Z)
    state = np.bincount(Z, weights=wt, minlength=n_states).astype(float)
    firsts = starts[:-1][starts[1:] > starts[:-1]]
    start = np.bincount(Z[firsts], weights=wt[firsts], minlength=n_states).astype(float)
    inside = np.ones(n, dtype=bool)  # k -> k + 1 stays in the sequence
    ends = starts[1:]
    inside[ends[ends > 0] - 1] = False
    k = np.flatnonzero(inside)
    cell = (V[k] * n_states + Z[k]) * n_states + Z[k + 1]
    trans = np.bincount(cell, weights=wt[k], minlength=n_inputs * n_states * n_states)
    out = np.zeros((W.shape[1], n_codes, n_states))
    for j in range(W.shape[1]):
        out[j] = np.bincount(W[:, j] * n_states + Z, weights=wt,
                             minlength=n_codes * n_states).reshape(n_codes, n_states)
    return trans.reshape(n_inputs, n_states, n_states), out, state, start


@dataclass
class BehaviouralModel:
    """The identified automaton: transitions, initial distribution and output model.

    Attributes
    ----------
    transition : ndarray of shape (n_inputs, n_states, n_states)
        T[v, z, z'] = P(z' | z, v) in use, rows summing to one: the counted
        transitions mixed with the initial distribution by the temporal
        strength (:meth:`set_temporal_strength`).
    initial : ndarray of shape (n_states,)
        P(z_0).
    output_model : OutputModel
        The output side of L (see :mod:`skautomata.automaton.output_models`).
    kernel : KernelModel
        What the compiled kernels take, at ``output_weight``.
    counted : ndarray or None
        The transitions as identified, before any mixing (None: ``transition``).
    mask : ndarray of bool or None
        The feasible transitions, which the mixing keeps.
    temporal_strength : float
        s in T_s = s T + (1 - s) P0 (restricted to the feasible successors).
    output_weight : float
        The exponent g on the output likelihood in use: the one place that holds
        it (the output model serves every weight; :meth:`frame` and
        :attr:`kernel` are made at this one).
    """

    transition: np.ndarray
    initial: np.ndarray
    output_model: object
    kernel: Optional[object] = None
    counted: Optional[np.ndarray] = None
    mask: Optional[np.ndarray] = None
    temporal_strength: float = 1.0
    output_weight: float = 1.0

    def set_output_weight(self, weight: float) -> "BehaviouralModel":
        """Use the output weight ``weight`` from now on (its kernel made once)."""
        self.output_weight = float(weight)
        self.kernel = self.output_model.kernel_model(self.transition, self.initial,
                                                     self.output_weight)
        return self

    def frame(self, outputs: np.ndarray, V: np.ndarray):
        """The kernel inputs of output rows and their input codes, at the output weight."""
        return self.output_model.frame(outputs, V, self.output_weight)

    def online_encoder(self):
        """The output model's per-row encoder at the output weight."""
        return self.output_model.online_encoder(self.output_weight)

    def identified_transition(self) -> np.ndarray:
        """The transitions as counted, before the temporal strength mixes them."""
        return self.transition if self.counted is None else self.counted

    def set_temporal_strength(self, strength: float, output_weight=None) -> "BehaviouralModel":
        """Mix the counted transitions with the initial distribution: s = 1 is the automaton,
        s = 0 a frame model whose every step starts from P(z_0) (within the feasible
        successors). Keeps the output weight, or sets ``output_weight`` (one kernel made)."""
        if self.counted is None:
            self.counted = self.transition
        self.temporal_strength = float(strength)
        self.transition = mix_with_initial(self.counted, self.initial, self.mask, strength)
        return self.set_output_weight(self.output_weight if output_weight is None
                                      else output_weight)


def mix_with_initial(T, P0, mask, strength):
    """s T + (1 - s) P0, P0 restricted to each row's feasible successors and renormalised.

    Examples
    --------
    >>> import numpy as np
    >>> T = np.array([[[0.9, 0.1], [0.2, 0.8]]])
    >>> mix_with_initial(T, np.array([0.5, 0.5]), None, 0.0).tolist()
    [[[0.5, 0.5], [0.5, 0.5]]]
    >>> mix_with_initial(T, np.array([0.5, 0.5]), None, 0.5).tolist()
    [[[0.7, 0.3], [0.35, 0.65]]]
    """
    strength = float(strength)
    if strength == 1.0:
        return T
    feasible = np.ones(T.shape, dtype=bool) if mask is None else mask
    prior = np.where(feasible, P0[None, None, :], 0.0)
    total = prior.sum(axis=2, keepdims=True)
    # a row whose feasible successors all have P0 = 0: uniform over them
    uniform = feasible / np.maximum(feasible.sum(axis=2, keepdims=True), 1)
    prior = np.where(total > 0, prior / np.where(total > 0, total, 1.0), uniform)
    return strength * T + (1.0 - strength) * prior


def _transition_matrix(counts, mask, bias):
    """Masked counts plus ``bias`` where feasible and unseen, rows normalised."""
    smoothed = np.where(mask, counts + bias * (counts == 0), 0.0)
    total = smoothed.sum(axis=2, keepdims=True)
    # A (state, input) row never seen and without bias: uniform over feasible successors.
    uniform = mask / np.maximum(mask.sum(axis=2, keepdims=True), 1)
    return np.where(total > 0, smoothed / np.where(total > 0, total, 1.0), uniform)


def _initial(option, state_counts, start_counts):
    n_states = state_counts.shape[0]
    if not isinstance(option, str):
        p0 = np.asarray(option, dtype=float)
        if p0.shape != (n_states,) or not np.all(np.isfinite(p0)) or np.any(p0 < 0) \
                or p0.sum() <= 0:
            raise ValueError(f"initial_state must be 'frequency', 'uniform', 'start' or "
                             f"{n_states} finite non-negative numbers (one per class), not all "
                             f"zero, got {option!r}")
        return p0 / p0.sum()
    if isinstance(option, str):
        if option == "frequency":
            return state_counts / state_counts.sum()
        if option == "uniform":
            return np.full(n_states, 1.0 / n_states)
        if option == "start":
            return (start_counts + 1.0) / (start_counts.sum() + n_states)
    raise ValueError(f"unknown initial_state {option!r}")


def _warn_masked(counts, mask):
    forbidden = counts[~mask].sum()
    if forbidden > 0:
        warn(f"transition_mask forbids transitions seen {forbidden:g} times in the "
             "training labels; those counts are ignored", UserWarning)


@dataclass
class StepCounts:
    """Unweighted counts of labelled steps: the sufficient statistics of a counting automaton.

    Counts of disjoint parts of the data add up (``a + b``; ``-a`` takes a
    part away), so a fold's model is the sum of the other folds' counts and
    ``partial_fit`` adds the counts of each new batch. Weights
    (``class_weight``) are applied when the automaton is identified from them
    (:func:`identify_counts`).

    Attributes
    ----------
    trans : ndarray of shape (n_inputs, n_states, n_states)
        Transitions k -> k + 1 inside a sequence, by the input at k.
    state, start : ndarray of shape (n_states,)
        Steps, and first steps of sequences, per state.
    output : object or None
        The output model's counts (:meth:`OutputModel.count`); None for a
        model that does not count. Counts support ``+``, ``-`` and
        ``scaled(factor)``.
    """

    trans: np.ndarray
    state: np.ndarray
    start: np.ndarray
    output: object

    def __add__(self, other: "StepCounts") -> "StepCounts":
        output = None if self.output is None else self.output + other.output
        return StepCounts(self.trans + other.trans, self.state + other.state,
                          self.start + other.start, output)

    def __neg__(self) -> "StepCounts":
        output = None if self.output is None else -self.output
        return StepCounts(-self.trans, -self.state, -self.start, output)

    def scaled(self, factor: float) -> "StepCounts":
        """Every count times ``factor`` (expected counts enter EM at a weight)."""
        output = None if self.output is None else self.output.scaled(factor)
        return StepCounts(factor * self.trans, factor * self.state, factor * self.start, output)


def count_steps(output_model, outputs, steps) -> Optional[StepCounts]:
    """The counts of labelled steps, or None when the output model does not count."""
    if not is_counting(output_model):
        return None
    output = output_model.count(outputs, steps)
    return _step_counts(steps, np.zeros(len(steps.Z), dtype=np.int64), [output])[0]


def count_step_parts(output_model, outputs, steps, part, n_parts):
    """:func:`count_steps` of every part of the steps (``part[k]``: the part of step k, the
    same along each sequence), in one pass: a list of ``n_parts`` counts, or None when the
    output model does not count."""
    if not is_counting(output_model):
        return None
    outputs_of = output_model.count_parts(outputs, steps, part, n_parts)
    return _step_counts(steps, np.asarray(part, dtype=np.int64), outputs_of)


def _step_counts(steps, part, outputs_of):
    """StepCounts of each part: its transitions inside sequences, states and starts, with
    the output model's counts ``outputs_of``."""
    N, M, P = steps.n_states, steps.n_inputs, len(outputs_of)
    Z = steps.Z
    state = np.bincount(part * N + Z, minlength=P * N).reshape(P, N)
    firsts = steps.starts[:-1][steps.starts[1:] > steps.starts[:-1]]
    start = np.bincount(part[firsts] * N + Z[firsts], minlength=P * N).reshape(P, N)
    k = steps.inside()
    cell = ((part[k] * M + steps.V[k]) * N + Z[k]) * N + Z[k + 1]
    trans = np.bincount(cell, minlength=P * M * N * N).reshape(P, M, N, N)
    return [StepCounts(trans[p].astype(float), state[p].astype(float), start[p].astype(float),
                       outputs_of[p]) for p in range(P)]


def _behaviour(output_model, trans, state, start, mask, transition_bias, initial_state,
               output_weight, kernel=True):
    _warn_masked(trans, mask)
    model = BehaviouralModel(transition=_transition_matrix(trans, mask, transition_bias),
                             initial=_initial(initial_state, state, start),
                             output_model=output_model, mask=mask)
    if not kernel:
        model.output_weight = float(output_weight)
        return model
    return model.set_output_weight(output_weight)


def identify_counts(output_model, counts: StepCounts, weight, mask, *, transition_bias,
                    initial_state, output_weight=1.0, kernel=True) -> BehaviouralModel:
    """The automaton of summed counts, each state's steps weighted by ``weight``.

    ``kernel=False`` leaves :attr:`BehaviouralModel.kernel` unset (None): for a model whose
    kernels are made elsewhere (the held-out scoring of :mod:`._tuning`).
    """
    output_model.fit_counts(counts.output, weight)
    return _behaviour(output_model, counts.trans * weight[None, :, None], counts.state * weight,
                      counts.start * weight, mask, transition_bias, initial_state,
                      output_weight, kernel)


def identify(output_model, outputs, steps, *, transition_bias, initial_state,
             output_weight=1.0) -> BehaviouralModel:
    """Count transitions and starts, fit the output model, at the given output weight."""
    no_codes = np.zeros((len(steps.Z), 0), dtype=np.int64)
    trans, _, state, start = count_sequences(steps.Z, steps.V, no_codes, steps.starts,
                                             steps.weight, steps.n_inputs, steps.n_states, 1)
    return _behaviour(output_model.fit(outputs, steps), trans, state, start, steps.mask,
                      transition_bias, initial_state, output_weight)
