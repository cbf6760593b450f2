"""The observer's causal log-posterior split into its exact terms, per step and per signal.

At step k the filter's belief over the state z' is

    log P(z'_k | past) = predicted(z') + output(z') - normaliser,

* ``predicted(z') = log sum_z b_{k-1}(z) T[v_{k-1}, z, z']`` with ``b_{k-1}``
  the filtered belief one step earlier and T the transitions in use (mixed
  by the temporal strength); ``log P(z_0)`` at the start of a sequence and
  where the observer restarted;
* ``output(z')`` the rest of the log of the filter's unnormalised belief. For
  an output model whose step matrix is ``E(z) T`` (independent, classifier,
  density, your own through ``log_likelihood``) it is ``g log P(w_k | z')``;
  an independent model splits it into ``g log P(w_j | z')`` per output
  column. For the joint model, whose Q(w | z, v, z') depends on the next
  state, the filter predicts z' through the previous step's matrix,
  ``sum_z b_{k-1}(z) L_{k-1}(z, z') / P(w_{k-1} | z, v_{k-1})``: the output
  term is ``log P(w_k | z', v_k)`` (the row sum of step k's matrix) plus the
  log-ratio of that prediction to the predicted term (the previous output's
  say about the transition, the ``context``);
* ``normaliser`` the log of the sum over z' of the exponentiated sum of both.

Everything is computed from the compiled filter's beliefs: the predicted
term, the context and the normaliser by one compiled pass over the steps
(:func:`~skautomata._core.split_log_posterior`), the output terms by
vectorised NumPy; the belief with a signal left out is the compiled filter
run on the other columns' likelihoods.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted

from .._core import KernelModel, RecoveryMode, forward_filter, split_log_posterior
from ._explanation import Explanation
from .output_models import BackOffOutputModel, PerSignalOutputModel

_IGNORED = int(RecoveryMode.IGNORED)


def _frame_log_likelihood(frame, kernel):
    """log P(w_k | z, v_k)^g of every step from the frame (and the step blocks' row sums)."""
    n, n_tables = frame.W.shape[0], frame.O.shape[0]
    out = np.zeros((n, frame.O.shape[2]))
    with np.errstate(divide="ignore"):
        for j in range(n_tables):
            out += np.log(frame.O[j][frame.W[:, j]])
        if kernel.has_sparse:
            out += np.log(kernel.block_lik[frame.W[:, n_tables]])
    if frame.log_scale is not None:
        out += frame.log_scale[:, None]
    return out


def _leave_out(raw, V, starts, kernel):
    """The filtered belief with each column's term dropped, (n, n_columns, N): the compiled
    filter over the other columns' likelihoods, every column's run one set of sequences."""
    n, J, N = raw.shape
    if J == 0:
        return np.zeros((n, 0, N))
    rest = np.empty((J, n, N))
    keep = np.ones(J, dtype=bool)
    for j in range(J):
        keep[j] = False
        rest[j] = raw[:, keep].sum(axis=1)
        keep[j] = True
    peak = rest.max(axis=2, keepdims=True)
    peak[~np.isfinite(peak)] = 0.0
    O = np.exp(rest - peak).reshape(1, J * n, N)
    W = np.arange(J * n, dtype=np.int64)[:, None]
    all_starts = np.concatenate([starts[:-1] + j * n for j in range(J)] + [[J * n]])
    dense = KernelModel.dense(kernel.T, kernel.P0)
    filtered = forward_filter(W, np.tile(V, J), all_starts.astype(np.int64), O, dense)[0]
    return filtered.reshape(J, n, N).transpose(1, 0, 2)


def _impossible(raw, mode, support):
    """Per recovery row, the columns that no state of ``support`` could produce: those with
    zero likelihood in every such state, else the one of least likelihood there."""
    n, J, _ = raw.shape
    out = np.zeros((n, J), dtype=bool)
    rows = np.flatnonzero(mode > 0)
    if rows.size == 0 or J == 0:
        return out
    inside = support[rows][:, None, :]
    best = np.where(inside, raw[rows], -np.inf).max(axis=2)          # (r, J)
    zero = best == -np.inf
    least = np.zeros_like(zero)
    least[np.arange(rows.size), np.argmin(best, axis=1)] = True
    out[rows] = np.where(zero.any(axis=1, keepdims=True), zero, least)
    return out


def evidence_terms(behaviour, outputs, V, starts, leave_out=True):
    """The terms of the filter's log-posterior for steps in sequence-major order.

    Returns a dict of arrays over the steps (see :class:`Explanation`): ``proba``,
    ``mode``, ``predicted``, ``output``, ``context``, ``normaliser``, ``signal_terms`` and
    ``signal_likelihood`` (None without per-signal terms), ``without``, ``impossible`` and
    ``backed_off`` (None where they do not apply), ``first``.
    """
    kernel, model = behaviour.kernel, behaviour.output_model
    g = float(behaviour.output_weight)
    frame = behaviour.frame(outputs, V)
    proba, _, _, mode, _ = forward_filter(frame.W, V, starts, frame.O, kernel)
    n, N = proba.shape
    first = np.zeros(n, dtype=bool)
    first[starts[:-1][starts[:-1] < starts[1:]]] = True
    ignored = mode == _IGNORED
    per_signal = isinstance(model, PerSignalOutputModel) and not kernel.has_sparse
    signal_terms = signal_likelihood = without = impossible = None
    if per_signal:
        columns = model.column_log_likelihoods(outputs)
        raw = columns if g == 1.0 else g * columns
        signal_likelihood = np.exp(columns)
        signal_terms = raw.copy()
        signal_terms[ignored] = 0.0
        loglik = signal_terms.sum(axis=1)
    else:
        loglik = _frame_log_likelihood(frame, kernel)
    block = frame.W[:, -1] if kernel.has_sparse else np.zeros(n, dtype=np.int64)
    log_predicted, context, normaliser, support = split_log_posterior(
        proba, V, first, mode, kernel, block, loglik)
    if per_signal:
        impossible = _impossible(raw, mode, support)
        if leave_out:
            without = _leave_out(raw, V, starts, kernel)
        output = loglik
    else:
        output = np.where(ignored[:, None], 0.0, loglik)
    output += context
    backed_off = model.backed_off(outputs, V) if isinstance(model, BackOffOutputModel) else None
    return dict(proba=proba, mode=mode, first=first, predicted=log_predicted, output=output,
                context=context, normaliser=normaliser, signal_terms=signal_terms,
                signal_likelihood=signal_likelihood, without=without, impossible=impossible,
                backed_off=backed_off)


def _rows(values, n, name, dtype=float):
    values = np.asarray(values, dtype=dtype)
    if values.shape != (n,):
        raise ValueError(f"{name} must have one value per row of X, shape ({n},), got "
                         f"{values.shape}")
    return values


class Explaining:
    """Mixin of the automaton: :meth:`explain`, the evidence behind every causal decision."""

    def explain(self, X, sequence_ids=None, *, times=None, leave_out=True):
        """The exact terms of the causal log-posterior at every step, per signal where possible.

        At each step the filter's log P(z'_k | past) (the log of
        :meth:`predict_proba`) is the predicted term (the transitions from the
        previous belief, or log P(z_0) at a sequence start or a restart), plus
        the output term (``g log P(w_k | z')`` for output models whose
        likelihood does not depend on the next state, one such term per
        column for the independent model), minus a normaliser; the joint
        model's output term also holds the previous output's say about the
        transition (see :class:`Explanation`). For each step: the leading
        state, the runner-up, the margin between them in nats and each
        term's share of it.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        sequence_ids : array-like of shape (n_samples,), default=None
        times : array-like of shape (n_samples,), default=None
            Time of each row in seconds, for :meth:`Explanation.describe`
            and the display's x axis.
        leave_out : bool, default=True
            Per-signal models: also run the filter with each signal left out
            (one compiled pass over the rows per signal).

        Returns
        -------
        explanation : Explanation
            Rows in the order of X.

        Examples
        --------
        >>> import numpy as np
        >>> from skautomata import StochasticAutomatonClassifier
        >>> X = np.array([[0, 1], [0, 1], [1, 0], [1, 0], [0, 1], [1, 1]])
        >>> clf = StochasticAutomatonClassifier(output_model="independent",
        ...                                     output_weight=1.0).fit(X, [0, 0, 1, 1, 0, 1])
        >>> ex = clf.explain(X)
        >>> ex.term_names
        ['transitions', 'x0', 'x1']
        >>> np.allclose(ex.log_posterior, np.log(clf.predict_proba(X)))
        True
        """
        check_is_fitted(self)
        if not isinstance(leave_out, (bool, np.bool_)):
            raise ValueError(f"leave_out must be True or False, got {leave_out!r}")
        X, V, layout = self._steps(X, sequence_ids)
        n = X.shape[0]
        if times is not None:
            times = _rows(times, n, "times")
            if not np.all(np.isfinite(times)):
                raise ValueError("times must be finite numbers")
        outputs = self._outputs(X)
        parts = evidence_terms(self.behaviour_, outputs, V, layout.starts, bool(leave_out))
        scatter = layout.scatter
        previous = np.arange(n, dtype=np.int64) - 1
        previous[parts["first"]] = -1
        order = layout.order
        previous = scatter(np.where(previous >= 0, order[np.maximum(previous, 0)], -1))
        names = self._signal_names()
        per_signal = parts["signal_terms"] is not None
        term_names = ["transitions"] + (names if per_signal else ["outputs"])
        output_terms = parts["signal_terms"] if per_signal else parts["output"][:, None, :]
        terms = np.concatenate([parts["predicted"][:, None, :], output_terms], axis=1)

        def maybe(name):
            return None if parts[name] is None else scatter(parts[name])

        return Explanation(
            classes=self.classes_, proba=scatter(parts["proba"]), terms=scatter(terms),
            term_names=term_names, normaliser=scatter(parts["normaliser"]),
            context=scatter(parts["context"]), signal_names=names,
            signal_values=scatter(outputs), signal_likelihood=maybe("signal_likelihood"),
            output_weight=float(self.behaviour_.output_weight), mode=scatter(parts["mode"]),
            previous=previous, without=maybe("without"),
            impossible_signals=maybe("impossible"), backed_off=maybe("backed_off"),
            levels=bool(self.behaviour_.output_model.takes_levels), times=times,
            sequence_ids=None if sequence_ids is None else np.asarray(sequence_ids))

    def _signal_names(self):
        names = getattr(self, "feature_names_in_", None)
        return [str(names[j]) if names is not None else f"x{j}" for j in self.output_columns_]
