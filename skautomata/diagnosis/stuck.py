"""Stuck signals: a raw value repeated exactly for longer than healthy data ever do.

The automaton's outputs are conditionally independent over time given the
state, so a sensor that freezes on a plausible reading stays *consistent*
with the automaton until the zone changes under it (see
:class:`~skautomata.diagnosis.ConsistencyMonitor`). Noisy continuous signals,
though, almost never repeat a value exactly: :class:`StuckSignalMonitor`
learns, per signal, the longest run of identical values in healthy data and
flags a signal whose current run is longer.
"""

from __future__ import annotations

from numbers import Integral

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils import Bunch
from sklearn.utils.validation import check_is_fitted

from .._atomic import keeps_previous_fit
from .._sklearn_compat import Interval
from ._model import in_row_order, rising_edges, sequence_rows
from ._validation import check_n_columns, check_sequence_ids


def repeat_runs(X, sequence_ids=None):
    """Per row and column, how many rows in a row (this one included) hold exactly this value.

    NaN repeats NaN. Runs restart at each new sequence and follow a sequence's own rows
    (which need not be contiguous).

    Parameters
    ----------
    X : array-like of shape (n_samples,) or (n_samples, n_features)
        Numeric values, rows in time order.
    sequence_ids : array-like of shape (n_samples,), default=None
        One id per row of X.

    Returns
    -------
    runs : ndarray of int of shape (n_samples, n_features)

    Raises
    ------
    ValueError
        If X is not numeric and 1-D or 2-D, or ``sequence_ids`` does not have
        one id per row of X.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.diagnosis import repeat_runs
    >>> repeat_runs(np.array([[1.0], [1.0], [np.nan], [np.nan], [2.0]]))[:, 0].tolist()
    [1, 2, 1, 2, 1]
    """
    values = _numeric(X)
    n = len(values)
    sequence_ids = check_sequence_ids(sequence_ids, n)
    order, start = sequence_rows(sequence_ids, n)
    values = values[order]
    same = np.zeros(values.shape, dtype=bool)
    if n > 1:
        same[1:] = (values[1:] == values[:-1]) | (np.isnan(values[1:]) & np.isnan(values[:-1]))
    same[start] = False
    runs = np.ones(values.shape, dtype=np.int64)
    for k in range(1, n):
        runs[k] = np.where(same[k], runs[k - 1] + 1, 1)
    return in_row_order(order, runs)


def _numeric(X, name="X"):
    """X as a 2-D float array (a 1-D X is one column)."""
    try:
        values = np.asarray(X, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must hold numbers: {exc}") from None
    if values.ndim == 1:
        values = values[:, None]
    if values.ndim != 2:
        raise ValueError(f"{name} must be 1-D or 2-D (n_samples, n_features), got shape "
                         f"{values.shape}")
    return values


class StuckSignalMonitor(BaseEstimator):
    """Flag signals that repeat one value for longer than they ever did in healthy data.

    Parameters
    ----------
    columns : list of str or int, default=None
        Signals to watch (names of a DataFrame or positions); ``None``: every
        column.
    margin : int >= 0, default=5
        Extra steps beyond the longest healthy run before a flag.

    Attributes
    ----------
    columns_ : list
        The watched columns; ``monitor`` needs X with these columns (the
        same number of columns as in ``fit`` when ``columns`` is None).
    max_run_ : ndarray of int
        Longest healthy run of each watched column; a run longer than
        ``max_run_ + margin`` is flagged.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.diagnosis import StuckSignalMonitor
    >>> rng = np.random.default_rng(0)
    >>> healthy = rng.normal(size=(100, 2))
    >>> monitor = StuckSignalMonitor(margin=2).fit(healthy)
    >>> faulty = healthy.copy()
    >>> faulty[50:, 1] = faulty[50, 1]
    >>> result = monitor.monitor(faulty)
    >>> int(result.onsets[0]), result.stuck_columns[result.onsets[0]]
    (53, [1])
    """

    _parameter_constraints = {
        "columns": [list, None],
        "margin": [Interval(Integral, 0, None, closed="left")],
    }

    def __init__(self, *, columns=None, margin=5):
        self.columns = columns
        self.margin = margin

    def _values(self, X):
        if self.columns is None:
            return _numeric(X)
        try:
            if hasattr(X, "iloc"):
                picked = X[self.columns] if all(isinstance(c, str) for c in self.columns) \
                    else X.iloc[:, self.columns]
            else:
                picked = _numeric(X)[:, self.columns]
        except (KeyError, IndexError) as exc:
            raise ValueError(f"X lacks watched columns {self.columns}: {exc}") from None
        return _numeric(picked)

    @keeps_previous_fit
    def fit(self, X, y=None, sequence_ids=None):
        """Learn the longest healthy run of each signal (rows in time order).

        Parameters
        ----------
        X : array-like or DataFrame of shape (n_samples, n_features)
            Healthy numeric rows holding the watched columns.
        y : None
            Ignored.
        sequence_ids : array-like of shape (n_samples,), default=None
            One id per row of X.

        Returns
        -------
        self
        """
        self._validate_params()
        values = self._values(X)
        runs = repeat_runs(values, sequence_ids)
        self.columns_ = list(self.columns) if self.columns is not None else (
            list(X.columns) if hasattr(X, "columns") else list(range(values.shape[1])))
        self.max_run_ = runs.max(axis=0) if len(runs) else np.zeros(values.shape[1], int)
        return self

    def monitor(self, X, sequence_ids=None):
        """Flag each step where a watched signal is stuck.

        Parameters
        ----------
        X : array-like or DataFrame of shape (n_samples, n_features)
            Numeric rows holding the watched columns (as many columns as in
            ``fit`` when ``columns`` is None).
        sequence_ids : array-like of shape (n_samples,), default=None
            One id per row of X.

        Returns
        -------
        result : Bunch
            ``flag`` (bool per step), ``stuck`` (bool, n_samples x n_columns),
            ``stuck_columns`` (list per step of the stuck columns), ``onsets``
            (rows where the flag rises).

        Raises
        ------
        ValueError
            If X does not have the watched columns, or ``sequence_ids`` does
            not have one id per row of X.
        """
        check_is_fitted(self)
        values = self._values(X)
        check_n_columns(values, len(self.columns_), type(self).__name__)
        runs = repeat_runs(values, sequence_ids)
        stuck = runs > self.max_run_ + self.margin
        flag = stuck.any(axis=1)
        names = np.array(self.columns_, dtype=object)
        return Bunch(flag=flag, stuck=stuck,
                     stuck_columns=[names[row].tolist() for row in stuck],
                     onsets=rising_edges(flag, sequence_ids))

    def predict(self, X, sequence_ids=None):
        """The flag per step, as a bool array."""
        return self.monitor(X, sequence_ids).flag
