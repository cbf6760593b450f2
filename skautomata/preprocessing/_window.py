"""Causal window features of signal sequences, in batch and one row at a time."""

from __future__ import annotations

from numbers import Integral

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted

from .._atomic import keeps_previous_fit
from .._sequences import sequence_layout
from .._sklearn_compat import (Interval, StrOptions, check_feature_names_in, fit_context,
                              validate_data)
from ._kernels import STATISTICS, new_state, window_batch, window_step


class WindowFeatures(TransformerMixin, BaseEstimator):
    """Statistics of each signal over its last k rows, inside each sequence (causal).

    For every input column and every window length k, row t gets statistics
    of the rows t-k+1, ..., t of its own sequence: never a later row, never a
    row of another sequence. A sequence is the set of rows sharing one
    ``sequence_ids`` value, in row order; interleaved ids give the features
    of the same sequences laid end to end.

    The statistics (``name`` is the input column's name):

    * ``"mean"`` (``name__mean_k``): mean of the window's values;
    * ``"std"`` (``name__std_k``): their standard deviation with ``ddof``
      degrees of freedom (pandas' default, 1: the sample standard deviation);
    * ``"min"``, ``"max"`` (``name__min_k``, ``name__max_k``);
    * ``"diff"`` (``name__diff_k``): the change over k rows, x_t - x_{t-k};
    * ``"ewm"`` (``name__ewm_k``): exponentially weighted mean of span k,
      y_t = (1 - a) y_{t-1} + a x_t with a = 2 / (k + 1), starting from the
      first row of the sequence (pandas' ``ewm(span=k, adjust=False)``).

    These are pandas' ``groupby(ids).rolling(k, min_periods)``,
    ``groupby(ids).diff(k)`` and ``groupby(ids).ewm(span=k, adjust=False,
    min_periods)`` of each sequence, to rounding. A window's statistics are
    joined from two parts of the sequence, never updated by taking the
    leaving value out, so they carry only the rounding of the window's own
    values: a constant window has exactly its value as mean and exactly zero
    spread, and a large value that has left the window leaves no trace in
    it (in pandas' running sums it does).

    First rows and missing values: a statistic undefined for the rows
    available is NaN, never a made-up number. Missing values (NaN) are
    skipped, as pandas does: mean, std, min and max use the non-missing
    values of the window and are NaN while it holds fewer than
    ``min_periods`` of them (std also while it holds no more than ``ddof``);
    ``diff`` is NaN for the first k rows of a sequence and when either end is
    missing; ``ewm`` is NaN until its sequence has had ``min_periods``
    non-missing values, a missing row still ages the mean before the next
    value (pandas' ``ignore_na=False``). Infinite values are rejected.

    The transformer is stateless: ``fit`` only records the number and names
    of the columns. :meth:`stream` gives the same features one raw row at a
    time, for a robot.

    Parameters
    ----------
    windows : int or sequence of int, default=(5, 15)
        The window lengths k, in rows, each at least 1, no repeats.
    statistics : str or sequence of str, default=("mean", "std", "diff")
        Which of ``"mean"``, ``"std"``, ``"min"``, ``"max"``, ``"diff"``,
        ``"ewm"``, in the order of the output columns.
    min_periods : int or None, default=1
        Least number of non-missing values a window needs for mean, std,
        min and max (and the sequence so far for ``ewm``): 1 uses whatever
        rows a sequence has so far; ``None`` means each window's own k
        (pandas' default: full windows only). At most the smallest window.
    ddof : int, default=1
        Delta degrees of freedom of ``"std"`` (divisor n - ddof).
    keep_original : bool, default=True
        Put the raw columns first in the output.

    Attributes
    ----------
    n_features_in_ : int
        Number of input columns.
    feature_names_in_ : ndarray of str of shape (n_features,)
        Input column names, when ``X`` has string column names.

    See Also
    --------
    WindowStream : the same features, one row at a time.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.preprocessing import WindowFeatures
    >>> X = np.array([[1.0], [2.0], [4.0], [10.0], [20.0]])
    >>> ids = [0, 0, 0, 1, 1]
    >>> wf = WindowFeatures(windows=2, statistics=("mean", "diff"))
    >>> wf.fit_transform(X, sequence_ids=ids)
    array([[ 1. ,  1. ,  nan],
           [ 2. ,  1.5,  nan],
           [ 4. ,  3. ,  3. ],
           [10. , 10. ,  nan],
           [20. , 15. ,  nan]])
    >>> wf.get_feature_names_out().tolist()
    ['x0', 'x0__mean_2', 'x0__diff_2']
    """

    # With metadata routing on, a Pipeline passes the ids to fit and transform without a
    # set_*_request call: a window must never run across a sequence boundary.
    __metadata_request__fit = {"sequence_ids": True}
    __metadata_request__transform = {"sequence_ids": True}

    _parameter_constraints: dict = {
        "windows": [Interval(Integral, 1, None, closed="left"), "array-like"],
        "statistics": [StrOptions(set(STATISTICS)), "array-like"],
        "min_periods": [Interval(Integral, 1, None, closed="left"), None],
        "ddof": [Interval(Integral, 0, None, closed="left")],
        "keep_original": ["boolean"],
    }

    def __init__(self, windows=(5, 15), *, statistics=("mean", "std", "diff"), min_periods=1,
                 ddof=1, keep_original=True):
        self.windows = windows
        self.statistics = statistics
        self.min_periods = min_periods
        self.ddof = ddof
        self.keep_original = keep_original

    # ------------------------------------------------------------------ parameters
    def _windows(self) -> np.ndarray:
        raw = [self.windows] if isinstance(self.windows, Integral) else list(self.windows)
        if not raw:
            raise ValueError("windows is empty; give at least one window length")
        for k in raw:
            if isinstance(k, (bool, np.bool_)) or not isinstance(k, Integral) or k < 1:
                raise ValueError(f"every window must be an integer of at least 1 row, "
                                 f"got {k!r} in windows={self.windows!r}")
        if len(set(int(k) for k in raw)) != len(raw):
            raise ValueError(f"windows={self.windows!r} repeats a window length")
        return np.array([int(k) for k in raw], dtype=np.int64)

    def _statistics(self) -> tuple:
        raw = [self.statistics] if isinstance(self.statistics, str) else list(self.statistics)
        if not raw:
            raise ValueError(f"statistics is empty; choose some of {list(STATISTICS)}")
        for s in raw:
            if s not in STATISTICS:
                raise ValueError(f"unknown statistic {s!r}; choose among {list(STATISTICS)}")
        if len(set(raw)) != len(raw):
            raise ValueError(f"statistics={self.statistics!r} repeats a statistic")
        return tuple(raw)

    def _spec(self, n_columns: int):
        """Everything the kernels need: windows, weights, min_periods, output slots."""
        windows, statistics = self._windows(), self._statistics()
        if self.min_periods is not None and self.min_periods > windows.min():
            raise ValueError(f"min_periods={self.min_periods} exceeds the smallest window "
                             f"({windows.min()}); a window of k rows has at most k values")
        min_periods = windows.copy() if self.min_periods is None else np.full_like(
            windows, self.min_periods)
        alphas = 2.0 / (windows + 1.0)
        targets = np.full((n_columns, len(windows), len(STATISTICS)), -1, dtype=np.int64)
        first = n_columns if self.keep_original else 0
        codes = [STATISTICS.index(s) for s in statistics]
        slots = first + np.arange(n_columns * len(windows) * len(codes)).reshape(
            n_columns, len(windows), len(codes))
        targets[:, :, codes] = slots
        return dict(windows=windows, alphas=alphas, min_periods=min_periods,
                    ddof=int(self.ddof), targets=targets,
                    n_out=first + slots.size, statistics=statistics)

    # ------------------------------------------------------------------ fit / transform
    def _check_X(self, X, reset: bool) -> np.ndarray:
        try:
            return validate_data(self, X, reset=reset, dtype=np.float64,
                                 ensure_all_finite="allow-nan", order="C")
        except ValueError as exc:
            if not str(exc).startswith("could not convert"):
                raise
            dtypes = getattr(X, "dtypes", None)
            where = ""
            if dtypes is not None:
                bad = [str(c) for c, d in dtypes.items() if not pd.api.types.is_numeric_dtype(d)]
                where = f" (non-numeric columns: {bad})" if bad else ""
            raise ValueError(f"{type(self).__name__} takes numeric signals only{where}: "
                             f"{exc}") from exc

    @keeps_previous_fit
    @fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None, sequence_ids=None):
        """Record the columns of ``X`` and check the parameters (nothing is learned).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Numeric signals; NaN allowed, infinite values not.
        y : None
            Ignored.
        sequence_ids : array-like of shape (n_samples,), default=None
            Per-row sequence id; checked like :meth:`transform`'s.

        Returns
        -------
        self : WindowFeatures
        """
        X = self._check_X(X, reset=True)
        self._spec(X.shape[1])
        sequence_layout(sequence_ids, X.shape[0])
        return self

    def transform(self, X, sequence_ids=None):
        """Window features of every row, from that row and the rows before it in its sequence.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Numeric signals in time order within each sequence; NaN allowed
            (skipped by the statistics), infinite values not.
        sequence_ids : array-like of shape (n_samples,), default=None
            Per-row sequence id; ``None``: all rows are one sequence in row
            order.

        Returns
        -------
        Xt : ndarray of shape (n_samples, n_features_out)
            The raw columns (with ``keep_original``), then per input column,
            per window, the statistics in the order given: the columns of
            :meth:`get_feature_names_out`.
        """
        check_is_fitted(self)
        X = self._check_X(X, reset=False)
        return self._transform(X, sequence_ids)

    @keeps_previous_fit
    @fit_context(prefer_skip_nested_validation=True)
    def fit_transform(self, X, y=None, sequence_ids=None):
        """``fit(X, y, sequence_ids).transform(X, sequence_ids)``, ``X`` validated once.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : None
            Ignored.
        sequence_ids : array-like of shape (n_samples,), default=None
            Per-row sequence id, as in :meth:`transform`.

        Returns
        -------
        Xt : ndarray of shape (n_samples, n_features_out)
        """
        X = self._check_X(X, reset=True)
        return self._transform(X, sequence_ids)

    def _transform(self, X: np.ndarray, sequence_ids) -> np.ndarray:
        spec = self._spec(X.shape[1])
        layout = sequence_layout(sequence_ids, X.shape[0])
        # column-major: the kernel writes each feature as one contiguous run
        out_t = np.empty((spec["n_out"], X.shape[0]))
        if self.keep_original:
            out_t[:X.shape[1]] = X.T
        window_batch(X, np.ascontiguousarray(layout.order, dtype=np.int64),
                     np.ascontiguousarray(layout.starts, dtype=np.int64), spec["windows"],
                     spec["alphas"], spec["min_periods"], spec["ddof"], spec["targets"], out_t)
        return out_t.T

    def get_feature_names_out(self, input_features=None):
        """Names of the output columns: the raw names, then ``name__statistic_k``.

        Parameters
        ----------
        input_features : array-like of str, default=None
            Input column names; ``None``: ``feature_names_in_``, or ``x0``,
            ``x1``, ... when fitted on an array.

        Returns
        -------
        feature_names_out : ndarray of str objects
        """
        check_is_fitted(self)
        names = check_feature_names_in(self, input_features)
        windows, statistics = self._windows(), self._statistics()
        out = list(names) if self.keep_original else []
        out += [f"{name}__{s}_{k}" for name in names for k in windows for s in statistics]
        return np.asarray(out, dtype=object)

    def stream(self):
        """A :class:`WindowStream` giving these features one raw row at a time.

        Returns
        -------
        WindowStream
            At the start of a sequence; its parameters are this
            transformer's now (a later ``set_params`` does not change it).
        """
        return WindowStream(self)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        return tags


class WindowStream:
    """The features of a fitted :class:`WindowFeatures`, one raw row of one sequence at a time.

    Keeps the state of one sequence: a ring buffer of the last rows, each
    window's count, mean, spread, min and max of the rows so far in its
    current block of k rows and of the tails of the previous block, and the
    exponential means. An update costs O(1) amortised (min and max included)
    whatever the windows, and gives the row of ``WindowFeatures.transform``
    for the sequence seen so far, to the last bit (both accumulate through
    the same compiled functions in the same order). Call :meth:`reset` when a new
    sequence starts. For several sequences at once (several robots), keep
    one stream each.

    Parameters
    ----------
    features : WindowFeatures
        A fitted transformer (usually obtained as ``features.stream()``).

    Attributes
    ----------
    n_seen : int
        Rows of the current sequence seen so far.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.preprocessing import WindowFeatures
    >>> X = np.array([[1.0], [2.0], [4.0], [10.0], [20.0]])
    >>> wf = WindowFeatures(windows=2, statistics=("mean", "diff")).fit(X)
    >>> stream = wf.stream()
    >>> rows = [stream.update(x) for x in X[:3]]
    >>> rows[-1]
    array([4., 3., 3.])
    >>> stream.reset()             # a new sequence: nothing before it counts
    >>> stream.update(X[3])
    array([10., 10., nan])
    >>> bool(np.array_equal(np.vstack(rows), wf.transform(X[:3]), equal_nan=True))
    True
    """

    def __init__(self, features: WindowFeatures):
        check_is_fitted(features)
        self._n_columns = features.n_features_in_
        self._names = getattr(features, "feature_names_in_", None)
        self._spec = features._spec(self._n_columns)
        self._keep_original = bool(features.keep_original)
        self._names_out = features.get_feature_names_out()
        self.reset()

    def reset(self):
        """Start a new sequence: forget every row seen so far."""
        self._state = new_state(self._n_columns, len(self._spec["windows"]),
                                int(self._spec["windows"].max()))
        self.n_seen = 0

    def update(self, row) -> np.ndarray:
        """The features of the next row of the current sequence.

        Parameters
        ----------
        row : array-like of shape (n_features,)
            The raw values, in the order of the fitted columns (a pandas
            Series is taken by the fitted column names); NaN for a missing
            reading.

        Returns
        -------
        features : ndarray of shape (n_features_out,)
            The row ``WindowFeatures.transform`` gives this row of the
            sequence (a new array each call).
        """
        if self._names is not None and hasattr(row, "index") and hasattr(row, "reindex"):
            missing = [name for name in self._names if name not in row.index]
            if missing:
                raise ValueError(f"row lacks the fitted column(s) {missing}")
            row = row[list(self._names)]
        try:
            x = np.asarray(row, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"a row must hold {self._n_columns} numbers: {exc}") from None
        if x.ndim != 1 or x.shape[0] != self._n_columns:
            raise ValueError(f"expected a row of {self._n_columns} values, got shape {x.shape}")
        if np.isinf(x).any():
            raise ValueError(f"row {self.n_seen} of the sequence holds an infinite value; "
                             "use NaN for a missing reading")
        x = np.ascontiguousarray(x)
        spec = self._spec
        out = np.empty(spec["n_out"])
        if self._keep_original:
            out[:self._n_columns] = x
        window_step(x, self.n_seen, *self._state, spec["windows"], spec["alphas"],
                    spec["min_periods"], spec["ddof"], spec["targets"], out)
        self.n_seen += 1
        return out

    def get_feature_names_out(self):
        """Names of the values :meth:`update` returns (as ``WindowFeatures``)."""
        return self._names_out.copy()
