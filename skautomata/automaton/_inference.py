"""The automaton's inference on batches: the causal filter, smoothing, Viterbi, scores.

:class:`SequenceInference` is a mixin of the classifier: every method runs a
compiled kernel over the sequences of X (``sequence_ids``, on ``n_jobs``
threads), from the identified model in ``behaviour_``.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils import Bunch
from sklearn.utils.validation import check_is_fitted

from .._warnings import warn
from .._core import (forward_backward, forward_filter, over_sequences, state_values, step_matrix,
                     viterbi)
from .._sequence_classifier import SequenceClassifierMixin
from .._sequences import sequence_layout

# Warn when more than this share of a call's rows carry a joint symbol never
# seen in training (and there are enough rows for the share to mean something).
_UNSEEN_WARNING_SHARE = 0.5
_UNSEEN_WARNING_MIN_ROWS = 20


class ImpossibleObservationWarning(UserWarning):
    """An observation that no predicted state could produce; the observer recovered.

    A diagnosis signal: a sensor fault, a map change, or a model that never
    saw this situation. :meth:`StochasticAutomatonClassifier.filter` says
    where it happened.
    """


class UnseenSymbolWarning(UserWarning):
    """Most output tuples given to the joint model were never seen in training.

    The joint model then rests on its back-off, the factorised model
    prod_j P(w_j | z): with many output columns, nearly every tuple is new.
    """


def _warn_if_recovered(mode: np.ndarray) -> None:
    if mode.any():
        rows = np.flatnonzero(mode)
        warn(
            f"{rows.size} observation(s) could not be produced by any predicted state "
            f"(first at row {rows[0]}); the observer restarted from the initial "
            "distribution or ignored them. filter() reports the rows.",
            ImpossibleObservationWarning)



class SequenceInference(SequenceClassifierMixin):
    """Mixin of the automaton: the batch inference methods over sequences.

    Needs the fitted ``behaviour_``, ``classes_`` and the encoding of
    :class:`~skautomata.automaton._encoding.InputEncoding`; ``predict`` (the
    causal arg-max) and ``score`` (its accuracy) are the sequence models'
    shared ones.
    """

    def _prepare(self, X, sequence_ids):
        """Validated X in sequence-major order, as kernel inputs: (frame, V, layout)."""
        X, V, layout = self._steps(X, sequence_ids)
        return self.behaviour_.frame(self._outputs(X), V), V, layout

    def _steps(self, X, sequence_ids):
        """Validated X in sequence-major order, its input codes and the layout."""
        check_is_fitted(self)
        X = self._validate_X(X, reset=False)
        layout = sequence_layout(sequence_ids, X.shape[0])
        X = layout.gather(X)
        return X, self._encode_inputs(X), layout

    def _over_sequences(self, kernel, X, sequence_ids, **options):
        """``kernel`` over the sequences of X (on ``n_jobs`` threads, each encoding its own
        steps): its outputs, the frames' log scale and the layout."""
        X, V, layout = self._steps(X, sequence_ids)
        outputs, behaviour = self._outputs(X), self.behaviour_
        out, log_scale, unseen = over_sequences(
            kernel, lambda lo, hi: behaviour.frame(outputs[lo:hi], V[lo:hi]), V,
            layout.starts, self.behaviour_.kernel, self.n_jobs, **options)
        if unseen > _UNSEEN_WARNING_SHARE and X.shape[0] >= _UNSEEN_WARNING_MIN_ROWS:
            warn(
                f"{unseen:.0%} of the output tuples were never seen in training: the "
                "joint model rests on its factorised back-off for them. With many output "
                "columns consider output_model='independent', fewer columns, or an "
                "estimator output model", UnseenSymbolWarning)
        return out, log_scale, layout

    def _run_filter(self, X, sequence_ids, want_loglik):
        (filtered, _, step_loglik, mode, _), log_scale, layout = self._over_sequences(
            forward_filter, X, sequence_ids, want_loglik=want_loglik)
        if want_loglik and log_scale is not None:
            step_loglik = step_loglik + log_scale
        filtered, mode = layout.scatter(filtered), layout.scatter(mode)
        if want_loglik:
            step_loglik = layout.scatter(step_loglik)
        _warn_if_recovered(mode)
        return filtered, step_loglik, mode

    def filter(self, X, sequence_ids=None):
        """Run the recursive observer and return everything it knows.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        sequence_ids : array-like of shape (n_samples,), default=None

        Returns
        -------
        result : Bunch
            ``proba`` (n_samples, n_states): P(z_k | v_0..k, w_0..k);
            ``confidence``: its maximum per row; ``state``: the arg-max class;
            ``log_likelihood``: log P(w_k | v_0..k, w_0..k-1) per row (-inf
            where the observation was impossible; with a classifier output
            model, up to the per-row constant log p(x_k)); ``recovered``: bool
            rows where the observer had to recover; ``mode``: the
            :class:`~skautomata.automaton.RecoveryMode` of each row as int8
            (0 normal, 1 restarted from the initial distribution, 2
            observation ignored).
        """
        proba, step_loglik, mode = self._run_filter(X, sequence_ids, True)
        return Bunch(proba=proba, confidence=proba.max(axis=1),
                     state=self.classes_[np.argmax(proba, axis=1)],
                     log_likelihood=step_loglik, recovered=mode > 0, mode=mode)

    def predict_proba(self, X, sequence_ids=None):
        """Causal state probabilities P(z_k | v_0..k, w_0..k), Eq. 1-2.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        sequence_ids : array-like of shape (n_samples,), default=None

        Returns
        -------
        proba : ndarray of shape (n_samples, n_states)
            Columns ordered as ``classes_``.
        """
        return self._run_filter(X, sequence_ids, False)[0]

    def predict_log_proba(self, X, sequence_ids=None):
        """Logarithm of :meth:`predict_proba` (-inf where a state is impossible)."""
        with np.errstate(divide="ignore"):
            return np.log(self.predict_proba(X, sequence_ids))

    def predict_proba_smoothed(self, X, sequence_ids=None):
        """Offline state probabilities P(z_k | whole sequence), by forward-backward.

        Looks at future observations: use it for analysis of a recording,
        not online.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_states)
        """
        (smoothed, mode), _, layout = self._over_sequences(forward_backward, X, sequence_ids)
        _warn_if_recovered(layout.scatter(mode))
        return layout.scatter(np.minimum(smoothed, 1.0, out=smoothed))

    def predict_viterbi(self, X, sequence_ids=None):
        """Most probable joint state path of each sequence (Viterbi decoding, offline).

        Returns
        -------
        states : ndarray of shape (n_samples,)
        """
        (path, _, mode), _, layout = self._over_sequences(viterbi, X, sequence_ids)
        _warn_if_recovered(layout.scatter(mode))
        return state_values(self.classes_, layout.scatter(path))

    def score_samples(self, X, sequence_ids=None):
        """Per-step log-likelihood log P(w_k | v_0..k, w_0..k-1) of the model in use.

        At output weight 1 (and temporal strength 1) the steps sum to the
        sequence's log-likelihood under the identified automaton; at another
        weight g the output likelihood is raised to g, which is no longer a
        normalised distribution over w: compare such scores only between
        models of the same weight. -inf where the observation was impossible
        (see :meth:`filter`).
        """
        return self._run_filter(X, sequence_ids, True)[1]

    def possible_states(self, X, sequence_ids=None, threshold=0.0):
        """States with probability above ``threshold`` at each step (Sec. 3.2).

        Returns
        -------
        possible : ndarray of bool of shape (n_samples, n_states)
        """
        return self.predict_proba(X, sequence_ids) > threshold

    def behavioural_function(self, outputs, inputs=None):
        """L(z', w | z, v) for one output tuple w and input v, as an (n_states, n_states) array.

        Parameters
        ----------
        outputs : array-like of shape (n_outputs,)
            Values of the output columns (in the order of ``output_columns_``).
        inputs : array-like of shape (n_input_columns,), default=None
            Values of the input columns; ``None`` when there are none.

        Returns
        -------
        L : ndarray of shape (n_states, n_states)
            ``L[z, z']``; summing over z' gives P(w | z, v). With a classifier
            output model, P(w | z) is the scaled likelihood P(z | x) / P(z).
        """
        check_is_fitted(self)
        row = np.zeros((1, self.n_features_in_))
        outputs = np.asarray(outputs, dtype=float).ravel()
        if outputs.shape != (self.output_columns_.size,):
            raise ValueError(f"outputs must have {self.output_columns_.size} values (one per "
                             f"output column), got {outputs.shape[0]}")
        row[0, self.output_columns_] = outputs
        if self.input_columns_.size:
            if inputs is None:
                raise ValueError("this automaton has inputs: pass inputs=")
            inputs = np.asarray(inputs, dtype=float).ravel()
            if inputs.shape != (self.input_columns_.size,):
                raise ValueError(f"inputs must have {self.input_columns_.size} values (one "
                                 f"per input column), got {inputs.shape[0]}")
            row[0, self.input_columns_] = inputs
        elif inputs is not None and np.size(inputs):
            raise ValueError("this automaton has no input columns: leave inputs=None")
        frame, V, _ = self._prepare(row, None)
        L = step_matrix(0, frame.W, V, frame.O, self.behaviour_.kernel)
        if frame.log_scale is not None:
            L = L * np.exp(frame.log_scale[0])
        return L
