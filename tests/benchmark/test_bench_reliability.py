"""`skautomata benchmark` loses no work: the output folder is checked first, finished tasks are
kept as they come and a rerun resumes."""

import os

import numpy as np
import pandas as pd
import pytest

from skautomata.benchmark import _runner
from skautomata.benchmark import CHECKPOINT_NAME
from skautomata.cli import main
from skautomata.datasets import make_quantisation_demo

N_TASKS = 2 * 2 * 2 * 2  # protocols x repeats x folds x methods


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    frame = make_quantisation_demo(240, random_state=0, return_X_y=False, as_frame=True).frame
    frame["tour"] = np.repeat(["a", "b", "c", "d"], 60)
    path = tmp_path_factory.mktemp("data") / "table.csv"
    frame.to_csv(path, index=False)
    return path


def _args(table, out):
    return ["benchmark", "--data", str(table), "--target", "state", "--sequence", "tour",
            "--methods", "adaboost,ghmm", "--repeats", "2", "--quick", "--no-scaling",
            "--n-jobs", "1", "--out", str(out)]  # serial: the tests patch functions in-process


def _no_work(monkeypatch):
    def fail(*args, **kwargs):
        raise AssertionError("the benchmark started although --out is unusable")
    monkeypatch.setattr(_runner, "run_benchmark", fail)
    monkeypatch.setattr(_runner, "_run_one", fail)


def test_out_is_an_existing_file(table, tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    target = tmp_path / "report.txt"
    target.write_text("keep me")
    assert main(_args(table, target) + ["--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is an existing file" in err[0] and "report.txt" in err[0]
    assert target.read_text() == "keep me"


def test_out_below_a_file_cannot_be_created(table, tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    (tmp_path / "plain").write_text("")
    assert main(_args(table, tmp_path / "plain" / "report") + ["--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot write the report there" in err[0]


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="needs a non-root POSIX user: root writes into read-only folders")
def test_out_not_writable(table, tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert main(_args(table, locked) + ["--quiet"]) == 2
    finally:
        locked.chmod(0o700)
    assert "cannot write the report there" in capsys.readouterr().err


def _stable(path):
    frame = pd.read_csv(path)
    return frame.drop(columns=["fit_time", "predict_time"]).sort_values(
        ["protocol", "repeat", "fold", "method"]).reset_index(drop=True)


def _stored_folds(folder):
    """The folds kept in a run's store of finished tasks (one output file each)."""
    return sorted(folder.rglob("output.pkl"))


def test_interrupted_run_keeps_finished_tasks_and_resumes(table, tmp_path, monkeypatch, capsys):
    real_run_one = _runner._run_one
    calls = []

    def dies_after_five(*args, **kwargs):
        if len(calls) == 5:
            raise KeyboardInterrupt  # Ctrl-C in the middle of the sixth task
        calls.append(1)
        return real_run_one(*args, **kwargs)

    out = tmp_path / "report"
    monkeypatch.setattr(_runner, "_run_one", dies_after_five)
    with pytest.raises(KeyboardInterrupt):
        main(_args(table, out))
    kept = _stored_folds(out / CHECKPOINT_NAME)
    assert len(kept) == 5 and not (out / "results.csv").exists()

    # a kill in the middle of a write leaves a broken file: that fold runs again
    kept[0].write_bytes(kept[0].read_bytes()[:20])
    resumed_calls = []

    def counting(*args, **kwargs):
        resumed_calls.append(1)
        return real_run_one(*args, **kwargs)

    monkeypatch.setattr(_runner, "_run_one", counting)
    capsys.readouterr()
    assert main(_args(table, out)) == 0
    err = capsys.readouterr().err
    assert f"resuming: 5 of {N_TASKS} tasks already finished" in err
    assert len(resumed_calls) == N_TASKS - 5 + 1  # the broken one again
    assert not (out / CHECKPOINT_NAME).exists()  # the report holds everything now

    # the same as a run that was never interrupted (all but the times)
    monkeypatch.setattr(_runner, "_run_one", real_run_one)
    fresh = tmp_path / "fresh"
    assert main(_args(table, fresh) + ["--quiet"]) == 0
    pd.testing.assert_frame_equal(_stable(out / "results.csv"), _stable(fresh / "results.csv"))


def test_tasks_of_other_settings_are_not_mixed_in(table, tmp_path, monkeypatch):
    real_run_one = _runner._run_one
    calls = []

    def dies_after_two(*args, **kwargs):
        if len(calls) == 2:
            raise RuntimeError("killed")
        calls.append(1)
        return real_run_one(*args, **kwargs)

    out = tmp_path / "report"
    monkeypatch.setattr(_runner, "_run_one", dies_after_two)
    with pytest.raises(RuntimeError):
        main(_args(table, out) + ["--quiet"])
    assert len(_stored_folds(out / CHECKPOINT_NAME)) == 2
    rerun = []

    def counting(*args, **kwargs):
        rerun.append(1)
        return real_run_one(*args, **kwargs)

    monkeypatch.setattr(_runner, "_run_one", counting)
    assert main(_args(table, out) + ["--quiet", "--seed", "7"]) == 0
    assert len(rerun) == N_TASKS  # another seed: nothing stored applies
    fresh = tmp_path / "fresh"
    assert main(_args(table, fresh) + ["--quiet", "--seed", "7"]) == 0
    pd.testing.assert_frame_equal(_stable(out / "results.csv"), _stable(fresh / "results.csv"))
