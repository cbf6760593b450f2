"""Identification of the behavioural function by frequency counts (Sec. 3.4).

Counting happens inside labelled sequences only: the pair (k, k + 1) is a
transition only when both steps belong to the same sequence, never across a
boundary. Each (state, input) row is normalised on its own.

The result is a :class:`BehaviouralModel`, the representation the inference
kernels use (see :mod:`skautomata.inference._kernels`):

* independent outputs: L(z', w | z, v) = T[v, z, z'] * prod_j O_j(w_j | z);
* joint outputs: L(z', w | z, v) = (C(v, z, z', w) + a T[v, z, z'] O(w | z)) / (N(v, z) + a),
  the joint frequency counts C smoothed towards the factorised model with
  weight ``a = joint_smoothing`` pseudo-samples (``a = 0``: the paper's pure
  counts).

T is the count-based transition matrix with ``transition_bias`` added where
a transition is feasible (mask) but unseen; O are output frequencies with
``output_pseudocount`` added to every symbol, including one "unseen" symbol
standing for every value not met in training.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numba import njit


@njit(cache=True)
def count_sequences(Z, V, W, starts, weight, n_inputs, n_states, n_codes):
    """Weighted counts of transitions, outputs, states and sequence starts.

    ``trans[v, z, z']`` counts k -> k + 1 inside a sequence with input V[k];
    ``out[j, W[k, j], z]`` and ``state[z]`` count every step.
    """
    trans = np.zeros((n_inputs, n_states, n_states))
    out = np.zeros((W.shape[1], n_codes, n_states))
    state = np.zeros(n_states)
    start = np.zeros(n_states)
    for s in range(starts.shape[0] - 1):
        lo, hi = starts[s], starts[s + 1]
        if hi > lo:
            start[Z[lo]] += weight[Z[lo]]
        for k in range(lo, hi):
            z = Z[k]
            wt = weight[z]
            state[z] += wt
            for j in range(W.shape[1]):
                out[j, W[k, j], z] += wt
            if k + 1 < hi:
                trans[V[k], z, Z[k + 1]] += wt
    return trans, out, state, start


@dataclass
class BehaviouralModel:
    """The identified automaton in the form the kernels take.

    Attributes
    ----------
    transition : ndarray of shape (n_inputs, n_states, n_states)
        T[v, z, z'], rows summing to one.
    emission : ndarray of shape (n_tables, n_codes, n_states)
        Emission tables O (see module docstring).
    initial : ndarray of shape (n_states,)
        P(z_0).
    joint : bool
        Whether the sparse joint-count corrections are used.
    n_symbols : int
        Joint model: number of observed output symbols R (symbol R is "unseen").
    ptr, ent_from, ent_to, ent_val : ndarray
        Sparse corrections C per (input, symbol) pair id ``v * (R + 1) + w``.
    symbol_probabilities : ndarray of shape (R + 1, n_states) or None
        Joint model: the smoothed P(w | z) of the factorised prior.
    """

    transition: np.ndarray
    emission: np.ndarray
    initial: np.ndarray
    joint: bool
    n_symbols: int
    ptr: np.ndarray
    ent_from: np.ndarray
    ent_to: np.ndarray
    ent_val: np.ndarray
    symbol_probabilities: Optional[np.ndarray] = None

    def kernel_symbols(self, V: np.ndarray, outputs: np.ndarray) -> np.ndarray:
        """Per-step table indices W: output codes (independent) or pair ids (joint)."""
        if self.joint:
            return (V * (self.n_symbols + 1) + outputs[:, 0])[:, None].astype(np.int64)
        return np.ascontiguousarray(outputs, dtype=np.int64)

    def kernel_args(self):
        return (self.emission, self.transition, self.initial, self.joint, self.ptr,
                self.ent_from, self.ent_to, self.ent_val)


def _transition_matrix(counts, mask, bias):
    """Masked counts plus ``bias`` where feasible and unseen, rows normalised."""
    smoothed = np.where(mask, counts + bias * (counts == 0), 0.0)
    total = smoothed.sum(axis=2, keepdims=True)
    # A (state, input) row never seen and without bias: uniform over feasible successors.
    uniform = mask / np.maximum(mask.sum(axis=2, keepdims=True), 1)
    return np.where(total > 0, smoothed / np.where(total > 0, total, 1.0), uniform)


def _initial(option, state_counts, start_counts):
    n_states = state_counts.shape[0]
    if isinstance(option, str):
        if option == "frequency":
            return state_counts / state_counts.sum()
        if option == "uniform":
            return np.full(n_states, 1.0 / n_states)
        if option == "start":
            return (start_counts + 1.0) / (start_counts.sum() + n_states)
    p0 = np.asarray(option, dtype=float)
    if p0.shape != (n_states,) or np.any(p0 < 0) or p0.sum() <= 0:
        raise ValueError(f"initial_state must be 'frequency', 'uniform', 'start' or "
                         f"{n_states} non-negative numbers (one per class), got {option!r}")
    return p0 / p0.sum()


def _warn_masked(counts, mask):
    forbidden = counts[~mask].sum()
    if forbidden > 0:
        warnings.warn(f"transition_mask forbids transitions seen {forbidden:g} times in the "
                      "training labels; those counts are ignored", UserWarning, stacklevel=5)


def identify_independent(Z, V, codes, sizes, starts, weight, mask, *, transition_bias,
                         output_pseudocount, initial_state) -> BehaviouralModel:
    """L = T[v, z, z'] * prod_j O_j(w_j | z) from codes of each output column."""
    n_inputs, n_states = mask.shape[0], mask.shape[1]
    n_codes = int(sizes.max()) + 1 if sizes.size else 1
    trans, out, state, start = count_sequences(Z, V, codes, starts, weight, n_inputs,
                                               n_states, n_codes)
    _warn_masked(trans, mask)
    emission = np.zeros_like(out)
    for j, size in enumerate(sizes):
        # size seen codes plus the unseen code, each with the pseudo-count
        denom = state + output_pseudocount * (size + 1)
        emission[j, :size + 1] = (out[j, :size + 1] + output_pseudocount) / denom
    if emission.shape[0] == 0:
        emission = np.ones((0, 1, n_states))
    return BehaviouralModel(
        transition=_transition_matrix(trans, mask, transition_bias), emission=emission,
        initial=_initial(initial_state, state, start), joint=False, n_symbols=0,
        ptr=np.zeros(1, dtype=np.int64), ent_from=np.zeros(0, dtype=np.int64),
        ent_to=np.zeros(0, dtype=np.int64), ent_val=np.zeros(0))


def identify_joint(Z, V, symbols, n_symbols, starts, weight, mask, *, transition_bias,
                   output_pseudocount, joint_smoothing, initial_state) -> BehaviouralModel:
    """Joint-symbol frequency counts C(v, z, z', w), smoothed towards T * O."""
    n_inputs, n_states = mask.shape[0], mask.shape[1]
    R = int(n_symbols)
    trans, out, state, start = count_sequences(Z, V, symbols[:, None], starts, weight,
                                               n_inputs, n_states, R + 1)
    _warn_masked(trans, mask)
    transition = _transition_matrix(trans, mask, transition_bias)
    base_output = (out[0] + output_pseudocount) / (state + output_pseudocount * (R + 1))

    # joint counts over transitions inside sequences
    inside = np.ones(len(Z), dtype=bool)
    inside[starts[1:] - 1] = False
    k = np.flatnonzero(inside)
    pair = V[k] * (R + 1) + symbols[k]
    z_from, z_to = Z[k], Z[k + 1]
    keep = mask[V[k], z_from, z_to]
    pair, z_from, z_to, wt = pair[keep], z_from[keep], z_to[keep], weight[Z[k]][keep]
    key = (pair * n_states + z_from) * n_states + z_to
    unique_key, inverse = np.unique(key, return_inverse=True)
    counts = np.bincount(inverse.ravel(), weights=wt, minlength=len(unique_key))
    ent_to = (unique_key % n_states).astype(np.int64)
    ent_from = ((unique_key // n_states) % n_states).astype(np.int64)
    ent_pair = unique_key // (n_states * n_states)
    ptr = np.searchsorted(ent_pair, np.arange(n_inputs * (R + 1) + 1)).astype(np.int64)

    n_from = np.where(mask, trans, 0.0).sum(axis=2)            # N(v, z)
    denom = n_from + joint_smoothing
    weight_base = np.where(denom > 0, joint_smoothing / np.where(denom > 0, denom, 1.0), 1.0)
    ent_v = ent_pair // (R + 1)
    ent_val = counts / denom[ent_v, ent_from]
    # emission table over pair ids: a * O(w | z) / (N(v, z) + a)
    emission = (weight_base[:, None, :] * base_output[None, :, :]).reshape(1, -1, n_states)
    return BehaviouralModel(
        transition=transition, emission=np.ascontiguousarray(emission),
        initial=_initial(initial_state, state, start), joint=True, n_symbols=R, ptr=ptr,
        ent_from=ent_from, ent_to=ent_to, ent_val=ent_val, symbol_probabilities=base_output)
