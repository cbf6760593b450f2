"""Online use of a fitted automaton or pipeline: one raw observation at a time, as on the robot.

:class:`RecursiveObserver` holds the belief between calls, so an update costs
one compiled step whatever the history length. Given a whole fitted
pipeline (quantiser or column transformer + automaton), it applies the
fitted transformers itself: a quantiser's levels are looked up with
``bisect`` on the cut points (no scikit-learn call per row); any other
transformer is called through its ``transform`` on the single row.
"""

from __future__ import annotations

from bisect import bisect_left

import numpy as np
from sklearn.pipeline import Pipeline
from sklearn.utils.validation import check_is_fitted

from ._kernels import _forward_outputs, _make_forward, _sizes

_ONE_STEP = np.array([0, 1], dtype=np.int64)


def _level_function(cuts, nan_level):
    """value -> level: ``bisect_left`` on the cut points, NaN to its own level."""
    cuts = [float(c) for c in cuts]

    def level(value):
        value = float(value)
        return nan_level if value != value else bisect_left(cuts, value)
    return level


def _column_indices(columns, names, n_features):
    """Indices of a ColumnTransformer column selection."""
    if isinstance(columns, slice):
        return list(range(n_features))[columns]
    columns = list(np.atleast_1d(columns))
    if columns and isinstance(columns[0], (bool, np.bool_)):
        return [i for i, keep in enumerate(columns) if keep]
    if columns and isinstance(columns[0], str):
        return [list(names).index(c) for c in columns]
    return [int(c) for c in columns]


def _is_passthrough(transformer):
    from sklearn.preprocessing import FunctionTransformer

    if isinstance(transformer, str):
        return transformer == "passthrough"
    # ColumnTransformer's fitted remainder="passthrough" is an identity FunctionTransformer
    return isinstance(transformer, FunctionTransformer) and transformer.func is None


def quantisation_spec(steps, n_features):
    """Per automaton column, where it comes from in the raw row; None if not expressible.

    Each entry is ``("level", raw_column, cuts, nan_level)`` (an ordinal
    ``OptimisedQuantiser`` feature) or ``("pass", raw_column)``. Supported
    steps: one ``OptimisedQuantiser``, or one ``ColumnTransformer`` of
    quantisers and passthrough columns.
    """
    from sklearn.compose import ColumnTransformer

    from ..quantisation import OptimisedQuantiser

    def levels(quantiser, raw_columns):
        return [("level", int(i), [float(c) for c in quantiser.bin_edges_[j][1:-1]],
                 int(quantiser.n_levels_[j])) for j, i in enumerate(raw_columns)]

    if len(steps) != 1:
        return None
    step = steps[0]
    if isinstance(step, OptimisedQuantiser) and step.encode == "ordinal":
        return levels(step, range(step.n_features_in_))
    if not isinstance(step, ColumnTransformer):
        return None
    names = getattr(step, "feature_names_in_", [])
    spec = []
    for _, transformer, columns in step.transformers_:
        idx = _column_indices(columns, names, n_features)
        if (isinstance(transformer, str) and transformer == "drop") or len(idx) == 0:
            continue
        if _is_passthrough(transformer):
            spec += [("pass", int(i)) for i in idx]
        elif isinstance(transformer, OptimisedQuantiser) and transformer.encode == "ordinal":
            spec += levels(transformer, idx)
        else:
            return None
    return spec


def front_end(spec):
    """Functions of the raw row, one per automaton column, from a :func:`quantisation_spec`."""
    functions = []
    for entry in spec:
        if entry[0] == "pass":
            functions.append(lambda row, i=entry[1]: row[i])
        else:
            f = _level_function(entry[2], entry[3])
            functions.append(lambda row, i=entry[1], f=f: f(row[i]))
    return functions


class _QuantisedStep:
    """The lean per-row encoding of a quantised automaton (independent or joint outputs).

    Dictionaries replace the vectorised encoders: a row costs a few dictionary
    lookups, and for the joint model an unseen tuple one small numpy product.
    """

    def __init__(self, automaton):
        from ..automaton._emissions import JointEmission

        emission = automaton.behaviour_.emission
        self.joint = isinstance(emission, JointEmission)
        columns = emission.factorised if self.joint else emission
        self.code_maps = [{int(v): c for c, v in enumerate(values)}
                          for values in columns.codes.values]
        self.unseen_codes = [len(values) for values in columns.codes.values]
        self.outputs = [int(j) for j in automaton.output_columns_]
        self.inputs = [int(j) for j in automaton.input_columns_]
        self.radices = [int(r) for r in automaton.input_radices_]
        self.V = np.zeros(1, dtype=np.int64)
        if not self.joint:
            self.W = np.zeros((1, len(self.outputs)), dtype=np.int64)
            self.O = columns.tables
            return
        R = emission.n_symbols
        self.R = R
        codes = columns.codes.encode(emission.symbol_rows)
        self.symbol_of = {tuple(int(c) for c in row): s for s, row in enumerate(codes)}
        n_pairs = len(emission.pairs)
        self.pair_of = {(int(k) // R, int(k) % R): p for p, k in enumerate(emission.pairs)}
        self.no_pair = n_pairs
        self.W = np.zeros((1, 2), dtype=np.int64)
        n_states = emission.symbol_table.shape[1]
        self.O = np.vstack([emission.symbol_table, np.ones((1, n_states)),
                            np.zeros((1, n_states))])[None]
        with np.errstate(divide="ignore"):
            self.log_tables = np.log(columns.probabilities)
            self.log_mu = np.log(emission.mu)
        self.weight = emission.weight

    def encode(self, row):
        """Fill W and V from one row of values; returns the row's log scale."""
        v = 0
        for j, radix in zip(self.inputs, self.radices):
            value = row[j]
            if not (value == int(value) and 0 <= value < radix):
                raise ValueError(f"input column {j} has value {value!r}, outside the input "
                                 f"range [0, {radix}) known from training and transition_mask")
            v = v * radix + int(value)
        self.V[0] = v
        codes = []
        for k, j in enumerate(self.outputs):
            value = row[j]
            if value != value or value != int(value):
                raise ValueError(f"X must hold integer-coded symbols (quantise first); "
                                 f"column {j} has {value!r}")
            codes.append(self.code_maps[k].get(int(value), self.unseen_codes[k]))
        if not self.joint:
            self.W[0, :] = codes
            return 0.0
        symbol = self.symbol_of.get(tuple(codes))
        if symbol is not None:
            pair = self.pair_of.get((v, symbol))
            if pair is None:  # a seen tuple under an input it never met: E = P(w|z)^g, Td[v]
                self.W[0, 0], self.W[0, 1] = symbol, self.no_pair + v
            else:             # the pair's block holds the whole step matrix
                self.W[0, 0], self.W[0, 1] = self.R, pair
            return 0.0
        # a tuple never seen: the factorised back-off, (mu prod_j P(w_j | z))^g
        logp = self.log_mu.copy()
        for j, c in enumerate(codes):
            logp += self.log_tables[j, c]
        logp *= self.weight
        peak = logp.max()
        peak = peak if np.isfinite(peak) else 0.0
        self.O[0, self.R + 1] = np.exp(logp - peak)
        self.W[0, 0] = self.R + 1
        self.W[0, 1] = self.no_pair + v
        return float(peak)


class RecursiveObserver:
    """The recursive observer of Eq. 1-2, stepped one raw observation at a time.

    Gives exactly the rows of the model's ``predict_proba`` on the same
    sequence, recovery rows included.

    Parameters
    ----------
    model : StochasticAutomatonClassifier or Pipeline
        A fitted automaton, or a fitted pipeline whose last step is one
        (quantiser, column transformer or perception-free transformers
        before it).

    Attributes
    ----------
    belief : ndarray of shape (n_states,)
        P(z_k | everything seen up to k) after the last update (P(z_0) before any).
    prediction : ndarray of shape (n_states,)
        P(z_{k+1} | everything seen up to k): the prior of the next update.
    confidence : float
        The largest entry of ``belief``.
    state : object
        The most probable state (a class label).
    possible_states : ndarray of bool of shape (n_states,)
        States with non-zero probability (Sec. 3.2).
    log_likelihood : float
        log P(w_k | past) of the last update (-inf on a recovery step).
    last_mode : int
        Recovery mode of the last update (0 normal, 1 restarted, 2 ignored).
    n_steps : int
        Updates since the last reset.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> X = np.array([[0], [0], [1], [1], [0], [1]])
    >>> y = np.array([0, 0, 1, 1, 0, 1])
    >>> automaton = StochasticAutomatonClassifier().fit(X, y)
    >>> obs = automaton.observer()
    >>> online = np.vstack([obs.update(row) for row in X])
    >>> bool(np.allclose(online, automaton.predict_proba(X)))
    True

    From raw signals, through a fitted pipeline:

    >>> from sklearn.pipeline import make_pipeline
    >>> from skautomata import OptimisedQuantiser
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.inference import RecursiveObserver
    >>> Xr, yr = make_quantisation_demo(600, random_state=0)
    >>> pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier()).fit(Xr, yr)
    >>> obs = RecursiveObserver(pipe)
    >>> online = np.vstack([obs.update(row) for row in Xr[:50]])
    >>> bool(np.allclose(online, pipe.predict_proba(Xr[:50])))
    True
    """

    def __init__(self, model):
        from ..automaton import StochasticAutomatonClassifier

        automaton = model[-1] if isinstance(model, Pipeline) else model
        if not isinstance(automaton, StochasticAutomatonClassifier):
            raise TypeError("RecursiveObserver needs a fitted StochasticAutomatonClassifier or "
                            f"a pipeline ending in one, got {type(automaton).__name__}")
        check_is_fitted(automaton)
        self.model = model
        self.automaton = automaton
        self._model = automaton.behaviour_
        self._front = None
        self._transformers = None
        self.spec = None
        if isinstance(model, Pipeline) and len(model) > 1:
            self._transformers = model[:-1]
            self._n_raw = model.n_features_in_ if hasattr(model, "n_features_in_") else None
            self.spec = quantisation_spec(list(self._transformers), self._n_raw)
            if self.spec is not None:
                self._front = front_end(self.spec)
        n_states = len(automaton.classes_)
        self._lean = None if automaton._uses_estimator() else _QuantisedStep(automaton)
        self._kernels = {}
        self.n_states = n_states
        self._buffers = _forward_outputs(1, n_states, 1, True, False)
        self.reset()

    @classmethod
    def from_quantisation(cls, automaton, spec, n_raw):
        """An observer of ``automaton`` behind the quantisation described by ``spec``.

        ``spec`` is a :func:`quantisation_spec` (how each automaton column is
        computed from a raw row of ``n_raw`` values); used by
        :func:`~skautomata.inference.load_model`.
        """
        obs = cls(automaton)
        obs.spec = spec
        obs._n_raw = int(n_raw)
        obs._front = front_end(spec)
        obs._transformers = ()  # raw rows are expected; no scikit-learn transformer to call
        return obs

    # ---------------------------------------------------------------- state
    def _check_model(self):
        if self.automaton.behaviour_ is not self._model:
            raise RuntimeError("the automaton was refitted after this observer was made; "
                               "make a new one with RecursiveObserver(model) or "
                               "automaton.observer()")

    def reset(self):
        """Forget the past: the next update starts from the initial distribution."""
        self._check_model()
        self.prediction = self._model.initial.copy()
        self.belief = self.prediction.copy()
        self.log_likelihood = 0.0
        self.last_mode = 0
        self.n_steps = 0
        return self

    @property
    def confidence(self) -> float:
        return float(self.belief.max())

    @property
    def state(self):
        return self.automaton.classes_[int(np.argmax(self.belief))]

    @property
    def possible_states(self) -> np.ndarray:
        return self.belief > 0

    # --------------------------------------------------------------- update
    def _automaton_row(self, x, inputs):
        automaton = self.automaton
        if inputs is not None:
            if self._transformers is not None:
                raise ValueError("with a pipeline, pass the whole raw row as the model takes "
                                 "it (inputs included) and leave inputs=None")
            row = np.empty(automaton.n_features_in_)
            row[automaton.output_columns_] = np.asarray(x, dtype=float).ravel()
            row[automaton.input_columns_] = np.asarray(inputs, dtype=float).ravel()
            return row[None]
        if self._transformers is None:
            return np.asarray(x).reshape(1, -1) if self._lean is None else \
                [np.asarray(x, dtype=float).ravel()]
        raw = np.asarray(x, dtype=float).ravel()
        if self._front is not None:
            if raw.shape[0] != self._n_raw:
                raise ValueError(f"expected {self._n_raw} raw values, got {raw.shape[0]}")
            return [[f(raw) for f in self._front]]
        names = getattr(self._transformers, "feature_names_in_", None)
        if names is not None:  # fitted on a DataFrame: columns may be selected by name
            import pandas as pd

            raw = pd.DataFrame(raw[None], columns=names)
        else:
            raw = raw[None]
        return np.asarray(self._transformers.transform(raw), dtype=float)

    def update(self, x, inputs=None) -> np.ndarray:
        """Take one observation and return P(z_k | everything seen up to k).

        Parameters
        ----------
        x : array-like of shape (n_features,)
            One raw row as the model takes it: for a pipeline, the raw
            signals (and input columns) before its transformers; for a bare
            automaton, its integer-coded row — or, with ``inputs`` given,
            only its output columns.
        inputs : array-like, default=None
            Bare automaton only: the input column values, when ``x`` holds
            the outputs alone.

        Returns
        -------
        proba : ndarray of shape (n_states,)
        """
        self._check_model()
        row = self._automaton_row(x, inputs)
        model = self._model.kernel
        if self._lean is not None:
            if len(row[0]) != self.automaton.n_features_in_:
                raise ValueError(f"X has {len(row[0])} features, but the automaton is "
                                 f"expecting {self.automaton.n_features_in_}")
            log_scale = self._lean.encode(row[0])
            W, V, O = self._lean.W, self._lean.V, self._lean.O
        else:
            frame, V, _ = self.automaton._prepare(row, None, warn_unseen=False, row=True)
            W, O = frame.W, frame.O
            log_scale = 0.0 if frame.log_scale is None else float(frame.log_scale[0])
        key = (bool(model.has_sparse), O.shape[0])
        kernel = self._kernels.get(key)
        if kernel is None:
            _sizes(model, W, O)
            kernel = self._kernels[key] = _make_forward(key[0], True, False, self.n_states,
                                                        key[1])
        filtered, predicted, loglik, mode, final = self._buffers
        kernel(W, V, _ONE_STEP, O, model.T, model.Td, model.P0, self.prediction,
               *model.sparse, filtered, predicted, loglik, mode, final)
        self.prediction = final[0].copy()
        self.belief = filtered[0].copy()  # the kernel clips to 1; the buffer is reused
        self.log_likelihood = float(loglik[0]) + log_scale
        self.last_mode = int(mode[0])
        self.n_steps += 1
        return self.belief
