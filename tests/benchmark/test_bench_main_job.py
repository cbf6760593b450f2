"""The main job: the default run's layout, progress, budget, stale outputs, messages."""

import re

import numpy as np
import pandas as pd
import pytest

import skautomata
from skautomata.benchmark import make_methods, run_benchmark, run_scaling
from skautomata.benchmark import CHECKPOINT_NAME, MANIFEST_NAME, clear_report
from skautomata.cli import build_parser, main
from skautomata.datasets import make_quantisation_demo


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    frame = make_quantisation_demo(400, random_state=0, return_X_y=False, as_frame=True).frame
    frame["tour"] = np.repeat(["a", "b", "c", "d"], 100)
    path = tmp_path_factory.mktemp("data") / "table.csv"
    frame.to_csv(path, index=False)
    return path


def _run(table, out, *extra):
    return main(["benchmark", "--data", str(table), "--target", "state", "--sequence", "tour",
                 "--quick", "--repeats", "1", "--n-jobs", "1", "--out", str(out), *extra])


class _Counter:
    def __init__(self):
        self.n = 0

    def update(self, n=1):
        self.n += n


def test_version_and_help_defaults(capsys):
    with pytest.raises(SystemExit) as info:
        build_parser().parse_args(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"skautomata {skautomata.__version__}"
    text = build_parser()._subparsers._group_actions[0].choices["benchmark"].format_help()
    text = " ".join(text.split())
    assert "(default: benchmark-report)" in text and "(default: both)" in text
    assert "paper: 5 x stratified random 2-fold" in text and "--full" in text
    assert "default: -1, all CPUs" in text


def test_defaults_of_the_main_job():
    args = build_parser().parse_args(["benchmark"])
    assert args.n_jobs == -1 and not args.full and args.protocol == "both"


def test_a_second_run_leaves_no_stale_output_and_keeps_other_files(table, tmp_path, capsys):
    out = tmp_path / "r"
    assert _run(table, out, "--methods", "adaboost", "--features", "2", "--sizes", "100",
                "--quiet") == 0
    assert (out / "scaling.csv").is_file() and (out / "scaling.png").is_file()
    (out / "my-notes.txt").write_text("mine")
    assert _run(table, out, "--methods", "adaboost", "--no-scaling", "--quiet") == 0
    assert not (out / "scaling.csv").exists() and not (out / "scaling.png").exists()
    assert (out / "my-notes.txt").read_text() == "mine"
    assert (out / "summary.md").is_file() and (out / MANIFEST_NAME).is_file()
    assert not (out / CHECKPOINT_NAME).exists()


def test_clearing_keeps_the_checkpoint_so_that_a_run_resumes(table, tmp_path, capsys):
    out = tmp_path / "r"
    out.mkdir()
    for name in ("summary.md", "scaling.csv", "accuracy.png"):
        (out / name).write_text("x")
    (out / CHECKPOINT_NAME).mkdir()
    (out / CHECKPOINT_NAME / "a-finished-fold").write_text("x")
    (out / "orchard").mkdir()
    (out / "orchard" / "results.json").write_text("{}")
    (out / MANIFEST_NAME).write_text("summary.md\nscaling.csv\naccuracy.png\n"
                                     "orchard/results.json\n")
    removed = clear_report(out)
    assert sorted(p.name for p in removed) == [MANIFEST_NAME, "accuracy.png", "results.json",
                                               "scaling.csv", "summary.md"]
    assert (out / CHECKPOINT_NAME / "a-finished-fold").exists()
    assert not (out / "orchard").exists()


def test_interrupted_run_resumes_after_clearing(table, tmp_path, capsys):
    out = tmp_path / "r"
    assert _run(table, out, "--methods", "adaboost,hgb", "--no-scaling", "--quiet") == 0
    # a run killed after its first tasks: keep them in the checkpoint, remove the rest
    first = pd.read_csv(out / "results.csv")
    capsys.readouterr()
    from skautomata.benchmark import _runner

    seen = []
    original = _runner._run_one
    try:
        def stop_after_two(*a, **k):
            if len(seen) == 2:
                raise KeyboardInterrupt
            seen.append(1)
            return original(*a, **k)
        _runner._run_one = stop_after_two
        with pytest.raises(KeyboardInterrupt):
            _run(table, out, "--methods", "adaboost,hgb", "--no-scaling")
    finally:
        _runner._run_one = original
    assert (out / CHECKPOINT_NAME).is_dir() and not (out / "results.csv").exists()
    capsys.readouterr()
    assert _run(table, out, "--methods", "adaboost,hgb", "--no-scaling") == 0
    assert "resuming: 2 of 8 tasks already finished" in capsys.readouterr().err
    again = pd.read_csv(out / "results.csv")
    pd.testing.assert_frame_equal(first.drop(columns=["fit_time", "predict_time"]),
                                  again.drop(columns=["fit_time", "predict_time"]))


def test_warnings_are_one_clean_line_once_even_when_quiet(table, tmp_path, capsys):
    assert _run(table, tmp_path / "r", "--methods", "automaton_topology,adaboost",
                "--features", "2", "--sizes", "100", "--quiet") == 0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "automaton_topology skipped" in ln]
    assert lines == ["skautomata benchmark: warning: method automaton_topology skipped: "
                     "needs an input column (--input)"]
    assert "warnings.warn" not in err and "UserWarning" not in err


def test_stdout_table_is_aligned_for_long_method_names(table, tmp_path, capsys):
    assert _run(table, tmp_path / "r", "--methods",
                "sklearn.ensemble.RandomForestClassifier,adaboost", "--no-scaling",
                "--quiet") == 0
    out = capsys.readouterr().out.splitlines()
    rows = [ln for ln in out if "±" in ln]
    assert len(rows) == 4 and any("RandomForestClassifier" in r for r in rows)
    assert len({r.index("±") for r in rows}) == 1
    assert out[0].split()[:3] == ["protocol", "method", "accuracy"]


def test_lines_not_bar_when_stderr_is_not_a_terminal(table, tmp_path, capsys):
    assert _run(table, tmp_path / "r", "--methods", "adaboost", "--features", "2",
                "--sizes", "100,200") == 0
    err = capsys.readouterr().err
    assert "\r" not in err  # no progress bar drawn
    assert re.search(r"\[\s*4/4\] sequence", err)
    assert re.search(r"\[\s*3/3\] scaling samples", err)


def test_csv_errors_name_the_line_of_the_file(tmp_path, capsys):
    csv = tmp_path / "t.csv"
    csv.write_text("a,z\n0.1,x\n0.2,x\noops,y\n0.4,y\n")
    assert main(["benchmark", "--data", str(csv), "--target", "z", "--out",
                 str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "line 4 of the file" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("text, line", [
    ("\na,b,z\n\n0.1,p,x\n\n\n0.2,p,x\noops,p,y\n0.4,p,y\n", 8),  # blank lines
    ('a,b,z\n0.1,"two\nlines",x\n0.2,"x",x\noops,"three\nline\nnote",y\n0.4,r,y\n'
     '0.5,s,x\n', 5),
    ('a,b,z\n0.1,"a\n\nb",x\n0.2,c,y\n\n0.3,d,x\n0.4,"e",y\n0.5,f,\n', 9),  # no label
])
def test_csv_errors_name_the_line_after_blank_lines_and_quoted_newlines(tmp_path, capsys, text,
                                                                        line):
    csv = tmp_path / "t.csv"
    csv.write_text(text)
    assert main(["benchmark", "--data", str(csv), "--target", "z", "--drop", "b", "--out",
                 str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert f"line {line} of the file" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("methods", [",", " , ", ""])
def test_empty_method_list_is_refused(tmp_path, capsys, methods):
    csv = tmp_path / "t.csv"
    csv.write_text("a,z\n0.1,x\n0.2,x\n0.3,y\n0.4,y\n")
    with pytest.raises(SystemExit) as exc:
        main(["benchmark", "--data", str(csv), "--target", "z", "--methods", methods,
              "--out", str(tmp_path / "r")])
    assert exc.value.code == 2
    assert "--methods" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_progress_counts_every_task_and_measurement():
    X, y = make_quantisation_demo(200, random_state=0)
    bar = _Counter()
    run_benchmark(X, y, methods=["adaboost"], n_repeats=1, protocol="both", verbose=False,
                  progress=bar)
    assert bar.n == 4
    run_scaling(make_methods(["adaboost"]), X, y, feature_counts=(2, 4), sample_sizes=(50, 100),
                verbose=False, progress=bar)
    assert bar.n == 8


def test_scaling_budget_is_enforced_before_a_measurement_starts():
    X, y = make_quantisation_demo(300, random_state=0)
    methods = make_methods(["adaboost", "hgb"], quick=True)
    # a reference time far over the budget: adaboost never starts; hgb has none and runs
    df = run_scaling(methods, X, y, feature_counts=(2,), sample_sizes=(100, 200),
                     time_budget=5.0, reference_times={"adaboost": (150, 500.0)},
                     verbose=False)
    ada = df[df["method"] == "adaboost"]
    assert ada["fit_time"].isna().all()
    assert ada["status"].iloc[0].startswith("skipped: predicted")
    assert all(s.startswith("skipped: ") for s in ada["status"])
    assert (df.loc[df["method"] == "hgb", "status"] == "ok").all()
    # no time left for the study: everything with a prediction is skipped
    df = run_scaling(methods, X, y, feature_counts=(2,), sample_sizes=(100, 200),
                     time_budget=60.0, total_budget=0.0, verbose=False)
    later = df[df["predicted_time"].notna()]
    assert len(later) and all("of the 0s of the scaling study" in s for s in later["status"])


def test_default_run_reports_every_data_set_in_its_own_folder(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["benchmark", "--quick", "--repeats", "1", "--methods", "adaboost,hgb",
                 "--no-scaling", "--n-jobs", "1", "--quiet", "--out", str(out)]) == 0
    for folder in ("orchard", "wall_following", "occupancy"):
        assert (out / folder / "summary.md").is_file(), folder
    top = (out / "summary.md").read_text()
    for folder in ("orchard", "wall_following", "occupancy"):
        assert f"[{folder}]({folder}/summary.md)" in top
    assert "load average" in top and "about 500 rows" in top
    # the headline opens the page: a line per data set before the run's provenance
    head = top[:top.index("Written")]
    for folder in ("orchard", "wall_following", "occupancy"):
        assert f"- **{folder}** (" in head, folder
    occ = pd.read_csv(out / "occupancy" / "results.csv")
    assert set(occ["protocol"]) == {"sequence"}
    assert "data" in capsys.readouterr().out.splitlines()[0]


def test_real_data_that_cannot_be_read_is_a_note_not_an_error(tmp_path, monkeypatch):
    """The tables ship with the package; a damaged copy (its checksum fails) is a note."""
    import skautomata.datasets as datasets
    from skautomata.benchmark import _main_data

    def damaged(**kwargs):
        raise ValueError("the packaged copy of datatest.txt is damaged: reinstall skautomata")

    monkeypatch.setattr(datasets, "load_occupancy", damaged)
    args = build_parser().parse_args(["benchmark", "--quick"])
    data, why = _main_data._real_data("occupancy", args)
    assert data is None and why.startswith("occupancy skipped: not available in")
    assert "damaged" in why
    data, why = _main_data._real_data("wall_following", args)  # the other one still reads
    assert data is not None and why == ""


def test_default_run_leaves_methods_out_of_the_real_sequences_only():
    from skautomata.benchmark import (DATASET_FOLDERS, DEFAULT_METHODS, REAL_DATA_LEFT_OUT,
                                      default_method_names)

    default = build_parser().parse_args(["benchmark"])
    full = build_parser().parse_args(["benchmark", "--full"])
    chosen = build_parser().parse_args(["benchmark", "--methods", "svm_sigmoid,hgb"])
    assert default_method_names("orchard", default) == list(DEFAULT_METHODS)
    for folder in DATASET_FOLDERS[1:]:
        names = default_method_names(folder, default)
        assert not set(REAL_DATA_LEFT_OUT) & set(names)
        # the rest stays, with both sides of the per-frame / over-time pairs that remain
        assert {"svm_rbf", "hgb", "hgb_over_time", "automaton", "automaton_per_frame", "ghmm",
                "ghmm_per_frame", "svm_linear", "adaboost"} <= set(names)
        assert default_method_names(folder, full) == list(DEFAULT_METHODS)
        assert default_method_names(folder, chosen) is None  # --methods decides


def test_a_left_out_method_is_named_in_the_summaries():
    from skautomata.benchmark import markdown_summary

    X, y = make_quantisation_demo(200, random_state=0)
    res = run_benchmark(X, y, methods=["adaboost"], n_repeats=1, protocol="paper",
                        verbose=False)
    res.meta["left_out"] = {"methods": ["svm_poly3", "svm_sigmoid"], "why": "to be short"}
    assert "Not run on this data set: svm_poly3, svm_sigmoid (to be short)" in \
        markdown_summary(res)


def test_a_folder_of_the_users_own_files_is_refused_and_left_alone(table, tmp_path, capsys):
    """The user's results.csv (the input) and summary.md in --out, no manifest: untouched."""
    import os

    folder = tmp_path / "work"
    folder.mkdir()
    data = folder / "results.csv"
    data.write_text(table.read_text())
    (folder / "summary.md").write_text("my notes")
    cwd = os.getcwd()
    try:
        os.chdir(folder)
        code = _run(data, folder, "--methods", "adaboost", "--no-scaling", "--quiet")
    finally:
        os.chdir(cwd)
    assert code != 0
    assert "did not write" in capsys.readouterr().err
    assert data.read_text() == table.read_text()
    assert (folder / "summary.md").read_text() == "my notes"


def test_the_input_table_listed_by_a_manifest_is_never_removed(table, tmp_path, capsys):
    out = tmp_path / "r"
    assert _run(table, out, "--methods", "adaboost", "--no-scaling", "--quiet") == 0
    data = out / "results.csv"               # listed by the manifest, now the user's input
    data.write_text(table.read_text())
    capsys.readouterr()
    assert _run(data, out, "--methods", "adaboost", "--no-scaling", "--quiet") != 0
    assert "input table" in capsys.readouterr().err
    assert data.is_file()



@pytest.mark.parametrize("extra, match", [
    (("--input", "state"), "is the target column"),
    (("--columns", "signal_1,state"), "the target or sequence"),
])
def test_the_target_never_becomes_a_feature(table, tmp_path, capsys, extra, match):
    assert _run(table, tmp_path / "r", "--methods", "adaboost", "--no-scaling", "--quiet",
                *extra) != 0
    assert match in capsys.readouterr().err
