"""What the main job tells of a run: the top-level ``summary.md`` and the final console table."""

from __future__ import annotations

import shlex
import sys
import time

import numpy as np

from ._main_data import REAL_DATA_LEFT_OUT


def _fmt_acc(summ, protocol, method):
    try:
        row = summ.loc[(protocol, method)]
    except KeyError:
        return "n/a"
    return f"{row['accuracy_mean']:.3f} ± {row['accuracy_std']:.3f}"


def headline_lines(folder, result):
    """The headline of one data set, read off its tables: a line or two of Markdown.

    The best causal method by mean accuracy, and the reference method (the
    paper's automaton) against the best frame classifier (a method that reads
    neither the test sequence nor its ids), with the 5x2cv F-test of the paired
    accuracies when the folds are complete. On the ``sequence`` protocol where
    the data set has it (whole sequences held out), else the first one run.

    Parameters
    ----------
    folder : str
        The data set's name in the report.
    result : BenchmarkResult

    Returns
    -------
    lines : list of str

    Examples
    --------
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import run_benchmark
    >>> X, y = make_quantisation_demo(300, random_state=0)
    >>> res = run_benchmark(X, y, methods=["automaton", "adaboost"], protocol="paper",
    ...                     n_repeats=1, verbose=False)
    >>> print(headline_lines("demo", res)[0])  # doctest: +ELLIPSIS
    - **demo** (paper protocol): best ... of accuracy (mean over 2 folds).
    """
    summ = result.summary()
    if not len(summ):
        return [f"- **{folder}**: no method completed a fold."]
    protos = list(dict.fromkeys(summ.index.get_level_values(0)))
    protocol = "sequence" if "sequence" in protos else protos[0]
    causal = {m: info for m, info in result.methods.items()
              if not info.offline and (protocol, m) in summ.index}
    acc = summ.loc[protocol, "accuracy_mean"]
    n_folds = int(summ.loc[protocol, "n_folds"].max())
    best = max(causal, key=lambda m: acc[m])
    lines = [f"- **{folder}** ({protocol} protocol): best {best}, {acc[best]:.3f} of accuracy "
             f"(mean over {n_folds} folds)."]
    reference = result.reference()
    frame = [m for m, info in causal.items() if not info.sequence and not info.over_time]
    if reference in causal and frame:
        rival = max(frame, key=lambda m: acc[m])
        diff = acc[reference] - acc[rival]
        tests = result.significance(reference)
        row = tests[(tests["protocol"] == protocol) & (tests["method"] == rival)] \
            if len(tests) else tests
        p_text = (f", 5x2cv F p = {row['p_F'].iloc[0]:.3g}"
                  if len(row) and np.isfinite(row["p_F"].iloc[0]) else "")
        lines.append(f"  {reference}: {acc[reference]:.3f} against the best frame classifier "
                     f"{rival}, {acc[rival]:.3f} ({diff:+.3f}{p_text}).")
    return lines


def index_summary(plans, results, notes, warning_lines, elapsed, load_start, load_end, mode,
                  args):
    """The top-level ``summary.md`` of a run over several data sets: links and headline tables.

    Parameters
    ----------
    plans : list of tuple
        ``(folder, data, protocol, still_level, methods, make_methods kwargs)`` per data set.
    results : list of BenchmarkResult
        One per data set, same order.
    notes : list of str
        Data sets left out, and why.
    warning_lines : list of str
        Warnings printed during the run.
    elapsed : float
        Wall time of the run in seconds.
    load_start, load_end : float
        One-minute load average of the machine at the start and the end.
    mode : str
        ``"default"``, ``"full"`` or ``"quick"``.
    args : argparse.Namespace
        The command line.

    Returns
    -------
    text : str
        Markdown.
    """
    import joblib

    lines = ["# skautomata benchmark", ""]
    if mode == "quick":
        lines += ["Quick run: a few hundred rows per table, so these are checks that the run "
                  "works, not findings.", ""]
    for (folder, *_), res in zip(plans, results):
        lines += headline_lines(folder, res)
    lines += ["",
             (f"Written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
             f"{mode} run, {elapsed / 60:.1f} min wall time on {joblib.cpu_count()} CPUs "
             f"(n_jobs={args.n_jobs}; load average {load_start:.1f} at the start, "
             f"{load_end:.1f} at the end)."), "",
             ("One folder per data set, each with its own `summary.md` (tables, significance "
             "tests, findings), figures and raw results:"), ""]
    for (folder, data, protocol, *_), res in zip(plans, results):
        left = res.meta.get("left_out") or {}
        lines.append(f"* [{folder}]({folder}/summary.md): {data.name}; protocol "
                     f"{'paper and sequence' if protocol == 'both' else protocol}"
                     + (f"; {', '.join(left['methods'])} not run here" if left else ""))
    for note in notes:
        lines.append(f"* {note}")
    if mode == "quick":
        lines += ["", ("Quick run: every table decimated to about 500 rows and small grids; "
                      "the verdicts in the folders rest on these few rows.")]
    elif mode == "default":
        lines += ["", "Default run: every table cut to a fixed number of rows by keeping every "
                      "k-th row (named above; the orchard keeps the paper's 2,281 frames), SVMs "
                      "tuned by successive halving on 2 inner folds, the over-time methods' "
                      "output weight on 2 inner folds with an SVM inside tuned once per "
                      "training fold, " + ", ".join(REAL_DATA_LEFT_OUT) + " on the orchard only, "
                      "a time budget on the scaling study. `skautomata benchmark --full` "
                      "runs every row and every method with exhaustive grids."]
    for (folder, data, protocol, *_), res in zip(plans, results):
        summ = res.summary()
        protos = list(dict.fromkeys(summ.index.get_level_values(0))) if len(summ) else []
        lines += ["", f"## {folder}", "", (f"{data.name}. Accuracy, mean ± std over the folds "
                  f"([details]({folder}/summary.md)):"), ""]
        lines.append("| method | " + " | ".join(f"{p} protocol" for p in protos) + " |")
        lines.append("|---|" + "---|" * len(protos))
        for m, info in res.methods.items():
            name = f"{m} (offline)" if info.offline else m
            lines.append(f"| {name} | " + " | ".join(_fmt_acc(summ, p, m) for p in protos)
                         + " |")
        if res.scaling is not None:
            sk = res.scaling[~res.scaling["status"].isin(["ok"])]
            budget = res.meta.get("scaling_budget", {})
            lines += ["", f"Scaling study ([scaling.csv]({folder}/scaling.csv)): budget "
                          f"{budget.get('per_measurement_s', float('nan')):g} s per "
                          "measurement" + (f", {budget['study_s']:g} s in all"
                                           if budget.get("study_s") else "")
                      + ("; planned from the cross-validation's times to fit it, each "
                         "method measured at the sizes shown."
                         if "scaling_plan" in res.meta else
                         "; a measurement predicted from the smaller ones to exceed it is "
                         "skipped before it starts.")]
            lines += [f"* {m}: {why}" for m, why in res.meta.get("scaling_plan", {}).items()]
            if len(sk):
                lines += ["", "| method | study | features | rows | status |",
                          "|---|---|---|---|---|"]
                for _, r in sk.iterrows():
                    lines.append(f"| {r['method']} | {r['study']} | {r['n_features']} | "
                                 f"{r['n_samples']} | {r['status']} |")
            elif "scaling_plan" not in res.meta:
                lines.append("Every measurement ran.")
    if warning_lines:
        lines += ["", "## Warnings", ""] + [f"* {w}" for w in warning_lines]
    lines += ["", f"Command: `skautomata {shlex.join(sys.argv[1:]) if sys.argv[1:] else ''}`"
              .rstrip()]
    return "\n".join(lines)


def _final_table(plans, results, elapsed, first):
    """The stdout table: one line per (data set, protocol, method), columns aligned."""
    rows = []
    for (folder, *_), res in zip(plans, results):
        for (p, m), r in res.summary().iterrows():
            rows.append((folder or "", p, m, f"{r['accuracy_mean']:.3f} ± {r['accuracy_std']:.3f}",
                         f"{r['fit_time_mean']:.3f}s", f"{r['predict_time_mean']:.3f}s"))
    head = ("data", "protocol", "method", "accuracy", "fit", "predict")
    keep = [i for i in range(6) if i != 0 or any(r[0] for r in rows)]
    table = [tuple(r[i] for i in keep) for r in [head] + rows]
    widths = [max(len(r[c]) for r in table) for c in range(len(keep))]
    right = {3, 4, 5}
    out = []
    for r in table:
        cells = [r[c].rjust(widths[c]) if keep[c] in right else r[c].ljust(widths[c])
                 for c in range(len(keep))]
        out.append("  ".join(cells).rstrip())
    for (folder, *_), res in zip(plans, results):
        if res.scaling is None:
            continue
        sk = res.scaling[res.scaling["status"] != "ok"]
        if len(sk):
            out.append(f"scaling study{' (' + folder + ')' if folder else ''}: "
                       f"{len(sk)} of {len(res.scaling)} measurements not within the budget "
                       "(details in summary.md and scaling.csv):")
            for (study, m), g in sk.groupby(["study", "method"], sort=False):
                what = ("features " + ",".join(map(str, g["n_features"])) if study == "features"
                        else "rows " + ",".join(map(str, g["n_samples"])))
                first_reason = str(g["status"].iloc[0])
                out.append(f"  {m}: {what}: {first_reason}")
    out.append(f"report: {first} ({elapsed:.0f}s)")
    return "\n".join(out)
