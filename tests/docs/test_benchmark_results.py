"""The results page renders a benchmark report's own numbers: the report kept with the docs,
a given one before it, and the quick run, made once, only without either."""

import json
import sys
from types import SimpleNamespace

import pytest

pytest.importorskip("sphinx")  # the docs extra

from checkout import require  # noqa: E402

DOCS = require("docs/_ext").parent
sys.path.insert(0, str(DOCS / "_ext"))

from benchmark_results import (  # noqa: E402
    STAMP_NAME,
    benchmark_paths,
    page_lines,
    quick_report,
    report_files,
    report_lines,
)
from docutils import nodes  # noqa: E402
from docutils.core import publish_doctree  # noqa: E402
from docutils.utils import Reporter  # noqa: E402

from skautomata._format import duration, mean_std  # noqa: E402
from skautomata.benchmark import run_benchmark, write_report  # noqa: E402
from skautomata.datasets import make_quantisation_demo  # noqa: E402


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    X, y = make_quantisation_demo(200, random_state=0)
    res = run_benchmark(X, y, methods=["adaboost", "automaton", "automaton_smoother"],
                        protocol="paper", n_repeats=1, verbose=False, data_name="demo")
    out = tmp_path_factory.mktemp("report")
    write_report(res, out)
    return res, out / "results.json"


def test_the_tables_hold_the_report_numbers(report):
    res, path = report
    doc = json.loads(path.read_text())
    text = "\n".join(report_lines(doc))
    summ = res.summary()
    for (protocol, method), r in summ.iterrows():
        row = (f"   * - ``{method}``\n     - {mean_std(r['accuracy_mean'], r['accuracy_std'])}\n"
               f"     - {mean_std(r['log_loss_mean'], r['log_loss_std'])}\n")
        assert row in text
        assert duration(r["fit_time_mean"]) in text and duration(r["predict_time_mean"]) in text
    # the offline smoother in a table of its own, after the causal methods
    causal = text.index("causal methods")
    offline = text.index("offline methods")
    assert causal < offline < text.index("``automaton_smoother``")
    assert text.index("``adaboost``") < offline
    assert res.meta["date_utc"] in text and res.meta["machine"] in text
    assert f"{res.meta['cpu_count']} CPUs" in text


def test_the_page_is_valid_restructuredtext(report):
    _, path = report
    lines = report_lines(json.loads(path.read_text()), figure="accuracy.png")
    tree = publish_doctree("\n".join(lines), settings_overrides={
        "report_level": Reporter.INFO_LEVEL + 1, "halt_level": Reporter.WARNING_LEVEL})
    assert len(list(tree.findall(nodes.table))) == 3  # causal, offline, significance
    assert [n["uri"] for n in tree.findall(nodes.image)] == ["accuracy.png"]


def test_a_report_that_is_not_one_is_refused(tmp_path):
    from sphinx.errors import ExtensionError

    with pytest.raises(ExtensionError, match="without 'summary'"):
        report_lines({"meta": {}, "methods": {}})
    with pytest.raises(ExtensionError, match="no such file or folder"):
        report_files(tmp_path / "absent")


def test_a_report_folder_gives_every_data_set_in_the_run_order(tmp_path):
    for name in ("zzz_mine", "occupancy", "orchard"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.json").write_text("{}")
    assert [p.parent.name for p in report_files(tmp_path)] == ["orchard", "occupancy", "zzz_mine"]
    assert report_files(tmp_path / "orchard" / "results.json") == [
        tmp_path / "orchard" / "results.json"]


def test_the_quick_run_is_reused_for_the_same_version(tmp_path, report):
    _, path = report
    runs = []

    def run(out):
        runs.append(out)
        (out / "orchard").mkdir(exist_ok=True)
        (out / "orchard" / "results.json").write_text(path.read_text())

    first = quick_report(tmp_path, "1.0", run=run)
    assert quick_report(tmp_path, "1.0", run=run) == first and len(runs) == 1
    quick_report(tmp_path, "1.1", run=run)  # another version: run again
    assert len(runs) == 2
    (tmp_path / "orchard" / "results.json").unlink()  # a report gone: run again
    quick_report(tmp_path, "1.1", run=run)
    assert len(runs) == 3 and first == [tmp_path / "orchard" / "results.json"]


def test_the_page_is_made_from_the_report_kept_with_the_docs():
    paths = report_files(DOCS / "benchmark")
    assert [p.parent.name for p in paths] == ["orchard", "wall_following", "occupancy"]
    text = "\n".join(page_lines(paths, DOCS))
    docs = [json.loads(p.read_text()) for p in paths]
    latest = max(d["meta"]["date_utc"] for d in docs)
    assert f"finished {latest} UTC on {docs[0]['meta']['machine']}" in text
    for p, doc in zip(paths, docs):
        meta = doc["meta"]
        # a default run: neither quick nor full, so the page says so and gives no quick caveat
        assert not meta["quick"] and not meta["full"]
        assert f"Cross-validation finished {meta['date_utc']} UTC on {meta['machine']}" in text
        assert f"{meta['n_samples']} rows, {meta['n_signals']} signals" in text
        for r in doc["summary"]:
            assert mean_std(r["accuracy_mean"], r["accuracy_std"]) in text
        # the headline's best accuracy, recomputed from the fold rows of the same file
        ok = [f for f in doc["folds"] if not f["error"] and f["protocol"] == "sequence"
              and not doc["methods"][f["method"]].get("offline")]
        means = {}
        for f in ok:
            means.setdefault(f["method"], []).append(f["accuracy"])
        best = max(means, key=lambda m: sum(means[m]) / len(means[m]))
        best_mean = sum(means[best]) / len(means[best])
        assert f"**{p.parent.name}** (sequence protocol): best {best}, {best_mean:.3f}" in text
        assert f"benchmark/{p.parent.name}/accuracy.png" in text
    assert "a default run (``skautomata benchmark``" in text and "quick mode" not in text
    tree = publish_doctree(text, settings_overrides={
        "report_level": Reporter.INFO_LEVEL + 1, "halt_level": Reporter.WARNING_LEVEL})
    assert len(list(tree.findall(nodes.image))) == 3


def _app(tmp_path, given=None, kept="benchmark"):
    config = SimpleNamespace(benchmark_report=given, benchmark_kept_report=kept,
                             benchmark_quick_dir=str(tmp_path / "quick"))
    return SimpleNamespace(config=config, confdir=str(DOCS))


def test_a_given_report_comes_first_then_the_kept_one_then_the_quick_run(tmp_path, report):
    import skautomata

    _, path = report
    assert benchmark_paths(_app(tmp_path, given=str(path))) == [path]
    kept = report_files(DOCS / "benchmark")
    assert benchmark_paths(_app(tmp_path)) == kept
    # no kept report: the quick run's folder, here already stamped for this version
    quick = tmp_path / "quick"
    (quick / "orchard").mkdir(parents=True)
    (quick / "orchard" / "results.json").write_text(path.read_text())
    (quick / STAMP_NAME).write_text(json.dumps({"version": skautomata.__version__,
                                                "results": ["orchard/results.json"]}))
    assert benchmark_paths(_app(tmp_path, kept="absent")) == [quick / "orchard" / "results.json"]
