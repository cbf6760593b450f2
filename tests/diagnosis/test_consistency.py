"""Consistency monitor: hand-made log-likelihoods, a stuck signal on the orchard, healthy tours."""

import doctest
import warnings

import numpy as np
import pytest
from sklearn.utils import Bunch

from skautomata.diagnosis import (ConsistencyMonitor, detection_delay, stick_signal,
                                  windowed_log_likelihood)
from skautomata.diagnosis import consistency as consistency_module
from skautomata.diagnosis._model import rising_edges
from skautomata.diagnosis.consistency import _threshold_onsets


def test_docstring_examples():
    assert doctest.testmod(consistency_module).failed == 0


def test_window_is_causal_and_restarts_per_sequence():
    ll = np.array([-1.0, -2.0, -3.0, -4.0, -5.0, -6.0])
    ids = np.array([0, 0, 0, 1, 1, 1])
    out = windowed_log_likelihood(ll, 2, ids)
    np.testing.assert_allclose(out, [-1.0, -1.5, -2.5, -4.0, -4.5, -5.5])
    # the future never changes the past
    changed = ll.copy()
    changed[4:] = -100.0
    np.testing.assert_allclose(windowed_log_likelihood(changed, 2, ids)[:4], out[:4])
    assert np.isnan(windowed_log_likelihood([-np.inf, -np.inf], 3)).all()


def test_onset_threshold_counts_rising_edges():
    score = np.array([0.0, -5.0, 0.0, -5.0, -6.0, 0.0, 0.0])
    # below -5 (strictly): only row 4 -> one onset; below 0: rows 1, 3, 4 -> two onsets
    assert _threshold_onsets(score, None, 0) == -6.0    # nothing flagged
    assert _threshold_onsets(score, None, 1) == -5.0
    assert _threshold_onsets(score, None, 2) == np.inf or _threshold_onsets(score, None, 2) >= 0
    assert rising_edges(score < 0).tolist() == [1, 3]


class _FakeAutomaton:
    """Public API of an automaton, with a given per-step log-likelihood (for exact tests)."""

    classes_ = np.array([0, 1])

    def filter(self, X, sequence_ids=None):
        ll = np.asarray(X, dtype=float)[:, 0]
        proba = np.tile([0.5, 0.5], (len(ll), 1))
        return Bunch(proba=proba, confidence=proba.max(1), state=np.zeros(len(ll), int),
                     log_likelihood=ll, recovered=~np.isfinite(ll), mode=(~np.isfinite(ll)) * 1)


def test_threshold_meets_the_rate_on_the_fitting_data_by_construction():
    rng = np.random.default_rng(0)
    healthy = rng.normal(-1.0, 0.3, size=(5000, 1))
    for rate in (0.0, 0.001, 0.01, 0.1):
        monitor = ConsistencyMonitor(_FakeAutomaton(), window=1, false_alarm_rate=rate)
        monitor.fit(healthy)
        assert monitor.healthy_flag_rate_ <= rate
        assert monitor.monitor(healthy).flag.mean() <= rate
    per_hour = ConsistencyMonitor(_FakeAutomaton(), window=5, false_alarm_rate=20, per="hour",
                                  frame_period=0.5).fit(healthy)
    hours = 5000 * 0.5 / 3600
    assert per_hour.healthy_alarms_per_hour_ * hours <= 20 * hours + 1e-9


def test_impossible_rows_are_flagged():
    ll = np.full((30, 1), -1.0)
    ll[12] = -np.inf
    monitor = ConsistencyMonitor(_FakeAutomaton(), window=3, false_alarm_rate=0.0).fit(
        np.full((30, 1), -1.0))
    result = monitor.monitor(ll)
    assert result.impossible.tolist() == [k == 12 for k in range(30)]
    assert result.flag.tolist() == result.impossible.tolist()
    assert result.onsets.tolist() == [12]


def test_per_hour_needs_the_frame_period():
    with pytest.raises(ValueError, match="frame_period"):
        ConsistencyMonitor(_FakeAutomaton(), per="hour").fit(np.zeros((5, 1)))
    with pytest.raises(ValueError, match="y and sequence_ids"):
        ConsistencyMonitor(_FakeAutomaton(), cv=2).fit(np.zeros((5, 1)))


def test_detection_delay():
    d = detection_delay([False, False, True, False, True], 3, frame_period=0.2)
    assert (d.steps, d.seconds, d.flags_before, d.share_after) == (1, 0.2, 1, 0.5)
    assert detection_delay([True, False], 1).steps is None


def test_orchard_stuck_signal_at_an_unseen_value_rises_after_onset_not_before(orchard):
    X, ids, model = orchard["X"], orchard["ids"], orchard["model"]
    train = orchard["train"]
    monitor = ConsistencyMonitor(model, window=10, false_alarm_rate=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        monitor.fit(X[train], sequence_ids=ids[train])
        # calibrated on the training tours: by construction nothing is flagged there
        assert monitor.healthy_flag_rate_ == 0.0
        tour = X[~train]
        onset = 1000
        # the obstacle count stuck far above anything seen: no zone produces it
        faulty = stick_signal(tour, "y_o", onset, value=50 * X["y_o"].max())
        healthy, result = monitor.monitor(tour), monitor.monitor(faulty)
    # before the onset the faulty tour is the healthy tour: same flags, same score
    np.testing.assert_array_equal(result.flag[:onset], healthy.flag[:onset])
    assert np.isfinite(result.score).all()
    delay = detection_delay(result.flag, onset)
    assert delay.steps is not None and delay.steps <= 10
    assert result.flag[onset + 10:].mean() > 0.9
