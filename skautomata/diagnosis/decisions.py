"""Confidence-aware decisions: report a state only when the belief is sure enough.

Vocabulary (per time step, the truth being a state):

* **false alarm**: a state is reported and it is wrong;
* **missed detection**: the correct state is not reported (the decision is
  "uncertain", or it is wrong);
* **decision delay**: after each change of the true state, the number of steps
  until the new state is first reported.
"""

from __future__ import annotations

from numbers import Real

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils import Bunch
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import check_is_fitted

from ._model import sequence_rows


def _check_proba(proba, classes=None):
    proba = np.asarray(proba, dtype=float)
    if proba.ndim != 2 or proba.shape[1] < 1:
        raise ValueError(f"proba must have shape (n_samples, n_states), got {proba.shape}")
    if not np.all(np.isfinite(proba)):
        raise ValueError("proba must be finite")
    if classes is not None and len(classes) != proba.shape[1]:
        raise ValueError(f"proba has {proba.shape[1]} columns but there are {len(classes)} "
                         "classes")
    return proba


def decide(proba, classes, threshold, uncertain="uncertain"):
    """The arg-max class where its probability is at least ``threshold``, else ``uncertain``.

    Parameters
    ----------
    proba : array-like of shape (n_samples, n_states)
    classes : array-like of shape (n_states,)
    threshold : float
    uncertain : object, default="uncertain"
        The label of a step without a decision.

    Returns
    -------
    decisions : ndarray of shape (n_samples,), dtype object

    Examples
    --------
    >>> from skautomata.diagnosis import decide
    >>> decide([[0.9, 0.1], [0.6, 0.4], [0.05, 0.95]], ["road", "trees"], 0.8).tolist()
    ['road', 'uncertain', 'trees']
    """
    classes = np.asarray(classes)
    proba = _check_proba(proba, classes)
    out = np.empty(len(proba), dtype=object)
    out[:] = uncertain
    if len(proba):
        best = np.argmax(proba, axis=1)
        sure = proba[np.arange(len(proba)), best] >= threshold
        out[sure] = classes[best[sure]]
    return out


def _is_uncertain(decisions, uncertain):
    return np.array([d is uncertain or bool(d == uncertain) for d in decisions], dtype=bool)


def decision_report(y_true, decisions, *, uncertain="uncertain", sequence_ids=None,
                    frame_period=None):
    """False alarms, missed detections and decision delays of a decision sequence.

    Parameters
    ----------
    y_true : array-like of shape (n_samples,)
        True state per step; each sequence in time order (its rows need not be
        contiguous).
    decisions : array-like of shape (n_samples,)
        A state or ``uncertain`` per step (e.g. :meth:`ConfidentDecision.predict`).
    uncertain : object, default="uncertain"
    sequence_ids : array-like of shape (n_samples,), default=None
        A change of sequence is not a change of state (no delay is counted there).
    frame_period : float, default=None
        Seconds per step; gives ``delay_seconds``.

    Returns
    -------
    report : Bunch
        ``false_alarm_rate`` (share of steps with a wrong state reported),
        ``missed_detection_rate`` (share of steps where the true state is not
        reported), ``uncertain_rate``, ``correct_rate``;
        ``change_rows`` (rows where the true state changes), ``delays``
        (steps from each change to the first correct report before the next
        change; NaN if it never came), ``never_detected`` (how many),
        ``median_delay``, ``delay_seconds`` (``delays * frame_period`` or
        None).

    Examples
    --------
    >>> from skautomata.diagnosis import decision_report
    >>> truth = [1, 1, 1, 2, 2, 2, 2]
    >>> said = [1, 1, "uncertain", "uncertain", 1, 2, 2]
    >>> r = decision_report(truth, said)
    >>> r.false_alarm_rate, r.missed_detection_rate, r.delays.tolist()
    (0.14285714285714285, 0.42857142857142855, [2.0])
    """
    y_true = np.asarray(y_true)
    decisions = np.asarray(decisions, dtype=object)
    n = len(y_true)
    if decisions.shape != (n,):
        raise ValueError(f"decisions must have shape ({n},), got {decisions.shape}")
    unsure = _is_uncertain(decisions, uncertain)
    correct = np.array([d == t for d, t in zip(decisions, y_true)], dtype=bool) & ~unsure
    wrong = ~unsure & ~correct
    # changes and delays are counted along each sequence, its rows taken in order
    order, start = sequence_rows(sequence_ids, n)
    walked_truth, walked_correct = y_true[order], correct[order]
    change = np.zeros(n, dtype=bool)
    if n > 1:
        change[1:] = (walked_truth[1:] != walked_truth[:-1]) & ~start[1:]
    changes = np.flatnonzero(change)
    # a segment ends at the next change or at the end of its sequence
    ends = np.append(np.flatnonzero(change | start), n)
    delays = np.full(changes.size, np.nan)
    for i, c in enumerate(changes):
        stop = ends[np.searchsorted(ends, c, side="right")]
        hit = np.flatnonzero(walked_correct[c:stop])
        if hit.size:
            delays[i] = hit[0]
    by_row = np.argsort(order[changes], kind="stable")
    change_rows, delays = order[changes][by_row], delays[by_row]
    share = (lambda mask: float(mask.mean())) if n else (lambda mask: float("nan"))
    finite = delays[np.isfinite(delays)]
    return Bunch(false_alarm_rate=share(wrong), missed_detection_rate=share(~correct),
                 uncertain_rate=share(unsure), correct_rate=share(correct),
                 change_rows=change_rows, delays=delays,
                 never_detected=int(np.isnan(delays).sum()),
                 median_delay=float(np.median(finite)) if finite.size else float("nan"),
                 delay_seconds=None if frame_period is None else delays * frame_period)


def decision_curve(proba, y_true, classes, thresholds=None):
    """False-alarm, missed-detection and uncertain rates for each threshold.

    Parameters
    ----------
    proba : array-like of shape (n_samples, n_states)
    y_true : array-like of shape (n_samples,)
    classes : array-like of shape (n_states,)
    thresholds : array-like, default=None
        ``None``: every distinct confidence (the largest probability of a
        row), plus one above the largest.

    Returns
    -------
    curve : Bunch
        ``thresholds`` (increasing), ``false_alarm_rate``,
        ``missed_detection_rate`` and ``uncertain_rate`` at each: a row is
        reported when its confidence is at least the threshold.

    Examples
    --------
    >>> from skautomata.diagnosis import decision_curve
    >>> c = decision_curve([[0.9, 0.1], [0.7, 0.3], [0.4, 0.6]], [0, 1, 1], [0, 1],
    ...                    thresholds=[0.5, 0.8])
    >>> c.false_alarm_rate.tolist(), c.uncertain_rate.tolist()
    ([0.3333333333333333, 0.0], [0.0, 0.6666666666666666])
    """
    classes = np.asarray(classes)
    proba = _check_proba(proba, classes)
    y_true = np.asarray(y_true)
    n = len(proba)
    if y_true.shape != (n,):
        raise ValueError(f"y_true must have shape ({n},), got {y_true.shape}")
    if n == 0:
        raise ValueError("decision_curve needs at least one row")
    confidence = proba.max(axis=1)
    right = classes[np.argmax(proba, axis=1)] == y_true
    if thresholds is None:
        top = np.nextafter(confidence.max(), np.inf)
        thresholds = np.append(np.unique(confidence), top)
    thresholds = np.sort(np.asarray(thresholds, dtype=float))
    # reported(t) = confidence >= t: count with a sort instead of a loop
    order = np.argsort(confidence)
    conf_sorted = confidence[order]
    wrong_sorted = ~right[order]
    wrong_above = np.append(np.cumsum(wrong_sorted[::-1])[::-1], 0)
    right_above = np.append(np.cumsum(~wrong_sorted[::-1])[::-1], 0)
    first = np.searchsorted(conf_sorted, thresholds, side="left")
    false_alarm = wrong_above[first] / n
    correct = right_above[first] / n
    return Bunch(thresholds=thresholds, false_alarm_rate=false_alarm,
                 missed_detection_rate=1.0 - correct,
                 uncertain_rate=first / n)


class ConfidentDecision(BaseEstimator):
    """Report a state only when its probability clears a threshold chosen for a false-alarm rate.

    ``predict(proba)`` gives the arg-max state where its probability is at
    least ``threshold_``, and the label ``uncertain`` elsewhere. ``fit``
    chooses ``threshold_`` from held-out beliefs and true states (e.g. out of
    fold over whole tours, :func:`skautomata.diagnosis.held_out_filter`): the
    smallest threshold whose false-alarm rate (share of steps where a wrong
    state is reported) is at most ``false_alarm_rate``, so that as many
    correct states as possible are reported. Beliefs seen in training are
    over-confident; fit on held-out ones.

    Parameters
    ----------
    false_alarm_rate : float in [0, 1], default=0.01
        Target share of steps with a wrong state reported.
    threshold : float or None, default=None
        A fixed threshold; ``fit`` then only measures the rates.
    uncertain : object, default="uncertain"
        The label of a step without a decision.

    Attributes
    ----------
    classes_ : ndarray of shape (n_states,)
        Column order of ``proba``.
    threshold_ : float
        The threshold in use.
    false_alarm_rate_, missed_detection_rate_, uncertain_rate_ : float
        Achieved on the fitting data at ``threshold_``.
    curve_ : Bunch
        :func:`decision_curve` on the fitting data.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.diagnosis import ConfidentDecision
    >>> proba = np.array([[0.95, 0.05], [0.9, 0.1], [0.6, 0.4], [0.55, 0.45], [0.2, 0.8]])
    >>> truth = np.array(["road", "road", "trees", "road", "trees"])
    >>> rule = ConfidentDecision(false_alarm_rate=0.0).fit(proba, truth,
    ...                                                    classes=["road", "trees"])
    >>> float(rule.threshold_), rule.false_alarm_rate_
    (0.8, 0.0)
    >>> rule.predict([[0.85, 0.15], [0.5, 0.5]]).tolist()
    ['road', 'uncertain']
    """

    _parameter_constraints = {
        "false_alarm_rate": [Interval(Real, 0, 1, closed="both")],
        "threshold": [Interval(Real, 0, 1, closed="both"), None],
        "uncertain": "no_validation",
    }

    def __init__(self, *, false_alarm_rate=0.01, threshold=None, uncertain="uncertain"):
        self.false_alarm_rate = false_alarm_rate
        self.threshold = threshold
        self.uncertain = uncertain

    def fit(self, proba, y, classes=None):
        """Choose the threshold from held-out beliefs ``proba`` and true states ``y``.

        Parameters
        ----------
        proba : array-like of shape (n_samples, n_states)
        y : array-like of shape (n_samples,)
        classes : array-like of shape (n_states,), default=None
            The states of the columns of ``proba``; ``None``: the sorted
            distinct values of ``y`` (they must then be as many as columns).

        Returns
        -------
        self
        """
        self._validate_params()
        y = np.asarray(y)
        classes = np.unique(y) if classes is None else np.asarray(classes)
        proba = _check_proba(proba, classes)
        curve = decision_curve(proba, y, classes)
        if self.threshold is None:
            ok = np.flatnonzero(curve.false_alarm_rate <= self.false_alarm_rate)
            # rates only fall as the threshold rises; ok is never empty (the
            # last threshold reports nothing)
            threshold = float(curve.thresholds[ok[0]])
        else:
            threshold = float(self.threshold)
        at = decision_curve(proba, y, classes, thresholds=[threshold])
        self.classes_ = classes
        self.threshold_ = threshold
        self.curve_ = curve
        self.false_alarm_rate_ = float(at.false_alarm_rate[0])
        self.missed_detection_rate_ = float(at.missed_detection_rate[0])
        self.uncertain_rate_ = float(at.uncertain_rate[0])
        return self

    def predict(self, proba):
        """A state where the belief is sure enough, ``uncertain`` elsewhere.

        Parameters
        ----------
        proba : array-like of shape (n_samples, n_states)

        Returns
        -------
        decisions : ndarray of shape (n_samples,), dtype object
        """
        check_is_fitted(self)
        return decide(proba, self.classes_, self.threshold_, self.uncertain)

    def report(self, proba, y, *, sequence_ids=None, frame_period=None):
        """:func:`decision_report` of ``predict(proba)`` against the true states ``y``."""
        return decision_report(y, self.predict(proba), uncertain=self.uncertain,
                               sequence_ids=sequence_ids, frame_period=frame_period)
