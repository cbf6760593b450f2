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

import warnings
from dataclasses import dataclass
from typing import Optional

import numpy as np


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
    >>> trans[1].sum(), state.tolist(), start.tolist()
    (np.float64(0.0), [2.0, 2.0], [1.0, 1.0])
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
        T[v, z, z'] = P(z' | z, v), rows summing to one.
    initial : ndarray of shape (n_states,)
        P(z_0).
    output_model : OutputModel
        The output side of L (see :mod:`skautomata.automaton.output_models`).
    kernel : KernelModel
        What the compiled kernels take, for the current output weight.
    """

    transition: np.ndarray
    initial: np.ndarray
    output_model: object
    kernel: Optional[object] = None

    def set_output_weight(self, weight: float) -> "BehaviouralModel":
        self.output_model.set_weight(weight)
        self.kernel = self.output_model.kernel_model(self.transition, self.initial)
        return self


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
        warnings.warn(f"transition_mask forbids transitions seen {forbidden:g} times in the "
                      "training labels; those counts are ignored", UserWarning, stacklevel=5)


def identify(output_model, outputs, steps, *, transition_bias, initial_state,
             output_weight=1.0) -> BehaviouralModel:
    """Count transitions and starts, fit the output model, at the given output weight."""
    no_codes = np.zeros((len(steps.Z), 0), dtype=np.int64)
    trans, _, state, start = count_sequences(steps.Z, steps.V, no_codes, steps.starts,
                                             steps.weight, steps.n_inputs, steps.n_states, 1)
    _warn_masked(trans, steps.mask)
    model = BehaviouralModel(transition=_transition_matrix(trans, steps.mask, transition_bias),
                             initial=_initial(initial_state, state, start),
                             output_model=output_model.fit(outputs, steps))
    return model.set_output_weight(output_weight)
