"""What :meth:`StochasticAutomatonClassifier.explain` returns: the terms, and a reading in words."""

from __future__ import annotations

from dataclasses import dataclass, field
from numbers import Integral
from typing import Optional

import numpy as np

from .._core import summarise

# contributions below this many nats are left out of a reading
_NEGLIGIBLE = 0.005


class _OnFirstAccess:
    """A field whose value may also be given as a function of no arguments: called when the
    field is first read, and its result kept. ``default``: the field's default, or none."""

    _NONE = object()

    def __init__(self, default=_NONE):
        self._default = default

    def __set_name__(self, owner, name):
        self._name = f"_{name}_value"

    def __get__(self, obj, objtype=None):
        if obj is None:
            if self._default is self._NONE:
                raise AttributeError(self._name)     # a field without a default
            return self._default
        value = obj.__dict__[self._name]
        if callable(value):
            value = obj.__dict__[self._name] = value()
        return value

    def __set__(self, obj, value):
        obj.__dict__[self._name] = value

    def given(self, obj):
        """Whether the field holds a value or a function (not None), without calling it."""
        return obj.__dict__[self._name] is not None


@dataclass
class Explanation:
    """The exact decomposition of the observer's causal log-posterior, step by step.

    For every row k and state z' (rows in the order of X)::

        log P(z'_k | past) = terms[k, 0, z'] + sum_i terms[k, i, z'] - normaliser[k]

    ``terms[:, 0]`` is the predicted term (``term_names[0]``, the
    transitions): ``log sum_z b_{k-1}(z) T[v_{k-1}, z, z']``, ``log P(z_0)``
    at a sequence start or a restart. The other terms are the output's:
    one ``g log P(w_j | z')`` per output column for a per-signal output model
    (:class:`~skautomata.automaton.PerSignalOutputModel`, e.g. the
    independent model), else one term ``outputs``: ``g log P(w_k | z')`` for
    a model whose likelihood does not depend on the next state (classifier,
    density, your own); for the joint model ``log sum_z'' L_k(z', z'')`` (the
    likelihood of w_k from z' at step k's input) plus ``context``. The
    output weight g (``output_weight``) multiplies every output term:
    divide by it for the untempered log-likelihood.

    Attributes
    ----------
    classes : ndarray of shape (n_states,)
    proba : ndarray of shape (n_samples, n_states)
        The filter's belief, equal to ``predict_proba``.
    terms : ndarray of shape (n_samples, n_terms, n_states)
    term_names : list of str
        ``"transitions"``, then the output columns' names (per-signal) or
        ``"outputs"``.
    normaliser : ndarray of shape (n_samples,)
        log sum over z' of exp(sum of the terms).
    context : ndarray of shape (n_samples, n_states)
        The part of the output term that is the previous output's say about
        the transition into z' (joint model: the log-ratio of the filter's
        prediction through the previous step matrix to the predicted term);
        zero for the other models.
    signal_names : list of str
        The output columns' names (``feature_names_in_``, else ``x<j>``).
    signal_values : ndarray of shape (n_samples, n_outputs)
        The output columns' values (levels for a quantised model).
    signal_likelihood : ndarray of shape (n_samples, n_outputs, n_states) or None
        Per-signal models: P(w_j | z) at output weight 1. Like ``without``,
        it may be given as a function of no arguments, called when first
        read (``explain`` passes one: the array is as large as the terms).
    output_weight : float
        The output weight g in use.
    mode : ndarray of int8, shape (n_samples,)
        The :class:`~skautomata.automaton.RecoveryMode` of each row.
    previous : ndarray of int, shape (n_samples,)
        The row before each row in its sequence, -1 at a sequence start.
    without : ndarray of shape (n_samples, n_outputs, n_states) or None
        Per-signal models: the filtered belief with each signal left out
        (the same recursion with that column's term dropped). It may be
        given as a function of no arguments that returns it: it is then
        called when ``without`` is first read (``explain`` passes one, so
        that the left-out filters run only for a caller who reads them).
    impossible_signals : ndarray of bool, shape (n_samples, n_outputs) or None
        Per-signal models, at recovery rows: the columns whose likelihood is
        zero in every predicted state (restarts) or every state (ignored
        rows); where no single column is zero everywhere, the column of
        least likelihood there.
    backed_off : ndarray of bool, shape (n_samples,) or None
        Joint model: the rows whose tuple was never seen in training (their
        probability is the back-off's).
    levels : bool
        Whether the signal values are quantisation levels.
    times : ndarray of shape (n_samples,) or None
        Seconds, when given to ``explain``.
    sequence_ids : ndarray of shape (n_samples,) or None
    leader, runner_up : ndarray of int, shape (n_samples,)
        The leading state (the arg-max of ``proba``) and the second, per row.
    margin : ndarray of shape (n_samples,)
        Log-posterior of the leader minus that of the runner-up, in nats.
    contributions : ndarray of shape (n_samples, n_terms)
        Each term at the leader minus at the runner-up: they add up to the
        margin (the normaliser cancels).
    decisive : ndarray of int, shape (n_samples,)
        Index into ``term_names`` of the term of largest contribution (in size).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> X = np.array([[0, 1], [0, 1], [0, 1], [1, 0], [1, 0], [1, 0]])
    >>> clf = StochasticAutomatonClassifier(output_model="independent", output_weight=1.0)
    >>> ex = clf.fit(X, ["road", "road", "road", "tree", "tree", "tree"]).explain(X)
    >>> ex.changes().tolist()
    [3]
    >>> print(ex.describe(3))    # doctest: +NORMALIZE_WHITESPACE
    at step 3 the belief moved from road (0.97) to tree (0.89), 2.13 nats over road:
    x0 level 1 (P(level | tree) 0.67 against 0.17 on road) +1.39,
    x1 level 0 (P(level | tree) 0.67 against 0.17 on road) +1.39, transitions -0.65
    """

    classes: np.ndarray
    proba: np.ndarray
    terms: np.ndarray
    term_names: list
    normaliser: np.ndarray
    context: np.ndarray
    signal_names: list
    signal_values: np.ndarray
    signal_likelihood: Optional[np.ndarray] = _OnFirstAccess()
    output_weight: float
    mode: np.ndarray
    previous: np.ndarray
    without: Optional[np.ndarray] = _OnFirstAccess(None)
    impossible_signals: Optional[np.ndarray] = None
    backed_off: Optional[np.ndarray] = None
    levels: bool = True
    times: Optional[np.ndarray] = None
    sequence_ids: Optional[np.ndarray] = None

    def __post_init__(self):
        (self.leader, self.runner_up, self.contributions, self.margin,
         self.decisive) = summarise(self.proba, self.terms)

    # derived from the fields above in __post_init__
    leader: np.ndarray = field(init=False, repr=False)
    runner_up: np.ndarray = field(init=False, repr=False)
    contributions: np.ndarray = field(init=False, repr=False)
    margin: np.ndarray = field(init=False, repr=False)
    decisive: np.ndarray = field(init=False, repr=False)

    def __getstate__(self):
        # a pending field is a function, which does not pickle: run it first
        self.signal_likelihood, self.without
        return self.__dict__

    def __repr__(self):
        return (f"Explanation(n_samples={len(self.proba)}, classes={self.classes.tolist()}, "
                f"term_names={self.term_names}, output_weight={self.output_weight:g})")

    @property
    def log_posterior(self) -> np.ndarray:
        """The sum of the terms less the normaliser: log P(z'_k | past), (n_samples, n_states)."""
        return self.terms.sum(axis=1) - self.normaliser[:, None]

    @property
    def per_signal(self) -> bool:
        """Whether the output term splits by signal."""
        return vars(type(self))["signal_likelihood"].given(self)

    @property
    def signal_terms(self) -> Optional[np.ndarray]:
        """Per-signal models: the output terms, (n_samples, n_outputs, n_states)."""
        return self.terms[:, 1:] if self.per_signal else None

    @property
    def state(self) -> np.ndarray:
        """The leading state per row (``predict``)."""
        return self.classes[self.leader]

    def changes(self) -> np.ndarray:
        """The rows where the leading state differs from the row before in the sequence."""
        inside = self.previous >= 0
        changed = np.zeros(len(self.leader), dtype=bool)
        changed[inside] = self.leader[inside] != self.leader[self.previous[inside]]
        return np.flatnonzero(changed)

    def recoveries(self) -> np.ndarray:
        """The rows where the observer recovered from an impossible observation."""
        return np.flatnonzero(self.mode > 0)

    # ------------------------------------------------------------- in words
    def describe(self, step, stop=None) -> str:
        """A short reading of one step, or of the rows ``step`` to ``stop`` (exclusive).

        Parameters
        ----------
        step : int
            A row (negative counts from the end).
        stop : int, default=None
            With it: a summary of the rows ``step:stop`` and one line per
            change of the leading state and per recovery among them.

        Returns
        -------
        text : str
        """
        if stop is not None:
            return self._describe_range(step, stop)
        k = self._row(step, "step")
        return self._headline(k) + self._evidence(k)

    def describe_changes(self) -> list:
        """:meth:`describe` of every change of the leading state and every recovery."""
        rows = np.union1d(self.changes(), self.recoveries())
        return [self.describe(int(k)) for k in rows]

    def _row(self, value, name):
        n = len(self.proba)
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, Integral):
            raise TypeError(f"{name} must be an integer row, got {value!r}")
        value = int(value)
        if not -n <= value < n:
            raise ValueError(f"{name} {value} is outside the {n} rows")
        return value % n

    def _when(self, k):
        return f"step {k}" if self.times is None else f"{self.times[k]:.4g} s"

    def _state(self, z):
        return str(self.classes[z])

    def _value(self, k, j):
        value = self.signal_values[k, j]
        if self.levels:
            return f"level {int(value)}"
        return f"{value:.3g}"

    def _what(self, k):
        """The observation of row k, named."""
        if self.impossible_signals is not None and self.impossible_signals[k].any():
            cols = np.flatnonzero(self.impossible_signals[k])
        else:
            cols = np.arange(len(self.signal_names))
        return ", ".join(f"{self.signal_names[j]} {self._value(k, j)}" for j in cols)

    def _headline(self, k):
        when, lead, p = self._when(k), self.leader[k], self.proba[k]
        mode, before = int(self.mode[k]), self.previous[k]
        if mode == 2:
            return (f"at {when} the observation was ignored: no state could produce "
                    f"{self._what(k)}; the belief follows the transitions to "
                    f"{self._state(lead)} ({p[lead]:.2f})")
        if mode == 1:
            head = (f"at {when} the observer restarted from the initial distribution: no "
                    f"predicted state could produce {self._what(k)}; the belief is "
                    f"{self._state(lead)} ({p[lead]:.2f})")
        elif before < 0:
            head = f"at {when} (a sequence starts) the belief is {self._state(lead)} " \
                   f"({p[lead]:.2f})"
        elif self.leader[before] != lead:
            old = self.leader[before]
            head = (f"at {when} the belief moved from {self._state(old)} "
                    f"({self.proba[before, old]:.2f}) to {self._state(lead)} ({p[lead]:.2f})")
        else:
            head = f"at {when} the belief stays on {self._state(lead)} ({p[lead]:.2f})"
        if self.runner_up[k] == lead:
            return head
        return head + f", {self.margin[k]:.2f} nats over {self._state(self.runner_up[k])}"

    def _evidence(self, k, top=4):
        if int(self.mode[k]) == 2 or self.runner_up[k] == self.leader[k]:
            return ""
        c = self.contributions[k]
        size = np.where(np.isnan(c), -1.0, np.abs(c))
        order = [i for i in np.argsort(-size, kind="stable")[:top]
                 if size[i] >= _NEGLIGIBLE or i == self.decisive[k]]
        lead, run = self.leader[k], self.runner_up[k]
        items = []
        for i in order:
            name = self.term_names[i]
            if i == 0 or not self.per_signal:
                text = name
                if i > 0:
                    text += f" ({self._what(k)}"
                    if self.backed_off is not None and self.backed_off[k]:
                        text += ", never seen in training: the back-off's probability"
                    text += ")"
            else:
                j, kind = i - 1, "level" if self.levels else "value"
                like = self.signal_likelihood[k, j]
                text = (f"{name} {self._value(k, j)} (P({kind} | {self._state(lead)}) "
                        f"{like[lead]:.2f} against {like[run]:.2f} on {self._state(run)})")
            items.append(f"{text} {c[i]:+.2f}")
        tail = ""
        if self.output_weight != 1.0:
            tail = (f" (output terms at output weight {self.output_weight:.3g}: divide by it "
                    "for the untempered log-likelihood)")
        return ": " + ", ".join(items) + tail

    def _describe_range(self, start, stop):
        n = len(self.proba)
        start = self._row(start, "start")
        if isinstance(stop, (bool, np.bool_)) or not isinstance(stop, Integral):
            raise TypeError(f"stop must be an integer row, got {stop!r}")
        stop = n + int(stop) if int(stop) < 0 else min(int(stop), n)
        if stop <= start:
            raise ValueError(f"stop ({stop}) must come after start ({start})")
        rows = np.arange(start, stop)
        counts = np.bincount(self.leader[rows], minlength=len(self.classes))
        share = ", ".join(f"{self._state(z)} {counts[z]} rows" for z in np.flatnonzero(counts))
        events = np.union1d(self.changes(), self.recoveries())
        events = events[(events >= start) & (events < stop)]
        n_changes = int(np.isin(events, self.changes()).sum())
        n_recoveries = int((self.mode[rows] > 0).sum())
        lines = [f"from {self._when(start)} to {self._when(stop - 1)}: leading {share}; "
                 f"{n_changes} change(s) of the leading state, {n_recoveries} recovery step(s)"]
        lines += [self.describe(int(k)) for k in events]
        return "\n".join(lines)
