"""The filter's log-posterior split into its exact terms, from its own beliefs, compiled.

:func:`log_posterior_terms` is not a recursion: every step reads the filtered
belief of the step before (the forward filter's output), so the pass is one
loop over the steps that writes every term of the explanation in place (the
predicted term, the output terms per table or per column, the context, the
normaliser). The tables are logged once, before the pass, and indexed per
step. :func:`leave_one_out` runs the filter once for every left-out column,
all of them in the same pass over the steps. :func:`summarise` reads the
leader, the runner-up and their margin off the terms.

Like the kernels, each pass is compiled per number of states and of tables
or columns (closure constants), so that its per-state loops unroll.
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

from .buffers import state_vector
from .recovery import RecoveryMode
from .sum_product import row_sum_step
from .vector_ir import VECTOR_STATES

_RESTARTED, _IGNORED = int(RecoveryMode.RESTARTED), int(RecoveryMode.IGNORED)
# the forward filter's thresholds (see :mod:`.kernels`): the left-out filters decide their
# recoveries by the same rule
_RESCALE_BELOW, _IMPOSSIBLE, _TINY = 1e-150, 1e-300, 1e-280


@functools.lru_cache(maxsize=None)
def _make_terms(has_sparse, with_context, per_signal, has_scale, n_states, n_parts):
    @njit(cache=True, nogil=True)
    def kernel(filtered, V, first, mode, T, Td, P0, blocks, inv_block_lik, log_block_lik, W,
               offsets, log_tables, log_scale, g, terms, context, normaliser, impossible):
        n = filtered.shape[0]
        pred, transit = state_vector(n_states), state_vector(n_states)
        total, out = state_vector(n_states), state_vector(n_states)
        for i in range(n):
            # unsigned indices: no wraparound of negative ones (see :mod:`.kernels`)
            k = np.uint64(i)
            md = mode[k]
            if first[k]:
                for z in range(n_states):
                    pred[z] = P0[z]
                    transit[z] = P0[z]
            else:
                kp = np.uint64(i - 1)
                v = np.uint64(V[kp])
                after_ignored = mode[kp] == _IGNORED
                for zn in range(n_states):
                    pred[zn] = 0.0
                    transit[zn] = 0.0
                for z in range(n_states):
                    b = filtered[kp, z]
                    if b == 0.0:
                        continue
                    for zn in range(n_states):
                        pred[zn] += b * T[v, z, zn]
                    if not with_context:
                        continue
                    if has_sparse and not after_ignored:
                        p = np.uint64(W[kp, n_parts])
                        w = b * inv_block_lik[p, z]
                        for zn in range(n_states):
                            transit[zn] += w * blocks[p, z, zn]
                    else:
                        for zn in range(n_states):
                            transit[zn] += b * (T[v, z, zn] if after_ignored else Td[v, z, zn])
            mass = 1.0
            if with_context and not first[k]:
                mass = 0.0
                for z in range(n_states):
                    mass += transit[z]
            if per_signal and md > 0:
                # the states predicted before the restart
                _impossible(k, W, offsets, log_tables, g, pred, transit, with_context, md,
                            impossible, n_states, n_parts)
            if md == _RESTARTED:
                for z in range(n_states):
                    pred[z] = P0[z]
                    transit[z] = P0[z]
                mass = 1.0
            # the output terms: per column (0 on an ignored row), or the frame's tables
            for z in range(n_states):
                out[z] = 0.0
            if per_signal:
                ignored = md == _IGNORED
                for j in range(n_parts):
                    r = np.uint64(W[k, j] + offsets[j])
                    if ignored:
                        for z in range(n_states):
                            terms[k, 1 + j, z] = 0.0
                    else:
                        for z in range(n_states):
                            t = g * log_tables[0, r, z]
                            terms[k, 1 + j, z] = t
                            out[z] += t
            elif md != _IGNORED:
                for j in range(n_parts):
                    r = np.uint64(W[k, j])
                    for z in range(n_states):
                        out[z] += log_tables[j, r, z]
                if has_sparse:
                    p = np.uint64(W[k, n_parts])
                    for z in range(n_states):
                        out[z] += log_block_lik[p, z]
                if has_scale:
                    for z in range(n_states):
                        out[z] += log_scale[k]
            lead = 0
            inv_mass = 1.0 / mass if mass > 0 else 0.0
            for z in range(n_states):
                lp = np.log(pred[z])
                terms[k, 0, z] = lp
                c = 0.0
                if with_context and np.isfinite(lp) and mass > 0:
                    c = np.log(transit[z] * inv_mass) - lp
                if with_context:
                    context[k, z] = c
                if not per_signal:
                    terms[k, 1, z] = out[z] + c
                total[z] = lp + c + out[z]
                if filtered[k, z] > filtered[k, lead]:
                    lead = z
            # The filter's belief is exp(total) normalised, so the normaliser is read off
            # at its leader (a belief of at least 1 / N, whose log is well conditioned): one
            # log instead of a sum of N exponentials.
            if np.isfinite(total[lead]) and filtered[k, lead] > 0:
                normaliser[k] = total[lead] - np.log(filtered[k, lead])
            else:
                normaliser[k] = _log_sum_exp(total, n_states)
    return kernel


@njit(cache=True, inline="always")
def _log_sum_exp(total, n_states):
    peak = -np.inf
    for z in range(n_states):
        peak = total[z] if total[z] > peak else peak
    if not np.isfinite(peak):
        peak = 0.0
    s = 0.0
    for z in range(n_states):
        s += np.exp(total[z] - peak)
    return np.log(s) + peak


@njit(cache=True, inline="always")
def _impossible(k, W, offsets, log_tables, g, pred, transit, with_context, md, impossible, n_states,
                n_parts):
    """The columns no predicted state could produce at recovery row k: those of zero
    likelihood in every such state, else the one of least likelihood there."""
    any_zero = False
    least, worst = 0, np.inf
    for j in range(n_parts):
        r = W[k, j] + offsets[j]
        best = -np.inf
        for z in range(n_states):
            inside = md == _IGNORED or (transit[z] if with_context else pred[z]) > 0
            if inside and g * log_tables[0, r, z] > best:
                best = g * log_tables[0, r, z]
        zero = best == -np.inf
        impossible[k, j] = zero
        any_zero = any_zero or zero
        if best < worst:
            least, worst = j, best
    if not any_zero and n_parts > 0:
        impossible[k, least] = True


def log_posterior_terms(filtered, V, first, mode, model, W, log_tables, *, per_signal,
                        offsets=None, log_scale=None, weight=1.0):
    """Every term of the filter's log-posterior, in one compiled pass over the steps.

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
    W : ndarray of int64, shape (n, n_parts + has_sparse)
        Per step, a row of each table (and the step block last, joint model).
    log_tables : ndarray of shape (n_tables, n_rows, N)
        Per signal: one table (``n_tables`` 1), ``log P(w_j | z)`` at output
        weight 1 in row ``W[k, j]`` for column j. Otherwise the frame's
        tables, logged.
    per_signal : bool
        One output term per column, else one for all of them.
    offsets : ndarray of int64, shape (n_parts,), default=None
        Per signal: column j's row is ``W[k, j] + offsets[j]`` (default 0).
    log_scale : ndarray of shape (n,), default=None
        The frame's per-step log-factor (not per signal).
    weight : float, default=1.0
        The output weight g (per signal: it multiplies ``log_tables``).

    Returns
    -------
    terms : ndarray of shape (n, 1 + n_terms, N)
        The predicted term ``log sum_z b_{k-1}(z) T[v_{k-1}, z, z']`` (log P0
        at a start or a restart), then the output terms (with the context
        when not per signal).
    context : ndarray of shape (n, N)
        The log-ratio of the filter's own prediction (through the previous
        step's matrix, normalised) to the predicted term (zeros, not
        written, for a model that predicts through T itself).
    normaliser : ndarray of shape (n,)
        log sum over z' of exp(predicted + context + outputs).
    impossible : ndarray of bool, shape (n, n_parts) or None
        Per signal, at recovery rows: the columns no predicted state could
        produce (every state on ignored rows), else the least likely one.
    """
    n, N = filtered.shape
    n_parts = W.shape[1] - int(model.has_sparse)
    n_terms = n_parts if per_signal else 1
    terms = np.empty((n, 1 + n_terms, N))
    blocks, block_lik = model.sparse
    # a dense model whose transition factor is T predicts through T itself: no context
    with_context = bool(model.has_sparse) or not (model.Td is model.T
                                                  or np.array_equal(model.Td, model.T))
    # zeros from np.zeros are the operating system's untouched pages: nothing to write
    context = np.empty((n, N)) if with_context else np.zeros((n, N))
    normaliser = np.empty(n)
    impossible = np.zeros((n, n_parts) if per_signal else (0, 0), dtype=np.bool_)
    if blocks.shape[0] == 0:
        blocks, block_lik = np.zeros((1, N, N)), np.ones((1, N))
    with np.errstate(divide="ignore"):
        log_block_lik = np.log(block_lik)
    # a row of zero likelihood carries no belief into the next step
    inv_block_lik = np.divide(1.0, block_lik, out=np.zeros_like(block_lik), where=block_lik > 0)
    has_scale = log_scale is not None
    kernel = _make_terms(bool(model.has_sparse), with_context, bool(per_signal), has_scale,
                         N, n_parts)
    kernel(np.ascontiguousarray(filtered), np.asarray(V, dtype=np.int64), first,
           np.asarray(mode, dtype=np.int8), model.T, np.ascontiguousarray(model.Td), model.P0,
           np.ascontiguousarray(blocks), inv_block_lik, log_block_lik,
           np.ascontiguousarray(W, dtype=np.int64),
           np.zeros(n_parts, dtype=np.int64) if offsets is None
           else np.asarray(offsets, dtype=np.int64), np.ascontiguousarray(log_tables),
           np.asarray(log_scale, dtype=float) if has_scale else np.zeros(0), float(weight),
           terms, context, normaliser, impossible)
    return terms, context, normaliser, impossible if per_signal else None


@njit(cache=True, nogil=True)
def _gather(W, offsets, table, out):
    for i in range(W.shape[0]):
        k = np.uint64(i)
        for j in range(W.shape[1]):
            r = np.uint64(W[k, j] + offsets[j])
            for z in range(table.shape[1]):
                out[k, j, z] = table[r, z]


def column_rows(W, offsets, table):
    """Row ``W[k, j] + offsets[j]`` of ``table`` for every step k and column j.

    Parameters
    ----------
    W : ndarray of int64, shape (n, n_columns)
    offsets : ndarray of int64, shape (n_columns,)
    table : ndarray of shape (n_rows, N)

    Returns
    -------
    rows : ndarray of shape (n, n_columns, N)
    """
    out = np.empty((W.shape[0], W.shape[1], table.shape[1]))
    _gather(np.ascontiguousarray(W, dtype=np.int64), np.asarray(offsets, dtype=np.int64),
            np.ascontiguousarray(table), out)
    return out


@functools.lru_cache(maxsize=None)
def _make_leave_out(n_states, n_columns):
    n_pred = n_columns * n_states

    @njit(cache=True, nogil=True)
    def kernel(W, offsets, V, starts, tables, T, P0, without):
        # every left-out filter's prediction, column j at j * n_states: on the stack
        pred = state_vector(n_pred)
        lik, nxt = state_vector(n_states), state_vector(n_states)
        weights = state_vector(n_states)
        for q in range(starts.shape[0] - 1):
            for j in range(n_columns):
                for z in range(n_states):
                    pred[j * n_states + z] = P0[z]
            for k in range(starts[q], starts[q + 1]):
                v = np.uint64(V[k])
                for j in range(n_columns):
                    _others(k, j, W, offsets, tables, lik, n_states, n_columns)
                    s = 0.0
                    for z in range(n_states):
                        s += pred[j * n_states + z] * lik[z]
                    if s < _TINY:
                        peak = 0.0
                        for z in range(n_states):
                            peak = lik[z] if lik[z] > peak else peak
                        if 0.0 < peak < 1e-200:
                            for z in range(n_states):
                                lik[z] /= peak
                        s = 0.0
                        for z in range(n_states):
                            s += pred[j * n_states + z] * lik[z]
                    ignored = False
                    if not s > _IMPOSSIBLE:
                        s0 = 0.0
                        for z in range(n_states):
                            s0 += P0[z] * lik[z]
                        if s0 > _IMPOSSIBLE:
                            for z in range(n_states):
                                pred[j * n_states + z] = P0[z]
                            s = s0
                        else:
                            ignored = True
                    for zn in range(n_states):
                        nxt[zn] = 0.0
                    if ignored:
                        mass = 0.0
                        for z in range(n_states):
                            mass += pred[j * n_states + z]
                        inv = 1.0 / mass
                        for z in range(n_states):
                            b = pred[j * n_states + z] * inv
                            without[k, j, z] = min(b, 1.0)
                            for zn in range(n_states):
                                nxt[zn] += b * T[v, z, zn]
                    else:
                        inv = 1.0 / s
                        for z in range(n_states):
                            weights[z] = pred[j * n_states + z] * lik[z]
                            without[k, j, z] = min(weights[z] * inv, 1.0)
                        if n_states <= VECTOR_STATES:
                            row_sum_step(weights, T[v], nxt, n_states)
                        else:
                            for z in range(n_states):
                                for zn in range(n_states):
                                    nxt[zn] += weights[z] * T[v, z, zn]
                        if s < 1e-30 or s > 1e30:
                            for zn in range(n_states):
                                nxt[zn] *= inv
                    for zn in range(n_states):
                        pred[j * n_states + zn] = nxt[zn]
    return kernel


@njit(cache=True, inline="always")
def _others(k, j, W, offsets, tables, lik, n_states, n_columns):
    """lik[z] = prod over the columns i != j of tables[W[k, i] + offsets[i], z], rescaled
    against underflow as the filter's emission is (the product is recomputed so only where it
    nears it)."""
    for z in range(n_states):
        lik[z] = 1.0
    peak = 0.0
    for i in range(n_columns):
        if i != j:
            r = W[k, i] + offsets[i]
            for z in range(n_states):
                lik[z] *= tables[r, z]
    for z in range(n_states):
        peak = lik[z] if lik[z] > peak else peak
    if peak >= _RESCALE_BELOW * 1e10:
        return
    for z in range(n_states):
        lik[z] = 1.0
    for i in range(n_columns):
        if i != j:
            peak = 0.0
            for z in range(n_states):
                peak = lik[z] if lik[z] > peak else peak
            if 0.0 < peak < _RESCALE_BELOW:
                for z in range(n_states):
                    lik[z] /= peak
            r = W[k, i] + offsets[i]
            for z in range(n_states):
                lik[z] *= tables[r, z]


def leave_one_out(W, V, starts, tables, model, offsets=None):
    """The filtered belief with each column's factor dropped, every column in one pass.

    Parameters
    ----------
    W : ndarray of int64, shape (n, n_columns)
        Per step, the row of ``tables`` of each column (less its offset).
    V : ndarray of int64, shape (n,)
    starts : ndarray of int64, shape (n_sequences + 1,)
    tables : ndarray of shape (n_rows, N)
        Each column's likelihood at the output weight (any positive factor
        per row: the beliefs are normalised).
    model : KernelModel
        Its transitions T and initial distribution P0 (the left-out filters
        step with T, the transition factor of a per-signal model).
    offsets : ndarray of int64, shape (n_columns,), default=None
        Column j's row is ``W[k, j] + offsets[j]`` (default 0).

    Returns
    -------
    without : ndarray of shape (n, n_columns, N)
        The forward filter's belief over the other columns, with its own
        recoveries.
    """
    n, J = W.shape
    N = int(model.P0.shape[0])
    without = np.empty((n, J, N))
    if J == 0 or n == 0:
        return without
    offsets = np.zeros(J, dtype=np.int64) if offsets is None else offsets
    _make_leave_out(N, J)(np.ascontiguousarray(W, dtype=np.int64),
                          np.asarray(offsets, dtype=np.int64), np.asarray(V, dtype=np.int64),
                          np.asarray(starts, dtype=np.int64), np.ascontiguousarray(tables),
                          model.T, model.P0, without)
    return without


@functools.lru_cache(maxsize=None)
def _make_summarise(n_terms, n_states):
    @njit(cache=True, nogil=True)
    def kernel(proba, terms, leader, runner_up, contributions, margin, decisive):
        for i in range(proba.shape[0]):
            k = np.uint64(i)
            lead = 0
            for z in range(1, n_states):
                if proba[k, z] > proba[k, lead]:
                    lead = z
            run = lead
            if n_states > 1:
                run = 1 if lead == 0 else 0
                for z in range(n_states):
                    if z != lead and proba[k, z] > proba[k, run]:
                        run = z
            leader[k], runner_up[k] = lead, run
            m = 0.0
            best, size = 0, -np.inf
            for t in range(n_terms):
                c = terms[k, t, lead] - terms[k, t, run]
                contributions[k, t] = c
                m += c
                a = -1.0 if np.isnan(c) else abs(c)
                if a > size:
                    best, size = t, a
            margin[k] = m
            decisive[k] = best
    return kernel


def summarise(proba, terms):
    """The leader, runner-up, each term's contribution to their margin, the margin and the
    decisive term of every row (see :class:`~skautomata.automaton.Explanation`).

    Parameters
    ----------
    proba : ndarray of shape (n, N)
    terms : ndarray of shape (n, n_terms, N)

    Returns
    -------
    leader, runner_up : ndarray of int64, shape (n,)
    contributions : ndarray of shape (n, n_terms)
    margin : ndarray of shape (n,)
    decisive : ndarray of int64, shape (n,)
    """
    n, n_terms = terms.shape[:2]
    leader, runner_up = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    contributions, margin = np.empty((n, n_terms)), np.empty(n)
    decisive = np.empty(n, dtype=np.int64)
    _make_summarise(int(n_terms), int(proba.shape[1]))(
        np.ascontiguousarray(proba, dtype=float), np.ascontiguousarray(terms, dtype=float),
        leader, runner_up, contributions, margin, decisive)
    return leader, runner_up, contributions, margin, decisive
