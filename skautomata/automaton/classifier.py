"""The stochastic automaton S = (N_z, N_v, N_w, L, P(z_0)) as a scikit-learn classifier."""

from __future__ import annotations

import warnings
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, _fit_context
from sklearn.metrics import accuracy_score
from sklearn.utils import Bunch
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from .._sequences import sequence_layout
from ..inference._kernels import _step_matrix, forward_backward, forward_filter, viterbi
from ._identification import identify_independent, identify_joint
from ._symbols import ColumnCodes, SymbolTable


class ImpossibleObservationWarning(UserWarning):
    """An observation that no predicted state could produce; the observer recovered.

    A diagnosis signal: a sensor fault, a map change, or a model that never
    saw this situation. :meth:`StochasticAutomatonClassifier.filter` says
    where it happened.
    """


def _warn_if_recovered(mode: np.ndarray) -> None:
    if mode.any():
        rows = np.flatnonzero(mode)
        warnings.warn(
            f"{rows.size} observation(s) could not be produced by any predicted state "
            f"(first at row {rows[0]}); the observer restarted from the initial "
            "distribution or ignored them. filter() reports the rows.",
            ImpossibleObservationWarning, stacklevel=4)


class StochasticAutomatonClassifier(ClassifierMixin, BaseEstimator):
    """Stochastic automaton identified from labelled sequences, with a recursive observer.

    The automaton has discrete inputs v, states z (the classes) and outputs
    w, and the behavioural function

        L(z', w | z, v) = P(z_{k+1} = z', w_k = w | z_k = z, v_k = v),

    identified by frequency counts inside each labelled sequence (Sec. 3.4).
    :meth:`predict_proba` is the causal observer of Eq. 1-2: P(z_k | v_0..k,
    w_0..k), evaluated recursively with no look-ahead. Offline smoothing and
    Viterbi decoding are explicit methods.

    Parameters
    ----------
    input_features : list of int or str, default=None
        Columns of X that are discrete inputs v (non-negative integers, e.g.
        0 standing still / 1 moving) rather than outputs. ``None``: a single
        input value. With one input column, input value ``v`` is row ``v`` of
        a 3-D ``transition_mask``; several input columns combine in row-major
        order of their ranges (``input_radices_``).
    output_model : {"joint", "independent"}, default="joint"
        ``"joint"``: w is the tuple of all output columns, as in the paper,
        held as a table over the tuples seen in training; L is the joint
        frequency count, smoothed towards the factorised model by
        ``joint_smoothing``. ``"independent"``: L(z', w | z, v) =
        T(z' | z, v) prod_j P(w_j | z), outputs independent given the state.
    transition_mask : array-like of bool, shape (n_states, n_states) or (n_inputs, n_states, n_states), default=None
        Feasible transitions z -> z' (the topology), states ordered as
        ``classes_``; per input if 3-D (e.g. standing still forbids state
        changes). ``None``: all transitions allowed. Forbidden transitions
        have probability zero even if the labels contain them (a warning
        then says how many counts were dropped).
    transition_bias : float >= 0, default=1.0
        Pseudo-count added to feasible transitions never seen in training,
        the paper's bias for physically feasible but unobserved transitions.
    output_pseudocount : float >= 0, default=1.0
        Pseudo-count added to every output symbol, and to one "unseen"
        symbol that stands for any value not met in training, so an unseen
        symbol never zeroes the belief. ``0`` gives pure frequencies.
    joint_smoothing : float >= 0, default=1.0
        Joint model only: weight, in pseudo-samples per (state, input) row,
        of the factorised model T(z'|z, v) P(w|z) as a prior for the joint
        counts. ``0`` is the paper's pure frequency count.
    class_weight : "balanced", dict or None, default=None
        Weights of each state's samples in the counts; "balanced" gives every
        state the same total weight (the paper's equal proportion per state).
        Rows are normalised per (state, input), so weights act on the
        initial distribution and on the relative strength of pseudo-counts.
    initial_state : {"frequency", "uniform", "start"} or array-like, default="frequency"
        P(z_0): weighted state frequencies, uniform, the (Laplace-smoothed)
        first states of the training sequences, or given probabilities.

    Attributes
    ----------
    classes_ : ndarray of shape (n_states,)
        The states, sorted.
    input_columns_, output_columns_ : ndarray of int
        Column indices of inputs and outputs in X.
    n_inputs_ : int
        Number of input values M.
    input_radices_ : ndarray of int
        Range of each input column.
    transition_matrix_ : ndarray of shape (n_inputs_, n_states, n_states)
        The marginal P(z' | z, v) = sum_w L(z', w | z, v).
    initial_distribution_ : ndarray of shape (n_states,)
    output_values_ : list of ndarray
        Per output column, the values seen in training.
    emission_probabilities_ : list of ndarray of shape (n_values + 1, n_states)
        Independent model: P(w_j | z) per output column; last row = unseen.
    output_symbols_ : ndarray of shape (n_symbols, n_outputs)
        Joint model: the output tuples seen in training, symbol by symbol.
    symbol_probabilities_ : ndarray of shape (n_symbols + 1, n_states)
        Joint model: smoothed P(w | z); last row = unseen symbol.
    behaviour_ : BehaviouralModel
        The identified L in the form the compiled kernels use.
    n_features_in_ : int
    feature_names_in_ : ndarray of str
        Defined when X has string column names.

    See Also
    --------
    skautomata.quantisation.OptimisedQuantiser : turns continuous signals into levels.

    Notes
    -----
    Sequences are given per sample: ``sequence_ids`` (same length as X) on
    fit and on every inference method; without it X is one sequence in row
    order. Transitions are counted only inside a sequence. Through
    Pipeline / GridSearchCV / cross_validate the ids travel by metadata
    routing (``set_fit_request(sequence_ids=True)`` and the same for
    ``score``/``predict``/``predict_proba``); string scorers call
    ``predict(X)`` without metadata, so a test fold is then one sequence in
    row order.

    Recovery from impossible observations: if no predicted state can produce
    an observation, the observer restarts from ``initial_distribution_`` and
    corrects with that observation; if no state at all can produce it, the
    observation is ignored (belief propagated by ``transition_matrix_``).
    Either way an :class:`ImpossibleObservationWarning` is issued and
    :meth:`filter` reports the rows.

    Examples
    --------
    >>> from sklearn.pipeline import make_pipeline
    >>> from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
    >>> from skautomata.datasets import make_quantisation_demo
    >>> X, y = make_quantisation_demo(2000, random_state=0)
    >>> model = make_pipeline(OptimisedQuantiser(),
    ...                       StochasticAutomatonClassifier(output_model="independent"))
    >>> model.fit(X[:1000], y[:1000]).score(X[1000:], y[1000:]) > 0.9
    True
    >>> model.predict_proba(X[1000:1003]).shape
    (3, 3)
    """

    _parameter_constraints: dict = {
        "input_features": ["array-like", None],
        "output_model": [StrOptions({"joint", "independent"})],
        "transition_mask": ["array-like", None],
        "transition_bias": [Interval(Real, 0, None, closed="left")],
        "output_pseudocount": [Interval(Real, 0, None, closed="left")],
        "joint_smoothing": [Interval(Real, 0, None, closed="left")],
        "class_weight": [StrOptions({"balanced"}), dict, None],
        "initial_state": [StrOptions({"frequency", "uniform", "start"}), "array-like"],
    }

    def __init__(self, *, input_features=None, output_model="joint", transition_mask=None,
                 transition_bias=1.0, output_pseudocount=1.0, joint_smoothing=1.0,
                 class_weight=None, initial_state="frequency"):
        self.input_features = input_features
        self.output_model = output_model
        self.transition_mask = transition_mask
        self.transition_bias = transition_bias
        self.output_pseudocount = output_pseudocount
        self.joint_smoothing = joint_smoothing
        self.class_weight = class_weight
        self.initial_state = initial_state

    # ------------------------------------------------------------ validation
    @staticmethod
    def _as_levels(X: np.ndarray) -> np.ndarray:
        if X.dtype.kind == "f":
            fractional = X != np.round(X)
            if fractional.any():
                i, j = np.argwhere(fractional)[0]
                raise ValueError(
                    f"X must hold integer-coded symbols (e.g. OptimisedQuantiser levels); "
                    f"X[{i}, {j}] = {X[i, j]!r} is not an integer")
        return X.astype(np.int64, copy=False)

    def _validate_X(self, X):
        return self._as_levels(validate_data(self, X, reset=False, dtype="numeric"))

    def _resolve_columns(self):
        n = self.n_features_in_
        if self.input_features is None:
            inputs = np.zeros(0, dtype=np.int64)
        else:
            spec = list(np.atleast_1d(np.asarray(self.input_features, dtype=object)))
            names = list(getattr(self, "feature_names_in_", []))
            inputs = []
            for item in spec:
                if isinstance(item, str):
                    if item not in names:
                        raise ValueError(f"input feature {item!r} is not a column of X "
                                         f"(columns: {names})")
                    inputs.append(names.index(item))
                elif isinstance(item, (Integral, np.integer)) and 0 <= int(item) < n:
                    inputs.append(int(item))
                else:
                    raise ValueError(f"input_features entry {item!r} must be a column name "
                                     f"or an index in [0, {n})")
            inputs = np.unique(np.asarray(inputs, dtype=np.int64))
        outputs = np.setdiff1d(np.arange(n), inputs)
        return inputs, outputs

    def _encode_inputs(self, X: np.ndarray) -> np.ndarray:
        values = X[:, self.input_columns_]
        if values.shape[1] == 0:  # a single input value: a read-only view, no allocation
            return np.broadcast_to(np.zeros(1, dtype=np.int64), (X.shape[0],))
        bad = (values < 0) | (values >= self.input_radices_)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise ValueError(
                f"input column {self.input_columns_[j]} has value {values[i, j]} at row {i}, "
                f"outside the input range [0, {self.input_radices_[j]}) known from training "
                "and transition_mask")
        v = np.zeros(X.shape[0], dtype=np.int64)
        for j in range(values.shape[1]):
            v = v * self.input_radices_[j] + values[:, j]
        return v

    def _encode_outputs(self, X: np.ndarray) -> np.ndarray:
        outputs = X if self.input_columns_.size == 0 else X[:, self.output_columns_]
        codes = self._output_codes.encode(outputs)
        if self.output_model == "joint":
            return self._symbol_table.encode(codes)[:, None]
        return codes

    def _mask(self, n_inputs: int, n_states: int) -> np.ndarray:
        if self.transition_mask is None:
            return np.ones((n_inputs, n_states, n_states), dtype=bool)
        mask = np.asarray(self.transition_mask)
        if mask.dtype.kind not in "biuf" or not np.isin(mask, [0, 1]).all():
            raise ValueError("transition_mask must hold booleans (or 0/1)")
        mask = mask.astype(bool)
        if mask.shape == (n_states, n_states):
            mask = np.broadcast_to(mask, (n_inputs, n_states, n_states))
        if mask.shape != (n_inputs, n_states, n_states):
            raise ValueError(
                f"transition_mask must have shape ({n_states}, {n_states}) or "
                f"({n_inputs}, {n_states}, {n_states}) for {n_states} states and "
                f"{n_inputs} input values, got {np.shape(self.transition_mask)}")
        dead = ~mask.any(axis=2)
        if dead.any():
            v, z = np.argwhere(dead)[0]
            raise ValueError(f"transition_mask leaves state {self.classes_[z]!r} without any "
                             f"feasible successor under input {v}")
        return np.ascontiguousarray(mask)

    def _sample_weights(self, y_code: np.ndarray, n_states: int) -> np.ndarray:
        counts = np.bincount(y_code, minlength=n_states).astype(float)
        if self.class_weight is None:
            return np.ones(n_states)
        if isinstance(self.class_weight, str):  # "balanced"
            return counts.sum() / (n_states * counts)
        weights = np.ones(n_states)
        for label, w in self.class_weight.items():
            hit = np.flatnonzero(self.classes_ == label)
            if hit.size == 0:
                raise ValueError(f"class_weight names {label!r}, which is not a class")
            if not w > 0:
                raise ValueError(f"class_weight for {label!r} must be positive, got {w}")
            weights[hit[0]] = w
        return weights

    # ------------------------------------------------------------------ fit
    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, sequence_ids=None):
        """Identify L by frequency counts inside each labelled sequence.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Integer-coded outputs (and inputs, see ``input_features``).
        y : array-like of shape (n_samples,)
            State labels.
        sequence_ids : array-like of shape (n_samples,), default=None
            Sequence of each row; rows of one sequence are taken in row order.
            ``None``: X is one sequence.

        Returns
        -------
        self : StochasticAutomatonClassifier
        """
        X, y = validate_data(self, X, y, dtype="numeric")
        X = self._as_levels(X)
        check_classification_targets(y)
        layout = sequence_layout(sequence_ids, X.shape[0])
        X, y = layout.gather(X), layout.gather(np.asarray(y))
        self.classes_, y_code = np.unique(y, return_inverse=True)
        y_code = y_code.ravel().astype(np.int64)
        n_states = len(self.classes_)
        self.input_columns_, self.output_columns_ = self._resolve_columns()

        inputs = X[:, self.input_columns_]
        if inputs.size and inputs.min() < 0:
            raise ValueError("input columns must hold non-negative integers")
        radices = inputs.max(axis=0) + 1 if inputs.size else np.ones(0, dtype=np.int64)
        mask_spec = None if self.transition_mask is None else np.asarray(self.transition_mask)
        if mask_spec is not None and mask_spec.ndim == 3 and len(radices) == 1:
            radices = np.maximum(radices, mask_spec.shape[0])
        self.input_radices_ = radices.astype(np.int64)
        self.n_inputs_ = int(np.prod(self.input_radices_)) if radices.size else 1
        mask = self._mask(self.n_inputs_, n_states)
        V = self._encode_inputs(X)
        weight = self._sample_weights(y_code, n_states)

        outputs = X[:, self.output_columns_]
        self._output_codes = ColumnCodes(outputs)
        self.output_values_ = self._output_codes.values
        codes = self._output_codes.encode(outputs)
        common = dict(transition_bias=self.transition_bias,
                      output_pseudocount=self.output_pseudocount,
                      initial_state=self.initial_state)
        if self.output_model == "joint":
            self._symbol_table = SymbolTable(codes, self._output_codes.sizes + 1)
            symbols = self._symbol_table.encode(codes)
            _, first = np.unique(symbols, return_index=True)
            self.output_symbols_ = outputs[first]
            self.behaviour_ = identify_joint(
                y_code, V, symbols, self._symbol_table.n_symbols, layout.starts, weight, mask,
                joint_smoothing=self.joint_smoothing, **common)
            self.symbol_probabilities_ = self.behaviour_.symbol_probabilities
        else:
            self.behaviour_ = identify_independent(
                y_code, V, codes, self._output_codes.sizes, layout.starts, weight, mask,
                **common)
            self.emission_probabilities_ = [
                self.behaviour_.emission[j, :size + 1]
                for j, size in enumerate(self._output_codes.sizes)]
        self.initial_distribution_ = self.behaviour_.initial
        self.transition_matrix_ = self._marginal_transitions()
        return self

    def _marginal_transitions(self) -> np.ndarray:
        model = self.behaviour_
        if not model.joint:
            return model.transition.copy()
        n_states = len(self.classes_)
        R = model.n_symbols
        base = model.emission[0].reshape(self.n_inputs_, R + 1, n_states)
        # sum_w a O(w|z) / (N + a) = weight of the factorised part per (v, z)
        marginal = model.transition * base.sum(axis=1)[:, :, None]
        ent_v = np.repeat(np.arange(len(model.ptr) - 1) // (R + 1), np.diff(model.ptr))
        np.add.at(marginal, (ent_v, model.ent_from, model.ent_to), model.ent_val)
        return marginal

    # ------------------------------------------------------------ inference
    def _prepare(self, X, sequence_ids):
        check_is_fitted(self)
        X = self._validate_X(X)
        layout = sequence_layout(sequence_ids, X.shape[0])
        X = layout.gather(X)
        V = self._encode_inputs(X)
        W = self.behaviour_.kernel_symbols(V, self._encode_outputs(X))
        return W, V, layout

    def _args(self):
        m = self.behaviour_
        return (m.emission, m.transition, m.initial)

    def _sparse(self):
        m = self.behaviour_
        return (m.joint, m.ptr, m.ent_from, m.ent_to, m.ent_val)

    def _run_filter(self, X, sequence_ids, want_loglik):
        W, V, layout = self._prepare(X, sequence_ids)
        O, T, P0 = self._args()
        filtered, _, step_loglik, mode, _ = forward_filter(
            W, V, layout.starts, O, T, P0, P0, *self._sparse(), want_loglik, False)
        filtered, mode = layout.scatter(filtered), layout.scatter(mode)
        if want_loglik:
            step_loglik = layout.scatter(step_loglik)
        _warn_if_recovered(mode)
        return filtered, step_loglik, mode

    def filter(self, X, sequence_ids=None):
        """Run the recursive observer and return everything it knows.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features_in_)
        sequence_ids : array-like of shape (n_samples,), default=None

        Returns
        -------
        result : Bunch
            ``proba`` (n_samples, n_states): P(z_k | v_0..k, w_0..k);
            ``confidence``: its maximum per row; ``state``: the arg-max class;
            ``log_likelihood``: log P(w_k | v_0..k, w_0..k-1) per row (-inf
            where the observation was impossible); ``recovered``: bool rows
            where the observer had to recover; ``mode``: 0 normal, 1 restarted
            from the initial distribution, 2 observation ignored.
        """
        proba, step_loglik, mode = self._run_filter(X, sequence_ids, True)
        return Bunch(proba=proba, confidence=proba.max(axis=1),
                     state=self.classes_[np.argmax(proba, axis=1)],
                     log_likelihood=step_loglik, recovered=mode > 0, mode=mode)

    def predict_proba(self, X, sequence_ids=None):
        """Causal state probabilities P(z_k | v_0..k, w_0..k), Eq. 1-2.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features_in_)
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

    def predict(self, X, sequence_ids=None):
        """Most probable state at each step given the past (causal)."""
        proba = self.predict_proba(X, sequence_ids)
        return self.classes_[np.argmax(proba, axis=1)]

    def predict_proba_smoothed(self, X, sequence_ids=None):
        """Offline state probabilities P(z_k | whole sequence), by forward-backward.

        Looks at future observations: use it for analysis of a recording,
        not online.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_states)
        """
        W, V, layout = self._prepare(X, sequence_ids)
        O, T, P0 = self._args()
        smoothed, mode = forward_backward(W, V, layout.starts, O, T, P0, *self._sparse())
        _warn_if_recovered(layout.scatter(mode))
        return layout.scatter(smoothed)

    def predict_viterbi(self, X, sequence_ids=None):
        """Most probable joint state path of each sequence (Viterbi decoding, offline).

        Returns
        -------
        states : ndarray of shape (n_samples,)
        """
        W, V, layout = self._prepare(X, sequence_ids)
        O, T, P0 = self._args()
        _, _, _, mode, _ = forward_filter(W, V, layout.starts, O, T, P0, P0, *self._sparse(),
                                          False, False)
        _warn_if_recovered(layout.scatter(mode))
        path, _ = viterbi(W, V, layout.starts, O, T, P0, *self._sparse(), mode)
        return self.classes_[layout.scatter(path)]

    def score_samples(self, X, sequence_ids=None):
        """Per-step log-likelihood log P(w_k | v_0..k, w_0..k-1); sums to the sequence's.

        -inf where the observation was impossible (see :meth:`filter`).
        """
        return self._run_filter(X, sequence_ids, True)[1]

    def possible_states(self, X, sequence_ids=None, threshold=0.0):
        """States with probability above ``threshold`` at each step (Sec. 3.2).

        Returns
        -------
        possible : ndarray of bool of shape (n_samples, n_states)
        """
        return self.predict_proba(X, sequence_ids) > threshold

    def score(self, X, y, sequence_ids=None, sample_weight=None):
        """Accuracy of :meth:`predict` on the sequences of X."""
        return accuracy_score(y, self.predict(X, sequence_ids), sample_weight=sample_weight)

    def behavioural_function(self, outputs, inputs=None):
        """L(z', w | z, v) for one output tuple w and input v, as an (n_states, n_states) array.

        Parameters
        ----------
        outputs : array-like of shape (n_outputs,)
            Values of the output columns (in the order of ``output_columns_``).
        inputs : array-like of shape (n_inputs_columns,), default=None
            Values of the input columns; ``None`` when there are none.

        Returns
        -------
        L : ndarray of shape (n_states, n_states)
            ``L[z, z']``; summing over z' gives P(w | z, v).
        """
        check_is_fitted(self)
        row = np.zeros((1, self.n_features_in_), dtype=np.int64)
        row[0, self.output_columns_] = np.asarray(outputs, dtype=np.int64).ravel()
        if self.input_columns_.size:
            if inputs is None:
                raise ValueError("this automaton has inputs: pass inputs=")
            row[0, self.input_columns_] = np.asarray(inputs, dtype=np.int64).ravel()
        V = self._encode_inputs(row)
        W = self.behaviour_.kernel_symbols(V, self._encode_outputs(row))
        n_states = len(self.classes_)
        base, lik, M = np.empty(n_states), np.empty(n_states), np.empty((n_states, n_states))
        O, T, _ = self._args()
        log_scale = _step_matrix(0, W, V, O, T, *self._sparse(), 0, base, lik, M, n_states,
                                 O.shape[0])
        return M * np.exp(log_scale)

    def observer(self):
        """A :class:`~skautomata.inference.RecursiveObserver` for online use, one row at a time."""
        from ..inference.observer import RecursiveObserver

        return RecursiveObserver(self)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.categorical = True
        tags.target_tags.required = True
        return tags
