"""Online use of a fitted automaton or pipeline: one raw observation at a time, as on the robot.

:class:`RecursiveObserver` holds the belief between calls, so an update costs
one compiled step whatever the history length. Given a whole fitted
pipeline (quantiser or column transformer + automaton), it applies the
fitted transformers itself: a quantiser's levels are looked up with
``bisect`` on the cut points (no scikit-learn call per row); window
features over the recent past (:class:`~skautomata.preprocessing.WindowFeatures`,
first in the pipeline) are stepped by their stream, in ring buffers that
restart with :meth:`RecursiveObserver.reset`; any other transformer is
called through its ``transform`` on the single row. The
output model's own online encoder turns the row into the step's kernel
inputs.
"""

from __future__ import annotations

import math

import numpy as np
from sklearn.pipeline import Pipeline
from sklearn.utils.validation import check_is_fitted

from .._core import OneStepFilter, RecoveryMode
from ..automaton import StochasticAutomatonClassifier
from ._front_end import PassColumn, chosen_model, front_end


class RecursiveObserver:
    """The recursive observer of Eq. 1-2, stepped one raw observation at a time.

    Gives exactly the rows of the model's ``predict_proba`` on the same
    sequence, recovery rows included, and refuses, with the same exception
    type, a row that ``predict_proba`` refuses (a classifier whose posteriors
    for the row are not finite, too). A pandas row (Series) of a model
    fitted on a DataFrame is read by column name, in any order. A bad value
    (NaN or infinite where the column cannot take it, an input outside its
    range, a row or ``inputs`` of the wrong length) is a ValueError naming
    the column.

    A frame classifier that is a ``HistGradientBoostingClassifier`` or a
    logistic linear model is evaluated in a compiled kernel from its arrays
    (the same posteriors as its ``predict_proba``, to rounding), other
    estimators through their ``predict_proba`` on the row.

    **Threads.** An observer holds one belief and its own work buffers, and
    :meth:`update` changes them: use one observer per thread (per robot,
    per stream), never one observer from two threads at once. Observers of
    the same fitted model may run in different threads: what they share —
    the fitted model, its tables and compiled kernels — is only read by
    :meth:`update`, as long as nobody refits or re-weights the model
    meanwhile (a refit makes every observer of it refuse to update).

    Parameters
    ----------
    model : StochasticAutomatonClassifier, Pipeline or fitted model selector
        A fitted automaton, or a fitted pipeline whose last step is one
        (quantiser, column transformer or perception-free transformers
        before it); a fitted ``SequenceModelSelector`` (or search) gives
        the model it chose, its ``best_estimator_``.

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
    last_mode : RecoveryMode
        What the last update did (``NORMAL``, ``RESTARTED`` or ``IGNORED``).
    n_steps : int
        Updates since the last reset.
    last_row : ndarray of shape (n_automaton_columns,) or None
        The automaton's row of the last update (its levels and inputs, after
        the pipeline's transformers), for a batch analysis of what was
        replayed (:meth:`~skautomata.automaton.StochasticAutomatonClassifier.explain`).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> X = np.array([[0], [0], [1], [1], [0], [1]])
    >>> y = np.array([0, 0, 1, 1, 0, 1])
    >>> from skautomata.inference import RecursiveObserver
    >>> automaton = StochasticAutomatonClassifier().fit(X, y)
    >>> obs = RecursiveObserver(automaton)
    >>> online = np.vstack([obs.update(row) for row in X])
    >>> bool(np.allclose(online, automaton.predict_proba(X)))
    True

    From raw signals, through a fitted pipeline:

    >>> from sklearn.pipeline import make_pipeline
    >>> from skautomata import OptimisedQuantiser
    >>> from skautomata.datasets import make_quantisation_demo
    >>> Xr, yr = make_quantisation_demo(600, random_state=0)
    >>> pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier()).fit(Xr, yr)
    >>> obs = RecursiveObserver(pipe)
    >>> online = np.vstack([obs.update(row) for row in Xr[:50]])
    >>> bool(np.allclose(online, pipe.predict_proba(Xr[:50])))
    True
    """

    def __init__(self, model):
        model = chosen_model(model)
        automaton = model[-1] if isinstance(model, Pipeline) else model
        if not isinstance(automaton, StochasticAutomatonClassifier):
            raise TypeError("RecursiveObserver needs a fitted StochasticAutomatonClassifier or "
                            f"a pipeline ending in one, got {type(automaton).__name__}")
        check_is_fitted(automaton)
        self.model = model
        self.automaton = automaton
        self._model = automaton.behaviour_
        self._rules = None
        self._transformers = None
        self.rules = None
        self._stream, self._after_stream = None, None
        if isinstance(model, Pipeline) and len(model) > 1:
            self._transformers = model[:-1]
            self._n_raw = model.n_features_in_ if hasattr(model, "n_features_in_") else None
            window, self.rules = front_end(list(self._transformers), self._n_raw)
            if window is not None:
                # features over the recent past (window features): stepped by their own
                # stream, one raw row at a time, never transformed as a sequence of one row
                self._stream = window.stream()
                if self.rules is None:
                    self._after_stream = model[1:-1]
        names = getattr(model, "feature_names_in_", None)
        self._feature_names = None if names is None else [str(n) for n in names]
        self.n_states = len(automaton.classes_)
        self._encoder = self._model.online_encoder()
        self._step = OneStepFilter(self._model.kernel)
        self._V = np.zeros(1, dtype=np.int64)
        self._passes_all = _passes_all(self.rules)
        self.reset()

    @classmethod
    def from_quantisation(cls, automaton, rules, n_raw, feature_names=None, window=None):
        """An observer of ``automaton`` behind the quantisation described by ``rules``.

        ``rules`` (one :class:`LevelColumn` or :class:`PassColumn` per
        automaton column) say how each automaton column is computed from a
        raw row of ``n_raw`` values (named ``feature_names``, if given: a
        pandas row is then read by name), or, with ``window`` (fitted
        :class:`~skautomata.preprocessing.WindowFeatures` on those raw
        columns), from the row's window features; used by
        :func:`~skautomata.inference.load_model`.
        """
        obs = cls(automaton)
        obs.rules = list(rules)
        obs._n_raw = int(n_raw)
        obs._transformers = ()  # raw rows are expected; no scikit-learn transformer to call
        obs._feature_names = None if feature_names is None else [str(n) for n in feature_names]
        obs._stream = None if window is None else window.stream()
        obs._after_stream = None
        obs._passes_all = _passes_all(obs.rules)
        return obs.reset()

    # ---------------------------------------------------------------- state
    def _check_model(self):
        if self.automaton.behaviour_ is not self._model:
            raise RuntimeError("the automaton was refitted after this observer was made; "
                               "make a new one with RecursiveObserver(model)")

    def reset(self):
        """Forget the past: the next update starts from the initial distribution."""
        self._check_model()
        self.prediction = self._model.initial.copy()
        self.belief = self.prediction.copy()
        if self.__dict__.get("_stream") is not None:
            self._stream.reset()
        self.log_likelihood = 0.0
        self.last_mode = RecoveryMode.NORMAL
        self.last_row = None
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
    def _in_fitted_order(self, x):
        """A pandas row (Series) in the column order the model was fitted with."""
        if self._feature_names is None or not hasattr(x, "iloc"):
            return x
        index = [str(n) for n in x.index]
        if index == self._feature_names:
            return x
        missing = [n for n in self._feature_names if n not in index]
        if missing:
            raise ValueError(f"the row lacks the model's columns {missing} (it has {index})")
        return x.set_axis(index)[self._feature_names]

    def _numbers(self, x) -> np.ndarray:
        """The raw row as floats; a value that is not a number is a ValueError naming its
        column."""
        try:
            return np.asarray(x, dtype=float).ravel()
        except (TypeError, ValueError):
            values = list(x.values) if hasattr(x, "values") else list(x)
            for j, value in enumerate(values):
                problem = _value_problem(value, integer=False)
                if problem is not None and "not a number" in problem:
                    names = self._feature_names
                    name = repr(names[j]) if names is not None and j < len(names) else str(j)
                    raise ValueError(f"raw column {name} {problem}") from None
            raise

    def _automaton_row(self, x, inputs):
        """The automaton's row (a 1-d sequence of its columns' values) for one observation."""
        automaton = self.automaton
        x = self._in_fitted_order(x)
        if inputs is not None:
            if self._transformers is not None:
                raise ValueError("with a pipeline, pass the whole raw row as the model takes "
                                 "it (inputs included) and leave inputs=None")
            outputs = np.asarray(x, dtype=float).ravel()
            inputs = np.asarray(inputs, dtype=float).ravel()
            for what, values, columns in (("x", outputs, automaton.output_columns_),
                                          ("inputs", inputs, automaton.input_columns_)):
                if values.shape[0] != columns.size:
                    names = [self._column_name(int(c)) for c in columns]
                    raise ValueError(f"{what} has {values.shape[0]} values, expected "
                                     f"{columns.size}: the {'output' if what == 'x' else 'input'}"
                                     f" columns {names}")
            row = np.empty(automaton.n_features_in_)
            row[automaton.output_columns_] = outputs
            row[automaton.input_columns_] = inputs
            return row
        raw = self._numbers(x)
        if self._transformers is None:
            return raw
        if self._n_raw is not None and raw.shape[0] != self._n_raw:
            raise ValueError(f"expected {self._n_raw} raw values, got {raw.shape[0]}")
        if self._stream is not None:
            raw = self._stream.update(raw)
            if self.rules is None:
                return np.asarray(self._after_stream.transform(raw[None]), dtype=float)[0]
        if self.rules is not None:
            if self._stream is not None and self._passes_all:
                return raw
            return [rule(raw) for rule in self.rules]
        names = getattr(self._transformers, "feature_names_in_", None)
        if names is not None:  # fitted on a DataFrame: columns may be selected by name
            import pandas as pd

            frame = pd.DataFrame(raw[None], columns=names)
        else:
            frame = raw[None]
        try:
            return np.asarray(self._transformers.transform(frame), dtype=float)[0]
        except ValueError as exc:
            bad = np.flatnonzero(~np.isfinite(raw))
            if bad.size == 0:
                raise
            j = int(bad[0])
            name = repr(str(names[j])) if names is not None else str(j)
            raise ValueError(f"raw column {name} is {'NaN' if np.isnan(raw[j]) else 'infinite'}"
                             f", which the pipeline's transformers refuse ({exc})") from exc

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
        try:
            outputs, v = self.automaton.encode_row(row)
            W, O, log_scale = self._encoder.encode(outputs, v)
        except (ValueError, OverflowError, TypeError) as exc:
            raise self._explain(row, exc) from exc
        self._V[0] = v
        self.belief, self.prediction, loglik, self.last_mode = self._step.step(
            W, self._V, O, self.prediction)
        self.log_likelihood = loglik + log_scale
        self.last_row = row
        self.n_steps += 1
        return self.belief

    # ---------------------------------------------------------- bad values
    def _column_name(self, k: int) -> str:
        """The automaton column ``k`` as the user knows it: its raw feature's name."""
        raw = k
        if self.rules is not None:
            raw = self.rules[k].raw_column
            if self._stream is not None:  # a column of the window features
                return repr(str(self._stream.get_feature_names_out()[raw]))
        elif self._transformers:
            try:
                return repr(str(self._transformers.get_feature_names_out()[k]))
            except (AttributeError, ValueError, IndexError, TypeError):
                return str(k)
        names = self._feature_names if self._transformers is not None else \
            getattr(self.automaton, "feature_names_in_", None)
        if names is not None and 0 <= raw < len(names):
            return repr(str(names[raw]))
        return str(raw)

    def _explain(self, row, exc):
        """A ValueError naming the column and what is wrong with it, else ``exc`` itself."""
        automaton = self.automaton
        try:
            if len(row) != automaton.n_features_in_:
                return exc
        except TypeError:
            return exc
        for column, radix in zip(automaton.input_columns_.tolist(),
                                 automaton.input_radices_.tolist()):
            problem = _value_problem(row[column], integer=True)
            if problem is None and not 0 <= float(row[column]) < radix:
                problem = f"is {float(row[column]):g}, outside the range"
            if problem is not None:
                return ValueError(f"input column {self._column_name(column)} {problem}: an input "
                                  f"is an integer in [0, {radix}) (the range known from training "
                                  "and transition_mask)")
        output_model = self._model.output_model
        for column in automaton.output_columns_.tolist():
            value = row[column]
            problem = _value_problem(value, integer=output_model.takes_levels)
            if problem is None:
                continue
            name = self._column_name(column)
            if output_model.takes_levels:
                return ValueError(f"output column {name} {problem}: the output model takes "
                                  "integer levels (quantise first)")
            if problem == "is NaN" and not output_model.allows_nan() or \
                    problem == "is infinite" and "finit" in str(exc) or "number" in problem:
                return ValueError(f"output column {name} {problem}, which the output model "
                                  f"({_estimator_name(output_model)}) does not take")
        return exc


def _passes_all(rules) -> bool:
    """Whether the rules pass every column through, in order (the row is the automaton's)."""
    return rules is not None and rules == [PassColumn(j) for j in range(len(rules))]


def _value_problem(value, integer: bool):
    """What is wrong with one value of a row ("is NaN", ...), or None."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return f"is {value!r}, not a number"
    if number != number:
        return "is NaN"
    if math.isinf(number):
        return "is infinite"
    if integer and number != int(number):
        return f"is {number:g}, not an integer"
    return None


def _estimator_name(output_model) -> str:
    estimator = getattr(output_model, "estimator", None)
    return type(output_model).__name__ if estimator is None else type(estimator).__name__
