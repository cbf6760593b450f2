"""The ``benchmark-results`` directive: a benchmark report's tables, read from its results.json.

The report is, in this order: the ``benchmark_report`` setting (``SKAUTOMATA_DOCS_REPORT`` in
``conf.py``), a ``results.json`` written by :func:`skautomata.benchmark.write_report` or a
report folder (every ``results.json`` in it and in its data-set sub-folders); the report kept
with the documentation's sources (``benchmark_kept_report``, relative to the configuration
folder: ``docs/benchmark``, each data set's ``results.json`` and ``accuracy.png`` copied from
the folder of a ``skautomata benchmark`` run); without either, the quick benchmark
(``skautomata benchmark --quick``) runs once into ``benchmark_quick_dir`` and is reused by
later builds while the package version is the same. Every result on the page, the run's date
and machine included, is the report's own: nothing is typed in by hand.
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


def _mode_text(meta):
    if meta.get("quick"):
        return ("a quick run (``skautomata benchmark --quick``: at most 500 rows per table and "
                "small grids), whose tables show what the methods do at small sizes, not the "
                "paper's full comparison")
    if meta.get("full"):
        return ("a full run (``skautomata benchmark --full``: every row of every table and "
                "exhaustive grid searches)")
    return ("a default run (``skautomata benchmark``: every table cut to a fixed number of "
            "rows by keeping every k-th row, SVMs tuned by successive halving; ``--full`` "
            "runs every row with exhaustive grids)")


def _folder_name(path):
    name = Path(path).parent.name
    return name if name in _DATA_TITLES else None


def overview_lines(docs, paths, names=None):
    """reStructuredText of what run the report is and its headline per data set.

    Parameters
    ----------
    docs : list of dict
        The parsed ``results.json`` of each data set, in the report's order.
    paths : list of str or Path
        The same files, read back as :class:`~skautomata.benchmark.BenchmarkResult`.
    names : list of str, default=None
        Each data set's name in the headlines (its report folder); ``None`` or a ``None``
        entry: the data's description.

    Returns
    -------
    lines : list of str
    """
    from skautomata.benchmark import BenchmarkResult
    from skautomata.benchmark._main_summary import headline_lines

    names = names or [None] * len(docs)
    metas = [doc.get("meta", {}) for doc in docs]
    modes = list(dict.fromkeys(_mode_text(m) for m in metas))
    machines = list(dict.fromkeys(f"{m.get('machine') or 'an unrecorded machine'} "
                                  f"({m.get('cpu_count')} CPUs)" for m in metas))
    dates = sorted(str(m["date_utc"]) for m in metas if m.get("date_utc"))
    versions = list(dict.fromkeys(str(m["skautomata"]) for m in metas if m.get("skautomata")))
    when = f"finished {dates[-1]} UTC" if dates else "finished at an unrecorded time"
    lines = [f"These tables come from {' and '.join(modes)}, {when} on {', '.join(machines)}"
             + (f" with skautomata {', '.join(versions)}" if versions else "") + ".", ""]
    heads = []
    for path, name, meta in zip(paths, names, metas):
        try:
            result = BenchmarkResult.from_json(path)
        except (KeyError, TypeError, ValueError) as exc:
            raise ExtensionError(f"results.json of {meta.get('data')!r} cannot be read back "
                                 f"as a benchmark result: {exc!r}") from None
        heads += headline_lines(name or str(meta.get("data", "data")), result)
    if heads:
        lines += ["The headline of each data set: the best method by mean accuracy, and the "
                  "reference method against the best frame classifier with the 5x2cv F-test "
                  "of their paired accuracies.", ""] + heads + [""]
    return lines


def page_lines(paths, here=None):
    """reStructuredText of the whole directive: the overview, then one section per data set.

    Parameters
    ----------
    paths : list of str or Path
        The report's ``results.json`` files (:func:`report_files`).
    here : str or Path, default=None
        Folder of the page, that figure paths are made relative to; ``None``: no figures.

    Returns
    -------
    lines : list of str
    """
    docs, names, sections = [], [], []
    for path in paths:
        try:
            doc = json.loads(Path(path).read_text())
        except (OSError, ValueError) as exc:
            raise ExtensionError(f"cannot read benchmark report {path}: {exc}") from None
        png = Path(path).parent / "accuracy.png"
        figure = os.path.relpath(png, here) if here is not None and png.is_file() else None
        name = _folder_name(path)
        sections += report_lines(doc, figure, name=_DATA_TITLES.get(name))
        docs.append(doc)
        names.append(name)
    return overview_lines(docs, paths, names) + sections


class BenchmarkResults(SphinxDirective):
    """``.. benchmark-results::``: the configured report's tables, one section per data set."""

    has_content = False
    required_arguments = 0
    optional_arguments = 0

    def run(self):
        paths = benchmark_paths(self.env.app)
        here = Path(self.env.doc2path(self.env.docname)).parent
        for path in paths:
            self.env.note_dependency(str(path))
        try:
            lines = page_lines(paths, here)
        except ExtensionError as exc:
            raise self.error(str(exc)) from None
        container = nodes.section()
        container.document = self.state.document
        nested_parse_with_titles(self.state, StringList(lines, source=str(paths[0])), container)
        return container.children


def benchmark_paths(app):
    """The report files of this build: the given report, else the kept one, else a quick run.

    The quick run is made at most once per build.
    """
    cached = getattr(app, "_skautomata_benchmark_paths", None)
    if cached is None:
        given = app.config.benchmark_report
        kept = app.config.benchmark_kept_report
        kept = Path(app.confdir, kept) if kept else None
        if given:
            cached = report_files(given)
            if not cached:
                raise ExtensionError(f"benchmark report {given!r} holds no results.json")
        elif kept is not None and kept.exists() and report_files(kept):
            cached = report_files(kept)
        else:
            import skautomata

            cached = quick_report(app.config.benchmark_quick_dir, skautomata.__version__)
        app._skautomata_benchmark_paths = cached
    return cached


def setup(app):
    app.add_config_value("benchmark_report", None, "env")
    app.add_config_value("benchmark_kept_report", "benchmark", "env")
    app.add_config_value("benchmark_quick_dir", "_build/benchmark-report", "env")
    app.add_directive("benchmark-results", BenchmarkResults)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
