"""A fitted quantisation front end as plain per-column rules, for one raw row at a time.

A pipeline's quantiser (or a column transformer of quantisers and
passthrough columns) becomes one rule per automaton column: a level looked
up with ``bisect`` on the cut points, or a raw value passed through. No
scikit-learn call per row, and the rules are what a model file stores.
Window features first in the pipeline are stepped by their own stream
before the rules, which then read the window features' columns.
"""

from __future__ import annotations

from bisect import bisect_left
from dataclasses import dataclass

import numpy as np
from sklearn.compose import ColumnTransformer
from sklearn.preprocessing import FunctionTransformer

from ..preprocessing import WindowFeatures
from ..quantisation import OptimisedQuantiser


def chosen_model(model):
    """The model a fitted selector chose (its ``best_estimator_``), else ``model`` itself.

    A model selector (``SequenceModelSelector``, ``GridSearchCV``) is asked for
    the model it refitted on all rows, so the inference takes it without
    knowing the selector's class.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from skautomata.inference._front_end import chosen_model
    >>> chosen_model(SimpleNamespace(best_estimator_="the chosen one"))
    'the chosen one'
    >>> chosen_model("a model")
    'a model'
    """
    if hasattr(model, "steps") or hasattr(model, "behaviour_"):
        return model
    return getattr(model, "best_estimator_", model)


@dataclass(frozen=True)
class LevelColumn:
    """An automaton column that is the level of one raw column (an ordinal quantiser feature).

    Attributes
    ----------
    raw_column : int
    cuts : tuple of float
        Inner cut points: level = ``bisect_left(cuts, value)``.
    nan_level : int
        The level of NaN (the quantiser's last).
    """

    raw_column: int
    cuts: tuple
    nan_level: int

    def __call__(self, row) -> int:
        value = float(row[self.raw_column])
        return self.nan_level if value != value else bisect_left(self.cuts, value)


@dataclass(frozen=True)
class PassColumn:
    """An automaton column that is one raw column, passed through (an input, say)."""

    raw_column: int

    def __call__(self, row):
        return row[self.raw_column]


def _levels(quantiser, raw_columns):
    return [LevelColumn(int(i), tuple(float(c) for c in quantiser.bin_edges_[j][1:-1]),
                        int(quantiser.n_levels_[j])) for j, i in enumerate(raw_columns)]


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
    if isinstance(transformer, str):
        return transformer == "passthrough"
    # ColumnTransformer's fitted remainder="passthrough" is an identity FunctionTransformer
    return isinstance(transformer, FunctionTransformer) and transformer.func is None


def quantisation_rules(steps, n_features):
    """One rule per automaton column, from a pipeline's transformer steps; None if not expressible.

    Supported steps: one ordinal ``OptimisedQuantiser``, or one
    ``ColumnTransformer`` of ordinal quantisers and passthrough columns.

    Returns
    -------
    rules : list of LevelColumn or PassColumn, or None
    """
    if len(steps) != 1:
        return None
    step = steps[0]
    if isinstance(step, OptimisedQuantiser) and step.encode == "ordinal":
        return _levels(step, range(step.n_features_in_))
    if not isinstance(step, ColumnTransformer):
        return None
    names = getattr(step, "feature_names_in_", [])
    rules = []
    for _, transformer, columns in step.transformers_:
        idx = _column_indices(columns, names, n_features)
        if (isinstance(transformer, str) and transformer == "drop") or len(idx) == 0:
            continue
        if _is_passthrough(transformer):
            rules += [PassColumn(int(i)) for i in idx]
        elif isinstance(transformer, OptimisedQuantiser) and transformer.encode == "ordinal":
            rules += _levels(transformer, idx)
        else:
            return None
    return rules


def front_end(steps, n_features):
    """A pipeline's transformer steps as (window features or None, rules or None).

    Window features first in ``steps`` are kept as they are (a stream of
    them gives each row's features); the steps after them must then be
    expressible as rules (:func:`quantisation_rules`) over the window
    features' columns, or be absent (every window feature passed through).
    The rules are None when the steps are not expressible.

    Returns
    -------
    window : WindowFeatures or None
    rules : list of LevelColumn or PassColumn, or None
    """
    steps = list(steps)
    if not steps or not isinstance(steps[0], WindowFeatures):
        return None, quantisation_rules(steps, n_features)
    window, rest = steps[0], steps[1:]
    n_out = len(window.get_feature_names_out())
    if not rest:
        return window, [PassColumn(j) for j in range(n_out)]
    return window, quantisation_rules(rest, n_out)
