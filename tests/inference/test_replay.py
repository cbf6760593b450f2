"""Replay of recorded logs through a model file: against the batch observer, and the command."""

import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest
from orchard_replay import COLUMNS
from rosbag_writer import write_bag

from skautomata.automaton import JointOutputModel
from skautomata.cli import main
from skautomata.datasets import simulate_orchard_tour
from skautomata.inference import load_model, plot_replay, replay_log, save_model
from skautomata.orchard import make_orchard_pipeline
from skautomata.perception import PerceptionSignals

@pytest.fixture(scope="module")
def tour():
    return simulate_orchard_tour(3, n_frames=30)


@pytest.fixture(scope="module")
def bag(tour, tmp_path_factory):
    return write_bag(tour, tmp_path_factory.mktemp("bags") / "tour")


BAG_ARGS = {"cloud_topic": "/cloud", "odom_topic": "/odom"}


def _belief(result):
    return result.filter(regex="^p_").to_numpy()


def test_a_bag_replays_as_the_batch_observer_on_the_recorded_signals(model_file, fitted,
                                                                     tour, bag):
    result = replay_log(model_file, bag, bag_options={"laser_height": tour.laser_height},
                        **BAG_ARGS)
    # independently: the perception on the simulated recording itself (default permeability
    # models: a bag has no laser labels), then the fitted pipeline's batch causal filter
    signals = PerceptionSignals(class_models="default", add_moving=True)
    X = pd.DataFrame(signals.fit_transform(tour), columns=COLUMNS)
    expected = fitted.predict_proba(X)
    np.testing.assert_allclose(_belief(result), expected, atol=1e-9)
    classes = fitted[-1].classes_
    assert list(result.columns) == ["time", "frame", *[f"p_{c}" for c in classes], "state",
                                    "confidence", "log_likelihood", "impossible", "uncertain",
                                    "alarm"]
    np.testing.assert_array_equal(result.state, classes[expected.argmax(axis=1)])
    np.testing.assert_allclose(result.confidence, expected.max(axis=1), atol=1e-9)
    np.testing.assert_allclose(result.time, tour.time - tour.time[0], atol=1e-9)
    np.testing.assert_array_equal(result.uncertain, result.confidence < 0.5)
    np.testing.assert_array_equal(result.alarm, result.uncertain | result.impossible)
    # the zones of the tour are mostly found (a sanity check of the whole chain)
    assert (result.state.to_numpy() == tour.zone).mean() > 0.6


def test_a_given_perception_is_used(model_file, fitted, tour, bag):
    options = {"laser_height": tour.laser_height}
    perception = PerceptionSignals(no_return="zero", add_moving=True)   # unfitted: fitted here
    result = replay_log(model_file, bag, perception=perception, bag_options=options,
                        **BAG_ARGS)
    signals = PerceptionSignals(no_return="zero", class_models="default", add_moving=True)
    X = pd.DataFrame(signals.fit_transform(tour), columns=COLUMNS)
    with warnings.catch_warnings():     # other free space than in training: unseen symbols
        warnings.simplefilter("ignore")
        expected = fitted.predict_proba(X)
    np.testing.assert_allclose(_belief(result), expected, atol=1e-9)
    assert not hasattr(perception, "class_models_")       # the caller's object is left alone
    with pytest.raises(ValueError, match=r"does not give the model's columns \['moving'\]"):
        replay_log(model_file, bag, perception=PerceptionSignals(), bag_options=options,
                   **BAG_ARGS)


def test_a_csv_of_signals_replays_as_the_batch_observer(fitted, model_file, table, tmp_path):
    part = table[table.tour.isin([0, 1])].groupby("tour").head(150)
    path = tmp_path / "signals.csv"
    part.drop(columns=["zone"]).to_csv(path, index=False)
    result = replay_log(model_file, path, sequence="tour")
    np.testing.assert_allclose(
        _belief(result), fitted.predict_proba(part[COLUMNS], sequence_ids=part.tour),
        atol=1e-9)
    np.testing.assert_array_equal(result.time, part.time)
    # without the sequence column the two tours are one sequence whose time goes back
    with pytest.raises(ValueError, match="time goes back at row 150"):
        replay_log(model_file, path)
    joined = replay_log(model_file, part.drop(columns=["time"]))  # timed by the row number
    np.testing.assert_allclose(_belief(joined), fitted.predict_proba(part[COLUMNS]), atol=1e-9)
    assert not np.allclose(_belief(joined)[150:160], _belief(result)[150:160])
    # an in-memory table and a fitted model give the same
    np.testing.assert_allclose(_belief(replay_log(fitted, part, sequence="tour")),
                               _belief(result), atol=1e-12)


def test_impossible_frames_are_the_observers_recoveries(table, tmp_path):
    """Pure counts (no smoothing): some steps of an unseen tour are impossible."""
    train, test = table[table.tour != 0], table[table.tour == 0].head(600)
    model = make_orchard_pipeline(adjacency=None, output_weight=1.0, transition_bias=0.0,
                                  output_model=JointOutputModel(pseudocount=0.0, smoothing=0.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.fit(train[COLUMNS], train.zone,
                  stochasticautomatonclassifier__sequence_ids=train.tour)
        batch = model[-1].filter(model[0].transform(test[COLUMNS]))
    result = replay_log(save_model(model, tmp_path / "counts.npz"), test)
    assert batch.recovered.any()
    np.testing.assert_array_equal(result.impossible, batch.recovered)
    np.testing.assert_allclose(result.log_likelihood, batch.log_likelihood, atol=1e-9)
    assert np.isneginf(result.log_likelihood[result.impossible == 1]).all()
    np.testing.assert_array_equal(result.alarm, result.impossible | (batch.confidence < 0.5))


def test_bad_input_is_a_clear_value_error(model_file, table, bag, tmp_path):
    path = tmp_path / "partial.csv"
    table.head(5).drop(columns=["y_vp"]).to_csv(path, index=False)
    with pytest.raises(ValueError, match=r"lacks the model's columns \['y_vp'\]"):
        replay_log(model_file, path)
    with pytest.raises(ValueError, match="model file not found"):
        replay_log(tmp_path / "none.npz", path)
    with pytest.raises(ValueError, match="log not found"):
        replay_log(model_file, tmp_path / "none.csv")
    with pytest.raises(ValueError, match="min_confidence"):
        replay_log(model_file, path, min_confidence=2)
    with pytest.raises(ValueError, match=r"no column 'stamp' \(time_column\)"):
        replay_log(model_file, table.head(5), time_column="stamp")
    with pytest.raises(ValueError, match="'moving', but the recording has no motion input"):
        replay_log(model_file, bag)       # no odometry topic
    with pytest.raises(ValueError, match="sequence and time_column apply to a table"):
        replay_log(model_file, bag, sequence="tour", **BAG_ARGS)
    bad = table.head(5).assign(moving=[0, 1, 2, 1, 0])
    with pytest.raises(ValueError, match="frame 2: "):
        replay_log(model_file, bad)


def test_an_observer_is_reset_before_the_replay(model_file, table):
    observer = load_model(model_file)
    for row in table[COLUMNS].to_numpy()[:40]:
        observer.update(row)
    part = table.head(20)
    np.testing.assert_allclose(_belief(replay_log(observer, part)),
                               _belief(replay_log(model_file, part)), atol=1e-12)


# ------------------------------------------------------------------ the command
def test_command_writes_the_table_and_the_plot(model_file, bag, tour, tmp_path, capsys):
    out, png = tmp_path / "belief.csv", tmp_path / "belief.png"
    status = main(["replay", str(model_file), str(bag), "--out", str(out), "--plot", str(png),
                   "--cloud-topic", "/cloud", "--odom-topic", "/odom",
                   "--laser-height", str(tour.laser_height)])
    assert status == 0
    written = pd.read_csv(out)
    expected = replay_log(model_file, bag, bag_options={"laser_height": tour.laser_height},
                          **BAG_ARGS)
    np.testing.assert_allclose(_belief(written), _belief(expected), atol=1e-12)
    np.testing.assert_array_equal(written.state, expected.state)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"skautomata replay: 30 frames, {expected.impossible.sum()} impossible, "
                   f"{expected.uncertain.sum()} uncertain -> {out}"]


def test_command_without_out_writes_to_stdout(model_file, table, tmp_path, capsys):
    path = tmp_path / "signals.csv"
    table.head(12).to_csv(path, index=False)
    assert main(["replay", str(model_file), str(path), "--quiet", "--min-confidence", "0.9"]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    from io import StringIO

    written = pd.read_csv(StringIO(captured.out))
    np.testing.assert_allclose(_belief(written),
                               _belief(replay_log(model_file, path)), atol=1e-12)
    np.testing.assert_array_equal(written.uncertain, written.confidence < 0.9)


def _error(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("skautomata replay: error: "), err
    return err[0]


def test_command_bad_input_exits_2_with_one_line(model_file, table, bag, tmp_path, capsys,
                                                 monkeypatch):
    csv = tmp_path / "partial.csv"
    table.head(5).drop(columns=["y_o", "moving"]).to_csv(csv, index=False)
    assert "lacks the model's columns ['y_o', 'moving']" in _error(
        capsys, ["replay", str(model_file), str(csv)])
    assert "model file not found" in _error(capsys, ["replay", str(tmp_path / "x.npz"),
                                                     str(csv)])
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not a zip archive")
    assert "not a skautomata model file" in _error(capsys, ["replay", str(broken), str(csv)])
    assert "log not found" in _error(capsys, ["replay", str(model_file),
                                              str(tmp_path / "none.bag")])
    line = _error(capsys, ["replay", str(model_file), str(bag), "--scan-topic", "/laser"])
    assert "no topic '/laser'" in line and "/scan (sensor_msgs/LaserScan" in line
    assert "no folder" in _error(capsys, ["replay", str(model_file), str(csv), "--out",
                                          str(tmp_path / "no" / "belief.csv")])
    for name in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")]:
        monkeypatch.setitem(sys.modules, name, None)
    assert "pip install 'skautomata[ros]'" in _error(
        capsys, ["replay", str(model_file), str(bag), "--odom-topic", "/odom"])


def test_the_console_script_in_a_subprocess(model_file, table, tmp_path):
    path = tmp_path / "signals.csv"
    table.head(10).to_csv(path, index=False)
    command = [sys.executable, "-m", "skautomata", "replay", str(model_file)]
    ok = subprocess.run(command + [str(path), "--out", str(tmp_path / "b.csv")],
                        capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert len(pd.read_csv(tmp_path / "b.csv")) == 10
    bad = subprocess.run(command + [str(tmp_path / "none.csv")], capture_output=True,
                         text=True, timeout=300)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.strip().splitlines() == [
        f"skautomata replay: error: log not found: {tmp_path / 'none.csv'}"]


def test_plot_replay_marks_the_impossible_frames(model_file, table):
    import matplotlib

    matplotlib.use("Agg")
    result = replay_log(model_file, table.head(30))
    ax = plot_replay(result)
    assert ax.get_ylabel() == "P(state | past)"
    assert [t.get_text() for t in ax.get_legend().get_texts()][:4] == ["1", "2", "3", "4"]


@pytest.mark.parametrize("times", [[1.0] * 6, [0.0, 0.0, 0.0, 0.5, 0.5, 0.5], [2.0]])
def test_plot_replay_of_equal_times_spans_a_positive_width(model_file, table, times):
    import matplotlib

    matplotlib.use("Agg")
    rows = table.head(len(times)).assign(time=times)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no singular axis limits
        ax = plot_replay(replay_log(model_file, rows, time_column="time"))
    low, high = ax.get_xlim()
    # the last frame lasts the typical step between distinct times (0.5 s), or 1 without one
    assert (low, high) == (times[0], times[-1] + (0.5 if len(set(times)) > 1 else 1.0))
