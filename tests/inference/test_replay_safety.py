"""``skautomata replay`` writes only the files it is asked for, whole, and replays in time order."""

import os
import warnings

import numpy as np
import pandas as pd
import pytest
from orchard_replay import COLUMNS
from rosbag_writer import write_bag

from skautomata.cli import main
from skautomata.datasets import simulate_orchard_tour
from skautomata.inference import replay_log


@pytest.fixture
def log(table, tmp_path):
    path = tmp_path / "log.csv"
    table.head(30).assign(time=0.1 * np.arange(30)).to_csv(path, index=False)
    return path


def _error(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("skautomata replay: error: "), err
    return err[0]


def _snapshot(folder):
    return {p.name: (p.is_symlink(), p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.iterdir())}


def test_an_input_is_never_an_output(model_file, log, tmp_path, capsys):
    (tmp_path / "log-link.csv").symlink_to(log)
    (tmp_path / "model-link.npz").symlink_to(model_file)
    model_before = model_file.read_bytes()
    before = _snapshot(tmp_path)
    for out in (log, tmp_path / "log-link.csv"):
        assert "is the log" in _error(capsys, ["replay", str(model_file), str(log), "--out",
                                               str(out), "--force"])
        assert "is the log" in _error(capsys, ["replay", str(model_file), str(log), "--plot",
                                               str(out), "--force", "--quiet"])
    for out in (model_file, tmp_path / "model-link.npz"):
        assert "is the model file" in _error(
            capsys, ["replay", str(model_file), str(log), "--out", str(out), "--force"])
    assert _snapshot(tmp_path) == before
    assert model_file.read_bytes() == model_before


def test_out_and_plot_are_two_files(model_file, log, tmp_path, capsys):
    (tmp_path / "plot-link.png").symlink_to(tmp_path / "x.png")
    for plot in ("x.png", "plot-link.png"):
        line = _error(capsys, ["replay", str(model_file), str(log), "--out",
                               str(tmp_path / "x.png"), "--plot", str(tmp_path / plot),
                               "--force"])
        assert "are the same file" in line
    assert not (tmp_path / "x.png").exists()


def test_an_existing_output_is_replaced_only_with_force(model_file, log, tmp_path, capsys):
    out = tmp_path / "mine.csv"
    out.write_text("a user's own file\n")
    assert "exists; give --force" in _error(capsys, ["replay", str(model_file), str(log),
                                                     "--out", str(out)])
    assert out.read_text() == "a user's own file\n"
    assert main(["replay", str(model_file), str(log), "--out", str(out), "--force",
                 "--quiet"]) == 0
    assert len(pd.read_csv(out)) == 30


def test_an_unknown_plot_format_fails_before_anything_is_written(model_file, log, tmp_path,
                                                                 capsys):
    out = tmp_path / "belief.csv"
    line = _error(capsys, ["replay", str(model_file), str(log), "--out", str(out), "--plot",
                           str(tmp_path / "belief.xyz")])
    assert "--plot" in line and ".png" in line
    assert not out.exists()
    assert "--plot" in _error(capsys, ["replay", str(model_file), str(log), "--plot",
                                       str(tmp_path / "belief")])
    assert main(["replay", str(model_file), str(log), "--out", str(out), "--plot",
                 str(tmp_path / "belief.svg"), "--quiet"]) == 0
    assert (tmp_path / "belief.svg").read_text().lstrip().startswith("<?xml")


def test_a_failed_write_leaves_both_outputs_as_they_were(model_file, log, tmp_path, capsys,
                                                         monkeypatch):
    out, png = tmp_path / "belief.csv", tmp_path / "belief.png"
    assert main(["replay", str(model_file), str(log), "--out", str(out), "--plot", str(png),
                 "--quiet"]) == 0
    before = _snapshot(tmp_path)
    real = pd.DataFrame.to_csv

    def full_disk(self, handle, **kwargs):
        real(self.head(3), handle, **kwargs)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_csv", full_disk)
    line = _error(capsys, ["replay", str(model_file), str(log), "--out", str(out), "--plot",
                           str(png), "--force", "--min-confidence", "0.9"])
    assert "No space left on device" in line
    assert _snapshot(tmp_path) == before


@pytest.mark.parametrize("option, value", [("--tolerance", "inf"), ("--tolerance", "-1"),
                                           ("--laser-height", "nan"),
                                           ("--laser-height", "-3"), ("--laser-height", "0"),
                                           ("--max-range", "inf"),
                                           ("--min-confidence", "nan")])
def test_a_bad_number_is_one_line(model_file, log, capsys, option, value):
    line = _error(capsys, ["replay", str(model_file), str(log), option, value])
    assert option in line and "finite" in line


def test_the_library_refuses_the_bad_numbers_too(model_file, tmp_path):
    bag = write_bag(simulate_orchard_tour(3, n_frames=10), tmp_path / "tour")
    for key, value in (("tolerance", np.inf), ("laser_height", np.nan),
                       ("laser_height", -3.0)):
        with pytest.raises(ValueError, match=key):
            replay_log(model_file, bag, odom_topic="/odom", cloud_topic="/cloud",
                       bag_options={key: value})


def test_a_truncated_gzip_table_is_one_line(model_file, log, tmp_path, capsys):
    gz = tmp_path / "log.csv.gz"
    pd.read_csv(log).to_csv(gz, index=False)
    data = gz.read_bytes()
    gz.write_bytes(data[:len(data) // 2])
    assert "cannot read the CSV table" in _error(capsys, ["replay", str(model_file), str(gz)])


def test_a_damaged_ros1_bag_is_one_line(model_file, tmp_path, capsys):
    bag = write_bag(simulate_orchard_tour(3, n_frames=30), tmp_path / "tour.bag", ros1=True)
    data = bag.read_bytes()
    damaged = tmp_path / "damaged.bag"
    outcomes = set()
    # single bytes changed in the index records at the end of the bag
    for back in range(3030, 3050):
        changed = bytearray(data)
        changed[len(data) - back] ^= 0x9a
        damaged.write_bytes(bytes(changed))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            status = main(["replay", str(model_file), str(damaged), "--odom-topic", "/odom",
                           "--cloud-topic", "/cloud", "--quiet", "--out",
                           str(tmp_path / "b.csv"), "--force"])
        err = capsys.readouterr().err.strip().splitlines()
        if status == 2:
            assert len(err) == 1 and "cannot read the bag" in err[0], err
            outcomes.add(err[0].split("(")[-1])
        else:
            assert status == 0
    # one of them the reader does not catch itself (an assertion in it)
    assert any(line.startswith("AssertionError") for line in outcomes), outcomes


def test_a_time_going_back_is_refused_naming_the_row(model_file, log, table, tmp_path, capsys):
    part = table[table.tour == 0].head(40).assign(time=0.5 * np.arange(40))
    swapped = part.iloc[[*range(12), 13, 12, *range(14, 40)]]
    with pytest.raises(ValueError, match=r"time goes back at row 13 \(from 6.5 to 6\)"):
        replay_log(model_file, swapped)
    # two tours whose clocks restart: one sequence without the column, refused
    two = pd.concat([part.head(20), part.head(20).assign(tour=1)])
    with pytest.raises(ValueError, match="row 20.*give the column of sequence ids"):
        replay_log(model_file, two)
    assert len(replay_log(model_file, two, sequence="tour")) == 40
    path = tmp_path / "swapped.csv"
    swapped.to_csv(path, index=False)
    line = _error(capsys, ["replay", str(model_file), str(path), "--out",
                           str(tmp_path / "b.csv")])
    assert "row 13" in line and not (tmp_path / "b.csv").exists()


def test_rows_of_equal_time_are_replayed_in_the_log_order(fitted, model_file, table):
    part = table.head(6).assign(time=[0.0, 1.0, 1.0, 1.0, 1.5, 2.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = replay_log(model_file, part)
    assert result.frame.tolist() == list(range(6))
    np.testing.assert_allclose(result.filter(regex="^p_").to_numpy(),
                               fitted.predict_proba(part[COLUMNS]), atol=1e-9)


def test_a_sequence_is_every_row_of_its_id(fitted, model_file, table):
    a = table[table.tour == 0].head(20)
    b = table[table.tour == 1].head(20)
    mixed = pd.concat([a.iloc[:10], b, a.iloc[10:]]).assign(time=np.r_[0:10, 0:20, 10:20])
    result = replay_log(model_file, mixed, sequence="tour")
    expected = fitted.predict_proba(mixed[COLUMNS],
                                    sequence_ids=mixed.tour.to_numpy())
    expected = expected[result.frame.to_numpy()]
    np.testing.assert_allclose(result.filter(regex="^p_").to_numpy(), expected, atol=1e-9)


def test_nan_sequence_ids_are_refused(model_file, log, table, tmp_path, capsys):
    part = pd.read_csv(log).assign(tour=[1.0] * 10 + [np.nan] + [2.0] * 19)
    with pytest.raises(ValueError, match=r"'tour'.*row 10"):
        replay_log(model_file, part, sequence="tour")
    path = tmp_path / "nan.csv"
    part.to_csv(path, index=False)
    assert "row 10" in _error(capsys, ["replay", str(model_file), str(path),
                                       "--sequence", "tour"])


def test_replay_command_help_tells_the_order_and_force(capsys):
    with pytest.raises(SystemExit):
        main(["replay", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "a time going back within a sequence is refused" in text and "--force" in text


def test_a_folder_log_takes_no_output_inside_it(model_file, tmp_path, capsys):
    bag = write_bag(simulate_orchard_tour(3, n_frames=10), tmp_path / "tour")
    before = sorted(os.listdir(bag))
    assert "is the log" in _error(capsys, ["replay", str(model_file), str(bag), "--out",
                                           str(bag / "belief.csv")])
    assert sorted(os.listdir(bag)) == before


def test_no_temporary_file_is_left_by_the_command(model_file, log, tmp_path):
    assert main(["replay", str(model_file), str(log), "--out", str(tmp_path / "b.csv"),
                 "--plot", str(tmp_path / "b.png"), "--quiet"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.csv", "b.png", "log.csv"]


def test_a_failed_run_is_its_error_line_alone_and_a_run_tells_its_warnings(model_file,
                                                                           tmp_path, capsys):
    import dataclasses

    tour = simulate_orchard_tour(3, n_frames=8)
    speed = tour.speed.copy()
    speed[:3] = np.nan  # frames 0-2: odometry that says nothing of the motion
    bag = write_bag(dataclasses.replace(tour, speed=speed), tmp_path / "tour")
    argv = ["replay", str(model_file), str(bag), "--odom-topic", "/odom", "--cloud-topic",
            "/cloud", "--quiet", "--tolerance", "0"]
    line = _error(capsys, argv)  # the warnings that led to it are not printed
    assert "no motion input: 3 of 8 frames have no finite odometry message" in line
    assert "(3 messages are NaN or inf)" in line
    out = tmp_path / "belief.csv"
    assert main(argv + ["--drop-unmatched", "--out", str(out)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("skautomata replay: warning: ")
    assert "3 of 8 odometry messages on '/odom' have a non-finite pose or speed" in err[0]
    assert pd.read_csv(out)["frame"].tolist() == list(range(5))


def test_min_confidence_takes_numpy_numbers_and_refuses_the_rest(model_file, log):
    plain = replay_log(model_file, log, min_confidence=0.75)
    for value in (np.float32(0.75), np.float64(0.75)):
        pd.testing.assert_frame_equal(replay_log(model_file, log, min_confidence=value), plain)
    for value in (np.nan, np.inf, -0.1, 1.5, True, np.bool_(True), "0.5", None):
        with pytest.raises(ValueError, match=r"^min_confidence must be a number in \[0, 1\]"):
            replay_log(model_file, log, min_confidence=value)
