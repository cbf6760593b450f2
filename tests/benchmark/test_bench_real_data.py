"""benchmarks/bench_real_data.py: the harness on the real sequences, a block a sequence."""

import doctest
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from checkout import require
from sklearn.base import BaseEstimator, ClassifierMixin

from skautomata.datasets._fetch import PACKAGED, read_registered

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_real_data.py"


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    """The real data as the script reads them (a data folder), from the package's copies."""
    folder = tmp_path_factory.mktemp("data")
    for rel in PACKAGED:
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        (folder / rel).write_bytes(read_registered(rel)[1])
    return folder


@pytest.fixture(scope="module")
def bench():
    require("benchmarks/bench_real_data.py")
    spec = importlib.util.spec_from_file_location("bench_real_data", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop(spec.name, None)


@pytest.fixture(scope="module")
def toy():
    rng = np.random.default_rng(0)
    y = np.repeat([0, 1, 0, 1, 0, 1, 0, 1], 25)
    return y[:, None] + rng.normal(scale=0.4, size=(200, 2)), y


def test_quick_run_prints_a_table_per_data_set(bench, capsys, data_dir):
    status = bench.main(["--quick", "--max-rows", "1000", "--block-size", "100",
                         "--methods", "adaboost", "automaton", "hgb_over_time",
                         "--data-dir", str(data_dir)])
    assert status == 0
    out = capsys.readouterr().out
    for data in ("wall_following [--quick]", "occupancy [--quick]"):
        assert f"{data} (sequence protocol, 2 folds; best frame classifier: adaboost)" in out
    for name in ("adaboost", "automaton", "hgb_over_time"):
        assert sum(line.startswith(name + " ") for line in out.splitlines()) == 2


def test_scores_and_difference_against_the_best_frame_classifier(bench, toy):
    X, y = toy
    res = bench.run_dataset("toy", X, y, None, block_size=25, n_repeats=1, quick=True,
                            methods=["hgb", "adaboost", *bench.extra_methods()])
    assert (res.folds["error"] == "").all(), res.folds["error"].tolist()
    assert set(res.folds["protocol"]) == {"sequence"} and len(res.folds) == 4 * 2
    table = bench.format_table("toy", res)
    best = max(("hgb", "adaboost"),
               key=lambda m: res.folds.loc[res.folds["method"] == m, "accuracy"].mean())
    assert f"best frame classifier: {best})" in table
    acc = res.folds.pivot_table(index="fold", columns="method", values="accuracy")
    diff = (acc["automaton_paper"] - acc[best]).mean()
    row = next(line for line in table.splitlines() if line.startswith("automaton_paper"))
    assert row.endswith(f"{diff:+.3f}")
    frame_row = next(line for line in table.splitlines() if line.startswith("hgb "))
    assert not frame_row.rstrip().endswith(("+", "-")) and "±" in frame_row


class _Broken(ClassifierMixin, BaseEstimator):
    def fit(self, X, y):
        raise TypeError("unexpected keyword argument 'output_weight'")


def test_a_method_that_fails_is_reported_with_its_error(bench, toy):
    X, y = toy
    res = bench.run_dataset("toy", X, y, None, block_size=25, n_repeats=1,
                            methods=["adaboost", _Broken()])
    table = bench.format_table("toy", res)
    assert "_Broken                failed: TypeError: unexpected keyword" in table
    assert "adaboost " in table and "±" in table


def test_missing_data_dir_returns_2(bench, tmp_path, capsys):
    assert bench.main(["--quick", "--data-dir", str(tmp_path)]) == 2
    assert "not available" in capsys.readouterr().err


def test_docstring_examples_run(bench):
    result = doctest.testmod(bench, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def test_selector_crf_and_frame_classifiers_in_one_run(bench, toy):
    pytest.importorskip("sklearn_crfsuite")
    assert {"selector", "crf", "automaton_smoother", "hgb"} <= set(bench.BUILTIN)
    X, y = toy
    res = bench.run_dataset("toy", X, y, None, block_size=25, n_repeats=1, quick=True,
                            methods=["hgb", "automaton", "selector", "automaton_smoother",
                                     "crf"])
    assert (res.folds["error"] == "").all(), res.folds["error"].tolist()
    lines = bench.format_table("toy", res).splitlines()
    names = [line.split()[0] for line in lines[2:]]
    head = names.index("offline")
    assert set(names[:head]) == {"hgb", "automaton", "selector"}
    assert names[head + 1:head + 3] == ["automaton_smoother", "crf"]
    chose = next(line for line in lines if line.startswith("selector chose: "))
    import re

    assert sum(int(n) for n in re.findall(r" in (\d+) folds?\b", chose)) == len(
        res.folds[res.folds["method"] == "selector"])
