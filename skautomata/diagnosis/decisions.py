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
from sklearn.utils.validation import check_is_fitted

from .._atomic import keeps_previous_fit
from .._sklearn_compat import Interval
from ._model import sequence_rows
from ._validation import (
    check_1d,
    check_classes,
    check_labels,
    check_proba,
    check_real,
    check_sequence_ids,
)


def decide(proba, classes, threshold, uncertain="uncertain"):
    """The arg-max class where its probability is at least ``threshold``, else ``uncertain``.

    Parameters
    ----------
    proba : array-like of shape (n_samples, n_states)
        Beliefs: finite, non-negative, each row summing to 1, one column per
        class.
    classes : array-like of shape (n_states,)
        The states of the columns, without repeats.
    threshold : float
        A finite number; a row is reported when its confidence is at least
        ``threshold`` (above 1 nothing is reported, at 0 everything is).
    uncertain : object, default="uncertain"
        The label of a step without a decision.

    Returns
    -------
    decisions : ndarray of shape (n_samples,), dtype object

    Raises
    ------
    ValueError
        If ``proba`` is not a belief matrix with one column per class, a class
        repeats, or ``threshold`` is not finite.
    TypeError
        If ``threshold`` is not a number.

    Examples
    --------
    >>> from skautomata.diagnosis import decide
    >>> decide([[0.9, 0.1], [0.6, 0.4], [0.05, 0.95]], ["road", "trees"], 0.8).tolist()
    ['road', 'uncertain', 'trees']
    """
    classes = check_classes(classes)
    proba = check_proba(proba, n_classes=classes.size)
    threshold = check_real("threshold", threshold)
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
        True state per step, at least one; each sequence in time order (its
        rows need not be contiguous).
    decisions : array-like of shape (n_samples,)
        A state or ``uncertain`` per step (e.g. :meth:`ConfidentDecision.predict`),
        one per row of ``y_true``.
    uncertain : object, default="uncertain"
    sequence_ids : array-like of shape (n_samples,), default=None
        One id per row of ``y_true``. A change of sequence is not a change of
        state (no delay is counted there).
    frame_period : float > 0, default=None
        Seconds per step (finite); gives ``delay_seconds``.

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

    Raises
    ------
    ValueError
        If ``y_true`` is empty or not 1-D, ``decisions`` or ``sequence_ids``
        do not have one entry per row of ``y_true``, or ``frame_period`` is not
        a finite positive number.

    Examples
    --------
    >>> from skautomata.diagnosis import decision_report
    >>> truth = [1, 1, 1, 2, 2, 2, 2]
    >>> said = [1, 1, "uncertain", "uncertain", 1, 2, 2]
    >>> r = decision_report(truth, said)
    >>> r.false_alarm_rate, r.missed_detection_rate, r.delays.tolist()
    (0.14285714285714285, 0.42857142857142855, [2.0])
    """
    y_true = check_1d("y_true", y_true, min_samples=1)
    n = len(y_true)
    decisions = check_1d("decisions", decisions, n, "y_true", dtype=object)
    sequence_ids = check_sequence_ids(sequence_ids, n, "y_true")
    frame_period = check_real("frame_period", frame_period, min_val=0,
                              include_boundaries="neither", allow_none=True)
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
    finite = delays[np.isfinite(delays)]
    return Bunch(false_alarm_rate=float(wrong.mean()),
                 missed_detection_rate=float((~correct).mean()),
                 uncertain_rate=float(unsure.mean()), correct_rate=float(correct.mean()),
                 change_rows=change_rows, delays=delays,
                 never_detected=int(np.isnan(delays).sum()),
                 median_delay=float(np.median(finite)) if finite.size else float("nan"),
                 delay_seconds=None if frame_period is None else delays * frame_period)


def decision_curve(proba, y_true, classes, thresholds=None):
    """False-alarm, missed-detection and uncertain rates for each threshold.

    Parameters
    ----------
    proba : array-like of shape (n_samples, n_states)
        Beliefs, at least one row: finite, non-negative, each row summing to
        1, one column per class.
    y_true : array-like of shape (n_samples,)
        True state per row of ``proba``, each one of ``classes``.
    classes : array-like of shape (n_states,)
        The states of the columns, without repeats.
    thresholds : array-like of float, default=None
        Finite numbers; ``None``: every distinct confidence (the largest
        probability of a row), plus one above the largest.

    Returns
    -------
    curve : Bunch
        ``thresholds`` (increasing), ``false_alarm_rate``,
        ``missed_detection_rate`` and ``uncertain_rate`` at each: a row is
        reported when its confidence is at least the threshold.

    Raises
    ------
    ValueError
        If ``proba`` is empty or not a belief matrix with one column per
        class, ``y_true`` does not have one label of ``classes`` per row, or a
        threshold is not finite.

    Examples
    --------
    >>> from skautomata.diagnosis import decision_curve
    >>> c = decision_curve([[0.9, 0.1], [0.7, 0.3], [0.4, 0.6]], [0, 1, 1], [0, 1],
    ...                    thresholds=[0.5, 0.8])
    >>> c.false_alarm_rate.tolist(), c.uncertain_rate.tolist()
    ([0.3333333333333333, 0.0], [0.0, 0.6666666666666666])
    """
    classes = check_classes(classes)
    proba = check_proba(proba, n_classes=classes.size, min_samples=1)
    n = len(proba)
    y_true = check_1d("y_true", y_true, n, "proba")
    check_labels("y_true", y_true, classes)
    confidence = proba.max(axis=1)
    right = classes[np.argmax(proba, axis=1)] == y_true
    if thresholds is None:
        top = np.nextafter(confidence.max(), np.inf)
        thresholds = np.append(np.unique(confidence), top)
    thresholds = np.sort(check_1d("thresholds", thresholds, dtype=float))
    if not np.all(np.isfinite(thresholds)):
        raise ValueError(f"thresholds must be finite numbers, got {thresholds.tolist()[:5]}")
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
        The threshold in use; just above 1 when only reporting nothing meets
        the target.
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

    @keeps_previous_fit
    def fit(self, proba, y, classes=None):
        """Choose the threshold from held-out beliefs ``proba`` and true states ``y``.

        Parameters
        ----------
        proba : array-like of shape (n_samples, n_states)
            Held-out beliefs, at least one row: finite, non-negative, each row
            summing to 1, one column per class.
        y : array-like of shape (n_samples,)
            True state per row of ``proba``, each one of ``classes``.
        classes : array-like of shape (n_states,), default=None
            The states of the columns of ``proba``, without repeats; ``None``:
            the sorted distinct values of ``y`` (they must then be as many as
            columns).

        Returns
        -------
        self

        Raises
        ------
        ValueError
            If ``proba`` is not a belief matrix with one column per class,
            ``y`` does not have one label of ``classes`` per row, or a
            parameter is out of range.
        """
        self._validate_params()
        y = check_1d("y", y, min_samples=1)
        classes = np.unique(y) if classes is None else check_classes(classes)
        proba = check_proba(proba, n_classes=classes.size, min_samples=1)
        y = check_1d("y", y, len(proba), "proba")
        check_labels("y", y, classes)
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
            Beliefs: finite, non-negative, each row summing to 1, one column
            per class of ``classes_``.

        Returns
        -------
        decisions : ndarray of shape (n_samples,), dtype object
        """
        check_is_fitted(self)
        return decide(proba, self.classes_, self.threshold_, self.uncertain)

    def report(self, proba, y, *, sequence_ids=None, frame_period=None):
        """:func:`decision_report` of ``predict(proba)`` against the true states ``y``.

        ``y`` and ``sequence_ids`` have one entry per row of ``proba``.
        """
        decisions = self.predict(proba)
        y = check_1d("y", y, len(decisions), "proba")
        sequence_ids = check_sequence_ids(sequence_ids, len(decisions), "proba")
        return decision_report(y, decisions, uncertain=self.uncertain,
                               sequence_ids=sequence_ids, frame_period=frame_period)
