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

Everything is computed from the compiled filter's beliefs, by one compiled
pass over the steps that writes every term in place from the tables, logged
once (:func:`~skautomata._core.log_posterior_terms`); the beliefs with a
signal left out are the filter run once per column, all columns in one more
compiled pass (:func:`~skautomata._core.leave_one_out`).
"""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted

from .._core import column_rows, forward_filter, leave_one_out, log_posterior_terms
from ._explanation import Explanation
from .output_models import (BackOffOutputModel, IndependentOutputModel, JointOutputModel,
                            PerSignalOutputModel)


def _its_own(model, kind, names):
    """Whether the model is a ``kind`` whose methods ``names`` are not overridden."""
    return isinstance(model, kind) and all(
        getattr(type(model), name) is getattr(kind, name) for name in names)


def _reads_its_frame(model):
    """Whether the model's column likelihoods are its frame's tables, row ``W[k, j]`` of
    table j (the independent model's own methods)."""
    return _its_own(model, IndependentOutputModel,
                    ("frame", "tables", "column_log_likelihoods"))


def _backed_off(model, frame, outputs, V):
    """The rows whose probability is the back-off's, None for a model without one."""
    if _its_own(model, JointOutputModel, ("frame", "_frame", "_indices", "backed_off")):
        # its frame gives each tuple never seen a row of O of its own, after the seen
        # tuples' rows and the row of ones: the flags without encoding the rows again
        return frame.W[:, 0] > model.n_symbols
    return model.backed_off(outputs, V) if isinstance(model, BackOffOutputModel) else None


def _column_tables(model, outputs, frame, g):
    """Per signal, every column's likelihoods as rows of one table: the row of column j at
    step k (``rows[k, j] + offsets[j]``), ``log P(w_j | z)`` and ``P(w_j | z)`` at output
    weight 1, and a function that gives (to leave columns out) the likelihood at the output
    weight, up to a factor per row."""
    if _reads_its_frame(model):
        # the tables themselves, not a row per step: nothing is encoded or logged twice
        P = model.tables(1.0)
        J, R, N = P.shape
        with np.errstate(divide="ignore"):
            logs = np.log(P).reshape(1, J * R, N)
        weighted = frame.O.reshape(J * R, N)
        return (frame.W, R * np.arange(J, dtype=np.int64), logs, P.reshape(J * R, N),
                lambda: weighted)
    columns = model.column_log_likelihoods(outputs)
    n, J, N = columns.shape
    rows = np.arange(n * J, dtype=np.int64).reshape(n, J)

    def weighted():
        raw = g * columns
        peak = raw.max(axis=2, keepdims=True)
        peak[~np.isfinite(peak)] = 0.0
        return np.exp(raw - peak).reshape(n * J, N)

    return (rows, np.zeros(J, dtype=np.int64), columns.reshape(1, n * J, N),
            np.exp(columns).reshape(n * J, N), weighted)


def evidence_terms(behaviour, outputs, V, starts, leave_out=True):
    """The terms of the filter's log-posterior for steps in sequence-major order.

    Returns a dict of arrays over the steps (see :class:`Explanation`): ``proba``,
    ``mode``, ``terms``, ``context``, ``normaliser``, ``impossible`` and ``backed_off``
    (None where they do not apply), ``first``; and, None without per-signal terms,
    functions of no arguments that give ``signal_likelihood`` and ``without`` (the
    left-out filters, None also with ``leave_out=False``).
    """
    kernel, model = behaviour.kernel, behaviour.output_model
    g = float(behaviour.output_weight)
    frame = behaviour.frame(outputs, V)
    proba, _, _, mode, _ = forward_filter(frame.W, V, starts, frame.O, kernel)
    n = proba.shape[0]
    first = np.zeros(n, dtype=bool)
    first[starts[:-1][starts[:-1] < starts[1:]]] = True
    per_signal = isinstance(model, PerSignalOutputModel) and not kernel.has_sparse
    without = None
    if per_signal:
        rows, offsets, logs, likelihood, weighted = _column_tables(model, outputs, frame, g)
        terms, context, normaliser, impossible = log_posterior_terms(
            proba, V, first, mode, kernel, rows, logs, per_signal=True, offsets=offsets,
            weight=g)

        def signal_likelihood():
            return column_rows(rows, offsets, likelihood)
        if leave_out:
            def without():
                return leave_one_out(rows, V, starts, weighted(), kernel, offsets)
    else:
        with np.errstate(divide="ignore"):
            logs = np.log(frame.O)
        signal_likelihood = None
        terms, context, normaliser, impossible = log_posterior_terms(
            proba, V, first, mode, kernel, frame.W, logs, per_signal=False,
            log_scale=frame.log_scale)
    backed_off = _backed_off(model, frame, outputs, V)
    return dict(proba=proba, mode=mode, first=first, terms=terms, context=context,
                normaliser=normaliser, signal_likelihood=signal_likelihood, without=without,
                impossible=impossible, backed_off=backed_off)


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
            Per-signal models: also give the belief with each signal left out
            (:attr:`Explanation.without`), computed when first read: one
            compiled pass over the rows that runs the filter once per signal.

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
        per_signal = parts["signal_likelihood"] is not None
        term_names = ["transitions"] + (names if per_signal else ["outputs"])

        def maybe(name):
            return None if parts[name] is None else scatter(parts[name])

        return Explanation(
            classes=self.classes_, proba=scatter(parts["proba"]), terms=scatter(parts["terms"]),
            term_names=term_names, normaliser=scatter(parts["normaliser"]),
            context=scatter(parts["context"]), signal_names=names,
            signal_values=scatter(outputs),
            signal_likelihood=self._on_first_access(parts["signal_likelihood"], scatter),
            output_weight=float(self.behaviour_.output_weight), mode=scatter(parts["mode"]),
            previous=previous, without=self._on_first_access(parts["without"], scatter),
            impossible_signals=maybe("impossible"), backed_off=maybe("backed_off"),
            levels=bool(self.behaviour_.output_model.takes_levels), times=times,
            sequence_ids=None if sequence_ids is None else np.asarray(sequence_ids))

    @staticmethod
    def _on_first_access(run, scatter):
        """A field the explanation computes when first read (``run``), in the order of X."""
        return None if run is None else (lambda: scatter(run()))

    def _signal_names(self):
        names = getattr(self, "feature_names_in_", None)
        return [str(names[j]) if names is not None else f"x{j}" for j in self.output_columns_]
