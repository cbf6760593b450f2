"""Consistency monitoring of a quantised system (Lunze; Schroeder).

A stochastic automaton says not only where the robot is but also how likely
the observed input/output sequence is: log P(w_k | v_0..k, w_0..k-1) per step
(``filter().log_likelihood``). A sensor fault makes the sequence *unlikely*
(the windowed log-likelihood drops below what healthy data ever show) or
*impossible* (no state can produce it: the set of possible states would be
empty and the observer had to recover, ``filter().recovered``).
:class:`ConsistencyMonitor` flags both, with a threshold set on healthy data
for a target false-alarm rate.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils import Bunch
from sklearn.utils.validation import check_is_fitted

from .._atomic import keeps_previous_fit
from .._sklearn_compat import Interval, StrOptions
from ._model import (
    held_out_filter,
    in_row_order,
    rising_edges,
    run_filter,
    sequence_rows,
    split_model,
)
from ._validation import check_1d, check_flag, check_int, check_real, check_sequence_ids, n_samples


def windowed_log_likelihood(log_likelihood, window, sequence_ids=None):
    """Trailing mean of the per-step log-likelihood over ``window`` steps, inside each sequence.

    Rows with a non-finite value (impossible observations) are left out of
    the mean; a window with no finite value gives NaN. The first rows of a
    sequence average over the rows seen so far. Causal: row k uses rows
    k - window + 1 .. k only.

    Parameters
    ----------
    log_likelihood : array-like of shape (n_samples,)
        Per-step log-likelihood, 1-D (NaN and infinite values are left out of
        the mean).
    window : int >= 1
        An integer (a float, even ``5.0``, is refused).
    sequence_ids : array-like of shape (n_samples,), default=None
        Sequence of each row (one id per row of ``log_likelihood``); each
        sequence in time order, its rows need not be contiguous (the window is
        over a sequence's own rows).

    Returns
    -------
    score : ndarray of shape (n_samples,)
        NaN only where the window holds no finite value.

    Raises
    ------
    ValueError
        If ``log_likelihood`` is not 1-D, ``window`` < 1, or ``sequence_ids``
        does not have one id per row.
    TypeError
        If ``window`` is not an integer.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.diagnosis import windowed_log_likelihood
    >>> windowed_log_likelihood([-1.0, -3.0, -np.inf, -5.0], 2).tolist()
    [-1.0, -2.0, -3.0, -5.0]
    >>> windowed_log_likelihood([-1.0, -3.0, -5.0], 2, sequence_ids=[0, 1, 1]).tolist()
    [-1.0, -3.0, -4.0]
    """
    ll = check_1d("log_likelihood", log_likelihood, dtype=float)
    window = check_int("window", window, min_val=1)
    n = ll.size
    sequence_ids = check_sequence_ids(sequence_ids, n, "log_likelihood")
    order, start = sequence_rows(sequence_ids, n)
    walked = ll[order]
    finite = np.isfinite(walked)
    value = np.where(finite, walked, 0.0)
    c_sum = np.concatenate([[0.0], np.cumsum(value)])
    c_cnt = np.concatenate([[0], np.cumsum(finite)])
    rows = np.arange(n)
    start_rows = np.flatnonzero(start)
    seq_start = start_rows[np.searchsorted(start_rows, rows, side="right") - 1] if n else rows
    lo = np.maximum(rows - window + 1, seq_start)
    total = c_sum[rows + 1] - c_sum[lo]
    count = c_cnt[rows + 1] - c_cnt[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        score = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    return in_row_order(order, score)


def _threshold_per_step(score, rate):
    """Largest t such that the share of healthy scores below t is at most ``rate``."""
    s = np.sort(score)
    k = int(np.floor(rate * s.size + 1e-9))
    return float(s[k]) if k < s.size else float(np.inf)


def _threshold_onsets(score, sequence_ids, max_onsets):
    """Largest healthy score t such that flagging ``score < t`` gives at most ``max_onsets``
    rising edges, for t and every smaller candidate.

    An onset at row k occurs for t in (score[k], previous score] (previous = +inf
    at a sequence start); counting those intervals gives every candidate at once.
    """
    order, start = sequence_rows(sequence_ids, score.size)
    score = score[order]
    prev = np.roll(score, 1)
    prev[start] = np.inf
    rising = score < prev
    lows, highs = np.sort(score[rising]), np.sort(prev[rising])
    candidates = np.unique(score)
    onsets = (np.searchsorted(lows, candidates, side="left")
              - np.searchsorted(highs, candidates, side="left"))
    bad = np.flatnonzero(onsets > max_onsets)
    if bad.size == 0:
        return float(np.inf)
    return float(candidates[bad[0] - 1]) if bad[0] > 0 else float(candidates[0])


class ConsistencyMonitor(BaseEstimator):
    """Flag time steps where the observed sequence is unlikely or impossible under the automaton.

    Per step the monitor computes the trailing mean, over ``window`` steps,
    of the automaton's per-step log-likelihood log P(w_k | past) (the
    *score*), and flags the step **unlikely** when the score is below
    ``threshold_``, and **impossible** when no state could produce the
    observation (the observer recovered). ``fit`` sets ``threshold_`` on
    healthy data so that, there, at most ``false_alarm_rate`` of the steps
    (``per="step"``) or at most ``false_alarm_rate`` alarm onsets per hour
    (``per="hour"``) are flagged unlikely.

    Scores of data the automaton was trained on are higher than those of new
    data; with ``cv`` the healthy scores are out of fold (each sequence scored
    by a clone of ``estimator`` fitted on the other sequences), which keeps
    the rate on new healthy tours closer to the target.

    Parameters
    ----------
    estimator : StochasticAutomatonClassifier or Pipeline ending in one
        The fitted model to monitor (its per-step log-likelihoods are used).
    window : int >= 1, default=10
        Steps in the trailing mean.
    false_alarm_rate : float >= 0, default=0.001
        Target on the healthy fitting data: share of steps (``per="step"``)
        or alarm onsets per hour (``per="hour"``).
    per : {"step", "hour"}, default="step"
    frame_period : float > 0, default=None
        Seconds per step; needed for ``per="hour"`` and for the rates per hour
        reported after ``fit``.
    cv : None, int or "sequence", default=None
        How the healthy scores of ``fit`` are obtained: ``None``: ``estimator``
        itself on X (give data it was not trained on); an int: that many folds
        of whole sequences; ``"sequence"``: leave one sequence out. Out-of-fold
        scoring needs ``y`` and at least two sequences.

    Attributes
    ----------
    threshold_ : float
        Scores below it are flagged unlikely.
    healthy_score_ : ndarray
        The healthy scores the threshold was set on.
    healthy_flag_rate_ : float
        Share of healthy steps flagged (unlikely or impossible).
    healthy_alarms_per_hour_ : float or None
        Alarm onsets per hour on the healthy data (needs ``frame_period``).

    Examples
    --------
    A two-state automaton over one quantised signal (state 0 mostly shows
    level 0, state 1 level 1); from row 120 on the signal is stuck at a level
    the automaton never saw: the flag rises there, and not before.

    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.diagnosis import ConsistencyMonitor
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1, 0, 1], 50)
    >>> X = np.where(rng.random(200) < 0.9, y, 1 - y)[:, None]
    >>> model = StochasticAutomatonClassifier(output_weight=1).fit(X, y)
    >>> monitor = ConsistencyMonitor(model, window=5, false_alarm_rate=0.0).fit(X)
    >>> faulty = X.copy()
    >>> faulty[120:] = 2
    >>> result = monitor.monitor(faulty)
    >>> int(result.onsets[0]), bool(result.flag[120:].all())
    (120, True)
    """

    _parameter_constraints = {
        "estimator": [object],
        "window": [Interval(Integral, 1, None, closed="left")],
        "false_alarm_rate": [Interval(Real, 0, None, closed="left")],
        "per": [StrOptions({"step", "hour"})],
        "frame_period": [Interval(Real, 0, None, closed="neither"), None],
        "cv": [Interval(Integral, 2, None, closed="left"), StrOptions({"sequence"}), None],
    }

    def __init__(self, estimator, *, window=10, false_alarm_rate=0.001, per="step",
                 frame_period=None, cv=None):
        self.estimator = estimator
        self.window = window
        self.false_alarm_rate = false_alarm_rate
        self.per = per
        self.frame_period = frame_period
        self.cv = cv

    def _healthy_log_likelihood(self, X, y, sequence_ids):
        if self.cv is None:
            result = run_filter(self.estimator, X, sequence_ids)
            return result.log_likelihood, result.recovered
        if y is None or sequence_ids is None:
            raise ValueError("out-of-fold calibration (cv not None) needs y and sequence_ids")
        folds = None if self.cv == "sequence" else self.cv
        result = held_out_filter(self.estimator, X, y, sequence_ids, cv=folds)
        return result.log_likelihood, result.recovered

    @keeps_previous_fit
    def fit(self, X, y=None, sequence_ids=None):
        """Set the threshold on healthy rows X.

        Parameters
        ----------
        X : array-like or DataFrame of shape (n_samples, n_features)
            Healthy rows in the estimator's input format, each sequence in
            time order (its rows need not be contiguous).
        y : array-like of shape (n_samples,), default=None
            True states, one per row of X; needed only with ``cv``.
        sequence_ids : array-like of shape (n_samples,), default=None
            One id per row of X; needed with ``cv``.

        Returns
        -------
        self

        Raises
        ------
        ValueError
            If ``y`` or ``sequence_ids`` does not have one entry per row of
            X, a parameter is out of range, or no healthy score is finite.
        """
        self._validate_params()
        split_model(self.estimator)
        n = n_samples(X)
        if y is not None:
            y = check_1d("y", y, n, "X")
        sequence_ids = check_sequence_ids(sequence_ids, n)
        if self.per == "step" and self.false_alarm_rate > 1:
            raise ValueError("false_alarm_rate per step must be at most 1, got "
                             f"{self.false_alarm_rate}")
        if self.per == "hour" and self.frame_period is None:
            raise ValueError("per='hour' needs frame_period (seconds per step)")
        ll, recovered = self._healthy_log_likelihood(X, y, sequence_ids)
        score = windowed_log_likelihood(ll, self.window, sequence_ids)
        valid = np.isfinite(score)
        if not valid.any():
            raise ValueError("no finite log-likelihood in the healthy data")
        ids = None if sequence_ids is None else np.asarray(sequence_ids)[valid]
        if self.per == "step":
            threshold = _threshold_per_step(score[valid], self.false_alarm_rate)
        else:
            hours = valid.sum() * self.frame_period / 3600.0
            threshold = _threshold_onsets(score[valid], ids,
                                          np.floor(self.false_alarm_rate * hours + 1e-9))
        self.threshold_ = threshold
        self.healthy_score_ = score
        flag = (score < threshold) | recovered | ~np.isfinite(ll)
        self.healthy_flag_rate_ = float(flag.mean())
        self.healthy_alarms_per_hour_ = None
        if self.frame_period is not None:
            hours = flag.size * self.frame_period / 3600.0
            self.healthy_alarms_per_hour_ = rising_edges(flag, sequence_ids).size / hours
        return self

    def monitor(self, X, sequence_ids=None):
        """Run the automaton on X and flag each step.

        Parameters
        ----------
        X : array-like or DataFrame of shape (n_samples, n_features)
        sequence_ids : array-like of shape (n_samples,), default=None
            One id per row of X.

        Returns
        -------
        result : Bunch
            ``log_likelihood`` (per step), ``score`` (windowed), ``threshold``,
            ``unlikely`` (score below threshold), ``impossible`` (the observer
            recovered), ``flag`` (either), ``onsets`` (rows where the flag
            rises), and the belief: ``proba``, ``state``, ``confidence``.
        """
        check_is_fitted(self)
        sequence_ids = check_sequence_ids(sequence_ids, n_samples(X))
        result = run_filter(self.estimator, X, sequence_ids)
        ll = result.log_likelihood
        score = windowed_log_likelihood(ll, self.window, sequence_ids)
        with np.errstate(invalid="ignore"):
            unlikely = score < self.threshold_
        impossible = result.recovered | ~np.isfinite(ll)
        flag = unlikely | impossible
        return Bunch(log_likelihood=ll, score=score, threshold=self.threshold_,
                     unlikely=unlikely, impossible=impossible, flag=flag,
                     onsets=rising_edges(flag, sequence_ids), proba=result.proba,
                     state=result.state, confidence=result.confidence)

    def predict(self, X, sequence_ids=None):
        """The flag per step (unlikely or impossible), as a bool array."""
        return self.monitor(X, sequence_ids).flag


def detection_delay(flag, onset, *, frame_period=None):
    """Steps (and seconds) from a fault's onset row to the first flagged row at or after it.

    Parameters
    ----------
    flag : array-like of bool, shape (n_samples,)
        Booleans (or 0 and 1), at least one.
    onset : int
        First faulty row: an integer in ``[0, n_samples - 1]`` (a float, even
        ``3.0``, is refused).
    frame_period : float > 0, default=None
        Seconds per step (finite).

    Returns
    -------
    result : Bunch
        ``steps`` (None if never flagged after the onset), ``seconds``,
        ``flags_before`` (flagged rows before the onset), ``share_after``
        (share of rows from the onset on that are flagged).

    Raises
    ------
    ValueError
        If ``flag`` is empty or holds other values than booleans, ``onset`` is
        outside the rows, or ``frame_period`` is not a finite positive number.
    TypeError
        If ``onset`` is not an integer.

    Examples
    --------
    >>> from skautomata.diagnosis import detection_delay
    >>> d = detection_delay([0, 1, 0, 0, 0, 1, 1], 3, frame_period=0.5)
    >>> d.steps, d.seconds, d.flags_before
    (2, 1.0, 1)
    """
    flag = check_flag("flag", flag)
    if flag.size == 0:
        raise ValueError("flag must have at least one row")
    onset = check_int("onset", onset, min_val=0, max_val=flag.size - 1)
    frame_period = check_real("frame_period", frame_period, min_val=0,
                              include_boundaries="neither", allow_none=True)
    after = np.flatnonzero(flag[onset:])
    steps = int(after[0]) if after.size else None
    seconds = None if steps is None or frame_period is None else steps * frame_period
    return Bunch(steps=steps, seconds=seconds, flags_before=int(flag[:onset].sum()),
                 share_after=float(flag[onset:].mean()))
