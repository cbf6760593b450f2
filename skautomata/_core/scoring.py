"""Held-out log-loss of the causal observer under many kernels in one compiled call.

Choosing the output weight filters each held-out fold once per candidate
(output weight, temporal strength, back-off strength): at the paper's fold
size (a few hundred steps, a few states) a filter pass costs less than the
Python calls around it, and with many states building each candidate's step
blocks costs more than filtering with them. :func:`held_out_losses` takes the
candidates' kernels stacked and returns the log-loss of each; the joint
model's step blocks come factored, ``E[p, z] Td[v, z, z'] + C[p, z, z']``
with C sparse (its few entries): written once per candidate into one buffer
when they are few against the steps, used as factors at every step when
they are many (32 states: a thousand cells a block). Its filter
is the one of :func:`~skautomata._core.forward_filter` (the same recovery from
an impossible step, the same rescaling), and the per-step loss the one of
:func:`~skautomata._core.truth_log_loss`: each candidate's loss is what those
two give on the candidate's kernel model, up to rounding.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from numba import njit

from .buffers import state_vector
from .kernels import _FAST, _IMPOSSIBLE, _TINY, _emission, _predict, _rescale_tiny
from .sum_product import scale_rows
from .vector_ir import VECTOR_STATES


#: Block cells written once per candidate at any number of steps (beyond: up to
#: ``_WRITE_PER_STEP`` per scored step: a written cell costs a fraction of what the factors'
#: scattered corrections cost at every step).
_MATERIALISE_CELLS = 4096
_WRITE_PER_STEP = 8


@functools.lru_cache(maxsize=None)
def _make_losses(has_sparse, materialise, n_states, n_tables):
    # one plain flag per path, so that numba prunes the paths not taken before compiling
    written, factored = has_sparse and materialise, has_sparse and not materialise

    @njit(cache=True, fastmath=_FAST, nogil=True)
    def kernel(W, V, starts, truth, O, T, Td, Td_lik, P0, pair_v, E, ptr, entry_z, entry_zn,
               T_entry, difference, floor, losses):
        pred, base = state_vector(n_states), state_vector(n_states)
        lik, nxt = state_vector(n_states), state_vector(n_states)
        weights = state_vector(n_states)
        n_pairs = pair_v.shape[0]
        pairs_end = np.uint64(n_pairs)
        n_blocks = n_pairs + Td.shape[1] if written else 0
        blocks = np.empty((n_blocks, n_states, n_states))
        block_lik = np.empty((n_blocks, n_states))
        # the rows' corrections of the factored blocks
        row_correction = np.empty((n_pairs if factored else 0, n_states))
        correction = np.empty(ptr[n_pairs] if factored else 0)  # written: added as made
        n_weights = O.shape[0]
        for c in range(losses.shape[0]):
            w, t = c % n_weights, c // n_weights
            Oc, Tc, Tdc, Td_likc = O[w], T[t], Td[c], Td_lik[c]
            if factored:
                for j in range(ptr[n_pairs]):
                    correction[j] = T_entry[t, j] * difference[w, j]
            if written:  # the kernel model's blocks, as it writes them
                for p in range(n_pairs):
                    v = pair_v[p]
                    for z in range(n_states):
                        block_lik[p, z] = E[w, p, z] * Td_likc[v, z]
                    if n_states <= VECTOR_STATES:
                        scale_rows(E[w, p], Tdc[v], blocks[p], n_states)
                    else:
                        for z in range(n_states):
                            for zn in range(n_states):
                                blocks[p, z, zn] = E[w, p, z] * Tdc[v, z, zn]
                    for j in range(ptr[p], ptr[p + 1]):
                        correction_j = T_entry[t, j] * difference[w, j]
                        row = np.uint64(entry_z[j])
                        blocks[p, row, np.uint64(entry_zn[j])] += correction_j
                        block_lik[p, row] += correction_j
                for v in range(Td.shape[1]):
                    for z in range(n_states):
                        block_lik[n_pairs + v, z] = Td_likc[v, z]
                        for zn in range(n_states):
                            blocks[n_pairs + v, z, zn] = Tdc[v, z, zn]
            if factored:
                for p in range(n_pairs):
                    for z in range(n_states):
                        row_correction[p, z] = 0.0
                    for j in range(ptr[p], ptr[p + 1]):
                        row_correction[p, entry_z[j]] += correction[j]
            total, product = 0.0, 1.0
            for q in range(starts.shape[0] - 1):
                lo, hi = starts[q], starts[q + 1]
                for z in range(n_states):
                    pred[z] = P0[z]
                for i in range(lo, hi):
                    k = np.uint64(i)  # unsigned indices, as in the filter's kernel
                    _emission(k, W, Oc, base, n_states, n_tables)
                    v = np.uint64(V[k])
                    p = pairs_end
                    if written:
                        p = np.uint64(W[k, n_tables])
                        for z in range(n_states):
                            lik[z] = base[z] * block_lik[p, z]
                    elif factored:
                        p = np.uint64(W[k, n_tables])
                        if p < pairs_end:  # the pair's block: E Td[v] + C
                            v = np.uint64(pair_v[p])
                            for z in range(n_states):
                                lik[z] = base[z] * (E[w, p, z] * Td_likc[v, z]
                                                    + row_correction[p, z])
                        else:  # the block Td[v]
                            v = p - pairs_end
                            for z in range(n_states):
                                lik[z] = base[z] * Td_likc[v, z]
                    else:
                        for z in range(n_states):
                            lik[z] = base[z]
                    s = 0.0
                    for z in range(n_states):
                        s += pred[z] * lik[z]
                    if s < _TINY:
                        _rescale_tiny(base, lik, n_states)
                        s = 0.0
                        for z in range(n_states):
                            s += pred[z] * lik[z]
                    ignored = False
                    if not s > _IMPOSSIBLE:
                        s0 = 0.0
                        for z in range(n_states):
                            s0 += P0[z] * lik[z]
                        if s0 > _IMPOSSIBLE:
                            for z in range(n_states):
                                pred[z] = P0[z]
                            s = s0
                        else:
                            ignored = True
                    for zn in range(n_states):
                        nxt[zn] = 0.0
                    tk = np.uint64(truth[k])
                    if ignored:
                        vk = np.uint64(V[k])
                        mass = 0.0
                        for z in range(n_states):
                            mass += pred[z]
                        inv = 1.0 / mass
                        p_true = min(pred[tk] * inv, 1.0)
                        for z in range(n_states):
                            b = pred[z] * inv
                            for zn in range(n_states):
                                nxt[zn] += b * Tc[vk, z, zn]
                    else:
                        inv = 1.0 / s
                        p_true = min(pred[tk] * lik[tk] * inv, 1.0)
                        if written:
                            _predict(pred, base, blocks[p], weights, nxt, n_states)
                        elif factored and p < pairs_end:
                            for z in range(n_states):
                                b = pred[z] * base[z] * E[w, p, z]
                                for zn in range(n_states):
                                    nxt[zn] += b * Tdc[v, z, zn]
                            for e in range(ptr[p], ptr[p + np.uint64(1)]):
                                z = entry_z[e]
                                nxt[entry_zn[e]] += pred[z] * base[z] * correction[e]
                        else:
                            _predict(pred, base, Tdc[v], weights, nxt, n_states)
                        if s < 1e-30 or s > 1e30:
                            for zn in range(n_states):
                                nxt[zn] *= inv
                    for zn in range(n_states):
                        pred[zn] = nxt[zn]
                    # a log only when the running product nears underflow (one step takes
                    # at most a factor floor >= 1e-15): the sum of truth_log_loss, up to
                    # rounding, with a log every few thousand steps in place of every 16
                    product *= max(p_true, floor)
                    if product < 1e-200:
                        total -= np.log(product)
                        product = 1.0
            losses[c] = total - np.log(product)
    return kernel


class FactoredBlocks(NamedTuple):
    """The joint model's step blocks of the observed (input, symbol) pairs, factored.

    Block ``p`` (W's last column; ``p >= n_pairs``: the block ``Td[p - n_pairs]``)
    of the candidate of transitions ``t`` and output weight ``g`` is
    ``E[g, p, z] Td[t, g, pair_v[p], z, z']`` plus the correction
    ``T_entry[t, e] difference[g, e]`` at ``(entry_z[e], entry_zn[e])`` for the
    entries ``ptr[p] <= e < ptr[p + 1]`` (sorted by ``entry_z`` within a pair).

    Examples
    --------
    >>> empty = FactoredBlocks.none(n_states=2, n_weights=3)
    >>> empty.E.shape, empty.ptr.tolist()
    ((3, 0, 2), [0])
    """

    pair_v: np.ndarray
    E: np.ndarray
    ptr: np.ndarray
    entry_z: np.ndarray
    entry_zn: np.ndarray
    T_entry: np.ndarray
    difference: np.ndarray

    @classmethod
    def none(cls, n_states, n_weights=1, n_transitions=1):
        """No pairs (a model without step blocks)."""
        ints = np.zeros(0, np.int64)
        return cls(ints, np.zeros((n_weights, 0, n_states)), np.zeros(1, np.int64), ints, ints,
                   np.zeros((n_transitions, 0)), np.zeros((n_weights, 0)))


def held_out_losses(W, V, starts, truth, O, T, Td, P0, blocks=None, floor=1e-15):
    """-sum_k log max(P(z_k = truth_k | v_0..k, w_0..k), floor) under each of several kernels.

    The candidates are every pair (transitions ``T[t]``, output weight ``g``),
    transitions major: candidate ``t * len(O) + g`` filters the steps with the
    emission tables ``O[g]``, the transitions ``T[t]`` (of steps whose output
    is impossible everywhere), the dense factor ``Td[t * len(O) + g]`` and,
    with ``blocks`` (the joint model), its factored step blocks (block indices
    in W's last column): a :class:`~skautomata._core.KernelModel` each. Each
    sequence starts from ``P0``.

    Parameters
    ----------
    W, V, starts
        As in :func:`~skautomata._core.forward_filter`.
    truth : ndarray of int64, shape (n_steps,)
        The true state of each step.
    O : ndarray of shape (n_weights, n_tables, n_rows, n_states)
    T : ndarray of shape (n_transitions, n_inputs, n_states, n_states)
    Td : ndarray of shape (n_transitions * n_weights, n_inputs, n_states, n_states)
    P0 : ndarray of shape (n_states,)
    blocks : FactoredBlocks, optional
    floor : float >= 1e-15

    Returns
    -------
    losses : ndarray of shape (n_transitions * n_weights,)
        The summed log-loss of each candidate (what
        :func:`~skautomata._core.truth_log_loss` gives on its filtered rows).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata._core import KernelModel, forward_filter, truth_log_loss
    >>> T = np.array([[[0.9, 0.1], [0.2, 0.8]]])
    >>> O = np.array([[[0.8, 0.3], [0.2, 0.7]]])       # one table, two output rows
    >>> W, V = np.array([[0], [1], [1]]), np.zeros(3, np.int64)
    >>> starts, truth, P0 = np.array([0, 3]), np.array([0, 1, 1]), np.array([0.5, 0.5])
    >>> stacked = np.stack([O, O ** 0.5])                # two candidates: weights 1 and 0.5
    >>> losses = held_out_losses(W, V, starts, truth, stacked, T[None], np.stack([T, T]), P0)
    >>> filtered = forward_filter(W, V, starts, O ** 0.5, KernelModel.dense(T, P0))[0]
    >>> bool(np.isclose(losses[1], truth_log_loss(filtered, truth)))
    True
    """
    if not floor >= 1e-15:
        raise ValueError(f"floor must be at least 1e-15, got {floor!r}")
    n_states, n_tables = int(P0.shape[0]), int(O.shape[1])
    n_weights, n_transitions = len(O), len(T)
    has_sparse = blocks is not None
    if W.shape[1] != n_tables + int(has_sparse):
        raise ValueError(f"{W.shape[1]} symbol columns for {n_tables} emission tables")
    if len(Td) != n_transitions * n_weights:
        raise ValueError(f"{len(Td)} dense factors for {n_transitions} transitions x "
                         f"{n_weights} output weights")
    if blocks is None:
        blocks = FactoredBlocks.none(n_states, n_weights, n_transitions)
    blocks = blocks._replace(E=np.ascontiguousarray(blocks.E))  # read in rows by the vector steps
    # blocks written once per candidate when that costs less than the factors at every
    # step (whose scattered corrections keep the belief out of registers)
    n_cells = (len(blocks.pair_v) + Td.shape[1]) * n_states * n_states
    materialise = has_sparse and n_cells <= max(_WRITE_PER_STEP * W.shape[0], _MATERIALISE_CELLS)
    losses = np.empty(len(Td))
    _make_losses(has_sparse, bool(materialise), n_states, n_tables)(
        W, V, starts, np.asarray(truth, dtype=np.int64), O, T, np.ascontiguousarray(Td),
        np.ascontiguousarray(Td.sum(axis=3)), P0, *blocks, float(floor), losses)
    return losses
