"""The report of a quick run with every default method on part of the orchard."""

import numpy as np
import pytest

from skautomata.benchmark import (DEFAULT_METHODS, BenchmarkResult, markdown_summary,
                                  run_benchmark, write_report)
from skautomata.benchmark._figures import plot_scaling, plot_timings
from skautomata.benchmark._report import temporal_table

pytest.importorskip("skautomata.automaton")


@pytest.fixture(autouse=True, scope="module")
def _one_thread():
    """OpenMP pools of one thread, as in the runner (HGB on a few rows is slow otherwise)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def result():
    datasets = pytest.importorskip("skautomata.datasets")
    b = datasets.load_orchard_signals()
    keep = np.flatnonzero(np.isin(b.sequence_id, [0, 1, 2, 3]))[::40]
    return run_benchmark(b.data[keep], b.target[keep], b.sequence_id[keep],
                         input_values=b.moving[keep], methods=list(DEFAULT_METHODS),
                         n_repeats=1, quick=True, verbose=False, data_name="orchard subset",
                         orchard=True)


def test_every_method_has_probabilities(result):
    folds = result.folds
    assert set(folds["method"]) == set(DEFAULT_METHODS)
    assert (folds["error"] == "").all(), folds.loc[folds["error"] != "", "error"].tolist()
    for col in ("log_loss", "ece", "brier"):
        assert np.isfinite(folds[col]).all(), col
    for bins, n in zip(folds["reliability"], folds["n_test"]):
        assert np.sum(np.asarray(bins)[0]) == n


def test_temporal_table_is_the_paired_difference(result):
    t = temporal_table(result)
    assert set(t["protocol"]) == {"paper", "sequence"}
    assert {"automaton", "svm_rbf", "hgb", "ghmm"} <= set(t["method"])
    row = t[(t["protocol"] == "sequence") & (t["method"] == "hgb")].iloc[0]
    f = result.folds[result.folds["protocol"] == "sequence"].set_index(["repeat", "fold"])
    gain = (f.loc[f["method"] == "hgb_over_time", "accuracy"]
            - f.loc[f["method"] == "hgb", "accuracy"])
    assert row["gain_mean"] == pytest.approx(gain.mean())
    assert row["acc_time_mean"] - row["acc_frame_mean"] == pytest.approx(row["gain_mean"])


def test_summary_tables_findings_and_stamp(result):
    text = markdown_summary(result)
    assert text.count("Per frame against over time (`") == 2  # one table per protocol
    assert "| automaton | automaton_per_frame |" in text
    assert "| hgb | hgb | " in text and "| svm_rbf | svm_rbf | " in text
    assert "temporal filtering adds" in text or "temporal filtering costs" in text
    assert "splits into" in text  # the automaton's lead, per frame + filtering
    assert "### Calibration" in text and "### The paper's findings" in text
    assert "Report written " in text
    assert "**Quick mode**" in text and "rows" in text
    assert "| svm_rbf | median + missing indicator | feature column |" in text
    body = text.split("## Protocol `paper`")[1].split("## Protocol `sequence`")[0]
    assert "n/a |" not in body.split("Per frame against")[0]  # every method has log-loss


def test_no_quick_caveat_in_a_full_run(result):
    full = BenchmarkResult(result.folds, result.labels, result.methods,
                           {**result.meta, "quick": False})
    assert "**Quick mode**" not in markdown_summary(full)


def test_report_figures_render(result, tmp_path):
    paths = write_report(result, tmp_path)
    for name in ("reliability_paper.png", "reliability_sequence.png", "timings.png",
                 "accuracy.png"):
        assert paths[name].read_bytes()[:8] == PNG, name
    again = BenchmarkResult.from_json(paths["results.json"])
    assert temporal_table(again).equals(temporal_table(result))
    assert "reliability_sequence.png" in paths["summary.md"].read_text()


class _KeepFigures:
    """pyplot whose close() keeps the figure, to look at what was drawn."""

    def __init__(self):
        import matplotlib

        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt

        self.plt, self.figures = plt, []

    def __getattr__(self, name):
        return getattr(self.plt, name)

    def close(self, fig):
        self.figures.append(fig)


def test_plain_feature_ticks_and_readable_timings(result, tmp_path, monkeypatch):
    import pandas as pd

    import skautomata.benchmark._figures as figures

    keep = _KeepFigures()
    monkeypatch.setattr(figures, "_plt", lambda: keep)
    scaling = pd.DataFrame(
        [{"study": s, "method": m, "n_features": k, "n_samples": n, "fit_time": 0.01 * k,
          "predict_time": 0.001 * k, "status": "ok"}
         for m in ("automaton", "svm_rbf")
         for s, k, n in (("features", 5, 100), ("features", 10, 100), ("features", 15, 100),
                         ("samples", 5, 100), ("samples", 5, 1000))])
    plot_scaling(scaling, tmp_path / "s.png")
    plot_timings(result, tmp_path / "t.png")
    scaling_fig, timing_fig = keep.figures
    ax = scaling_fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["5", "10", "15"]
    assert [t.get_text() for t in ax.get_xticklabels(minor=True) if t.get_text()] == []
    names = [t.get_text() for t in timing_fig.axes[0].get_yticklabels()]
    assert names == list(result.methods)  # method names along the vertical axis


def test_the_reliability_legend_gives_the_tables_ece(result, tmp_path, monkeypatch):
    """One ECE in the report: the figure's legend shows the table's per-fold mean."""
    from skautomata.benchmark import _figures

    shown = {}

    class Recording(_figures.ReliabilityDisplay):
        def __init__(self, accuracy, confidence, counts, bin_edges, names, ece):
            shown.update(zip(names, ece))
            super().__init__(accuracy, confidence, counts, bin_edges, names, ece)

    monkeypatch.setattr(_figures, "ReliabilityDisplay", Recording)
    _figures.plot_reliability(result, "paper", tmp_path / "r.png")
    folds = result.folds[result.folds["protocol"] == "paper"]
    expected = folds.groupby("method")["ece"].mean()
    assert shown and set(shown) <= set(expected.index)
    for name, ece in shown.items():
        assert ece == pytest.approx(expected[name], abs=1e-12)


def test_the_headline_names_the_best_method_and_the_reference_against_the_best_frame(result):
    from skautomata.benchmark._main_summary import headline_lines

    lines = headline_lines("orchard", result)
    summ = result.summary()
    protocol = "sequence" if "sequence" in summ.index.get_level_values(0) else "paper"
    acc = summ.loc[protocol, "accuracy_mean"]
    causal = [m for m in acc.index if not result.methods[m].offline]
    best = max(causal, key=acc.get)
    assert lines[0].startswith(f"- **orchard** ({protocol} protocol): best {best}, "
                               f"{acc[best]:.3f}")
    frame = [m for m in causal if not result.methods[m].sequence
             and not result.methods[m].over_time]
    rival = max(frame, key=acc.get)
    reference = result.reference()
    assert lines[1].strip().startswith(f"{reference}: {acc[reference]:.3f} against the best "
                                       f"frame classifier {rival}, {acc[rival]:.3f} "
                                       f"({acc[reference] - acc[rival]:+.3f}, 5x2cv F p = ")
