"""The ``benchmark-results`` directive: a benchmark report's tables, read from its results.json.

The report comes from the ``benchmark_report`` setting (``SKAUTOMATA_DOCS_REPORT`` in
``conf.py``): a ``results.json`` written by :func:`skautomata.benchmark.write_report`, or a
report folder (every ``results.json`` in it and in its data-set sub-folders). Without one,
the quick benchmark (``skautomata benchmark --quick``) runs once into ``benchmark_quick_dir``
and is reused by later builds while the package version is the same. The numbers on the page
are always the report's own: nothing is typed in by hand.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.errors import ExtensionError
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

logger = logging.getLogger(__name__)

#: What the quick run's folder holds besides the report: the package version it was run with.
STAMP_NAME = "docs-build.json"

#: Section titles of the data-set folders of a report (the others: the data's description).
_DATA_TITLES = {"orchard": "Orchard (the built-in signal table)",
                "wall_following": "Wall-following robot (UCI)",
                "occupancy": "Room occupancy (UCI)"}

#: Columns of the comparison tables: (header, summary field, kind).
COLUMNS = (("accuracy", "accuracy", "score"), ("log-loss", "log_loss", "score"),
           ("ECE", "ece", "score"), ("Brier", "brier", "score"),
           ("fit time", "fit_time", "time"), ("predict time", "predict_time", "time"))


def quick_report(out_dir, version, run=None):
    """The ``results.json`` files of a quick benchmark run in ``out_dir``, run if needed.

    A run is reused when the folder's stamp names the same package ``version`` and every
    results file it lists is still there.

    Parameters
    ----------
    out_dir : str or Path
        The report folder.
    version : str
        The package version of this build.
    run : callable, default=None
        ``run(out_dir)`` writes the report; ``None``: ``skautomata benchmark --quick``.

    Returns
    -------
    paths : list of Path
    """
    out = Path(out_dir)
    stamp = out / STAMP_NAME
    if stamp.is_file():
        doc = json.loads(stamp.read_text())
        paths = [out / p for p in doc.get("results", [])]
        if doc.get("version") == version and paths and all(p.is_file() for p in paths):
            return paths
    out.mkdir(parents=True, exist_ok=True)
    if run is None:
        run = _run_quick_benchmark
    logger.info(f"benchmark_results: running the quick benchmark into {out}")
    run(out)
    paths = report_files(out)
    if not paths:
        raise ExtensionError(f"the quick benchmark wrote no results.json into {out}")
    stamp.write_text(json.dumps({"version": version,
                                 "results": [str(p.relative_to(out)) for p in paths]}))
    return paths


def _run_quick_benchmark(out):
    from skautomata.cli import main

    status = main(["benchmark", "--quick", "--no-scaling", "--quiet", "--out", str(out)])
    if status != 0:
        raise ExtensionError(f"skautomata benchmark --quick failed (exit status {status})")


def report_files(path):
    """The ``results.json`` of a report: the file itself, or those of a report folder.

    A folder's own ``results.json`` comes first, then those of its sub-folders in the
    order of :data:`skautomata.benchmark.DATASET_FOLDERS` (others after, by name).
    """
    from skautomata.benchmark import DATASET_FOLDERS

    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise ExtensionError(f"benchmark report {str(path)!r}: no such file or folder")
    order = {name: k for k, name in enumerate(DATASET_FOLDERS)}
    subs = sorted(path.glob("*/results.json"),
                  key=lambda p: (order.get(p.parent.name, len(order)), p.parent.name))
    return ([path / "results.json"] if (path / "results.json").is_file() else []) + subs


def _num(v):
    return float("nan") if v is None else float(v)


def _list_table(title, header, rows):
    """reStructuredText lines of a ``list-table``."""
    lines = [f".. list-table:: {title}", "   :header-rows: 1", "   :class: benchmark-table", ""]
    for row in [header] + rows:
        lines.append(f"   * - {row[0]}")
        lines += [f"     - {cell}" for cell in row[1:]]
    return lines + [""]


def _cell(record, field, kind):
    from skautomata._format import duration, mean_std

    if kind == "time":
        return duration(_num(record.get(f"{field}_mean")))
    return mean_std(_num(record.get(f"{field}_mean")), _num(record.get(f"{field}_std")))


def report_lines(doc, figure=None, name=None):
    """reStructuredText of one data set's report: what was run, where, and the tables.

    Parameters
    ----------
    doc : dict
        The parsed ``results.json``.
    figure : str, default=None
        URI of the report's ``accuracy.png``, shown under the tables.
    name : str, default=None
        The section's title (e.g. the report's data-set folder); ``None``: the data's
        description.

    Returns
    -------
    lines : list of str
    """
    from skautomata.benchmark._report import PROTOCOL_TEXT

    for key in ("meta", "methods", "summary"):
        if key not in doc:
            raise ExtensionError(f"results.json without {key!r}: not written by write_report")
    meta, methods = doc["meta"], doc["methods"]
    offline = {m for m, info in methods.items() if info.get("offline")}
    data = str(meta.get("data", "data"))
    title = name or data
    lines = [title, "-" * len(title), ""] + ([f"Data: {data}.", ""] if name else [])
    run = (f"{meta.get('n_samples')} rows, {meta.get('n_signals')} signals, "
           f"{meta.get('n_sequences')} sequence(s), classes {', '.join(meta.get('classes', []))}; "
           f"{meta.get('n_repeats')} repetitions x 2 folds"
           + (" (quick mode: small grids and few rows)" if meta.get("quick") else "")
           + f", seed {meta.get('random_state')}.")
    where = (f"Cross-validation finished {meta.get('date_utc', 'at an unrecorded time')} UTC on "
             f"{meta.get('machine') or 'an unrecorded machine'}, {meta.get('cpu_count')} CPUs "
             f"(n_jobs={meta.get('n_jobs')}), Python {meta.get('python')}, scikit-learn "
             f"{meta.get('sklearn')}"
             + (f", skautomata {meta['skautomata']}" if meta.get("skautomata") else "") + ".")
    lines += [run, "", where, ""]
    if (meta.get("n_jobs") or 1) != 1 or meta.get("scheduler"):
        lines += ["Fold times were measured with tasks running concurrently.", ""]
    left = (meta.get("left_out") or {}).get("methods")
    if left:
        lines += [f"Not run on this data set: {', '.join(left)}.", ""]
    header = ["method"] + [c[0] for c in COLUMNS]
    protocols = list(dict.fromkeys(r["protocol"] for r in doc["summary"]))
    for p in protocols:
        recs = [r for r in doc["summary"] if r["protocol"] == p]
        lines += [f"**Protocol** ``{p}``: {PROTOCOL_TEXT.get(p, p)}.", ""]
        for kind, keep in (("causal", lambda m: m not in offline),
                           ("offline", lambda m: m in offline)):
            rows = [[f"``{r['method']}``"] + [_cell(r, f, k) for _, f, k in COLUMNS]
                    for r in recs if keep(r["method"])]
            if rows:
                what = ("causal methods" if kind == "causal" else
                        "offline methods (each test row from its whole sequence)")
                lines += _list_table(f"``{p}`` protocol, {what}", header, rows)
    lines += ["Mean ± standard deviation over the folds; log-loss, ECE (top-label, 10 bins) "
              "and Brier from each method's test probabilities (n/a: none); times per fold.",
              ""]
    sig = [r for r in doc.get("significance", []) if r.get("method") not in offline]
    if sig:
        ref = sig[0].get("reference")
        rows = [[f"``{r['protocol']}``", f"``{r['method']}``", f"{_num(r['mean_diff']):+.4f}",
                 f"{_num(r['p_t']):.3g}", f"{_num(r['p_F']):.3g}"] for r in sig]
        lines += _list_table(f"``{ref}`` against each method (5x2cv paired tests of accuracy)",
                             ["protocol", "method", f"mean diff ({ref} minus)", "p (t)", "p (F)"],
                             rows)
    if figure:
        lines += [f".. figure:: {figure}", f"   :alt: accuracy per method, {title}", "",
                  "   Accuracy per method and protocol (the report's figure).", ""]
    return lines


class BenchmarkResults(SphinxDirective):
    """``.. benchmark-results::``: the configured report's tables, one section per data set."""

    has_content = False
    required_arguments = 0
    optional_arguments = 0

    def run(self):
        paths = benchmark_paths(self.env.app)
        here = Path(self.env.doc2path(self.env.docname)).parent
        lines = []
        for path in paths:
            self.env.note_dependency(str(path))
            try:
                doc = json.loads(Path(path).read_text())
            except (OSError, ValueError) as exc:
                raise self.error(f"cannot read benchmark report {path}: {exc}") from None
            png = Path(path).parent / "accuracy.png"
            figure = os.path.relpath(png, here) if png.is_file() else None
            folder = Path(path).parent.name
            lines += report_lines(doc, figure, name=_DATA_TITLES.get(folder))
        container = nodes.section()
        container.document = self.state.document
        nested_parse_with_titles(self.state, StringList(lines, source=str(paths[0])), container)
        return container.children


def benchmark_paths(app):
    """The report files of this build (the quick run made at most once per build)."""
    cached = getattr(app, "_skautomata_benchmark_paths", None)
    if cached is None:
        given = app.config.benchmark_report
        if given:
            cached = report_files(given)
            if not cached:
                raise ExtensionError(f"benchmark report {given!r} holds no results.json")
        else:
            import skautomata

            cached = quick_report(app.config.benchmark_quick_dir, skautomata.__version__)
        app._skautomata_benchmark_paths = cached
    return cached


def setup(app):
    app.add_config_value("benchmark_report", None, "env")
    app.add_config_value("benchmark_quick_dir", "_build/benchmark-report", "env")
    app.add_directive("benchmark-results", BenchmarkResults)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
