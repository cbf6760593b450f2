"""Bad inputs to the diagnosis tools: each is refused with an error naming the argument.

One row per attack that used to pass silently (broadcast ids, rows filled with
zeros, beliefs that are not probabilities, labels outside the classes, floats
truncated to windows and onsets, an infinite persistence), plus the checks of
the shared validation module itself.
"""

import doctest
import warnings

import numpy as np
import pandas as pd
import pytest

from skautomata import StochasticAutomatonClassifier
from skautomata.datasets import SensorRecording
from skautomata.diagnosis import (
    ConfidentDecision,
    ConsistencyMonitor,
    MissionMonitor,
    StuckSignalMonitor,
    blind_camera,
    decide,
    decision_curve,
    decision_report,
    detection_delay,
    fit_on_sequences,
    freeze_laser,
    held_out_filter,
    plot_diagnosis,
    repeat_runs,
    run_filter,
    split_by_sequence,
    stick_signal,
    windowed_log_likelihood,
    zone_plan,
)
from skautomata.diagnosis import _model, _validation

N = 40
Y = np.repeat([0, 1, 0, 1], 10)
IDS = np.repeat([0, 1, 2, 3], 10)
X = np.where(np.random.default_rng(0).random(N) < 0.9, Y, 1 - Y)[:, None]
PROBA = np.tile([0.8, 0.2], (N, 1))


def _model_fitted():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return StochasticAutomatonClassifier(output_weight=1).fit(X, Y, sequence_ids=IDS)


MODEL = _model_fitted()


def _consistency():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ConsistencyMonitor(MODEL, window=3, false_alarm_rate=0.0).fit(X)


def _stuck(n_columns=2):
    return StuckSignalMonitor().fit(np.random.default_rng(1).normal(size=(N, n_columns)))


def _recording(n=5):
    return SensorRecording(time=np.arange(n, dtype=float), scans=np.ones((n, 3)),
                           scan_angles=np.array([-1.0, 0.0, 1.0]), max_range=8.0,
                           clouds=[np.ones((4, 3))] * n)


def _with(array, row, column, value):
    out = np.array(array, dtype=float)
    out[row, column] = value
    return out


SHORT_IDS, LONG_IDS = IDS[:-1], np.r_[IDS, IDS]
NEW = StochasticAutomatonClassifier(output_weight=1)

# (attack, call, error type, a pattern the message must match: the argument and what is wrong)
ATTACKS = [
    # sequence ids of the wrong length (were broadcast: every row a new sequence)
    ("decision_report ids short", lambda: decision_report(Y, Y, sequence_ids=SHORT_IDS),
     ValueError, r"sequence_ids .*row of y_true.*\(40,\).*\(39,\)"),
    ("decision_report ids long", lambda: decision_report(Y, Y, sequence_ids=LONG_IDS),
     ValueError, r"sequence_ids .*\(40,\).*\(80,\)"),
    ("decision_report ids scalar", lambda: decision_report(Y, Y, sequence_ids=3),
     ValueError, r"sequence_ids must be 1-D"),
    ("decision_report ids 2-D", lambda: decision_report(Y, Y, sequence_ids=IDS[:, None]),
     ValueError, r"sequence_ids must be 1-D"),
    ("ConfidentDecision.report ids short",
     lambda: ConfidentDecision().fit(PROBA, Y, classes=[0, 1]).report(PROBA, Y,
                                                                     sequence_ids=SHORT_IDS),
     ValueError, r"sequence_ids .*row of proba"),
    ("MissionMonitor.run ids short",
     lambda: MissionMonitor([0, 1]).run(PROBA, [0, 1], sequence_ids=SHORT_IDS),
     ValueError, r"sequence_ids .*row of proba.*\(40,\).*\(39,\)"),
    ("MissionMonitor.run_estimator ids short",
     lambda: MissionMonitor([0, 1]).run_estimator(MODEL, X, sequence_ids=SHORT_IDS),
     ValueError, r"sequence_ids .*row of X"),
    ("StuckSignalMonitor.monitor ids short",
     lambda: _stuck().monitor(np.zeros((N, 2)), sequence_ids=SHORT_IDS),
     ValueError, r"sequence_ids .*row of X"),
    ("StuckSignalMonitor.fit ids short",
     lambda: StuckSignalMonitor().fit(np.zeros((N, 2)), sequence_ids=SHORT_IDS),
     ValueError, r"sequence_ids .*row of X"),
    ("repeat_runs ids short", lambda: repeat_runs(np.zeros((N, 2)), SHORT_IDS),
     ValueError, r"sequence_ids .*row of X"),
    ("windowed_log_likelihood ids short",
     lambda: windowed_log_likelihood(np.zeros(N), 3, SHORT_IDS),
     ValueError, r"sequence_ids .*row of log_likelihood"),
    ("ConsistencyMonitor.monitor ids short", lambda: _consistency().monitor(X, SHORT_IDS),
     ValueError, r"sequence_ids .*row of X"),
    ("run_filter ids short", lambda: run_filter(MODEL, X, SHORT_IDS),
     ValueError, r"sequence_ids .*row of X"),
    ("sequence_ids with a missing id",
     lambda: decision_report(Y, Y, sequence_ids=np.r_[IDS[:-1], np.nan]),
     ValueError, r"sequence_ids"),
    # y or ids one row short (the last row was filled with zeros, or an IndexError)
    ("held_out_filter ids short", lambda: held_out_filter(NEW, X, Y, SHORT_IDS),
     ValueError, r"sequence_ids .*row of X.*\(40,\).*\(39,\)"),
    ("held_out_filter y short", lambda: held_out_filter(NEW, X, Y[:-1], IDS),
     ValueError, r"\by must have one entry per row of X.*\(40,\).*\(39,\)"),
    ("held_out_filter without ids", lambda: held_out_filter(NEW, X, Y, None),
     ValueError, r"sequence_ids"),
    ("ConsistencyMonitor.fit y short", lambda: ConsistencyMonitor(MODEL, cv=2).fit(
        X, Y[:-1], IDS), ValueError, r"\by must have one entry per row of X"),
    ("ConsistencyMonitor.fit ids short", lambda: ConsistencyMonitor(MODEL, cv=2).fit(
        X, Y, SHORT_IDS), ValueError, r"sequence_ids .*row of X"),
    ("fit_on_sequences y short", lambda: fit_on_sequences(NEW, X, Y[:-1], IDS),
     ValueError, r"\by must have one entry per row of X"),
    ("decision_report decisions short", lambda: decision_report(Y, Y[:-1]),
     ValueError, r"decisions .*row of y_true"),
    ("decision_curve y_true short", lambda: decision_curve(PROBA, Y[:-1], [0, 1]),
     ValueError, r"y_true .*row of proba"),
    ("ConfidentDecision.fit y short", lambda: ConfidentDecision().fit(PROBA, Y[:-1]),
     ValueError, r"\by must have one entry per row of proba"),
    ("plot_diagnosis flag short",
     lambda: plot_diagnosis(PROBA, [0, 1], {"fault": np.zeros(N - 1, bool)}),
     ValueError, r"flags\['fault'\] .*row of proba"),
    # a monitor fitted on 2 columns, given 1 (was broadcast)
    ("StuckSignalMonitor 2 columns then 1", lambda: _stuck(2).monitor(np.zeros((N, 1))),
     ValueError, r"X has 1 watched column.*fitted on 2"),
    ("StuckSignalMonitor 1 column then 3", lambda: _stuck(1).monitor(np.zeros((N, 3))),
     ValueError, r"X has 3 watched column.*fitted on 1"),
    ("StuckSignalMonitor missing column",
     lambda: StuckSignalMonitor(columns=["a"]).fit(pd.DataFrame({"b": [1.0, 2.0]})),
     ValueError, r"X lacks watched columns \['a'\]"),
    # beliefs that are not probabilities (threshold_ of 2.35 from unnormalised rows)
    ("ConfidentDecision.fit NaN belief",
     lambda: ConfidentDecision().fit(_with(PROBA, 3, 0, np.nan), Y, classes=[0, 1]),
     ValueError, r"proba contains NaN"),
    ("ConfidentDecision.fit unnormalised", lambda: ConfidentDecision().fit(
        PROBA * 3, Y, classes=[0, 1]), ValueError, r"row of proba must sum to 1.*row 0"),
    ("ConfidentDecision.fit negative", lambda: ConfidentDecision().fit(
        PROBA - 0.5, Y, classes=[0, 1]), ValueError, r"proba must be non-negative.*row 0"),
    ("ConfidentDecision.fit wrong columns", lambda: ConfidentDecision().fit(
        PROBA, Y, classes=[0, 1, 2]), ValueError, r"proba must have 3 columns.*got 2"),
    ("ConfidentDecision.predict unnormalised",
     lambda: ConfidentDecision().fit(PROBA, Y, classes=[0, 1]).predict(PROBA / 2),
     ValueError, r"row of proba must sum to 1"),
    ("decide infinite belief", lambda: decide(_with(PROBA, 0, 1, np.inf), [0, 1], 0.5),
     ValueError, r"proba contains infinity"),
    ("decide 1-D belief", lambda: decide([0.5, 0.5], [0, 1], 0.5),
     ValueError, r"proba must be 2-D"),
    ("decision_curve negative", lambda: decision_curve(PROBA - 0.5, Y, [0, 1]),
     ValueError, r"proba must be non-negative"),
    ("MissionMonitor.run NaN belief",
     lambda: MissionMonitor([0, 1]).run(np.full((5, 2), np.nan), [0, 1]),
     ValueError, r"proba contains NaN"),
    ("MissionMonitor.run unnormalised",
     lambda: MissionMonitor([0, 1]).run(PROBA * 0.5, [0, 1]),
     ValueError, r"row of proba must sum to 1"),
    ("plot_diagnosis negative", lambda: plot_diagnosis(PROBA - 0.5, [0, 1], {}),
     ValueError, r"proba must be non-negative"),
    # labels that are not among the classes (were scored as wrong, or ignored)
    ("ConfidentDecision.fit y not in classes", lambda: ConfidentDecision().fit(
        PROBA, Y + 5, classes=[0, 1]), ValueError, r"\by has labels not in classes.*\[5, 6\]"),
    ("decision_curve y_true not in classes", lambda: decision_curve(PROBA, Y + 5, [0, 1]),
     ValueError, r"y_true has labels not in classes"),
    ("decide classes repeated", lambda: decide(PROBA, [0, 0], 0.5),
     ValueError, r"classes must not repeat"),
    ("MissionMonitor plan zone not a class", lambda: MissionMonitor([0, 7]).run(PROBA, [0, 1]),
     ValueError, r"plan has labels not in the model's states.*\[7\]"),
    ("MissionMonitor 2-D plan", lambda: MissionMonitor([[0, 1]]).run(PROBA, [0, 1]),
     ValueError, r"plan must be 1-D"),
    # windows, onsets, counts: non-integers were truncated, negatives crashed
    ("windowed_log_likelihood window 2.5", lambda: windowed_log_likelihood(np.zeros(5), 2.5),
     TypeError, r"window must be an instance of int, not float"),
    ("windowed_log_likelihood window 2.0", lambda: windowed_log_likelihood(np.zeros(5), 2.0),
     TypeError, r"window must be an instance of int"),
    ("windowed_log_likelihood window '3'", lambda: windowed_log_likelihood(np.zeros(5), "3"),
     TypeError, r"window must be an instance of int, not str"),
    ("windowed_log_likelihood window 0", lambda: windowed_log_likelihood(np.zeros(5), 0),
     ValueError, r"window == 0, must be >= 1"),
    ("windowed_log_likelihood window -1", lambda: windowed_log_likelihood(np.zeros(5), -1),
     ValueError, r"window == -1, must be >= 1"),
    ("windowed_log_likelihood window inf", lambda: windowed_log_likelihood(np.zeros(5), np.inf),
     TypeError, r"window must be an instance of int"),
    ("windowed_log_likelihood window True", lambda: windowed_log_likelihood(np.zeros(5), True),
     TypeError, r"window must be an integer, got the bool"),
    ("windowed_log_likelihood 2-D", lambda: windowed_log_likelihood(np.zeros((5, 2)), 2),
     ValueError, r"log_likelihood must be 1-D"),
    ("ConsistencyMonitor window 2.5", lambda: ConsistencyMonitor(MODEL, window=2.5).fit(X),
     ValueError, r"'window' parameter"),
    ("detection_delay onset 2.5", lambda: detection_delay([0, 1, 1, 0], 2.5),
     TypeError, r"onset must be an instance of int, not float"),
    ("detection_delay onset -1", lambda: detection_delay([0, 1, 1, 0], -1),
     ValueError, r"onset == -1, must be >= 0"),
    ("detection_delay onset past the end", lambda: detection_delay([0, 1, 1, 0], 4),
     ValueError, r"onset == 4, must be <= 3"),
    ("detection_delay flag not boolean", lambda: detection_delay([0, 2, np.nan], 0),
     ValueError, r"flag must hold booleans"),
    ("detection_delay frame_period 0", lambda: detection_delay([0, 1], 0, frame_period=0),
     ValueError, r"frame_period == 0, must be > 0"),
    ("stick_signal onset 1.7", lambda: stick_signal(np.zeros((5, 2)), 0, 1.7),
     TypeError, r"onset must be an instance of int, not float"),
    ("stick_signal stop 2.5", lambda: stick_signal(np.zeros((5, 2)), 0, 1, 2.5),
     TypeError, r"stop must be an instance of int, not float"),
    ("stick_signal stop before onset", lambda: stick_signal(np.zeros((5, 2)), 0, 3, 2),
     ValueError, r"stop == 2, must be >= 4"),
    ("stick_signal column outside", lambda: stick_signal(np.zeros((5, 2)), 2, 1),
     ValueError, r"column == 2, must be <= 1"),
    ("stick_signal unknown name", lambda: stick_signal(pd.DataFrame({"a": [1.0, 2.0]}), "b", 0),
     ValueError, r"column 'b' is not a column of X"),
    ("freeze_laser onset 1.5", lambda: freeze_laser(_recording(), 1.5),
     TypeError, r"onset must be an instance of int"),
    ("blind_camera n_points 1.5", lambda: blind_camera(_recording(), 1, n_points=1.5),
     TypeError, r"n_points must be an instance of int"),
    ("split_by_sequence cv 2.5", lambda: list(split_by_sequence(IDS, 2.5)),
     TypeError, r"cv must be an instance of int, not float"),
    ("split_by_sequence cv too large", lambda: list(split_by_sequence(IDS, 5)),
     ValueError, r"cv == 5, must be <= 4"),
    ("held_out_filter cv 2.5", lambda: held_out_filter(NEW, X, Y, IDS, cv=2.5),
     TypeError, r"cv must be an instance of int"),
    # persistence and other mission parameters (inf overflowed, NaN crashed)
    ("MissionMonitor persistence inf",
     lambda: MissionMonitor([0, 1], persistence=np.inf).run(PROBA, [0, 1]),
     TypeError, r"persistence must be an instance of int, not float"),
    ("MissionMonitor persistence nan",
     lambda: MissionMonitor([0, 1], persistence=np.nan).run(PROBA, [0, 1]),
     TypeError, r"persistence must be an instance of int"),
    ("MissionMonitor persistence 2.5",
     lambda: MissionMonitor([0, 1], persistence=2.5).run(PROBA, [0, 1]),
     TypeError, r"persistence must be an instance of int"),
    ("MissionMonitor persistence 0",
     lambda: MissionMonitor([0, 1], persistence=0).run(PROBA, [0, 1]),
     ValueError, r"persistence == 0, must be >= 1"),
    ("MissionMonitor max_skip inf",
     lambda: MissionMonitor([0, 1], max_skip=np.inf).run(PROBA, [0, 1]),
     TypeError, r"max_skip must be an instance of int"),
    ("MissionMonitor max_skip -1",
     lambda: MissionMonitor([0, 1], max_skip=-1).run(PROBA, [0, 1]),
     ValueError, r"max_skip == -1, must be >= 0"),
    ("MissionMonitor threshold nan",
     lambda: MissionMonitor([0, 1], threshold=np.nan).run(PROBA, [0, 1]),
     ValueError, r"threshold must be a finite number"),
    ("MissionMonitor threshold 1.5",
     lambda: MissionMonitor([0, 1], threshold=1.5).run(PROBA, [0, 1]),
     ValueError, r"threshold == 1.5, must be <= 1"),
    ("decide threshold nan", lambda: decide(PROBA, [0, 1], np.nan),
     ValueError, r"threshold must be a finite number"),
    ("decide threshold str", lambda: decide(PROBA, [0, 1], "0.5"),
     TypeError, r"threshold must be an instance of"),
    ("decision_curve threshold nan", lambda: decision_curve(PROBA, Y, [0, 1], [0.5, np.nan]),
     ValueError, r"thresholds must be finite"),
    ("decision_report frame_period -1", lambda: decision_report(Y, Y, frame_period=-1),
     ValueError, r"frame_period == -1, must be > 0"),
    ("decision_report empty", lambda: decision_report([], []),
     ValueError, r"y_true must have at least 1 row"),
    ("zone_plan 2-D", lambda: zone_plan([[1, 2]]), ValueError, r"zones must be 1-D"),
]


@pytest.mark.parametrize("call, error, pattern", [a[1:] for a in ATTACKS],
                         ids=[a[0] for a in ATTACKS])
def test_bad_input_is_refused_with_its_name(call, error, pattern):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(error, match=pattern):
            call()


def test_good_inputs_next_to_the_refused_ones_still_work():
    """The same calls with the right lengths and types give the documented results."""
    report = decision_report(Y, Y, sequence_ids=IDS)
    assert report.change_rows.size == 0 and report.correct_rate == 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = held_out_filter(NEW, X, Y, IDS, cv=2)
    assert out.fold.min() == 0 and np.allclose(out.proba.sum(axis=1), 1.0)
    assert _stuck(2).monitor(np.zeros((N, 2))).stuck.shape == (N, 2)
    np.testing.assert_array_equal(windowed_log_likelihood(np.arange(4.0), np.int64(2)),
                                  [0.0, 0.5, 1.5, 2.5])
    mission = MissionMonitor([0], persistence=np.int32(3)).run(PROBA, [0, 1], IDS)
    assert not mission.alarm.any() and mission.completed.tolist() == [True] * 4
    assert detection_delay([0, 0, 1], np.int64(1)).steps == 1
    # float32 beliefs within float32 rounding of 1 are beliefs
    rounded = np.array([[0.1, 0.2, 0.7]], dtype=np.float32)
    assert decide(rounded, [0, 1, 2], 0.5).tolist() == [2]


def test_belief_tolerance_follows_the_float_type():
    near = np.array([[0.5, 0.5 + 1e-6]])
    with pytest.raises(ValueError, match="sum to 1"):
        _validation.check_proba(near)
    assert _validation.check_proba(near.astype(np.float32)).dtype == np.float32
    assert _validation.check_proba([[0.5, 0.5 + 1e-10]]).dtype == np.float64


@pytest.mark.parametrize("module", [_validation, _model])
def test_docstring_examples(module):
    assert doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE).failed == 0
