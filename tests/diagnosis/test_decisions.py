"""Confident decisions against hand-made beliefs whose right answers are known."""

import doctest

import numpy as np
import pytest

from skautomata.diagnosis import ConfidentDecision, decide, decision_curve, decision_report
from skautomata.diagnosis import decisions as decisions_module


def test_docstring_examples():
    assert doctest.testmod(decisions_module).failed == 0


def test_threshold_is_the_smallest_with_the_target_rate():
    # confidences 0.99 (right), 0.9 (wrong), 0.8 (right), 0.7 (wrong), 0.6 (right)
    proba = np.array([[0.99, 0.01], [0.9, 0.1], [0.8, 0.2], [0.3, 0.7], [0.4, 0.6]])
    truth = np.array([0, 1, 0, 0, 1])
    # at most one wrong report in five steps: the 0.7 row may be dropped, the 0.9 one kept
    rule = ConfidentDecision(false_alarm_rate=0.2).fit(proba, truth)
    assert rule.threshold_ == pytest.approx(0.8)
    assert rule.false_alarm_rate_ == pytest.approx(0.2)
    assert rule.missed_detection_rate_ == pytest.approx(0.6)   # the 0.9, 0.7, 0.6 rows
    assert rule.predict(proba).tolist() == [0, 0, 0, "uncertain", "uncertain"]  # row 1 wrong
    # no false alarm at all: only the 0.99 row
    strict = ConfidentDecision(false_alarm_rate=0.0).fit(proba, truth)
    assert strict.threshold_ == pytest.approx(0.99)
    assert strict.false_alarm_rate_ == 0.0


def test_fixed_threshold_and_custom_label():
    rule = ConfidentDecision(threshold=0.5, uncertain=-1).fit([[0.6, 0.4]], [1], classes=[1, 2])
    assert rule.threshold_ == 0.5
    assert rule.predict([[0.45, 0.55], [0.5, 0.5]]).tolist() == [2, 1]
    assert decide([[0.4, 0.35, 0.25]], [7, 8, 9], 0.5, uncertain=None).tolist() == [None]


def test_curve_is_monotone_and_matches_a_loop():
    rng = np.random.default_rng(1)
    proba = rng.dirichlet(np.ones(3), size=200)
    truth = rng.integers(0, 3, size=200)
    curve = decision_curve(proba, truth, [0, 1, 2])
    assert np.all(np.diff(curve.false_alarm_rate) <= 0)
    assert np.all(np.diff(curve.uncertain_rate) >= 0)
    assert curve.uncertain_rate[-1] == 1.0
    for t, fa, md in zip(curve.thresholds[::17], curve.false_alarm_rate[::17],
                         curve.missed_detection_rate[::17]):
        said = decide(proba, [0, 1, 2], t)
        wrong = np.array([s != "uncertain" and s != y for s, y in zip(said, truth)])
        right = np.array([s == y for s, y in zip(said, truth)])
        assert fa == pytest.approx(wrong.mean())
        assert md == pytest.approx(1 - right.mean())


def test_report_delays_per_change_and_sequence():
    truth = np.array([1, 1, 2, 2, 2, 3, 3, 1, 1, 2, 2])
    ids = np.array([0] * 7 + [1] * 4)
    said = np.array([1, 1, "uncertain", 1, 2, "uncertain", "uncertain", "uncertain", 1, 2, 2],
                    dtype=object)
    r = decision_report(truth, said, sequence_ids=ids, frame_period=0.5)
    # changes at 2 (to 2, seen at 4), 5 (to 3, never before the sequence ends), 9 (to 2, at once);
    # row 7 starts a new sequence: not a change
    assert r.change_rows.tolist() == [2, 5, 9]
    np.testing.assert_array_equal(r.delays, [2.0, np.nan, 0.0])
    assert r.never_detected == 1 and r.median_delay == 1.0
    np.testing.assert_array_equal(r.delay_seconds, [1.0, np.nan, 0.0])
    assert r.false_alarm_rate == pytest.approx(1 / 11)          # row 3
    assert r.uncertain_rate == pytest.approx(4 / 11)
    assert r.missed_detection_rate == pytest.approx(5 / 11)


def test_bad_inputs():
    with pytest.raises(ValueError, match="columns"):
        ConfidentDecision().fit([[0.5, 0.5]], [0], classes=[0, 1, 2])
    with pytest.raises(ValueError, match="shape"):
        decision_report([1, 2], [1])
    with pytest.raises(ValueError):
        ConfidentDecision(false_alarm_rate=2.0).fit([[1.0]], [0])
