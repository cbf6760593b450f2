"""The console script: a quick run renders the report; bad CSVs give one line and exit 2."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from skautomata.cli import main
from skautomata.datasets import make_quantisation_demo


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    frame = make_quantisation_demo(600, random_state=0, return_X_y=False, as_frame=True).frame
    frame["tour"] = np.repeat(["a", "b", "c"], 200)
    frame["stamp"] = pd.date_range("2024-01-01", periods=600, freq="s").astype(str)
    path = tmp_path_factory.mktemp("data") / "table.csv"
    frame.to_csv(path, index=False)
    return path, frame


@pytest.fixture(scope="module")
def quick_report(table, tmp_path_factory):
    path, _ = table
    out = tmp_path_factory.mktemp("report")
    code = main(["benchmark", "--data", str(path), "--target", "state", "--sequence", "tour",
                 "--drop", "stamp", "--methods", "svm_linear,svm_rbf,adaboost,ghmm",
                 "--features", "2,4", "--quick", "--quiet", "--out", str(out)])
    return code, out


def test_quick_run_writes_a_report(quick_report):
    code, out = quick_report
    assert code == 0
    pngs = ["accuracy.png", "confusion_paper.png", "confusion_sequence.png", "timings.png",
            "scaling.png"]
    for name in pngs:
        with Image.open(out / name) as im:
            assert im.size[0] > 100 and im.size[1] > 100
            assert np.asarray(im.convert("L")).std() > 5  # not a blank canvas
    text = (out / "summary.md").read_text()
    assert "## Protocol `paper`" in text and "## Protocol `sequence`" in text
    assert "random sampling" in text and "whole" in text
    assert "5x2cv paired t-test" not in text  # no automaton here: no reference to test
    doc = json.loads((out / "results.json").read_text())
    assert doc["confusion_orientation"].startswith("rows predicted")
    csv = pd.read_csv(out / "results.csv")
    assert len(csv) == 4 * 20
    scaling = pd.read_csv(out / "scaling.csv")
    assert set(scaling["study"]) == {"features", "samples"}
    assert set(scaling.loc[scaling["study"] == "features", "n_features"]) == {2, 4}


@pytest.mark.parametrize("args, message", [
    (["--target", "nope"], "target column 'nope' not found"),
    (["--target", "state", "--sequence", "tour"], "signal column 'stamp' is not numeric"),
    (["--target", "state", "--drop", "stamp", "--sequence", "tours"],
     "sequence column 'tours' not found"),
    (["--target", "lonely", "--drop", "stamp,tour"], "has only 1 sample"),
    (["--target", "state", "--drop", "stamp,tour,lonely", "--methods", "svm_rbf,bogus"],
     "unknown method 'bogus'"),
])
def test_bad_csv_gives_one_line_and_exit_2(table, tmp_path, capsys, args, message):
    path, frame = table
    bad = frame.assign(lonely=["x"] * 599 + ["y"])
    csv = tmp_path / "bad.csv"
    bad.to_csv(csv, index=False)
    code = main(["benchmark", "--data", str(csv), "--quick", "--quiet", "--no-scaling",
                 "--out", str(tmp_path / "r"), *args])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_missing_file_as_a_subprocess(tmp_path):
    env = dict(os.environ)
    root = Path(__file__).resolve().parents[2]
    env["PYTHONPATH"] = str(root) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run([sys.executable, "-m", "skautomata", "benchmark",
                           "--data", str(tmp_path / "missing.csv"), "--target", "zone"],
                          capture_output=True, text=True, env=env, cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().endswith("not found") and "Traceback" not in proc.stderr


def test_results_json_round_trip(quick_report, tmp_path):
    from skautomata.benchmark import BenchmarkResult, write_report

    _, out = quick_report
    res = BenchmarkResult.from_json(out / "results.json")
    assert len(res.folds) == 4 * 20 and res.scaling is not None
    again = pd.read_csv(out / "results.csv")
    np.testing.assert_allclose(res.folds["accuracy"], again["accuracy"])
    paths = write_report(res, tmp_path / "again")
    def without_stamp(text):  # the report says when it was written: that line may differ
        return [line for line in text.splitlines() if not line.startswith("Report written")]

    assert without_stamp((tmp_path / "again" / "summary.md").read_text()) == \
        without_stamp((out / "summary.md").read_text())
    assert "scaling.png" in paths
