"""The filter's log-posterior split into its predicted and output terms, from its own beliefs.

Not a recursion: every step reads the filtered belief of the step before
(the forward filter's output), so the pass is one loop over the steps, each
step an N x N product, compiled like the kernels it reads.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .recovery import RecoveryMode

_RESTARTED, _IGNORED = int(RecoveryMode.RESTARTED), int(RecoveryMode.IGNORED)


@njit(cache=True, nogil=True)
def _split(filtered, V, first, mode, T, Td, P0, has_sparse, with_context, blocks, block_lik,
           block, loglik, log_predicted, context, normaliser, support):
    n, N = filtered.shape
    pred, transit = np.empty(N), np.empty(N)
    total = np.empty(N)
    for k in range(n):
        md = mode[k]
        if first[k]:
            for z in range(N):
                pred[z] = P0[z]
                transit[z] = P0[z]
        else:
            v = V[k - 1]
            after_ignored = mode[k - 1] == _IGNORED
            for zn in range(N):
                pred[zn] = 0.0
                transit[zn] = 0.0
            for z in range(N):
                b = filtered[k - 1, z]
                if b == 0.0:
                    continue
                if has_sparse and not after_ignored:
                    p = block[k - 1]
                    w = b / block_lik[p, z] if block_lik[p, z] > 0 else 0.0
                    for zn in range(N):
                        pred[zn] += b * T[v, z, zn]
                        transit[zn] += w * blocks[p, z, zn]
                else:
                    for zn in range(N):
                        pred[zn] += b * T[v, z, zn]
                        transit[zn] += b * (T[v, z, zn] if after_ignored else Td[v, z, zn])
        mass = 0.0
        for z in range(N):
            mass += transit[z]
        for z in range(N):
            support[k, z] = md == _IGNORED or transit[z] > 0
        if md == _RESTARTED:
            for z in range(N):
                pred[z] = P0[z]
                transit[z] = P0[z]
            mass = 1.0
        peak = -np.inf
        for z in range(N):
            lp = np.log(pred[z])
            log_predicted[k, z] = lp
            c = 0.0
            if with_context and np.isfinite(lp) and mass > 0:
                c = np.log(transit[z] / mass) - lp
            context[k, z] = c
            total[z] = lp + c + (0.0 if md == _IGNORED else loglik[k, z])
            if total[z] > peak:
                peak = total[z]
        if not np.isfinite(peak):
            peak = 0.0
        s = 0.0
        for z in range(N):
            s += np.exp(total[z] - peak)
        normaliser[k] = np.log(s) + peak


def split_log_posterior(filtered, V, first, mode, model, block, loglik):
    """The predicted term, the context and the normaliser of every step.

    Parameters
    ----------
    filtered : ndarray of shape (n, N)
        The forward filter's beliefs (sequence-major order).
    V : ndarray of int64, shape (n,)
    first : ndarray of bool, shape (n,)
        The first step of each sequence.
    mode : ndarray of int8, shape (n,)
        The filter's recovery modes.
    model : KernelModel
    block : ndarray of int64, shape (n,)
        The step block of each step (joint model; zeros otherwise).
    loglik : ndarray of shape (n, N)
        log P(w_k | z, v_k) at the output weight (ignored on mode-2 steps).

    Returns
    -------
    log_predicted, context : ndarray of shape (n, N)
        ``log sum_z b_{k-1}(z) T[v_{k-1}, z, z']`` (log P0 at a start or a
        restart), and the log-ratio of the filter's own prediction (through
        the previous step's matrix, normalised) to it.
    normaliser : ndarray of shape (n,)
        log sum over z' of exp(log_predicted + context + loglik).
    support : ndarray of bool, shape (n, N)
        The states the filter predicted before any restart (all on mode-2 steps).
    """
    n, N = filtered.shape
    log_predicted, context = np.empty((n, N)), np.empty((n, N))
    normaliser, support = np.empty(n), np.empty((n, N), dtype=np.bool_)
    blocks, block_lik = model.sparse
    # a dense model whose transition factor is T predicts through T itself: no context
    with_context = bool(model.has_sparse) or not (model.Td is model.T
                                                  or np.array_equal(model.Td, model.T))
    if blocks.shape[0] == 0:
        blocks, block_lik = np.zeros((1, N, N)), np.ones((1, N))
    with np.errstate(divide="ignore", invalid="ignore"):
        _split(np.ascontiguousarray(filtered), np.asarray(V, dtype=np.int64), first,
               np.asarray(mode, dtype=np.int8), model.T, np.ascontiguousarray(model.Td),
               model.P0, bool(model.has_sparse), with_context, np.ascontiguousarray(blocks),
               block_lik,
               np.asarray(block, dtype=np.int64), np.ascontiguousarray(loglik), log_predicted,
               context, normaliser, support)
    return log_predicted, context, normaliser, support
