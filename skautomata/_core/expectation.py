"""The E-step of EM: state and pair posteriors given the outputs and the known states.

Steps whose state is known are clamped: their emission is multiplied by the
indicator of that state (one more emission table in the frame, so the
observer's forward pass and its recovery rules are the ones used
everywhere). The backward pass then gives the smoothed P(z_k | all outputs,
known states) and accumulates the pair posteriors

    xi_k[z, z'] = P(z_k = z, z_{k+1} = z' | ...)
                  ~ predicted_k[z] L(z', w_k | z, v_k) beta_{k+1}[z']

into groups chosen by the caller (``group[k]``, -1: not accumulated), so the
expected counts of a long sequence take memory per group, not per step. A
pair is cut where the filter restarted at k + 1, as the smoother cuts it.
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

from .buffers import state_vector
from .frame import Frame
from .kernels import (_FAST, RESTARTED, _forward_outputs, _sizes, _smoothed_row, _step_matrix,
                      forward_filter)


def clamped(frame: Frame, known: np.ndarray, n_states: int) -> Frame:
    """The frame with one more emission table: the indicator of each step's known state.

    Parameters
    ----------
    frame : Frame
    known : ndarray of int64, shape (n_steps,)
        The state of each step, or -1 where it is not known.
    n_states : int

    Returns
    -------
    Frame
        Row 0 of the new table is all ones (an unknown state), row 1 + z the
        indicator of z; the tables are padded to one row count.

    Examples
    --------
    >>> import numpy as np
    >>> frame = Frame(W=np.zeros((2, 1), dtype=np.int64), O=np.full((1, 1, 2), 0.5))
    >>> out = clamped(frame, np.array([-1, 1]), 2)
    >>> out.W.tolist(), out.O[1, :3].tolist()
    ([[0, 0], [0, 2]], [[1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    """
    n_tables, n_rows = frame.O.shape[0], frame.O.shape[1]
    rows = max(n_rows, n_states + 1)
    O = np.zeros((n_tables + 1, rows, n_states))
    O[:n_tables, :n_rows] = frame.O
    O[n_tables, 0] = 1.0
    O[n_tables, 1:n_states + 1] = np.eye(n_states)
    W = np.insert(frame.W, n_tables, np.asarray(known, dtype=np.int64) + 1, axis=1)
    return Frame(W=np.ascontiguousarray(W), O=O, log_scale=frame.log_scale,
                 unseen=frame.unseen)


@functools.lru_cache(maxsize=None)
def _make_expected_pairs(has_sparse, n_states, n_tables):
    @njit(cache=True, fastmath=_FAST, nogil=True)
    def kernel(W, V, starts, O, T, Td, blocks, block_lik, predicted, mode, group,
               smoothed, pairs):
        beta, new_beta = state_vector(n_states), state_vector(n_states)
        base, lik = state_vector(n_states), state_vector(n_states)
        M = np.empty((n_states, n_states))
        for s in range(starts.shape[0] - 1):
            lo, hi = starts[s], starts[s + 1]
            for k in range(hi - 1, lo - 1, -1):
                _step_matrix(k, W, V, O, T, Td, has_sparse, blocks, block_lik, mode[k],
                             base, lik, M, n_states, n_tables)
                if k == hi - 1 or mode[k + 1] == RESTARTED:
                    for z in range(n_states):
                        new_beta[z] = lik[z]
                else:
                    for z in range(n_states):
                        acc = 0.0
                        for zn in range(n_states):
                            acc += M[z, zn] * beta[zn]
                        new_beta[z] = acc
                    g = group[k]
                    if g >= 0:
                        total = 0.0
                        for z in range(n_states):
                            total += predicted[k, z] * new_beta[z]
                        if total > 0.0:
                            inv = 1.0 / total
                            for z in range(n_states):
                                p = predicted[k, z] * inv
                                for zn in range(n_states):
                                    pairs[g, z, zn] += p * M[z, zn] * beta[zn]
                # a row left at zero is given the filter's belief afterwards
                _smoothed_row(k, new_beta, beta, predicted, smoothed, n_states)
    return kernel


def expected_pairs(frame: Frame, V, starts, model, known, group, n_groups):
    """Posteriors of the E-step over all sequences, with the known states clamped.

    Parameters
    ----------
    frame : Frame
        The output model's frame of the steps (not clamped).
    V : ndarray of int64, shape (n_steps,)
    starts : ndarray of int64, shape (n_sequences + 1,)
    model : KernelModel
    known : ndarray of int64, shape (n_steps,)
        Known state of each step, -1 where unknown.
    group : ndarray of int64, shape (n_steps,)
        Group of the pair (k, k + 1) (-1: not accumulated; ignored at a
        sequence's last step).
    n_groups : int

    Returns
    -------
    smoothed : ndarray of shape (n_steps, n_states)
        P(z_k | outputs, known states).
    pairs : ndarray of shape (n_groups, n_states, n_states)
        The pair posteriors summed per group.
    log_likelihood : float
        log P(outputs, known states), over the steps the filter did not have to
        recover (``mode`` 0; the others, impossible given the known states,
        restart or skip as in the observer).
    mode : ndarray of int8, shape (n_steps,)
        The filter's recovery mode of each step (:class:`RecoveryMode`).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata._core import KernelModel
    >>> T = np.array([[[0.9, 0.1], [0.1, 0.9]]])
    >>> model = KernelModel.dense(T, np.array([0.5, 0.5]))
    >>> O = np.array([[[0.8, 0.2], [0.2, 0.8]]])
    >>> frame = Frame(W=np.array([[0], [1], [1]]), O=O)
    >>> gamma, xi, ll, _ = expected_pairs(frame, np.zeros(3, np.int64), np.array([0, 3]), model,
    ...                                   np.array([0, -1, -1]), np.zeros(3, np.int64), 1)
    >>> gamma[0].tolist(), round(float(xi.sum()), 12)
    ([1.0, 0.0], 2.0)
    """
    n_states = int(model.P0.shape[0])
    full = clamped(frame, known, n_states)
    n_tables = _sizes(model, full.W, full.O)[1]
    n = full.W.shape[0]
    out = _forward_outputs(n, n_states, starts.shape[0] - 1, True, True)
    filtered, predicted, step_loglik, mode, _ = forward_filter(
        full.W, V, starts, full.O, model, want_loglik=True, store_predicted=True, out=out)
    smoothed = np.empty((n, n_states))
    pairs = np.zeros((int(n_groups), n_states, n_states))
    _make_expected_pairs(bool(model.has_sparse), n_states, n_tables)(
        full.W, V, starts, full.O, model.T, model.Td, *model.sparse, predicted, mode,
        np.asarray(group, dtype=np.int64), smoothed, pairs)
    # a sequence the smoother could not normalise keeps the filter's beliefs
    lost = ~(smoothed.sum(axis=1) > 0)
    smoothed[lost] = filtered[lost]
    return smoothed, pairs, _possible_log_likelihood(step_loglik, full.log_scale), mode


def _possible_log_likelihood(step_loglik, log_scale) -> float:
    """The sum of the per-step log-likelihoods (with the frame's log scale) over the steps
    the filter did not have to recover."""
    # a step no state can produce given the known ones (a labelled pair across a forbidden
    # transition) is recovered by the filter's restart rule and left out of the sum, so
    # that the likelihood of the rest still guides EM
    possible = np.isfinite(step_loglik)
    scale = 0.0 if log_scale is None else float(np.sum(log_scale[possible]))
    return float(np.sum(step_loglik[possible])) + scale


def clamped_log_likelihood(frame: Frame, V, starts, model, known) -> float:
    """log P(outputs, known states) over all sequences, by the forward pass alone.

    The quantity :func:`expected_pairs` returns as ``log_likelihood``, without
    its backward pass: what EM needs of the sequences it has nothing to
    expect in (every state known).

    Parameters
    ----------
    frame : Frame
        The output model's frame of the steps (not clamped).
    V : ndarray of int64, shape (n_steps,)
    starts : ndarray of int64, shape (n_sequences + 1,)
    model : KernelModel
    known : ndarray of int64, shape (n_steps,)
        Known state of each step, -1 where unknown.

    Returns
    -------
    float
        Over the steps the filter did not have to recover, as in
        :func:`expected_pairs`.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata._core import KernelModel
    >>> T = np.array([[[0.9, 0.1], [0.1, 0.9]]])
    >>> model = KernelModel.dense(T, np.array([0.5, 0.5]))
    >>> frame = Frame(W=np.array([[0], [1]]), O=np.array([[[0.8, 0.2], [0.2, 0.8]]]))
    >>> ll = clamped_log_likelihood(frame, np.zeros(2, np.int64), np.array([0, 2]), model,
    ...                             np.array([0, 1]))
    >>> bool(np.isclose(ll, np.log(0.5 * 0.8 * 0.1 * 0.8)))
    True
    """
    n_states = int(model.P0.shape[0])
    full = clamped(frame, known, n_states)
    _, _, step_loglik, _, _ = forward_filter(full.W, V, starts, full.O, model, want_loglik=True)
    return _possible_log_likelihood(step_loglik, full.log_scale)
