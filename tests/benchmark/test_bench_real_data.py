"""benchmarks/bench_real_data.py: a quick run on a slice of the shared real data."""

import doctest
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from skautomata.datasets import get_data_home

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_real_data.py"
DATA = get_data_home()


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_real_data", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop(spec.name, None)


def _need(*subfolders):
    for sub in subfolders:
        if not (DATA / sub).is_dir():
            pytest.skip(f"real data not available: {DATA / sub}")


def test_quick_run_prints_a_table_per_data_set(bench, capsys):
    _need("wall_following", "occupancy")
    status = bench.main(["--quick", "--max-rows", "1000", "--block-size", "250",
                         "--data-dir", str(DATA)])
    assert status == 0
    out = capsys.readouterr().out
    names = list(bench.method_builders())
    for data in ("wall_following [--quick]", "occupancy [--quick]"):
        assert f"{data} (blocked CV, 2 folds; best frame baseline:" in out
    table = out.split("occupancy [--quick] (blocked CV")[-1]
    for name in names:  # every method has a row: scores or the reason it was skipped
        rows = [line for line in table.splitlines() if line.startswith(name + " ")]
        assert len(rows) == 1, name
        assert "±" in rows[0] or "skipped:" in rows[0]
    for name in ("hgb", "svm_rbf", "svm_linear", "adaboost"):
        assert f"[occupancy] {name:<22} fold  2/2" in out  # progress, one line a fold
    assert "Δacc vs best" in out


def test_run_dataset_scores_and_differences(bench):
    _need("wall_following")
    X, y, rec = bench.load_dataset("wall_following", DATA, max_rows=1000)
    assert X.shape == (1000, 24) and rec is None
    log = []
    results = bench.run_dataset("wf", X, y, rec, block_size=250, n_repeats=1, quick=True,
                                methods=["hgb", "adaboost", "automaton_independent"],
                                log=log.append)
    assert len(log) == 1 + 3 * 2
    by_name = {r.name: r for r in results}
    for r in results:
        assert r.skipped is None
        assert len(r.accuracy) == len(r.log_loss) == len(r.ece) == 2
        assert all(0 <= a <= 1 for a in r.accuracy) and all(v >= 0 for v in r.log_loss)
    assert np.mean(by_name["hgb"].accuracy) > 0.5  # well above chance (4 actions)
    best = bench.best_frame(results)
    assert best.kind == "frame"
    table = bench.format_table("wf", results)
    row = next(line for line in table.splitlines() if line.startswith("automaton_independent"))
    diff = np.mean(by_name["automaton_independent"].accuracy) - np.mean(best.accuracy)
    assert f"{diff:+.3f}" in row


def test_a_method_that_cannot_be_built_is_skipped(bench, monkeypatch):
    X = np.random.default_rng(0).normal(size=(40, 2))
    y = np.repeat([0, 1], 20)

    def broken():
        raise TypeError("unexpected keyword argument 'output_weight'")

    builders = bench.method_builders(quick=True)
    builders["automaton_hgb_auto"] = ("sequence", broken)
    monkeypatch.setattr(bench, "method_builders", lambda **kw: builders)
    log = []
    results = bench.run_dataset("toy", X, y, None, block_size=10, n_repeats=1, quick=True,
                                methods=["adaboost", "automaton_hgb_auto"], log=log.append)
    assert results[1].skipped.startswith("TypeError: unexpected keyword")
    assert results[0].skipped is None and len(results[0].accuracy) == 2
    assert "automaton_hgb_auto" in log[-1] and "skipped:" in log[-1]
    assert "skipped: TypeError" in bench.format_table("toy", results)


def test_missing_data_dir_returns_2(bench, tmp_path, capsys):
    assert bench.main(["--quick", "--data-dir", str(tmp_path)]) == 2
    assert "not available" in capsys.readouterr().err


def test_docstring_examples_run(bench):
    result = doctest.testmod(bench, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
