"""Rows of two sequences interleaved give the results of the same sequences one after the other."""

import warnings

import numpy as np
import pandas as pd
import pytest

from skautomata.diagnosis import (
    ConsistencyMonitor,
    MissionMonitor,
    StuckSignalMonitor,
    decision_report,
    held_out_filter,
    repeat_runs,
    run_filter,
    split_by_sequence,
    stick_signal,
    windowed_log_likelihood,
    zone_plan,
)


def interleaving(ids, seed=0):
    """A row order mixing the sequences, each sequence's rows kept in their order."""
    ids = np.asarray(ids)
    rng = np.random.default_rng(seed)
    pick = rng.permutation(ids)                  # which sequence each slot takes its next row from
    queues = {s: list(np.flatnonzero(ids == s)) for s in np.unique(ids)}
    return np.array([queues[s].pop(0) for s in pick])


def same_rows(interleaved_rows, perm, contiguous_rows):
    """Row indices found on the interleaved table name the same rows as on the contiguous one."""
    return sorted(perm[np.asarray(interleaved_rows, dtype=int)].tolist()) == list(contiguous_rows)


@pytest.fixture(scope="module")
def two_tours(orchard):
    """Held-out tour 0 with a stuck obstacle count from row 600, then tour 1; 900 rows each."""
    X, y, ids = orchard["X"], orchard["y"], orchard["ids"]
    first = X[ids == 0].iloc[:900]
    faulty = stick_signal(first, "y_o", 600, value=50 * X["y_o"].max())
    X_c = pd.concat([faulty, X[ids == 1].iloc[:900]], ignore_index=True)
    y_c = np.concatenate([y[ids == 0][:900], y[ids == 1][:900]])
    ids_c = np.repeat([0, 1], 900)
    perm = interleaving(ids_c)
    assert not np.array_equal(perm, np.arange(perm.size))
    return X_c, y_c, ids_c, perm


def test_interleaving_keeps_each_sequence_in_order():
    ids = np.repeat([5, 7], [3, 4])
    perm = interleaving(ids)
    for s in (5, 7):
        rows = perm[ids[perm] == s]
        assert rows.tolist() == np.flatnonzero(ids == s).tolist()


def test_windowed_log_likelihood_by_hand():
    ll = [-1.0, -10.0, -3.0, -20.0, -5.0]
    ids = ["a", "b", "a", "b", "a"]
    # a: -1, -3, -5 -> windows of 2: -1, -2, -4; b: -10, -20 -> -10, -15
    assert windowed_log_likelihood(ll, 2, ids).tolist() == [-1.0, -10.0, -2.0, -15.0, -4.0]


def test_decision_report_by_hand():
    # sequence a: 1 1 2 2 (change at its row 2, reported right one step later)
    # sequence b: 3 3 3   (no change); rows alternate a b a b a b a
    truth = [1, 3, 1, 3, 2, 3, 2]
    said = [1, 3, 1, 3, "uncertain", 3, 2]
    ids = [0, 1, 0, 1, 0, 1, 0]
    report = decision_report(truth, said, sequence_ids=ids)
    assert report.change_rows.tolist() == [4] and report.delays.tolist() == [1.0]
    # without the ids the rows are one sequence that changes state at every row
    assert decision_report(truth, said).change_rows.size == 6


def test_repeat_runs_by_hand():
    values = np.array([[1.0], [2.0], [1.0], [2.0], [1.0], [3.0]])
    assert repeat_runs(values, [0, 1, 0, 1, 0, 1])[:, 0].tolist() == [1, 1, 2, 2, 3, 1]


def test_filter_and_consistency_monitor(orchard, two_tours):
    X_c, _, ids_c, perm = two_tours
    X_i, ids_i = X_c.iloc[perm], ids_c[perm]
    model = orchard["model"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        contiguous, interleaved = run_filter(model, X_c, ids_c), run_filter(model, X_i, ids_i)
        np.testing.assert_allclose(interleaved.proba, contiguous.proba[perm], atol=1e-12)
        np.testing.assert_allclose(interleaved.log_likelihood, contiguous.log_likelihood[perm],
                                   atol=1e-9)
        for per, rate in (("step", 0.01), ("hour", 20.0)):
            on_c = ConsistencyMonitor(model, false_alarm_rate=rate, per=per,
                                      frame_period=0.17).fit(X_c, sequence_ids=ids_c)
            on_i = ConsistencyMonitor(model, false_alarm_rate=rate, per=per,
                                      frame_period=0.17).fit(X_i, sequence_ids=ids_i)
            assert on_i.threshold_ == pytest.approx(on_c.threshold_)
            assert on_i.healthy_alarms_per_hour_ == pytest.approx(on_c.healthy_alarms_per_hour_)
            result_c, result_i = on_c.monitor(X_c, ids_c), on_i.monitor(X_i, ids_i)
            np.testing.assert_allclose(result_i.score, result_c.score[perm], atol=1e-9)
            np.testing.assert_array_equal(result_i.flag, result_c.flag[perm])
            assert result_c.onsets.size > 0
            assert same_rows(result_i.onsets, perm, result_c.onsets)


def test_held_out_filter(orchard):
    X, y, ids = orchard["X"], orchard["y"], orchard["ids"]
    keep = np.flatnonzero(np.isin(ids, [0, 1, 2]))
    keep = keep[np.isin(np.arange(keep.size) % 4, [0])]        # a quarter of the rows: quick
    X_c, y_c, ids_c = X.iloc[keep].reset_index(drop=True), y[keep], ids[keep]
    perm = interleaving(ids_c, seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        contiguous = held_out_filter(orchard["model"], X_c, y_c, ids_c)
        interleaved = held_out_filter(orchard["model"], X_c.iloc[perm], y_c[perm], ids_c[perm])
    np.testing.assert_allclose(interleaved.proba, contiguous.proba[perm], atol=1e-12)
    np.testing.assert_array_equal(interleaved.fold, contiguous.fold[perm])
    folds = list(split_by_sequence(ids_c[perm]))
    assert len(folds) == 3 and all(set(ids_c[perm][test]) == {k} for k, (_, test) in
                                   enumerate(folds))


def test_decisions_mission_and_stuck_signals(orchard, two_tours):
    X_c, y_c, ids_c, perm = two_tours
    X_i, y_i, ids_i = X_c.iloc[perm], y_c[perm], ids_c[perm]
    model = orchard["model"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        proba_c = run_filter(model, X_c, ids_c).proba
    proba_i, classes = proba_c[perm], model[-1].classes_
    said_c = classes[proba_c.argmax(1)]
    rep_c = decision_report(y_c, said_c, sequence_ids=ids_c)
    rep_i = decision_report(y_i, said_c[perm], sequence_ids=ids_i)
    assert rep_c.change_rows.size >= 4
    assert rep_i.false_alarm_rate == pytest.approx(rep_c.false_alarm_rate)
    order = np.argsort(perm[rep_i.change_rows])
    assert perm[rep_i.change_rows][order].tolist() == rep_c.change_rows.tolist()
    np.testing.assert_array_equal(rep_i.delays[order], rep_c.delays)

    # dense and sparse rows swapped in the plan: alarms on both tours
    plan = np.array([{3: 4, 4: 3}.get(int(z), int(z)) for z in zone_plan(y_c[ids_c == 0])])
    mission = MissionMonitor(plan, max_skip=1)
    run_c, run_i = mission.run(proba_c, classes, ids_c), mission.run(proba_i, classes, ids_i)
    assert run_c.onsets.size > 0
    np.testing.assert_array_equal(run_i.progress, run_c.progress[perm])
    np.testing.assert_array_equal(run_i.alarm, run_c.alarm[perm])
    assert same_rows(run_i.onsets, perm, run_c.onsets)
    np.testing.assert_array_equal(run_i.completed, run_c.completed)

    columns = ["y_gp", "y_o", "y_ls", "y_fs", "y_vp"]
    stuck_c = StuckSignalMonitor(columns=columns).fit(X_c, sequence_ids=ids_c)
    stuck_i = StuckSignalMonitor(columns=columns).fit(X_i, sequence_ids=ids_i)
    np.testing.assert_array_equal(stuck_i.max_run_, stuck_c.max_run_)
    healthy = StuckSignalMonitor(columns=columns, margin=0).fit(
        orchard["X"][orchard["train"]], sequence_ids=orchard["ids"][orchard["train"]])
    flags_c, flags_i = healthy.monitor(X_c, ids_c), healthy.monitor(X_i, ids_i)
    assert flags_c.onsets.size > 0
    np.testing.assert_array_equal(flags_i.flag, flags_c.flag[perm])
    assert same_rows(flags_i.onsets, perm, flags_c.onsets)
