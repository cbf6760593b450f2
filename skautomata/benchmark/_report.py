"""Report folder: Markdown summary, PNG figures, JSON and CSV of raw results."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .._files import atomic_write, write_text
from .._format import duration, mean_std
from ..metrics import paired_ttest_5x2cv
from ..orchard import paper_findings
from ._figures import (
    _pooled_bins,
    plot_accuracy,
    plot_confusions,
    plot_reliability,
    plot_scaling,
    plot_timings,
)
from ._method import temporal_pairs

PROTOCOL_TEXT = {
    "paper": ("paper protocol (Sec. 4.2.2): 5x2-fold CV with stratified *random sampling* of "
              "rows; neighbouring time steps fall on both sides, so scores are optimistic; "
              "sequence models see each test half in time order"),
    "sequence": ("sequence-aware protocol: 5 distinct partitions by GroupKFold(2, "
                 "shuffle=True) over whole sequences (or 10 contiguous blocks when there are "
                 "fewer than 6 sequences); no "
                 "test row has a training neighbour"),
}


def _paired(acc, first, second):
    """(both columns on their common folds, second minus first, 5x2cv p of the F-test), or
    None when the two methods share no fold."""
    if first not in acc or second not in acc:
        return None
    both = acc[[first, second]].dropna()
    if not len(both):
        return None
    gain = both[second] - both[first]
    n_rep = both.index.get_level_values(0).nunique()
    p_f = np.nan
    if len(both) == 2 * n_rep and n_rep >= 1:
        p_f = paired_ttest_5x2cv(both[second].to_numpy().reshape(n_rep, 2),
                                 both[first].to_numpy().reshape(n_rep, 2))["p_F"]
    return both, gain, p_f


def window_table(result):
    """What window features add: each method against the same method fed them.

    Pairs come from ``MethodInfo.window_of`` (``hgb_windows`` is ``hgb`` fed
    :class:`~skautomata.preprocessing.WindowFeatures` of the same columns),
    both scored on the same folds, so the difference is paired. What the
    automaton adds over the window features is the temporal pair
    (:func:`temporal_table`) of ``hgb_windows`` and ``hgb_over_time_windows``.

    Parameters
    ----------
    result : BenchmarkResult

    Returns
    -------
    table : pandas.DataFrame
        One row per (protocol, pair): ``method`` (the one without window
        features), ``windowed`` (its version with them), ``acc_plain_mean/std``,
        ``acc_windows_mean/std``, ``gain_mean/std`` (with minus without, per
        fold), ``ll_plain``, ``ll_windows`` (mean log-loss) and ``p_F``
        (5x2cv combined F-test; NaN without complete repeats).

    Examples
    --------
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import run_benchmark, window_table
    >>> X, y = make_quantisation_demo(200, random_state=0)
    >>> res = run_benchmark(X, y, methods=["hgb"], window_features=True, quick=True,
    ...                     protocol="paper", n_repeats=1, verbose=False)
    >>> window_table(res)[["method", "windowed"]].values.tolist()
    [['hgb', 'hgb_windows']]
    """
    columns = ["protocol", "method", "windowed", "acc_plain_mean", "acc_plain_std",
               "acc_windows_mean", "acc_windows_std", "gain_mean", "gain_std", "ll_plain",
               "ll_windows", "p_F"]
    rows = []
    ok = result.folds[result.folds["error"] == ""]
    pairs = [(info.window_of, m) for m, info in result.methods.items()
             if getattr(info, "window_of", None) in result.methods]
    for protocol, df in ok.groupby("protocol", sort=False):
        acc = df.pivot_table(index=["repeat", "fold"], columns="method", values="accuracy")
        ll = df.groupby("method")["log_loss"].mean()
        for plain, windowed in pairs:
            paired = _paired(acc, plain, windowed)
            if paired is None:
                continue
            both, gain, p_f = paired
            rows.append({"protocol": protocol, "method": plain, "windowed": windowed,
                         "acc_plain_mean": both[plain].mean(),
                         "acc_plain_std": both[plain].std(),
                         "acc_windows_mean": both[windowed].mean(),
                         "acc_windows_std": both[windowed].std(),
                         "gain_mean": gain.mean(), "gain_std": gain.std(),
                         "ll_plain": ll.get(plain, np.nan), "ll_windows": ll.get(windowed, np.nan),
                         "p_F": p_f})
    return pd.DataFrame(rows, columns=columns)


def temporal_table(result):
    """What filtering over time adds: each model per frame against over time.

    Pairs come from :func:`temporal_pairs` (``MethodInfo.pair_of``): a
    sequence model against its per-frame version (every test row its own
    sequence), a frame classifier against its over-time version (the
    automaton's observer over its posteriors). Both members of a pair are scored on the same
    folds, so the difference is paired.

    Parameters
    ----------
    result : BenchmarkResult

    Returns
    -------
    table : pandas.DataFrame
        One row per (protocol, pair): ``method`` (the base), ``per_frame``,
        ``over_time`` (method names), ``acc_frame_mean/std``,
        ``acc_time_mean/std``, ``gain_mean/std`` (over time minus per frame,
        per fold), ``errors_removed`` (gain over the per-frame error rate),
        ``ll_frame``, ``ll_time`` (mean log-loss), ``p_F`` (5x2cv combined
        F-test of the paired accuracies; NaN without complete repeats).
    """
    rows = []
    ok = result.folds[result.folds["error"] == ""]
    pairs = temporal_pairs(result.methods.values())
    for protocol, df in ok.groupby("protocol", sort=False):
        acc = df.pivot_table(index=["repeat", "fold"], columns="method", values="accuracy")
        ll = df.groupby("method")["log_loss"].mean()
        for base, pf, ot in pairs:
            paired = _paired(acc, pf, ot)
            if paired is None:
                continue
            both, gain, p_f = paired
            err = 1.0 - both[pf].mean()
            rows.append({"protocol": protocol, "method": base, "per_frame": pf, "over_time": ot,
                         "acc_frame_mean": both[pf].mean(), "acc_frame_std": both[pf].std(),
                         "acc_time_mean": both[ot].mean(), "acc_time_std": both[ot].std(),
                         "gain_mean": gain.mean(), "gain_std": gain.std(),
                         "errors_removed": gain.mean() / err if err > 0 else np.nan,
                         "ll_frame": ll.get(pf, np.nan), "ll_time": ll.get(ot, np.nan),
                         "p_F": p_f})
    return pd.DataFrame(rows, columns=["protocol", "method", "per_frame", "over_time",
                                       "acc_frame_mean", "acc_frame_std", "acc_time_mean",
                                       "acc_time_std", "gain_mean", "gain_std",
                                       "errors_removed", "ll_frame", "ll_time", "p_F"])


_NAN_TEXT = {"imputed": "median + missing indicator", "own level": "own level",
             "native": "native", "indicator": "missing-indicator feature",
             "estimator": "as the estimator does"}


def _motion_text(info):
    if not info.uses_input:
        return "not read"
    return "drives the transitions" if info.input_drives_transitions else "feature column"


def inputs_table(result):
    """What every method reads: missing values, the motion input, temporal context.

    Parameters
    ----------
    result : BenchmarkResult

    Returns
    -------
    lines : list of str
        A Markdown table.
    """
    has_input = bool(result.meta.get("input_levels"))
    has_nan = bool(result.meta.get("has_nan"))
    lines = ["| method | missing values (NaN) | motion input | test rows classified |",
             "|---|---|---|---|"]
    for m, info in result.methods.items():
        ctx = ("the whole test sequence (offline: looks ahead)" if info.offline else
               "window features of its last rows (causal)" if info.window_of and
               not info.pair_of else
               "over the test sequence (causal filter)" if info.over_time
               else "each row on its own")
        nan = _NAN_TEXT[info.nan_handling] if has_nan else "—"
        lines.append(f"| {m} | {nan} | {_motion_text(info) if has_input else '—'} | {ctx} |")
    return lines


def _offline(result):
    """Names of the offline methods (``MethodInfo.offline``)."""
    return [m for m, info in result.methods.items() if info.offline]


def _causal_summary(result, summ):
    """``summ`` without the offline methods."""
    offline = set(_offline(result))
    keep = [m not in offline for m in summ.index.get_level_values(1)]
    return summ[keep]


def offline_table(result):
    """The offline methods, each against the causal reference on the same folds.

    Offline methods (``MethodInfo.offline``: a smoother, a CRF's marginals)
    see the whole test sequence, the rows after a test row too; they are
    compared with each other, and with the reference method (a causal
    filter, ``MethodInfo.reference``) by the paired accuracy difference:
    what looking ahead buys.

    Parameters
    ----------
    result : BenchmarkResult

    Returns
    -------
    table : pandas.DataFrame
        One row per (protocol, offline method): ``method``, ``accuracy_mean``,
        ``accuracy_std``, ``log_loss_mean``, ``ece_mean``, ``brier_mean``,
        ``fit_time_mean``, ``predict_time_mean``, ``n_folds``, ``reference``
        and ``gain_mean``, ``gain_std`` (method minus reference, per fold;
        NaN without a reference).

    Examples
    --------
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import offline_table, run_benchmark
    >>> X, y = make_quantisation_demo(200, random_state=0)
    >>> res = run_benchmark(X, y, methods=["automaton", "automaton_smoother"],
    ...                     protocol="paper", n_repeats=1, verbose=False)
    >>> offline_table(res)[["method", "reference"]].values.tolist()
    [['automaton_smoother', 'automaton']]
    """
    columns = ["protocol", "method", "accuracy_mean", "accuracy_std", "log_loss_mean",
               "ece_mean", "brier_mean", "fit_time_mean", "predict_time_mean", "n_folds",
               "reference", "gain_mean", "gain_std"]
    offline = _offline(result)
    summ = result.summary()
    if not offline or not len(summ):
        return pd.DataFrame(columns=columns)
    ref = result.reference()
    ok = result.folds[result.folds["error"] == ""]
    rows = []
    for protocol in dict.fromkeys(summ.index.get_level_values(0)):
        s = summ.loc[protocol]
        acc = ok[ok["protocol"] == protocol].pivot_table(index=["repeat", "fold"],
                                                         columns="method", values="accuracy")
        for m in offline:
            if m not in s.index:
                continue
            gain = (acc[[m, ref]].dropna().pipe(lambda d: d[m] - d[ref])
                    if ref is not None and ref in acc and m in acc else pd.Series(dtype=float))
            rows.append({"protocol": protocol, "method": m,
                         **{c: s.loc[m, c] for c in columns[2:10]},
                         "reference": ref if len(gain) else None,
                         "gain_mean": gain.mean() if len(gain) else np.nan,
                         "gain_std": gain.std() if len(gain) else np.nan})
    return pd.DataFrame(rows, columns=columns)


def choices_lines(result, protocol):
    """Markdown: how many folds chose each candidate, for every method that chooses.

    Parameters
    ----------
    result : BenchmarkResult
    protocol : str

    Returns
    -------
    lines : list of str
        Empty when no method of the run records a choice
        (``MethodInfo.choice_attribute``).
    """
    counts = result.choices()
    counts = counts[counts["protocol"] == protocol]
    if not len(counts):
        return []
    lines = [f"Candidates chosen on the training folds (`{protocol}` protocol): how many "
             "folds chose each.", "", "| method | chosen | folds |", "|---|---|---|"]
    for _, r in counts.iterrows():
        lines.append(f"| {r['method']} | {r['chosen']} | {int(r['n_folds'])} |")
    return lines + [""]


def _slope(df, col):
    d = df[df[col].notna() & (df[col] > 0)]
    if len(d) < 2:
        return np.nan
    return float(np.polyfit(np.log(d["n_samples"]), np.log(d[col]), 1)[0])


def scaling_slopes(scaling):
    """Log-log slope of time versus samples per method (1 = linear).

    Returns
    -------
    slopes : pandas.DataFrame
        ``fit_slope`` and ``predict_slope`` per method.

    Examples
    --------
    >>> import pandas as pd
    >>> from skautomata.benchmark import scaling_slopes
    >>> df = pd.DataFrame({"study": "samples", "method": "m", "n_samples": [10, 100],
    ...                    "fit_time": [1.0, 100.0], "predict_time": [1.0, 10.0]})
    >>> scaling_slopes(df)[["fit_slope", "predict_slope"]].round(6).values.tolist()
    [[2.0, 1.0]]
    """
    rows = []
    for m, g in scaling[scaling["study"] == "samples"].groupby("method", sort=False):
        rows.append({"method": m, "fit_slope": _slope(g, "fit_time"),
                     "predict_slope": _slope(g, "predict_time"),
                     "largest_n": int(g.loc[g["fit_time"].notna(), "n_samples"].max())
                     if g["fit_time"].notna().any() else 0})
    return pd.DataFrame(rows)


def _temporal_findings(temporal):
    """Claims read off the per-frame / over-time table."""
    out = []
    for p, t in temporal.groupby("protocol", sort=False):
        for _, r in t.iterrows():
            p_text = f"; 5x2cv F p = {r['p_F']:.3g}" if np.isfinite(r["p_F"]) else ""
            removed = ""
            if np.isfinite(r["errors_removed"]):
                share = 100 * abs(r["errors_removed"])
                removed = (f", removing {share:.0f} % of its per-frame errors"
                           if r["errors_removed"] >= 0 else
                           f", {share:.0f} % more errors than per frame")
            verb = "adds" if r["gain_mean"] >= 0 else "costs"
            out.append(f"- [{p}] **{r['method']}**: {r['acc_frame_mean']:.3f} per frame, "
                       f"{r['acc_time_mean']:.3f} over time: temporal filtering {verb} "
                       f"{abs(r['gain_mean']):.3f} ± {r['gain_std']:.3f} of accuracy"
                       f"{removed}{p_text}.")
    return out


def _calibration_findings(summ, temporal):
    """Claims read off the log-loss / ECE columns of the protocol tables."""
    out = []
    for p in dict.fromkeys(summ.index.get_level_values(0)):
        s = summ.loc[p]
        s = s[np.isfinite(s["log_loss_mean"])]
        missing = [m for m in summ.loc[p].index if m not in s.index]
        if not len(s):
            continue
        ll = s["log_loss_mean"].sort_values()
        ece = s["ece_mean"].sort_values()
        out.append(f"- [{p}] calibration: lowest log-loss {ll.index[0]} {ll.iloc[0]:.3f}, "
                   f"highest {ll.index[-1]} {ll.iloc[-1]:.3f}; lowest ECE {ece.index[0]} "
                   f"{ece.iloc[0]:.3f}, highest {ece.index[-1]} {ece.iloc[-1]:.3f}"
                   + (f"; no probabilities: {', '.join(missing)}" if missing else "") + ".")
        t = temporal[temporal["protocol"] == p] if len(temporal) else temporal
        t = t[np.isfinite(t["ll_frame"]) & np.isfinite(t["ll_time"])] if len(t) else t
        if len(t):
            lower = t[t["ll_time"] < t["ll_frame"]]
            parts = ", ".join(f"{r['method']} {r['ll_frame']:.3f} → {r['ll_time']:.3f}"
                              for _, r in t.iterrows())
            verb = ("lowers the log-loss of every model" if len(lower) == len(t) else
                    "raises the log-loss of every model" if not len(lower) else
                    f"lowers the log-loss of {len(lower)} of {len(t)} models")
            out.append(f"- [{p}] filtering over time {verb} (per frame → over time): "
                       f"{parts}.")
    return out


def _offline_findings(result):
    """Claims read off the offline table."""
    out = []
    for p, t in offline_table(result).groupby("protocol", sort=False):
        best = t.sort_values("accuracy_mean", ascending=False, kind="stable").iloc[0]
        parts = ", ".join(f"{r['method']} {r['accuracy_mean']:.3f}" for _, r in t.iterrows())
        line = (f"- [{p}] offline (the whole test sequence seen), accuracy: {parts}; best "
                f"{best['method']}")
        if np.isfinite(best["gain_mean"]):
            line += (f", {best['gain_mean']:+.3f} ± {best['gain_std']:.3f} against the causal "
                     f"{best['reference']} on the same folds")
        out.append(line + ".")
    return out


def _orchard_findings(result, summ):
    """The paper's findings about the orchard (:func:`skautomata.orchard.paper_findings`)."""
    protocols = list(dict.fromkeys(summ.index.get_level_values(0)))
    confusions = {p: {m: result.mean_confusion(p, m) for m in summ.loc[p].index}
                  for p in protocols}
    slopes = None
    if result.scaling is not None and len(result.scaling):
        slopes = scaling_slopes(result.scaling)
    return paper_findings(summ, confusions, result.labels,
                          {m: info.over_time for m, info in result.methods.items()}, slopes)


def _quick_caveat(meta):
    if not meta.get("quick"):
        return []
    return [(f"> **Quick mode**: every claim below rests on about {meta.get('n_samples')} rows "
            "(a decimated table), small SVM grids and short boosting; differences of a few "
            "points are within the noise. Decimation keeps every k-th row, so consecutive "
            "rows are k steps apart and filtering over time has less to work with than on "
            "the whole table. Run without `--quick` before drawing conclusions."),
            ""]


def _findings(result, summ):
    """Every claim of the findings section, each read off a table of the same run.

    What temporal filtering contributes (the per-frame / over-time table),
    calibration (the log-loss and ECE columns of the causal methods), the
    offline methods (their own table) and, on the orchard, the paper's
    findings (causal methods only).

    Returns
    -------
    lines : list of str
        Markdown, with a caveat first in quick mode.
    """
    temporal = temporal_table(result)
    out = _quick_caveat(result.meta)
    summ = _causal_summary(result, summ)
    for title, lines in (("Per frame against over time", _temporal_findings(temporal)),
                         ("Calibration", _calibration_findings(summ, temporal)),
                         ("Offline methods", _offline_findings(result))):
        if lines:
            out += [f"### {title}", ""] + lines + [""]
    if result.meta.get("orchard"):
        pf = _orchard_findings(result, summ)
        if pf:
            out += ["### The paper's findings", ""] + pf
    return out


_SVM_TUNING = {True: "exhaustive grid search", False: "successive halving"}


def _window_lines(table, protocol):
    """Markdown: each method against the same method fed window features."""
    if not len(table):
        return []
    lines = [(f"Window features (`{protocol}` protocol): each method against the same method "
              "fed the window features of the same columns, paired over the same folds: the "
              "difference is what the features add. What the automaton adds over them is the "
              "per-frame / over-time pair of the windowed methods in the next table."), "",
             ("| method | accuracy | with window features | accuracy | difference | p (F) | "
              "log-loss → with window features |"), "|---|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        p_f = f"{r['p_F']:.3g}" if np.isfinite(r["p_F"]) else "n/a"
        lines.append(f"| {r['method']} | {mean_std(r['acc_plain_mean'], r['acc_plain_std'])} | "
                     f"{r['windowed']} | "
                     f"{mean_std(r['acc_windows_mean'], r['acc_windows_std'])} | "
                     f"{r['gain_mean']:+.3f} ± {r['gain_std']:.3f} | {p_f} | "
                     f"{mean_std(r['ll_plain'], np.nan)} → {mean_std(r['ll_windows'], np.nan)} |")
    return lines + [""]


def markdown_summary(result):
    """The report's Markdown text.

    Parameters
    ----------
    result : BenchmarkResult

    Returns
    -------
    text : str

    Examples
    --------
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import markdown_summary, run_benchmark
    >>> X, y = make_quantisation_demo(200, random_state=0)
    >>> res = run_benchmark(X, y, methods=["adaboost"], n_repeats=1, verbose=False)
    >>> markdown_summary(res).splitlines()[0]
    '# skautomata benchmark: data'
    """
    summ = result.summary()
    meta = result.meta
    lines = [f"# skautomata benchmark: {meta.get('data', 'data')}", ""]
    lines += [f"{meta.get('n_samples')} rows, {meta.get('n_signals')} signals, "
              f"{meta.get('n_sequences')} sequence(s), classes {', '.join(meta.get('classes', []))}"
              + (f", input levels {', '.join(meta['input_levels'])}" if meta.get("input_levels")
                 else "") + ".",
              (f"Seed {meta.get('random_state')}, {meta.get('n_repeats')} repetitions x 2 folds"
              f"{' (quick mode)' if meta.get('quick') else ''}; n_jobs={meta.get('n_jobs')}"
              f"{', Dask scheduler ' + meta['scheduler'] if meta.get('scheduler') else ''}; "
              f"{meta.get('machine')}, {meta.get('cpu_count')} CPUs, Python {meta.get('python')}, "
              f"scikit-learn {meta.get('sklearn')}."),
              f"Report written {time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC "
              f"(cross-validation finished {meta.get('date_utc')} UTC)"
              + (f"; SVM tuning: {_SVM_TUNING[bool(meta['full'])]}" if "full" in meta else "")
              + ".", ""]
    if (meta.get("n_jobs") or 1) != 1 or meta.get("scheduler"):
        lines += [("Fold times were measured with tasks running concurrently; compare them "
                  "with care."), ""]
    lines += ["## Methods", ""] + [f"- **{m}**: {info.description}"
                                   for m, info in result.methods.items()] + [""]
    left = meta.get("left_out") or {}
    if left.get("methods"):
        lines += [(f"Not run on this data set: {', '.join(left['methods'])} "
                  f"({left.get('why', 'left out')})."), ""]
    lines += ["What each method reads (the same signals for all):", ""] + inputs_table(result)
    temporal = temporal_table(result)
    windows = window_table(result)
    if len(temporal):
        lines += ["", ("Per-frame versions: the same fitted model, every test row its own "
                  "sequence; over-time versions: the automaton's observer over that frame "
                  "classifier's posteriors. Each pair isolates what filtering over the test "
                  "sequence adds.")]
    lines.append("")
    offline = offline_table(result)
    causal = _causal_summary(result, summ)
    for p in dict.fromkeys(summ.index.get_level_values(0)):
        text = PROTOCOL_TEXT.get(p, p)
        if p == "sequence" and meta.get("sequence_protocol_groups"):
            text += f" (here: whole {meta['sequence_protocol_groups']})"
        lines += [f"## Protocol `{p}`", "", text + ".", "",
                  "| method | accuracy | log-loss | ECE | Brier | fit time | predict time |",
                  "|---|---|---|---|---|---|---|"]
        rows = causal.loc[p] if p in causal.index.get_level_values(0) else causal.iloc[:0]
        for m, r in rows.iterrows():
            lines.append(f"| {m} | {mean_std(r['accuracy_mean'], r['accuracy_std'])} | "
                         f"{mean_std(r['log_loss_mean'], r['log_loss_std'])} | "
                         f"{mean_std(r['ece_mean'], r['ece_std'])} | "
                         f"{mean_std(r['brier_mean'], r['brier_std'])} | "
                         f"{duration(r['fit_time_mean'])} | {duration(r['predict_time_mean'])} |")
        lines += ["", ("Accuracy is the correct-classification rate over each test half "
                  "(mean ± std over folds); log-loss, ECE (top-label expected calibration error, "
                  "10 bins, computed per fold; its mean is also the reliability figure's) and "
                  "Brier from each method's test probabilities; n/a: the method gives no "
                  "probabilities."
                  + (" Causal methods only: the offline ones are in the next table."
                     if len(offline) else "")), ""]
        o = offline[offline["protocol"] == p]
        if len(o):
            ref = next((r for r in o["reference"] if r), None)
            lines += [(f"Offline methods (`{p}` protocol): each test row classified from its "
                      "whole test sequence, the rows after it too; not comparable with the "
                      "causal filters above"
                      + (f", so the last column is what looking ahead buys over the causal "
                         f"{ref}, paired over the same folds" if ref else "") + "."), "",
                      ("| method | accuracy | log-loss | ECE | Brier | fit time | predict time "
                       + ("| vs " + ref + " |" if ref else "|")),
                      "|---|---|---|---|---|---|---|" + ("---|" if ref else "")]
            for _, r in o.iterrows():
                row = (f"| {r['method']} | {mean_std(r['accuracy_mean'], r['accuracy_std'])} | "
                       f"{mean_std(r['log_loss_mean'], np.nan)} | "
                       f"{mean_std(r['ece_mean'], np.nan)} | "
                       f"{mean_std(r['brier_mean'], np.nan)} | {duration(r['fit_time_mean'])} | "
                       f"{duration(r['predict_time_mean'])} |")
                if ref:
                    row += (f" {r['gain_mean']:+.3f} ± {r['gain_std']:.3f} |"
                            if np.isfinite(r["gain_mean"]) else " n/a |")
                lines.append(row)
            lines.append("")
        lines += choices_lines(result, p)
        lines += _window_lines(windows[windows["protocol"] == p], p)
        t = temporal[temporal["protocol"] == p]
        if len(t):
            lines += [(f"Per frame against over time (`{p}` protocol): the difference is what "
                      "filtering the test sequence contributes, paired over the same folds."), "",
                      ("| model | per frame | accuracy per frame | over time | accuracy over "
                      "time | difference | per-frame errors removed | log-loss per frame → "
                      "over time |"), "|---|---|---|---|---|---|---|---|"]
            for _, r in t.iterrows():
                removed = (f"{100 * r['errors_removed']:.0f} %"
                           if np.isfinite(r["errors_removed"]) else "n/a")
                lines.append(f"| {r['method']} | {r['per_frame']} | "
                             f"{mean_std(r['acc_frame_mean'], r['acc_frame_std'])} | "
                             f"{r['over_time']} | "
                             f"{mean_std(r['acc_time_mean'], r['acc_time_std'])} | "
                             f"{r['gain_mean']:+.3f} ± {r['gain_std']:.3f} | {removed} | "
                             f"{mean_std(r['ll_frame'], np.nan)} → "
                             f"{mean_std(r['ll_time'], np.nan)} |")
            lines.append("")
    failed = result.folds[result.folds["error"] != ""]
    if len(failed):
        lines += ["## Failed folds", ""]
        for (p, m), g in failed.groupby(["protocol", "method"], sort=False):
            lines.append(f"- {p} / {m}: {len(g)} fold(s) — {g['error'].iloc[0]}")
        lines.append("")
    sig = result.significance()
    if len(sig):  # causal methods only: the offline ones are compared in their own table
        sig = sig[~sig["method"].isin(_offline(result))]
    if len(sig):
        ref = result.reference()
        lines += [f"## Significance: {ref} vs each method (5x2cv paired t-test)", "",
                  ("Dietterich (1998) t with n_repeats degrees of freedom, and Alpaydin's (1999) "
                  f"combined F; mean diff = {ref} minus method accuracy, averaged over "
                  "the ten folds. Dietterich's t uses only the first fold's difference in its "
                  "numerator, so its sign can differ from the mean difference; the F-test uses "
                  "all ten."), "",
                  "| protocol | method | mean diff | t | p (t) | F | p (F) |",
                  "|---|---|---|---|---|---|---|"]
        for _, r in sig.iterrows():
            lines.append(f"| {r['protocol']} | {r['method']} | {r['mean_diff']:+.4f} | "
                         f"{r['t']:.3f} | {r['p_t']:.3g} | {r['F']:.3f} | {r['p_F']:.3g} |")
        lines.append("")
    if result.scaling is not None and len(result.scaling):
        lines += ["## Scaling (Fig. 15)", "",
                  ("Fit on n rows and classify n other rows; features replicated cyclically; "
                  "run serially."), "", "| method | fit slope | predict slope | largest n |",
                  "|---|---|---|---|"]
        slopes = scaling_slopes(result.scaling)
        for _, r in slopes[slopes["fit_slope"].notna()].iterrows():
            lines.append(f"| {r['method']} | {r['fit_slope']:.2f} | {r['predict_slope']:.2f} | "
                         f"{r['largest_n']} |")
        lines += ["", "Slope of log time against log rows (1 = linear), for the methods "
                      "measured at two sizes or more."]
        left_out = result.meta.get("scaling_plan", {})
        if left_out:
            lines += ["The study was planned from the cross-validation's times to fit its "
                      "budget:"] + [f"* {m}: {why}" for m, why in left_out.items()]
        lines.append("")
    lines += ["## Findings, each from a table above", ""] + _findings(result, summ) + [""]
    lines += ["## Figures", "", "![accuracy](accuracy.png)", ""]
    for p in dict.fromkeys(summ.index.get_level_values(0)):
        lines += [f"![confusion {p}](confusion_{p}.png)", ""]
        if _pooled_bins(result, p):
            lines += [f"![reliability {p}](reliability_{p}.png)", ""]
    lines += ["![timings](timings.png)", ""]
    if result.scaling is not None and len(result.scaling):
        lines += ["![scaling](scaling.png)", ""]
    return "\n".join(lines)


def _jsonable(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return None if not np.isfinite(o) else float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def write_report(result, out_dir):
    """Write the report folder.

    Parameters
    ----------
    result : BenchmarkResult
        From :func:`run_benchmark` (with ``scaling`` optionally filled).
    out_dir : str or Path
        Created if missing.

    Returns
    -------
    paths : dict
        Name -> written :class:`~pathlib.Path`: ``summary.md``,
        ``results.csv``, ``results.json``, ``accuracy.png``,
        ``confusion_<protocol>.png``, ``reliability_<protocol>.png`` (when
        some method gave probabilities), ``timings.png`` and, with scaling,
        ``scaling.csv`` and ``scaling.png``.

    Examples
    --------
    >>> import tempfile
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import run_benchmark, write_report
    >>> X, y = make_quantisation_demo(200, random_state=0)
    >>> res = run_benchmark(X, y, methods=["adaboost"], n_repeats=2, protocol="paper",
    ...                     verbose=False)
    >>> paths = write_report(res, tempfile.mkdtemp())
    >>> sorted(paths)  # doctest: +NORMALIZE_WHITESPACE
    ['accuracy.png', 'confusion_paper.png', 'reliability_paper.png', 'results.csv',
     'results.json', 'summary.md', 'timings.png']
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    folds = result.folds.copy()
    folds["confusion"] = [json.dumps(c) for c in folds["confusion"]]
    if "reliability" in folds:
        folds["reliability"] = [json.dumps(_clean(np.asarray(b).tolist()))
                                if isinstance(b, (list, np.ndarray)) else ""
                                for b in folds["reliability"]]
    paths["results.csv"] = out / "results.csv"
    with atomic_write(paths["results.csv"], "w", newline="") as handle:
        folds.to_csv(handle, index=False)
    summ = result.summary().reset_index()
    doc = {**result.to_dict(), "summary": summ.to_dict(orient="records"),
           "significance": result.significance().to_dict(orient="records"),
           "mean_confusion": {p: {m: result.mean_confusion(p, m).tolist()
                                  for m in summ.loc[summ["protocol"] == p, "method"]}
                              for p in summ["protocol"].unique()},
           "confusion_orientation": "rows predicted, columns actual, columns sum to 1",
           "per_frame_vs_over_time": temporal_table(result).to_dict(orient="records"),
           "offline": offline_table(result).to_dict(orient="records"),
           "choices": result.choices().to_dict(orient="records")}
    if result.scaling is not None:
        paths["scaling.csv"] = out / "scaling.csv"
        with atomic_write(paths["scaling.csv"], "w", newline="") as handle:
            result.scaling.to_csv(handle, index=False)
    paths["results.json"] = out / "results.json"
    write_text(paths["results.json"], json.dumps(_clean(doc), indent=1, default=_jsonable))
    if len(summ):
        paths["accuracy.png"] = out / "accuracy.png"
        plot_accuracy(result, paths["accuracy.png"])
        for p in summ["protocol"].unique():
            paths[f"confusion_{p}.png"] = out / f"confusion_{p}.png"
            plot_confusions(result, p, paths[f"confusion_{p}.png"])
            if _pooled_bins(result, p):
                paths[f"reliability_{p}.png"] = out / f"reliability_{p}.png"
                plot_reliability(result, p, paths[f"reliability_{p}.png"])
        paths["timings.png"] = out / "timings.png"
        plot_timings(result, paths["timings.png"])
    if result.scaling is not None and result.scaling["fit_time"].notna().any():
        paths["scaling.png"] = out / "scaling.png"
        plot_scaling(result.scaling, paths["scaling.png"])
    paths["summary.md"] = out / "summary.md"
    write_text(paths["summary.md"], markdown_summary(result) + "\n")
    return paths


def _clean(o):
    """NaN/inf -> None so that the JSON is standard."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (float, np.floating)):
        return float(o) if np.isfinite(o) else None
    if isinstance(o, np.integer):
        return int(o)
    return o
