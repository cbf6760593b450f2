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

Observation modes per step (``mode``, :class:`RecoveryMode`), the documented recovery rule:
  0  NORMAL: a normal update;
  1  RESTARTED: the observation is impossible under the predicted belief: the observer
     restarts from the initial distribution and corrects with it;
  2  IGNORED: the observation has zero likelihood in every state: it is ignored
     (belief kept, transition without output, L(z'|z, v) = T[v, z, z']).
"Impossible" is numerical: a probability below 1e-300 after the step's
likelihood has been rescaled to a peak of 1 (a product of many tiny
probabilities must not overflow 1 / s). Steps with mode 1 or 2 have a
per-step log-likelihood of -inf. The smoother cuts the sequence at the
filter's mode-1 steps and treats mode-2 steps as output-free; Viterbi finds
the modes on its own path scores, which have the filter's support, so all
three agree on the segments (short of path scores 1e-280 below the best).

Indices loaded on a step's path (the step, its symbols, its input and block) are
cast to unsigned (``np.uint64``) before they index: numba then skips the
wraparound of negative indices, three instructions a load, a tenth of a 4-state
step. Every such index is non-negative by construction (the output models'
encoders give W and the automaton V).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from numba import njit

from .buffers import state_vector
from .max_plus import max_plus_step
from .recovery import RecoveryMode
from .sum_product import row_sum_step
from .vector_ir import VECTOR_STATES

# the recovery modes as plain integers: compile-time constants inside the kernels
NORMAL, RESTARTED, IGNORED = (int(m) for m in RecoveryMode)

_RESCALE_BELOW = 1e-150
# Below this a step's probability counts as zero (1 / s must stay finite) ...
_IMPOSSIBLE = 1e-300
# ... and below this the likelihood is first rescaled to a peak of 1.
_TINY = 1e-280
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
    w = np.uint64(W[k, 0])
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
        w = np.uint64(W[k, j])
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
        p = np.uint64(W[k, n_tables])
        for z in range(n_states):
            lik[z] = base[z] * block_lik[p, z]
    return log_scale


@njit(cache=True, fastmath=_FAST, inline="always")
def _predict(pred, base, M, weights, nxt, n_states):
    """nxt[z'] = sum_z pred[z] base[z] M[z, z'], the step's unnormalised prediction: in
    vector instructions up to VECTOR_STATES states (:func:`row_sum_step`), ``weights`` a
    working vector."""
    if n_states <= VECTOR_STATES:
        for z in range(n_states):
            weights[z] = pred[z] * base[z]
        row_sum_step(weights, M, nxt, n_states)
    else:
        for zn in range(n_states):
            nxt[zn] = 0.0
        for z in range(n_states):
            b = pred[z] * base[z]
            for zn in range(n_states):
                nxt[zn] += b * M[z, zn]


@njit(cache=True, fastmath=_FAST, inline="always")
def _rescale_tiny(base, lik, n_states):
    """Divide a tiny likelihood (peak below 1e-200) by its peak; returns the log of the
    factor taken out. Rare: called only when a step's probability nears underflow."""
    peak = 0.0
    for z in range(n_states):
        peak = lik[z] if lik[z] > peak else peak
    if not 0.0 < peak < 1e-200:
        return 0.0
    for z in range(n_states):
        base[z] /= peak
        lik[z] /= peak
    return np.log(peak)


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


# Flags, the number of states and of emission tables are closure constants, so
# each compiled variant has its dead branches removed and its loops unrolled: a
# runtime flag or size inside the step loop costs 2x to 4x each, because LLVM
# can then no longer keep the belief in registers.
# numba's disk cache keys closures by their cell contents, so every variant
# compiles once per machine, on first use.
# The batch kernels release the GIL, so that threads can run them on separate
# sequences at once (:mod:`.parallel`).
# The forward pass is written inside its factory, not inlined from a helper:
# numba's inliner deep-copies a callee's IR, and for this body that copy was
# half of the compile time of a first fit.
@functools.lru_cache(maxsize=None)
def _make_forward(has_sparse, want_loglik, store_predicted, n_states, n_tables):
    @njit(cache=True, fastmath=_FAST, nogil=True)
    def kernel(W, V, starts, O, T, Td, P0, init, blocks, block_lik, filtered,
               predicted, step_loglik, mode, final):
        pred, base = state_vector(n_states), state_vector(n_states)
        lik, nxt = state_vector(n_states), state_vector(n_states)
        weights = state_vector(n_states)
        for q in range(starts.shape[0] - 1):
            lo, hi = starts[q], starts[q + 1]
            # The prediction is carried unnormalised and rescaled only when its mass
            # leaves [1e-30, 1e30]: a division per step on the loop-carried path would
            # double the latency of a step. Every output row is still normalised.
            for z in range(n_states):
                pred[z] = init[z]
            for i in range(lo, hi):
                k = np.uint64(i)
                log_scale = _likelihood(k, W, V, O, has_sparse, blocks, block_lik, base,
                                        lik, n_states, n_tables)
                s = 0.0
                for z in range(n_states):
                    s += pred[z] * lik[z]
                if s < _TINY:
                    log_scale += _rescale_tiny(base, lik, n_states)
                    s = 0.0
                    for z in range(n_states):
                        s += pred[z] * lik[z]
                md = NORMAL
                if not s > _IMPOSSIBLE:
                    s0 = 0.0
                    for z in range(n_states):
                        s0 += P0[z] * lik[z]
                    if s0 > _IMPOSSIBLE:
                        for z in range(n_states):
                            pred[z] = P0[z]
                        s = s0
                        md = RESTARTED
                    else:
                        md = IGNORED
                mode[k] = md
                if store_predicted:
                    for z in range(n_states):
                        predicted[k, z] = pred[z]
                if want_loglik:
                    if md == NORMAL:
                        mass = 0.0
                        for z in range(n_states):
                            mass += pred[z]
                        step_loglik[k] = np.log(s) - np.log(mass) + log_scale
                    else:
                        step_loglik[k] = -np.inf
                v = np.uint64(V[k])
                for zn in range(n_states):
                    nxt[zn] = 0.0
                if md == IGNORED:
                    mass = 0.0
                    for z in range(n_states):
                        mass += pred[z]
                    inv = 1.0 / mass
                    for z in range(n_states):
                        b = pred[z] * inv
                        filtered[k, z] = min(b, 1.0)
                        for zn in range(n_states):
                            nxt[zn] += b * T[v, z, zn]
                else:
                    inv = 1.0 / s
                    for z in range(n_states):
                        # the largest entry can round to 1 + eps
                        filtered[k, z] = min(pred[z] * lik[z] * inv, 1.0)
                    if has_sparse:
                        _predict(pred, base, blocks[np.uint64(W[k, n_tables])], weights, nxt,
                                 n_states)
                    else:
                        _predict(pred, base, Td[v], weights, nxt, n_states)
                    if s < 1e-30 or s > 1e30:
                        for zn in range(n_states):
                            nxt[zn] *= inv
                for zn in range(n_states):
                    pred[zn] = nxt[zn]
            mass = 0.0
            for z in range(n_states):
                mass += pred[z]
            for z in range(n_states):
                final[q, z] = pred[z] / mass
    return kernel


def forward_filter(W, V, starts, O, model, init=None, want_loglik=False,
                   store_predicted=False, out=None):
    """Causal observer over all sequences: P(z_k | v_0..k, w_0..k).

    Returns filtered (n, N), predicted (n, N) or (0, N) (unnormalised rows),
    per-step log-likelihood (n,) or (0,) unless ``want_loglik``, mode (n,)
    and the normalised prediction after each sequence's last step
    (n_sequences, N); each sequence starts from ``init`` (default ``P0``).
    ``out``: those arrays to write into (:func:`allocate_outputs`).
    """
    n_states, n_tables = _sizes(model, W, O)
    kernel = _make_forward(bool(model.has_sparse), bool(want_loglik), bool(store_predicted),
                           n_states, n_tables)
    if out is None:
        out = _forward_outputs(W.shape[0], n_states, starts.shape[0] - 1, want_loglik,
                               store_predicted)
    init = model.P0 if init is None else init
    blocks, block_lik = model.sparse
    # the vector step reads whole rows: C order (no copy when they are, as the models make them)
    kernel(W, V, starts, O, model.T, np.ascontiguousarray(model.Td), model.P0, init,
           np.ascontiguousarray(blocks), block_lik, *out)
    return out


@njit(cache=True, fastmath=_FAST, inline="always")
def _step_matrix(k, W, V, O, T, Td, has_sparse, blocks, block_lik, md, base, lik,
                 M, n_states, n_tables):
    """M[z, z'] = L(z', w_k | z, v_k) and lik = P(w_k | z, v_k), both up to the
    returned log scale; mode 2: T and ones."""
    v = V[k]
    if md == IGNORED:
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
        base, lik = state_vector(n_states), state_vector(n_states)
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
def _make_backward(has_sparse, n_states, n_tables):
    @njit(cache=True, fastmath=_FAST, nogil=True)
    def kernel(W, V, starts, O, T, Td, blocks, block_lik, filtered, predicted, mode,
               smoothed):
        _backward(W, V, starts, O, T, Td, has_sparse, blocks, block_lik, filtered,
                  predicted, mode, n_states, n_tables, smoothed)
    return kernel


@njit(cache=True, fastmath=_FAST, inline="always")
def _smoothed_row(k, new_beta, beta, predicted, smoothed, n_states):
    """beta = new_beta normalised; smoothed[k] = predicted[k] * beta normalised. Returns
    False (the row left unnormalised) where that product is zero everywhere."""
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
        return True
    return False


@njit(cache=True, fastmath=_FAST, inline="always")
def _backward(W, V, starts, O, T, Td, has_sparse, blocks, block_lik,
              filtered, predicted, mode, n_states, n_tables, smoothed):
    beta, new_beta = state_vector(n_states), state_vector(n_states)
    base, lik = state_vector(n_states), state_vector(n_states)
    M = np.empty((n_states, n_states))
    for s in range(starts.shape[0] - 1):
        lo, hi = starts[s], starts[s + 1]
        for k in range(hi - 1, lo - 1, -1):
            md = mode[k]
            _step_matrix(k, W, V, O, T, Td, has_sparse, blocks, block_lik, md,
                         base, lik, M, n_states, n_tables)
            if k == hi - 1 or mode[k + 1] == RESTARTED:
                # last step of a segment: no successor, only the output term
                for z in range(n_states):
                    new_beta[z] = lik[z]
            else:
                for z in range(n_states):
                    acc = 0.0
                    for zn in range(n_states):
                        acc += M[z, zn] * beta[zn]
                    new_beta[z] = acc
            if not _smoothed_row(k, new_beta, beta, predicted, smoothed, n_states):
                for z in range(n_states):
                    smoothed[k, z] = filtered[k, z]


def forward_backward(W, V, starts, O, model, out=None):
    """Smoothed P(z_k | whole sequence) and the mode of each step (``out``: the two arrays
    to write into)."""
    n_states, n_tables = _sizes(model, W, O)
    smoothed, mode = allocate_outputs(forward_backward, W.shape[0], starts.shape[0] - 1,
                                      n_states) if out is None else out
    forward = _forward_outputs(W.shape[0], n_states, starts.shape[0] - 1, False, True)
    filtered, predicted, _, _, _ = forward_filter(W, V, starts, O, model, store_predicted=True,
                                                  out=forward[:3] + (mode,) + forward[4:])
    _make_backward(bool(model.has_sparse), n_states, n_tables)(
        W, V, starts, O, model.T, model.Td, *model.sparse, filtered, predicted, mode, smoothed)
    return smoothed, mode


@njit(cache=True, fastmath=_FAST, inline="always")
def _best_end(delta, lik, n_states):
    """max_z delta[z] lik[z] and its arg-max."""
    best, arg = delta[0] * lik[0], 0
    for z in range(1, n_states):
        val = delta[z] * lik[z]
        better = val > best
        best = val if better else best
        arg = z if better else arg
    return best, arg


@njit(cache=True, fastmath=_FAST)
def _viterbi_mode(k, lo, W, V, O, P0, has_sparse, blocks, block_lik, n_states, n_tables,
                  delta, prev, base, lik, prev_base, prev_lik, back, mode, log_prev):
    """The exact treatment of step k: its likelihood, its mode and the best end state.

    Fills ``base`` and ``lik``; on a mode-1 step closes the segment at k - 1 (whose
    path scores are in ``prev``) and restarts ``delta`` from P0; on a mode-2 step
    sets the likelihood to one. Returns (mode, best, arg, log scale, log of the
    path score so far or NaN when the segment was not closed).
    """
    log_scale = _likelihood(k, W, V, O, has_sparse, blocks, block_lik, base, lik,
                            n_states, n_tables)
    best, arg = _best_end(delta, lik, n_states)
    if best < _TINY:
        log_scale += _rescale_tiny(base, lik, n_states)
        best, arg = _best_end(delta, lik, n_states)
    closed = np.nan
    if best > _IMPOSSIBLE:
        return NORMAL, best, arg, log_scale, closed
    best, arg = _best_end(P0, lik, n_states)
    if best > _IMPOSSIBLE and k > lo:
        # mode 1: end the segment at k - 1, then restart from the initial distribution
        if mode[k - 1] == IGNORED:
            prev_scale = 0.0
            for z in range(n_states):
                prev_lik[z] = 1.0
        else:
            prev_scale = _likelihood(k - 1, W, V, O, has_sparse, blocks, block_lik,
                                     prev_base, prev_lik, n_states, n_tables)
            prev_scale += _rescale_tiny(prev_base, prev_lik, n_states)
        end, end_arg = _best_end(prev, prev_lik, n_states)
        closed = log_prev + prev_scale + np.log(end)
        for z in range(n_states):
            back[k, z] = end_arg
            delta[z] = P0[z]
        return RESTARTED, best, arg, log_scale, closed
    # mode 2: no state explains the output; a transition without it
    for z in range(n_states):
        base[z] = 1.0
        lik[z] = 1.0
    best, arg = _best_end(delta, lik, n_states)
    return IGNORED, best, arg, 0.0, closed


@njit(cache=True, fastmath=_FAST, inline="always")
def _max_product(score, trans, nxt, back, k, n_states):
    """nxt[z'] = max_z score[z] trans[z, z'] with its arg-max in back[k]; returns the peak."""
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
        nxt[zn] = best
        back[k, zn] = arg
        peak = best if best > peak else peak
    return peak


@njit(cache=True, fastmath=_FAST, inline="always")
def _backtrack(lo, hi, back, path):
    """path[k - 1] = back[k, path[k]] from the end of a sequence (path[hi - 1] is set)."""
    state = path[hi - 1]  # carried in a register, not reloaded from path
    for k in range(hi - 1, lo, -1):
        state = back[k, state]
        path[k - 1] = state


@njit(cache=True, fastmath=_FAST, inline="always")
def _commit(delta, prev, nxt, peak, n_states):
    """Move to the next step's path scores, the old ones to ``prev``; returns the log of a
    rescaling (or 0)."""
    for zn in range(n_states):
        prev[zn] = delta[zn]
        delta[zn] = nxt[zn]
    if (peak < 1e-30 or peak > 1e30) and peak > 0.0:
        for zn in range(n_states):
            delta[zn] /= peak  # a division: 1 / peak may overflow
        return np.log(peak)
    return 0.0


# Viterbi comes in two kernels. The fast one works in logs (no rescaling, no
# division, one addition per product) and assumes every step is possible. It
# checks this with a lower bound on each step's probability gain and gives up
# on a sequence (flags it in ``failed``) when the bound falls below 1e-250;
# the exact kernel, in products like the filter, then decodes that sequence
# and decides each step's mode. The bound: with path scores d and emissions E
# in logs, the step's best end score max_z d[z] + E[z] + log P(w | z)
# (relative to the peaks of d and E, as the filter's rescaled likelihood
# would see it) is at least
#     max(next path scores) - max(d) - max(E),
# because every transition factor is at most one. Above log(1e-250) the exact
# kernel would find the step possible (its path scores peak within 1e30 of
# one), so both give the same path, up to ties.
_LOG_GIVE_UP = float(np.log(1e-250))


@njit(cache=True, fastmath=_FAST, inline="always")
def _log_scores(k, W, LO, delta, score, n_states, n_tables):
    """score[z] = delta[z] + sum_j LO[j, W[k, j], z]; returns the peak of the emission sum."""
    peak = -np.inf
    for z in range(n_states):
        e = 0.0
        for j in range(n_tables):
            e += LO[j, W[k, j], z]
        score[z] = delta[z] + e
        peak = max(peak, e)
    return peak


@njit(cache=True, fastmath=_FAST, inline="always")
def _max_plus_scalar(score, trans, nxt, back, k, n_states, arg):
    """:func:`max_plus_step` in scalar code, for more states than it vectorises: rows
    outermost (each read once, in order), ``arg`` a working vector."""
    for zn in range(n_states):
        nxt[zn] = score[0] + trans[0, zn]
        arg[zn] = 0.0
    for z in range(1, n_states):
        for zn in range(n_states):
            val = score[z] + trans[z, zn]
            better = val > nxt[zn]
            nxt[zn] = val if better else nxt[zn]
            arg[zn] = z if better else arg[zn]
    peak = nxt[0]
    for zn in range(n_states):
        back[k, zn] = int(arg[zn])
        peak = nxt[zn] if nxt[zn] > peak else peak
    return peak


@functools.lru_cache(maxsize=None)
def _make_viterbi_fast(has_sparse, n_states, n_tables):
    @njit(cache=True, fastmath=_FAST, nogil=True)
    def kernel(W, V, starts, LO, LTd, LP0, Lblocks, Lblock_lik, path, back, log_prob, failed):
        n_failed = 0
        delta, score, arg = state_vector(n_states), state_vector(n_states), state_vector(n_states)
        for s in range(starts.shape[0] - 1):
            lo, hi = starts[s], starts[s + 1]
            log_prob[s] = 0.0
            if hi <= lo:
                continue
            peak = -np.inf
            for z in range(n_states):
                delta[z] = LP0[z]
                peak = max(peak, LP0[z])
            possible = True
            for k in range(lo, hi - 1):
                e_peak = _log_scores(k, W, LO, delta, score, n_states, n_tables)
                # delta[z'] = max_z score[z] + trans[z, z'] and its arg-max in back[k + 1]
                trans = Lblocks[W[k, n_tables]] if has_sparse else LTd[V[k]]
                if n_states <= VECTOR_STATES:
                    new_peak = max_plus_step(score, trans, delta, back, k + 1, n_states)
                else:
                    new_peak = _max_plus_scalar(score, trans, delta, back, k + 1, n_states,
                                                arg)
                # a flag, not a branch, so the loop runs without one; NaN (from a
                # peak of -inf) clears it too
                possible &= new_peak - peak - e_peak >= _LOG_GIVE_UP
                peak = new_peak
            # the best end state, scored by the last step's likelihood
            e_peak = _log_scores(hi - 1, W, LO, delta, score, n_states, n_tables)
            best, end = -np.inf, 0
            for z in range(n_states):
                val = score[z] + (Lblock_lik[W[hi - 1, n_tables], z] if has_sparse else 0.0)
                end = z if val > best else end
                best = max(best, val)
            possible &= best - peak - e_peak >= _LOG_GIVE_UP
            log_prob[s] = best
            path[hi - 1] = end
            failed[s] = not possible
            if possible:
                _backtrack(lo, hi, back, path)
            else:
                n_failed += 1
        return n_failed
    return kernel


# The exact kernel is the rare path (a sequence with a recovery step), so it
# is compiled once for every model: sizes and flags are runtime values and the
# vectors live on the heap. Specialised like the others, it took 8 s to
# compile at 4 states and over 5 minutes at 32, where LLVM unrolled every loop.
@njit(cache=True, fastmath=_FAST, nogil=True)
def _viterbi_exact(W, V, starts, O, T, Td, P0, has_sparse, blocks, block_lik, n_states,
                   n_tables, path, back, mode, log_prob):
    # The modes are found on the path scores: a step is impossible on every
    # path exactly when the filter's prediction gives it zero probability,
    # since both have the same support (up to underflow of a path score 1e-280
    # below the best one).
    delta, prev, nxt = np.empty(n_states), np.empty(n_states), np.empty(n_states)
    base, lik, score = np.empty(n_states), np.empty(n_states), np.empty(n_states)
    prev_base, prev_lik = np.empty(n_states), np.empty(n_states)
    for s in range(starts.shape[0] - 1):
        lo, hi = starts[s], starts[s + 1]
        log_prob[s] = 0.0
        for z in range(n_states):
            delta[z] = P0[z]
        log_acc, log_prev = 0.0, 0.0
        for k in range(lo, hi):
            md, best, arg, log_scale, closed = _viterbi_mode(
                k, lo, W, V, O, P0, has_sparse, blocks, block_lik, n_states, n_tables,
                delta, prev, base, lik, prev_base, prev_lik, back, mode, log_prev)
            mode[k] = md
            if not np.isnan(closed):
                log_acc = closed
            if k == hi - 1:  # the last step: the best end state
                log_prob[s] = log_acc + log_scale + np.log(best)
                path[k] = arg
                break
            for z in range(n_states):
                score[z] = delta[z] * base[z]
            trans = T[V[k]] if md == IGNORED else (blocks[W[k, n_tables]] if has_sparse
                                             else Td[V[k]])
            peak = _max_product(score, trans, nxt, back, k + 1, n_states)
            log_prev = log_acc
            log_acc += log_scale + _commit(delta, prev, nxt, peak, n_states)
        _backtrack(lo, hi, back, path)


def _state_dtype(n_states):
    return np.uint8 if n_states <= 256 else np.int32


def viterbi(W, V, starts, O, model, out=None):
    """Most probable state path, its log-probability per sequence, and the modes.

    Returns ``path`` (n,) of state indices (uint8 up to 256 states, else int32;
    :func:`state_values` maps them to labels), ``log_prob`` (n_sequences,) and
    ``mode`` (n,) as :func:`forward_filter` defines it: the path is cut and
    restarted from P0 at mode-1 steps, mode-2 steps carry no output. ``out``:
    those arrays to write into.
    """
    n_states, n_tables = _sizes(model, W, O)
    n, dtype = W.shape[0], _state_dtype(n_states)
    path, log_prob, mode = allocate_outputs(viterbi, n, starts.shape[0] - 1, n_states) \
        if out is None else out
    mode[:] = 0
    back = np.empty((n, n_states), dtype)
    has_sparse = bool(model.has_sparse)
    with np.errstate(divide="ignore"):
        logs = [np.log(a) for a in (O, model.Td, model.P0, *model.sparse)]
    failed = np.zeros(starts.shape[0] - 1, dtype=np.bool_)
    if _make_viterbi_fast(has_sparse, n_states, n_tables)(W, V, starts, *logs, path, back,
                                                           log_prob, failed):
        # the exact kernel on the flagged sequences only, one call per run of them
        bad = np.flatnonzero(failed)
        for run in np.split(bad, np.flatnonzero(np.diff(bad) != 1) + 1):
            a, b = run[0], run[-1] + 1
            _viterbi_exact(W, V, starts[a:b + 1], O, model.T, model.Td, model.P0, has_sparse,
                           *model.sparse, n_states, n_tables, path, back, mode, log_prob[a:b])
    return path, log_prob, mode


@njit(cache=True)
def _gather(values, states, out):
    for i in range(states.shape[0]):
        out[i] = values[states[i]]


def state_values(values, states):
    """``values[states]`` for a state path of small integers (:func:`viterbi`'s uint8).

    numpy first converts small index types to intp, in chunks, which makes
    its gather 3x to 5x slower than this loop; object and string values take
    numpy's way.
    """
    values = np.asarray(values)
    if values.dtype.kind not in "biuf" or not values.flags.c_contiguous:
        return values.take(states.astype(np.intp))
    out = np.empty(states.shape[0], dtype=values.dtype)
    _gather(values, states, out)
    return out


@njit(cache=True)
def _truth_log_loss(filtered, truth, floor):
    # one log per 16 steps: a product of 16 probabilities >= floor (1e-15) stays above 1e-240,
    # and the log was most of the cost
    total, product = 0.0, 1.0
    for k in range(truth.shape[0]):
        product *= max(filtered[k, truth[k]], floor)
        if k % 16 == 15:
            total -= np.log(product)
            product = 1.0
    return total - np.log(product)


def truth_log_loss(filtered, truth, floor=1e-15):
    """-sum_k log max(filtered[k, truth[k]], floor): a held-out fold's log-loss in one pass.

    ``floor`` must be at least 1e-15 (a product of 16 such factors is a
    normal float).

    Examples
    --------
    >>> import numpy as np
    >>> p = np.array([[0.5, 0.5], [0.9, 0.1]])
    >>> bool(np.isclose(truth_log_loss(p, np.array([0, 1])), -np.log(0.5 * 0.1)))
    True
    """
    if not floor >= 1e-15:
        raise ValueError(f"floor must be at least 1e-15, got {floor!r}")
    return float(_truth_log_loss(filtered, np.asarray(truth, dtype=np.int64), float(floor)))


def allocate_outputs(kernel, n_steps, n_sequences, n_states, want_loglik=False,
                     store_predicted=False):
    """The arrays :func:`forward_filter`, :func:`forward_backward` or :func:`viterbi` returns,
    allocated for ``n_steps`` steps, to be filled in parts through their ``out``."""
    if kernel is forward_filter:
        return _forward_outputs(n_steps, n_states, n_sequences, want_loglik, store_predicted)
    if kernel is forward_backward:
        return np.empty((n_steps, n_states)), np.empty(n_steps, dtype=np.int8)
    if kernel is viterbi:
        return (np.empty(n_steps, _state_dtype(n_states)), np.empty(n_sequences),
                np.zeros(n_steps, dtype=np.int8))
    raise ValueError(f"no outputs known for {kernel!r}")
