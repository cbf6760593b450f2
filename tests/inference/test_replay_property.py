"""``skautomata replay`` over random command lines: it either runs and writes only its outputs,
or exits 2 with one line and leaves every file of the folder as it was.

Each example lays out a fresh folder (the model file, a CSV log, perhaps files where the
outputs go), draws the options (outputs that are inputs or exist, ``--force``, plot suffixes,
numbers that are NaN, infinite, negative or huge, a log whose times are shuffled or whose
sequence ids are missing) and checks the command's result against what the documented rules
say it must be.
"""

import contextlib
import dataclasses
import io
import shutil
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from orchard_replay import COLUMNS
from rosbag_writer import write_bag

from skautomata.cli import main
from skautomata.datasets import simulate_orchard_tour

N_ROWS = 12
NUMBERS = ["nan", "inf", "-inf", "-1", "0", "1e-300", "0.5", "1", "2", "1e308"]
PLOT_SUFFIXES = [".png", ".svg", ".PNG", ".pdf", ".xyz", ".csv.png", ""]
GOOD_SUFFIXES = {".png", ".svg", ".pdf"}  # formats matplotlib always writes


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    return tmp_path_factory.mktemp("property")


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    """ROS 2 bags of one simulated tour: with odometry, with NaN odometry, without odometry."""
    folder = tmp_path_factory.mktemp("bags")
    tour = simulate_orchard_tour(3, n_frames=N_ROWS)
    nan_odometry = dataclasses.replace(tour, speed=np.full(N_ROWS, np.nan))
    return {"bag": write_bag(tour, folder / "bag"),
            "bag_nan_odometry": write_bag(nan_odometry, folder / "bag_nan_odometry"),
            "bag_without_odometry": write_bag(tour, folder / "bag_without_odometry",
                                              odometry=False)}


def _files(folder):
    """Every file under ``folder``: relative path -> (bytes, mtime_ns)."""
    return {p.relative_to(folder).as_posix(): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _log_table(table, time, sequence_nan, signal_nan):
    log = table[table.tour == 1].head(N_ROWS)[COLUMNS + ["tour"]].reset_index(drop=True)
    log = log.assign(time=0.25 * np.arange(N_ROWS))
    if time == "shuffled":
        log["time"] = log["time"].to_numpy()[::-1]
    elif time == "equal":
        log["time"] = 1.0
    elif time == "missing":
        log.loc[3, "time"] = np.nan
    if sequence_nan:
        log["tour"] = log["tour"].astype(float)
        log.loc[5, "tour"] = np.nan
    if signal_nan:
        log.loc[4, "y_o"] = np.nan
    return log


def _number_ok(value, *, positive, at_most_one=False):
    v = float(value)
    return bool(np.isfinite(v) and (v > 0 if positive else v >= 0)
                and (not at_most_one or v <= 1))


#: Each drawn dimension: (values that may well work, values that are faults). An example
#: takes faults in at most two dimensions, so that runs that succeed are common too.
DIMENSIONS = {
    "model": (["good"], ["missing", "truncated", "the_log", "folder"]),
    "log": (["csv", "csv.gz", "bag"], ["missing", "empty", "header_only", "the_model",
                                       "truncated_gz", "bag_nan_odometry",
                                       "bag_without_odometry"]),
    "out": ([None, "new", "existing"], ["log", "model", "folder", "no_folder", "existing",
                                        "inside_log"]),
    "plot": ([None, None, "new", "existing"], ["log", "model", "out"]),
    "plot_suffix": ([".png", ".svg", ".PNG", ".pdf", ".csv.png"], [".xyz", ""]),
    "tolerance": ([None, "0", "0.5", "1e308"], NUMBERS),
    "laser_height": ([None, "0.5", "1e-300", "1e308"], NUMBERS),
    "max_range": ([None, "1", "2", "1e308"], NUMBERS),
    "min_confidence": ([None, "0", "0.5", "1"], NUMBERS),
    "time_option": ([None, "time"], ["stamp"]),
    "time": (["sorted", "equal"], ["shuffled", "missing"]),
    "sequence_nan": ([False], [True]),
}


@st.composite
def options(draw):
    faulty = draw(st.sets(st.sampled_from(sorted(DIMENSIONS)), max_size=2))
    o = {name: draw(st.sampled_from(bad if name in faulty else good))
         for name, (good, bad) in DIMENSIONS.items()}
    for flag in ("force", "sequence", "signal_nan", "explain", "quiet", "drop_unmatched"):
        o[flag] = draw(st.booleans())
    return o


def _expected_status(o):
    """0 or 2, from the rules the command documents (independently of how it checks them)."""
    if o["model"] != "good" or o["log"] not in ("csv", "csv.gz", "bag"):
        return 2
    if o["out"] in ("log", "model", "folder", "no_folder", "inside_log"):
        return 2
    if o["out"] == "existing" and not o["force"]:
        return 2
    if o["plot"] is not None:
        if o["plot"] in ("log", "model"):
            return 2
        if o["plot"] == "out" and o["out"] is not None:
            return 2  # --plot is --out's file: two names needed
        if o["plot"] == "existing" and not o["force"]:
            return 2
        if Path("figure" + o["plot_suffix"]).suffix.lower() not in GOOD_SUFFIXES:
            return 2  # the suffix names the format
    for name, positive in (("tolerance", False), ("laser_height", True), ("max_range", True)):
        if o[name] is not None and not _number_ok(o[name], positive=positive):
            return 2
    if o["min_confidence"] is not None and not _number_ok(o["min_confidence"], positive=False,
                                                          at_most_one=True):
        return 2
    if o["log"] == "bag":
        # a bag's frames are in stamp order; --sequence and --time are for tables
        return 2 if o["sequence"] or o["time_option"] is not None else 0
    if o["time_option"] == "stamp":
        return 2  # no such column
    if o["time"] in ("shuffled", "missing"):
        return 2  # a time going back (one sequence) or a missing time
    if o["sequence"] and o["sequence_nan"]:
        return 2  # a missing sequence id
    return 0


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture,
                                 HealthCheck.too_slow])
@given(o=options())
def test_replay_runs_and_writes_its_outputs_only_or_changes_nothing(o, model_file, table,
                                                                  bags, workspace):
    folder = Path(tempfile.mkdtemp(dir=workspace))
    try:
        _check_one_command_line(o, folder, model_file, table, bags)
    finally:
        shutil.rmtree(folder)


def _check_one_command_line(o, folder, model_file, table, bags):
    model = folder / "model.npz"
    if o["model"] == "folder":
        model.mkdir()
    elif o["model"] != "missing":
        raw = Path(model_file).read_bytes()
        model.write_bytes(raw[:len(raw) // 2] if o["model"] == "truncated" else raw)
    log = folder / ("log.csv.gz" if o["log"] in ("csv.gz", "truncated_gz") else "log.csv")
    frame = _log_table(table, o["time"], o["sequence_nan"], o["signal_nan"])
    if o["log"] in ("csv", "csv.gz", "truncated_gz"):
        frame.to_csv(log, index=False)
        if o["log"] == "truncated_gz":
            log.write_bytes(log.read_bytes()[:-20])
    elif o["log"] == "empty":
        log.write_bytes(b"")
    elif o["log"] == "header_only":
        frame.head(0).to_csv(log, index=False)
    elif o["log"] == "the_model":
        log = model
    elif o["log"].startswith("bag"):
        log = Path(shutil.copytree(bags[o["log"]], folder / "tour"))
    if o["model"] == "the_log":
        model = log
    argv = ["replay", str(model), str(log)]
    out = {None: None, "new": folder / "belief.csv", "existing": folder / "belief.csv",
           "log": log, "model": model, "folder": folder,
           "no_folder": folder / "missing" / "belief.csv",
           "inside_log": log / "belief.csv"}[o["out"]]
    if o["out"] == "existing":
        out.write_text("a user's own table\n")
    plot = None
    if o["plot"] is not None:
        plot = {"new": folder / f"figure{o['plot_suffix']}",
                "existing": folder / f"figure{o['plot_suffix']}", "log": log, "model": model,
                "out": (out if out is not None else folder / f"belief{o['plot_suffix']}")
                }[o["plot"]]
        if o["plot"] == "existing":
            plot.write_bytes(b"a user's own figure")
    if out is not None:
        argv += ["--out", str(out)]
    if plot is not None:
        argv += ["--plot", str(plot)]
    for name in ("tolerance", "laser_height", "max_range", "min_confidence"):
        if o[name] is not None:
            argv.append(f"--{name.replace('_', '-')}={o[name]}")
    if o["log"].startswith("bag"):
        argv += ["--odom-topic", "/odom", "--cloud-topic", "/cloud"]
    if o["sequence"]:
        argv += ["--sequence", "tour"]
    if o["time_option"] is not None:
        argv += ["--time", o["time_option"]]
    argv += [f"--{flag.replace('_', '-')}" for flag in ("force", "explain", "quiet",
                                                         "drop_unmatched") if o[flag]]

    before = _files(folder)
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr), \
            warnings.catch_warnings(record=True) as escaped:
        warnings.simplefilter("always")
        status = main(argv)
    # a warning is told by the command, one line each, never left to Python's own printing
    assert [str(w.message) for w in escaped] == []
    after = _files(folder)
    lines = stderr.getvalue().splitlines()
    assert status == _expected_status(o), (argv, lines)

    if status == 2:
        assert len(lines) == 1 and lines[0].startswith("skautomata replay: error: "), lines
        assert stdout.getvalue() == ""
        assert after == before  # no file created, removed or touched
        return
    outputs = {p.relative_to(folder).as_posix() for p in (out, plot) if p is not None}
    assert set(after) == set(before) | outputs
    for name, (content, mtime) in before.items():
        if name not in outputs:
            assert after[name] == (content, mtime), name  # the inputs, byte for byte
    written = pd.read_csv(out) if out is not None else pd.read_csv(io.StringIO(stdout.getvalue()))
    assert len(written) == N_ROWS and written["frame"].tolist() == list(range(N_ROWS))
    assert ("margin" in written) == o["explain"]
    if plot is not None:
        figure = after[plot.relative_to(folder).as_posix()][0]
        assert figure != b"a user's own figure" and len(figure) > 100
    if not o["quiet"]:
        assert lines[-1].startswith(f"skautomata replay: {N_ROWS} frames")
