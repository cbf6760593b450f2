"""Mission monitor on hand-made beliefs and an orchard tour; fault injection; stuck monitor."""

import doctest
import warnings

import matplotlib
import numpy as np
import pytest

from skautomata.datasets import SensorRecording
from skautomata.diagnosis import (ConsistencyMonitor, MissionMonitor, StuckSignalMonitor,
                                  blind_camera, freeze_laser, plot_diagnosis, stick_signal,
                                  zone_plan)
from skautomata.diagnosis import faults, mission, stuck
from skautomata.diagnosis import _plot

matplotlib.use("Agg")


@pytest.mark.parametrize("module", [mission, faults, stuck, _plot])
def test_docstring_examples(module):
    assert doctest.testmod(module).failed == 0


def _belief(zones, classes, p=0.95):
    rows = np.full((len(zones), len(classes)), (1 - p) / (len(classes) - 1))
    for t, z in enumerate(zones):
        rows[t, classes.index(z)] = p
    return rows


def test_mission_flicker_neither_advances_nor_alarms():
    classes = [1, 2, 3]
    zones = [1] * 10 + [3, 3] + [1] * 5 + [2] * 10 + [3] * 10    # a 2-step flicker to 3
    result = MissionMonitor([1, 2, 3], persistence=3).run(_belief(zones, classes), classes)
    assert not result.alarm.any()
    assert result.progress[:19].max() == 0 and result.progress[19] == 1   # 3rd step of zone 2
    assert result.completed.tolist() == [True]


def test_mission_wrong_plan_alarms_at_the_right_place():
    classes = [1, 2, 3, 4]
    zones = [1] * 10 + [2] * 10 + [4] * 10 + [2] * 10
    proba = _belief(zones, classes)
    right = MissionMonitor(zone_plan(zones), persistence=4).run(proba, classes)
    assert not right.alarm.any() and right.completed.all()
    wrong = MissionMonitor([1, 2, 3, 2], persistence=4).run(proba, classes)
    assert wrong.onsets.tolist() == [23]                  # 4th confident step in zone 4
    assert wrong.alarm[23:30].all() and not wrong.alarm[:23].any()
    # unconfident beliefs never alarm
    doubt = MissionMonitor([1, 2, 3, 2], threshold=0.99, persistence=4).run(proba, classes)
    assert not doubt.alarm.any()


def test_mission_restarts_per_sequence_and_checks_zones():
    classes = [1, 2]
    proba = _belief([1, 1, 2, 2, 1, 1, 2, 2], classes)
    r = MissionMonitor([1, 2], persistence=2).run(proba, classes, sequence_ids=[0] * 4 + [1] * 4)
    assert r.progress.tolist() == [0, 0, 0, 1, 0, 0, 0, 1] and r.completed.tolist() == [True] * 2
    with pytest.raises(ValueError, match=r"plan has labels not in the model's states.*\[5\]"):
        MissionMonitor([1, 5]).run(proba, classes)


def test_mission_on_an_orchard_tour(orchard):
    X, y, model, train = orchard["X"], orchard["y"], orchard["model_auto"], orchard["train"]
    truth = y[~train]
    plan = zone_plan(truth)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        quiet = MissionMonitor(plan, max_skip=1).run_estimator(model, X[~train])
        wrong_plan = np.array([{3: 4, 4: 3}.get(int(z), int(z)) for z in plan])
        bad = MissionMonitor(wrong_plan, max_skip=1).run_estimator(model, X[~train])
    assert quiet.onsets.size <= 1 and quiet.completed.all()
    # the alarm comes once the tour is in the first swapped zone (dense rows), within 30 s
    enters = np.flatnonzero(truth == 3)[0]
    assert bad.onsets.size and enters <= bad.onsets[0] <= enters + 180
    assert not bad.alarm[:enters].any()


def _recording(n=6):
    rng = np.random.default_rng(0)
    return SensorRecording(time=np.arange(n) * 0.2, scans=rng.uniform(1, 8, (n, 5)),
                           scan_angles=np.linspace(-1, 1, 5), max_range=8.0,
                           clouds=[rng.normal(size=(30, 3)) for _ in range(n)],
                           cloud_labels=[np.ones(30, int) for _ in range(n)],
                           zone=np.ones(n, int))


def test_faults_modify_a_copy_only():
    rec = _recording()
    frozen = freeze_laser(rec, 2, 4)
    np.testing.assert_array_equal(frozen.scans[2], frozen.scans[3])
    np.testing.assert_array_equal(frozen.scans[4:], rec.scans[4:])
    assert not np.array_equal(rec.scans[2], rec.scans[3])
    blind = blind_camera(rec, 3)
    assert [len(c) for c in blind.clouds] == [30, 30, 30, 0, 0, 0]
    assert [len(c) for c in blind.cloud_labels] == [30, 30, 30, 0, 0, 0]
    assert [len(c) for c in rec.clouds] == [30] * 6
    assert blind.meta["faults"][0]["fault"] == "blinded camera" and "faults" not in rec.meta
    with pytest.raises(ValueError, match="inside"):
        freeze_laser(rec, 6)


def test_stuck_signal_frame_and_array():
    import pandas as pd
    X = pd.DataFrame({"a": np.arange(5.0), "b": np.arange(5.0) * 2})
    out = stick_signal(X, "b", 2)
    assert out["b"].tolist() == [0.0, 2.0, 4.0, 4.0, 4.0] and X["b"].tolist()[-1] == 8.0


def test_stuck_monitor_on_the_orchard_table(orchard):
    data, X, ids, train = orchard["data"], orchard["X"], orchard["ids"], orchard["train"]
    monitor = StuckSignalMonitor(columns=list(data.feature_names)).fit(
        X[train], sequence_ids=ids[train])
    tour = X[~train]
    assert not monitor.monitor(tour).flag.any()
    faulty = stick_signal(tour, "y_gp", 700)
    result = monitor.monitor(faulty)
    assert not result.flag[:700].any()
    limit = monitor.max_run_[0] + monitor.margin
    assert result.onsets.tolist() == [700 + limit] and result.flag[700 + limit:].all()
    assert result.stuck_columns[-1] == ["y_gp"]


def test_plot_belief_and_flags(orchard, tmp_path):
    import matplotlib.pyplot as plt

    X, y, ids, model, train = (orchard[k] for k in ("X", "y", "ids", "model", "train"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        monitor = ConsistencyMonitor(model, false_alarm_rate=0.001).fit(
            X[train], sequence_ids=ids[train])
        faulty = stick_signal(X[~train], "y_o", 1000, value=50 * X["y_o"].max())
        result = monitor.monitor(faulty)
    alarm = MissionMonitor(zone_plan(y[~train]), max_skip=1).run(result.proba, model[-1].classes_)
    disp = plot_diagnosis(result.proba, model[-1].classes_,
                          {"unlikely": result.unlikely, "impossible": result.impossible,
                           "mission alarm": alarm.alarm}, y_true=y[~train])
    assert disp.flag_lines_["unlikely"] is not None and disp.flag_lines_["impossible"] is None
    path = tmp_path / "diagnosis.png"
    disp.figure_.savefig(path)
    assert path.stat().st_size > 0
    plt.close("all")
