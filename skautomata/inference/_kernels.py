"""Compiled kernels: the recursive observer (Eq. 1-2), forward-backward smoothing and Viterbi.

All kernels loop over sequences and time steps inside numba (cached on disk,
so a second process does not recompile). They share one representation of
the behavioural function for a step k with input v = V[k]:

    L(z', w_k | z, v) = E_k[z] * Td[v, z, z']   (joint model: E_k[z] * blocks[p_k, z, z'])

* ``E_k[z] = prod_j O[j, W[k, j], z]``: a product of emission tables, one
  per output column (independent model), or a single table whose rows are
  output symbols or individual time steps (joint model, estimator models).
* ``Td``: the transition factor of the dense part; the transition matrix T
  itself except in the joint model, where part of T's mass moves into C.
* joint model: the step's transition factor is a dense block chosen by the
  column after the table indices, ``p = W[k, n_tables]``: for an observed
  (input, symbol) pair the whole step matrix ``E[z] Td[v] + C`` (with
  ``E_k = 1``), otherwise ``Td[v]`` itself; ``block_lik[p]`` holds the row
  sums. So L = E_k[z] blocks[p, z, z'] and every step is one N x N product,
  like the independent model's.

So P(w_k | z, v) = sum_z' L(z', w_k | z, v), and the prediction is
``next[z'] = sum_z pred[z] L(z', w_k | z, v)`` normalised.

Observation modes per step (``mode``), the documented recovery rule:
  0  normal update;
  1  the observation is impossible under the predicted belief: the observer
     restarts from the initial distribution and corrects with it;
  2  the observation has zero likelihood in every state: it is ignored
     (belief kept, transition without output, L(z'|z, v) = T[v, z, z']).
Steps with mode 1 or 2 have a per-step log-likelihood of -inf. The smoother
and Viterbi cut the sequence at mode-1 steps and treat mode-2 steps as
output-free, so all three agree on the segments.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from numba import njit

_RESCALE_BELOW = 1e-150
# Reassociation and contraction only: inf and NaN keep their IEEE meaning.
_FAST = {"contract", "reassoc", "nsz", "arcp"}


@njit(cache=True, fastmath=_FAST, inline="always")
def _emission(k, W, O, base, n_states, n_tables):
    """base[z] = prod_j O[j, W[k, j], z], rescaled against underflow; returns log of the scale."""
    log_scale = 0.0
    m = n_tables
    if m == 0:
        for z in range(n_states):
            base[z] = 1.0
        return log_scale
    w = W[k, 0]
    for z in range(n_states):
        base[z] = O[0, w, z]
    for j in range(1, m):
        # bring the running product back to 1 before it gets near underflow;
        # then it stays positive as long as every table entry exceeds 1e-150,
        # which any positive pseudo-count guarantees in practice.
        peak = 0.0
        for z in range(n_states):
            if base[z] > peak:
                peak = base[z]
        if 0.0 < peak < _RESCALE_BELOW:
            for z in range(n_states):
                base[z] /= peak
            log_scale += np.log(peak)
        w = W[k, j]
        for z in range(n_states):
            base[z] *= O[j, w, z]
    return log_scale


@njit(cache=True, fastmath=_FAST, inline="always")
def _likelihood(k, W, V, O, has_sparse, blocks, block_lik, base, lik, n_states,
                n_tables):
    """Fill base (E_k) and lik (P(w_k | z, v_k), up to the returned log scale).

    With blocks, ``block_lik[p, z]`` is the row sum of the step's block."""
    log_scale = _emission(k, W, O, base, n_states, n_tables)
    if not has_sparse:
        for z in range(n_states):
            lik[z] = base[z]
    else:
        p = W[k, n_tables]
        for z in range(n_states):
            lik[z] = base[z] * block_lik[p, z]
    return log_scale


@njit(cache=True, fastmath=_FAST, inline="always")
def _forward_sequence(lo, hi, W, V, O, T, Td, P0, init, has_sparse, blocks, block_lik,
                      filtered, predicted, store_predicted, step_loglik,
                      want_loglik, mode, final, n_states, n_tables):
    # The prediction is carried unnormalised and rescaled only when its mass
    # leaves [1e-30, 1e30]: a division per step on the loop-carried path would
    # double the latency of a step. Every output row is still normalised.
    pred = init.copy()
    base = np.empty(n_states)
    lik = np.empty(n_states)
    nxt = np.empty(n_states)
    for k in range(lo, hi):
        log_scale = _likelihood(k, W, V, O, has_sparse, blocks, block_lik, base,
                                lik, n_states, n_tables)
        s = 0.0
        for z in range(n_states):
            s += pred[z] * lik[z]
        md = 0
        if not s > 0.0:
            s0 = 0.0
            for z in range(n_states):
                s0 += P0[z] * lik[z]
            if s0 > 0.0:
                for z in range(n_states):
                    pred[z] = P0[z]
                s = s0
                md = 1
            else:
                md = 2
        mode[k] = md
        if store_predicted:
            for z in range(n_states):
                predicted[k, z] = pred[z]
        if want_loglik:
            if md == 0:
                mass = 0.0
                for z in range(n_states):
                    mass += pred[z]
                step_loglik[k] = np.log(s) - np.log(mass) + log_scale
            else:
                step_loglik[k] = -np.inf
        v = V[k]
        for zn in range(n_states):
            nxt[zn] = 0.0
        if md == 2:
            mass = 0.0
            for z in range(n_states):
                mass += pred[z]
            inv = 1.0 / mass
            for z in range(n_states):
                filtered[k, z] = pred[z] * inv
                b = pred[z] * inv
                for zn in range(n_states):
                    nxt[zn] += b * T[v, z, zn]
        else:
            inv = 1.0 / s
            for z in range(n_states):
                filtered[k, z] = pred[z] * lik[z] * inv
            if has_sparse:
                p = W[k, n_tables]
                for z in range(n_states):
                    b = pred[z] * base[z]
                    for zn in range(n_states):
                        nxt[zn] += b * blocks[p, z, zn]
            else:
                for z in range(n_states):
                    b = pred[z] * base[z]
                    for zn in range(n_states):
                        nxt[zn] += b * Td[v, z, zn]
            if s < 1e-30 or s > 1e30:
                for zn in range(n_states):
                    nxt[zn] *= inv
        pred, nxt = nxt, pred
    mass = 0.0
    for z in range(n_states):
        mass += pred[z]
    for z in range(n_states):
        final[z] = pred[z] / mass


# Flags, the number of states and of emission tables are closure constants, so
# each compiled variant has its dead branches removed and its loops unrolled: a
# runtime flag or size inside the step loop costs 2x to 4x each, because LLVM
# can then no longer keep the belief in registers.
# numba's disk cache keys closures by their cell contents, so every variant
# compiles once per machine, on first use.
@njit(cache=True, fastmath=_FAST, inline="always")
def _forward_all(W, V, starts, O, T, Td, P0, init, has_sparse, blocks, block_lik,
                 want_loglik, store_predicted, n_states, n_tables, filtered, predicted,
                 step_loglik, mode, final):
    for s in range(starts.shape[0] - 1):
        _forward_sequence(starts[s], starts[s + 1], W, V, O, T, Td, P0, init, has_sparse,
                          blocks, block_lik, filtered, predicted, store_predicted,
                          step_loglik, want_loglik, mode, final[s], n_states, n_tables)


def _forward_outputs(n, n_states, n_sequences, want_loglik, store_predicted):
    """Output arrays of the forward pass, allocated by numpy (whose large
    allocations ask for huge pages: a fresh 32 MB result faults in far faster)."""
    return (np.empty((n, n_states)), np.empty((n if store_predicted else 0, n_states)),
            np.empty(n if want_loglik else 0), np.empty(n, dtype=np.int8),
            np.empty((n_sequences, n_states)))


class KernelModel(NamedTuple):
    """The fixed part of a fitted automaton, as the kernels take it.

    ``T`` (n_inputs, N, N): the transition matrix (used alone on mode-2
    steps); ``Td``: the dense transition factor (``T`` except in the joint
    model); ``P0``: the initial distribution;
    ``has_sparse`` (the joint model) and ``blocks, block_lik``: the dense
    step matrices of the observed (input, symbol) pairs and their row sums.
    The emission table O and the per-step indices W are given with each call.
    """

    T: np.ndarray
    Td: np.ndarray
    P0: np.ndarray
    has_sparse: bool
    blocks: np.ndarray
    block_lik: np.ndarray

    @classmethod
    def dense(cls, T, P0):
        """A model without corrections (Td = T)."""
        n_states = T.shape[1]
        return cls(T, T, P0, False, np.zeros((0, n_states, n_states)),
                   np.zeros((0, n_states)))

    @property
    def sparse(self):
        return self.blocks, self.block_lik


def _sizes(model, W, O):
    n_tables = int(O.shape[0])
    if W.shape[1] != n_tables + int(model.has_sparse):
        raise ValueError(f"{W.shape[1]} symbol columns for {n_tables} emission tables")
    return int(model.P0.shape[0]), n_tables


@functools.lru_cache(maxsize=None)
def _make_forward(has_sparse, want_loglik, store_predicted, n_states, n_tables):
    @njit(cache=True, fastmath=_FAST)
    def kernel(W, V, starts, O, T, Td, P0, init, blocks, block_lik, filtered,
               predicted, step_loglik, mode, final):
        _forward_all(W, V, starts, O, T, Td, P0, init, has_sparse, blocks, block_lik,
                     want_loglik, store_predicted, n_states, n_tables, filtered,
                     predicted, step_loglik, mode, final)
    return kernel


def forward_filter(W, V, starts, O, model, init=None, want_loglik=False,
                   store_predicted=False):
    """Causal observer over all sequences: P(z_k | v_0..k, w_0..k).

    Returns filtered (n, N), predicted (n, N) or (0, N) (unnormalised rows),
    per-step log-likelihood (n,) or (0,) unless ``want_loglik``, mode (n,)
    and the normalised prediction after each sequence's last step
    (n_sequences, N); each sequence starts from ``init`` (default ``P0``).
    """
    n_states, n_tables = _sizes(model, W, O)
    kernel = _make_forward(bool(model.has_sparse), bool(want_loglik), bool(store_predicted),
                           n_states, n_tables)
    out = _forward_outputs(W.shape[0], n_states, starts.shape[0] - 1, want_loglik,
                           store_predicted)
    init = model.P0 if init is None else init
    kernel(W, V, starts, O, model.T, model.Td, model.P0, init, *model.sparse, *out)
    return out


@njit(cache=True, fastmath=_FAST, inline="always")
def _step_matrix(k, W, V, O, T, Td, has_sparse, blocks, block_lik, md, base, lik,
                 M, n_states, n_tables):
    """M[z, z'] = L(z', w_k | z, v_k) and lik = P(w_k | z, v_k), both up to the
    returned log scale; mode 2: T and ones."""
    v = V[k]
    if md == 2:
        for z in range(n_states):
            lik[z] = 1.0
            for zn in range(n_states):
                M[z, zn] = T[v, z, zn]
        return 0.0
    log_scale = _likelihood(k, W, V, O, has_sparse, blocks, block_lik, base, lik,
                            n_states, n_tables)
    if has_sparse:
        p = W[k, n_tables]
        for z in range(n_states):
            for zn in range(n_states):
                M[z, zn] = base[z] * blocks[p, z, zn]
    else:
        for z in range(n_states):
            for zn in range(n_states):
                M[z, zn] = base[z] * Td[v, z, zn]
    return log_scale


@functools.lru_cache(maxsize=None)
def _make_step_matrix(has_sparse, n_states, n_tables):
    @njit(cache=True, fastmath=_FAST)
    def kernel(k, W, V, O, T, Td, blocks, block_lik, md, M):
        base = np.empty(n_states)
        lik = np.empty(n_states)
        return _step_matrix(k, W, V, O, T, Td, has_sparse, blocks, block_lik, md,
                            base, lik, M, n_states, n_tables)
    return kernel


def step_matrix(k, W, V, O, model, md=0):
    """L(z', w_k | z, v_k) of step ``k`` as an (N, N) array (exact scale)."""
    n_states, n_tables = _sizes(model, W, O)
    M = np.empty((n_states, n_states))
    log_scale = _make_step_matrix(bool(model.has_sparse), n_states, n_tables)(
        k, W, V, O, model.T, model.Td, *model.sparse, md, M)
    return M * np.exp(log_scale)


@functools.lru_cache(maxsize=None)
def _make_forward_backward(has_sparse, n_states, n_tables):
    @njit(cache=True, fastmath=_FAST)
    def kernel(W, V, starts, O, T, Td, P0, blocks, block_lik, filtered, predicted,
               step_loglik, mode, final, smoothed):
        _forward_all(W, V, starts, O, T, Td, P0, P0, has_sparse, blocks, block_lik,
                     False, True, n_states, n_tables, filtered, predicted,
                     step_loglik, mode, final)
        _backward(W, V, starts, O, T, Td, has_sparse, blocks, block_lik,
                  filtered, predicted, mode, n_states, n_tables, smoothed)
    return kernel


@njit(cache=True, fastmath=_FAST, inline="always")
def _backward(W, V, starts, O, T, Td, has_sparse, blocks, block_lik,
              filtered, predicted, mode, n_states, n_tables, smoothed):
    beta = np.empty(n_states)
    new_beta = np.empty(n_states)
    base = np.empty(n_states)
    lik = np.empty(n_states)
    M = np.empty((n_states, n_states))
    for s in range(starts.shape[0] - 1):
        lo, hi = starts[s], starts[s + 1]
        for k in range(hi - 1, lo - 1, -1):
            md = mode[k]
            _step_matrix(k, W, V, O, T, Td, has_sparse, blocks, block_lik, md,
                         base, lik, M, n_states, n_tables)
            if k == hi - 1 or mode[k + 1] == 1:
                # last step of a segment: no successor, only the output term
                for z in range(n_states):
                    new_beta[z] = lik[z]
            else:
                for z in range(n_states):
                    acc = 0.0
                    for zn in range(n_states):
                        acc += M[z, zn] * beta[zn]
                    new_beta[z] = acc
            total = 0.0
            for z in range(n_states):
                total += new_beta[z]
            inv = 1.0 / total if total > 0.0 else 1.0
            for z in range(n_states):
                beta[z] = new_beta[z] * inv
            norm = 0.0
            for z in range(n_states):
                smoothed[k, z] = predicted[k, z] * beta[z]
                norm += smoothed[k, z]
            if norm > 0.0:
                for z in range(n_states):
                    smoothed[k, z] /= norm
            else:
                for z in range(n_states):
                    smoothed[k, z] = filtered[k, z]


def forward_backward(W, V, starts, O, model):
    """Smoothed P(z_k | whole sequence) and the mode of each step."""
    n_states, n_tables = _sizes(model, W, O)
    kernel = _make_forward_backward(bool(model.has_sparse), n_states, n_tables)
    out = _forward_outputs(W.shape[0], n_states, starts.shape[0] - 1, False, True)
    smoothed = np.empty((W.shape[0], n_states))
    kernel(W, V, starts, O, model.T, model.Td, model.P0, *model.sparse, *out, smoothed)
    return smoothed, out[3]


@njit(cache=True, fastmath=_FAST, inline="always")
def _viterbi(W, V, starts, O, T, Td, P0, has_sparse, blocks, block_lik, mode,
             n_states, n_tables):
    # Max-product in probability space, the path scores renormalised by their
    # maximum at every step (one logarithm a step, not one per transition).
    n = W.shape[0]
    path = np.empty(n, dtype=np.int64)
    back = np.empty((n, n_states), dtype=np.int64)
    n_seq = starts.shape[0] - 1
    log_prob = np.empty(n_seq)
    delta = np.empty(n_states)
    new_delta = np.empty(n_states)
    base = np.empty(n_states)
    lik = np.empty(n_states)
    score = np.empty(n_states)
    for s in range(n_seq):
        lo, hi = starts[s], starts[s + 1]
        log_acc = 0.0
        for z in range(n_states):
            delta[z] = P0[z]
        for k in range(lo, hi):
            md = mode[k]
            v = V[k]
            if md == 2:  # output-free step: base 1, the plain transition matrix
                log_scale = 0.0
                for z in range(n_states):
                    base[z] = 1.0
                    lik[z] = 1.0
            else:
                log_scale = _likelihood(k, W, V, O, has_sparse, blocks, block_lik, base,
                                        lik, n_states, n_tables)
            if k == hi - 1 or mode[k + 1] == 1:
                # close the segment: best end state, then restart from P0
                best, arg = -1.0, 0
                for z in range(n_states):
                    val = delta[z] * lik[z]
                    if val > best:
                        best, arg = val, z
                log_acc += np.log(best) + log_scale
                if k == hi - 1:
                    log_prob[s] = log_acc
                    path[k] = arg
                else:
                    for zn in range(n_states):
                        delta[zn] = P0[zn]
                        back[k + 1, zn] = arg
                continue
            for z in range(n_states):
                score[z] = delta[z] * base[z]
            if md == 2:
                trans = T[v]
            elif has_sparse:
                trans = blocks[W[k, n_tables]]
            else:
                trans = Td[v]
            peak = 0.0
            for zn in range(n_states):
                # selects rather than branches: the arg-max is data-dependent
                best = score[0] * trans[0, zn]
                arg = 0
                for z in range(1, n_states):
                    val = score[z] * trans[z, zn]
                    better = val > best
                    best = val if better else best
                    arg = z if better else arg
                new_delta[zn] = best
                back[k + 1, zn] = arg
                peak = best if best > peak else peak
            inv = 1.0 / peak if peak > 0.0 else 1.0
            for zn in range(n_states):
                delta[zn] = new_delta[zn] * inv
            if peak > 0.0:
                log_acc += np.log(peak) + log_scale
        for k in range(hi - 1, lo, -1):
            path[k - 1] = back[k, path[k]]
    return path, log_prob


@functools.lru_cache(maxsize=None)
def _make_viterbi(has_sparse, n_states, n_tables):
    @njit(cache=True, fastmath=_FAST)
    def kernel(W, V, starts, O, T, Td, P0, blocks, block_lik, mode):
        return _viterbi(W, V, starts, O, T, Td, P0, has_sparse, blocks, block_lik,
                        mode, n_states, n_tables)
    return kernel


def viterbi(W, V, starts, O, model, mode):
    """Most probable state path (state indices) and its log-probability per sequence.

    ``mode`` comes from :func:`forward_filter`: the path is cut and restarted
    from P0 at mode-1 steps, mode-2 steps carry no output.
    """
    kernel = _make_viterbi(bool(model.has_sparse), *_sizes(model, W, O))
    return kernel(W, V, starts, O, model.T, model.Td, model.P0, *model.sparse, mode)
