"""What the harness knows about a compared method, as typed fields."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Literal

#: How a method treats NaN in the signals: an imputer with missing indicators in
#: front of it, NaN as a quantisation level of its own, read natively, a
#: missing-indicator feature in place of the value, or whatever the (user's)
#: estimator does.
NanHandling = Literal["imputed", "own level", "native", "indicator", "estimator"]


@dataclass(frozen=True)
class MethodInfo:
    """The description of a method that a report needs (no estimator).

    Stored in :attr:`BenchmarkResult.methods` and in ``results.json``.

    Attributes
    ----------
    name : str
        Key in results and figures.
    description : str
        One line for the report.
    sequence : bool
        Gets ``sequence_ids`` in ``fit`` and in prediction.
    uses_input : bool
        Reads the discrete input column (appended as the last column).
    over_time : bool
        Its prediction of a test row uses the rows before it in the test
        sequence (a causal filter); ``False``: each row on its own.
    pair_of : str or None
        The method this one is the other side of in a per-frame / over-time
        pair: the same model with (``over_time=True``) or without temporal
        context.
    nan_handling : {"imputed", "own level", "native", "indicator", "estimator"}
        How NaN in the signals is read.
    input_drives_transitions : bool
        The input column drives the automaton's transitions instead of being
        one more feature.
    reference : bool
        The method the significance tests compare the others with.
    offline : bool
        Its prediction of a test row uses the whole test sequence, the rows
        after it too (a smoother, a CRF's marginals): the report puts it
        beside the other offline methods, never among the causal ones.
    choice_attribute : str or None
        A fitted attribute naming what the method chose inside the training
        fold (``"best_name_"`` of a model selector): recorded per fold in the
        ``chosen`` column of the results.
    window_of : str or None
        The method this one is fed window features of (``hgb`` for
        ``hgb_windows``): the same model on the same columns plus their
        causal statistics over the last rows of the sequence.

    Examples
    --------
    >>> from skautomata.benchmark import MethodInfo
    >>> MethodInfo("hgb_over_time", over_time=True, pair_of="hgb").pair_of
    'hgb'
    """

    name: str
    description: str = ""
    sequence: bool = False
    uses_input: bool = False
    over_time: bool = False
    pair_of: str | None = None
    nan_handling: NanHandling = "estimator"
    input_drives_transitions: bool = False
    reference: bool = False
    offline: bool = False
    choice_attribute: str | None = None
    window_of: str | None = None

    @classmethod
    def from_dict(cls, doc) -> MethodInfo:
        """Read back :func:`dataclasses.asdict` of an info (unknown keys ignored).

        Parameters
        ----------
        doc : dict or str
            The fields, or a description alone.

        Returns
        -------
        info : MethodInfo
        """
        if isinstance(doc, str):
            return cls(name="", description=doc)
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in doc.items() if k in names})


@dataclass
class Method:
    """A compared method: an unfitted estimator and what the harness must know of it.

    Attributes
    ----------
    name : str
        Key in results and figures.
    estimator : estimator
        Unfitted scikit-learn estimator (cloned for every fold).
    sequence : bool, default=False
        Gets ``sequence_ids`` in ``fit``, ``predict`` and ``predict_proba``.
    uses_input : bool, default=False
        Reads the discrete input column (appended as the last column).
    description : str, default=""
        One line for the report.
    over_time, pair_of, nan_handling, input_drives_transitions, reference
        As in :class:`MethodInfo`.
    offline, choice_attribute, window_of
        As in :class:`MethodInfo`.
    cost_rank : int, default=3
        Rough order of a fold's length, 0 the longest: the longest folds are
        started first so that no worker waits alone for one at the end.
    jit : bool, default=True
        Something is compiled on first use: the method is fitted once on a few
        rows before it is timed.
    build : callable or None, default=None
        ``build(n_signals) -> estimator`` for estimators whose columns depend
        on the number of signals (the scaling study widens the table).

    Examples
    --------
    >>> from sklearn.tree import DecisionTreeClassifier
    >>> from skautomata.benchmark import Method
    >>> m = Method("tree", DecisionTreeClassifier(max_depth=3), description="a shallow tree")
    >>> m.sequence, m.info().over_time
    (False, False)
    """

    name: str
    estimator: object
    sequence: bool = False
    uses_input: bool = False
    description: str = ""
    over_time: bool = False
    pair_of: str | None = None
    nan_handling: NanHandling = "estimator"
    input_drives_transitions: bool = False
    reference: bool = False
    offline: bool = False
    choice_attribute: str | None = None
    window_of: str | None = None
    cost_rank: int = 3
    jit: bool = True
    build: Callable[[int], object] | None = None

    def info(self) -> MethodInfo:
        """The fields a report needs.

        Returns
        -------
        info : MethodInfo
        """
        names = [f.name for f in dataclasses.fields(MethodInfo)]
        return MethodInfo(**{k: getattr(self, k) for k in names})


def temporal_pairs(methods: Iterable[Method | MethodInfo]) -> list[tuple[str, str, str]]:
    """Pairs (per-frame method, over-time method) among ``methods``.

    Parameters
    ----------
    methods : iterable of Method or MethodInfo
        The methods of a run.

    Returns
    -------
    pairs : list of (str, str, str)
        ``(base, per_frame, over_time)`` for every method whose ``pair_of``
        is present too; ``base`` is the method it is paired with, and the
        pairs follow the order of the bases.

    Examples
    --------
    >>> from skautomata.benchmark import make_methods, temporal_pairs
    >>> methods = make_methods(["automaton", "automaton_per_frame", "hgb", "hgb_over_time",
    ...                         "ghmm"])
    >>> temporal_pairs(methods)
    [('automaton', 'automaton_per_frame', 'automaton'), ('hgb', 'hgb', 'hgb_over_time')]
    """
    methods = list(methods)
    order = {m.name: k for k, m in enumerate(methods)}
    out = []
    for m in methods:
        if m.pair_of is None or m.pair_of not in order:
            continue
        out.append((m.pair_of, m.pair_of, m.name) if m.over_time else
                   (m.pair_of, m.name, m.pair_of))
    return sorted(out, key=lambda t: order[t[0]])
