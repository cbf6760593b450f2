"""Expected-zone monitoring: does the belief follow the mission's plan?

A mission plans an ordered list of zones (road -> headland -> dense rows ->
...). :class:`MissionMonitor` follows the plan with the observer's belief:
it moves on to the next planned zone once the belief is confidently there,
and raises an alarm when the belief confidently says the robot is in a zone
that is neither the current nor the next planned one. Both need ``persistence``
consecutive confident steps, so a flicker of the belief neither moves the
plan on nor raises an alarm.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils import Bunch

from ._model import in_row_order, rising_edges, run_filter, sequence_rows, split_model
from ._validation import (
    check_1d,
    check_classes,
    check_int,
    check_labels,
    check_proba,
    check_real,
    check_sequence_ids,
    n_samples,
)


def zone_plan(zones):
    """The zones visited, in order, with repeats collapsed: the plan a tour followed.

    Parameters
    ----------
    zones : array-like of shape (n_samples,)
        A zone per step (1-D).

    Returns
    -------
    plan : ndarray
        ``zones`` without consecutive repeats.

    Examples
    --------
    >>> from skautomata.diagnosis import zone_plan
    >>> zone_plan([1, 1, 2, 2, 3, 3, 3, 2, 1]).tolist()
    [1, 2, 3, 2, 1]
    """
    zones = check_1d("zones", zones)
    if zones.size == 0:
        return zones
    keep = np.ones(zones.size, dtype=bool)
    keep[1:] = zones[1:] != zones[:-1]
    return zones[keep]


class MissionMonitor:
    """Follow a planned zone sequence with the belief; alarm when the robot is elsewhere.

    At each step the belief is *confident* about its arg-max zone when that
    zone's probability is at least ``threshold``. The monitor keeps the index
    of the current planned zone (starting at the first). A zone reported
    confidently for ``persistence`` consecutive steps

    * equal to the current planned zone: nothing happens;
    * equal to the next planned zone (or, with ``max_skip``, one of the
      ``max_skip`` zones after it, the ones between being missed, e.g. a
      short headland crossing the belief never confirmed): the plan moves on
      to it;
    * anything else: an **alarm** on that step and on every following step
      as long as the belief stays confidently in zones off the plan (the
      plan does not move).

    The parameters are checked when the monitor runs: a bad one is a
    ``ValueError`` (out of range) or a ``TypeError`` (wrong type) naming it.

    Parameters
    ----------
    plan : sequence of states
        The planned zones in order, 1-D and non-empty, each a state of the
        model (consecutive repeats are collapsed).
    threshold : float in [0, 1], default=0.9
        Probability above which the belief counts as confident.
    persistence : int >= 1, default=5
        Consecutive confident steps needed to move on or to raise an alarm;
        an integer (a float, even ``5.0`` or ``inf``, is refused).
    max_skip : int >= 0, default=0
        Planned zones that may pass unconfirmed (an integer). ``0``: only the
        current and the next planned zone are expected.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.diagnosis import MissionMonitor
    >>> classes = ["road", "headland", "trees"]
    >>> sure = {z: np.eye(3)[i] * 0.97 + 0.01 for i, z in enumerate(classes)}
    >>> proba = np.array([sure["road"]] * 4 + [sure["headland"]] * 4 + [sure["trees"]] * 4)
    >>> ok = MissionMonitor(["road", "headland", "trees"], persistence=2).run(proba, classes)
    >>> bool(ok.alarm.any()), str(ok.planned[-1])
    (False, 'trees')
    >>> bad = MissionMonitor(["road", "trees"], persistence=2).run(proba, classes)
    >>> int(bad.onsets[0]), str(bad.planned[-1])
    (5, 'trees')

    A short headland the belief never confirms: with ``max_skip=1`` the plan
    may pass it.

    >>> short = np.array([sure["road"]] * 4 + [sure["trees"]] * 4)
    >>> plan = ["road", "headland", "trees"]
    >>> MissionMonitor(plan, persistence=2).run(short, classes).onsets.tolist()
    [5]
    >>> MissionMonitor(plan, persistence=2, max_skip=1).run(short, classes).onsets.tolist()
    []
    """

    def __init__(self, plan, *, threshold=0.9, persistence=5, max_skip=0):
        self.plan = plan
        self.threshold = threshold
        self.persistence = persistence
        self.max_skip = max_skip

    def _check(self):
        plan = zone_plan(check_1d("plan", self.plan, min_samples=1))
        threshold = check_real("threshold", self.threshold, min_val=0, max_val=1)
        persistence = check_int("persistence", self.persistence, min_val=1)
        max_skip = check_int("max_skip", self.max_skip, min_val=0)
        return plan, threshold, persistence, max_skip

    def run(self, proba, classes, sequence_ids=None):
        """Follow the plan along a belief sequence.

        Parameters
        ----------
        proba : array-like of shape (n_samples, n_states)
            The causal belief, rows in time order: finite, non-negative, each
            row summing to 1, one column per class.
        classes : array-like of shape (n_states,)
            The states of the columns, without repeats; they include every
            planned zone.
        sequence_ids : array-like of shape (n_samples,), default=None
            One id per row of ``proba``. The plan starts again at each new
            sequence (each a mission).

        Returns
        -------
        result : Bunch
            ``progress`` (index into ``plan`` per step), ``planned`` (the
            current planned zone), ``confident`` (the confident zone or
            None), ``alarm`` (bool), ``onsets`` (rows where an alarm starts),
            ``plan`` (collapsed), ``completed`` (whether the last planned
            zone was reached, per sequence).

        Raises
        ------
        ValueError
            If ``proba`` is not a belief matrix with one column per class, a
            planned zone is not a class, ``sequence_ids`` does not have one id
            per row of ``proba``, or a parameter is out of range.
        TypeError
            If ``persistence`` or ``max_skip`` is not an integer, or
            ``threshold`` not a number.
        """
        plan, threshold, persistence, max_skip = self._check()
        classes = check_classes(classes)
        proba = check_proba(proba, n_classes=classes.size)
        check_labels("plan", plan, classes, classes_name="the model's states (classes)")
        n = len(proba)
        sequence_ids = check_sequence_ids(sequence_ids, n, "proba")
        # the plan is followed along each sequence, its rows taken in order
        order, starts = sequence_rows(sequence_ids, n)
        proba = proba[order]
        best = np.argmax(proba, axis=1) if n else np.zeros(0, dtype=int)
        sure = proba[np.arange(n), best] >= threshold if n else np.zeros(0, bool)
        progress = np.zeros(n, dtype=int)
        alarm = np.zeros(n, dtype=bool)
        confident = np.empty(n, dtype=object)
        completed = []
        k = persistence
        i = 0
        run_zone, run_length = None, 0
        for t in range(n):
            if starts[t]:
                if t:
                    completed.append(i == plan.size - 1)
                i, run_zone, run_length = 0, None, 0
            zone = classes[best[t]] if sure[t] else None
            confident[t] = zone
            if zone is not None and zone == run_zone:
                run_length += 1
            else:
                run_zone, run_length = zone, (1 if zone is not None else 0)
            ahead = plan[i + 1:i + 2 + max_skip].tolist()
            if zone is not None and run_length >= k:
                if zone == plan[i]:
                    pass
                elif zone in ahead:
                    i += 1 + ahead.index(zone)
                else:
                    alarm[t] = True
            elif zone is not None and t and not starts[t] and alarm[t - 1] \
                    and zone != plan[i] and zone not in ahead:
                # still confidently off the plan (another off-plan zone, not yet persistent)
                alarm[t] = True
            progress[t] = i
        if n:
            completed.append(i == plan.size - 1)
        progress, alarm = in_row_order(order, progress), in_row_order(order, alarm)
        planned = plan[progress] if n else plan[:0]
        return Bunch(progress=progress, planned=planned,
                     confident=in_row_order(order, confident), alarm=alarm,
                     onsets=rising_edges(alarm, sequence_ids), plan=plan,
                     completed=np.array(completed, dtype=bool))

    def run_estimator(self, model, X, sequence_ids=None):
        """:meth:`run` on the causal belief of a fitted automaton or Pipeline on rows X.

        ``sequence_ids`` has one id per row of X.
        """
        self._check()
        sequence_ids = check_sequence_ids(sequence_ids, n_samples(X))
        result = run_filter(model, X, sequence_ids)
        return self.run(result.proba, split_model(model)[1].classes_, sequence_ids)
