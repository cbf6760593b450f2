"""Report folder: Markdown summary, PNG figures, JSON and CSV of raw results."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

PROTOCOL_TEXT = {
    "paper": ("paper protocol (Sec. 4.2.2): 5x2-fold CV with stratified *random sampling* of "
              "rows; neighbouring time steps fall on both sides, so scores are optimistic; "
              "sequence models see each test half in time order"),
    "sequence": ("sequence-aware protocol: 5 distinct partitions by GroupKFold(2, "
                 "shuffle=True) over whole sequences (or 10 contiguous blocks when there are "
                 "fewer than 6 sequences); no "
                 "test row has a training neighbour"),
}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _fmt(mean, std, digits=3):
    if not np.isfinite(mean):
        return "n/a"
    return f"{mean:.{digits}f} ± {std:.{digits}f}" if np.isfinite(std) else f"{mean:.{digits}f}"


def _fmt_time(x):
    if not np.isfinite(x):
        return "n/a"
    return f"{x * 1e3:.1f} ms" if x < 1 else f"{x:.2f} s"


def plot_accuracy(result, path):
    """Bar chart of correct-classification rate, mean ± std (Fig. 13)."""
    plt = _plt()
    summ = result.summary().reset_index()
    protocols = list(dict.fromkeys(summ["protocol"]))
    methods = list(dict.fromkeys(summ["method"]))
    fig, ax = plt.subplots(figsize=(max(6, 0.9 * len(methods) + 2), 4))
    width = 0.8 / max(len(protocols), 1)
    for i, p in enumerate(protocols):
        s = summ[summ["protocol"] == p].set_index("method").reindex(methods)
        ax.bar(np.arange(len(methods)) + i * width, s["accuracy_mean"], width,
               yerr=s["accuracy_std"], capsize=3, label=p)
    ax.set_xticks(np.arange(len(methods)) + width * (len(protocols) - 1) / 2)
    ax.set_xticklabels(methods, rotation=30, ha="right")
    lo = np.nanmin(summ["accuracy_mean"] - summ["accuracy_std"].fillna(0))
    ax.set_ylim(max(0.0, lo - 0.05), 1.0)
    ax.set_ylabel("correct classification rate")
    ax.set_title("Correct classification rate, mean ± std over folds")
    ax.legend(title="protocol", loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: Up to this many classes every cell of a confusion matrix gets its value as text;
#: beyond, the cells are only shaded (thousands of labels are unreadable and slow).
ANNOTATE_MAX_CLASSES = 20
#: At most this many class names along each axis of a confusion matrix.
MAX_TICK_LABELS = 20


def _confusion_panel_inches(n_classes):
    """Side of one confusion panel: room for the values, or a shaded matrix that stays legible."""
    if n_classes <= ANNOTATE_MAX_CLASSES:
        return max(2.6, 0.3 * n_classes)
    return min(6.0, 2.6 + 0.015 * n_classes)


def _draw_confusion(ax, cm, labels, title):
    n = cm.shape[0]
    ax.axis("on")
    ax.imshow(cm, cmap="Greys", vmin=0, vmax=1, interpolation="nearest")
    if n <= ANNOTATE_MAX_CLASSES:
        for i in range(n):
            for j in range(n):
                ax.text(j, i, f"{cm[i, j]:.2f}", ha="center", va="center", fontsize=7,
                        color="white" if cm[i, j] > 0.5 else "black")
    ticks = np.arange(0, n, max(1, int(np.ceil(n / MAX_TICK_LABELS))))
    ax.set_xticks(ticks, [labels[k] for k in ticks], fontsize=7, rotation=90 if n > 10 else 0)
    ax.set_yticks(ticks, [labels[k] for k in ticks], fontsize=7)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("actual", fontsize=7)
    ax.set_ylabel("predicted", fontsize=7)


def plot_confusions(result, protocol, path):
    """Mean confusion matrices, rows predicted, columns actual (Fig. 14).

    Up to :data:`ANNOTATE_MAX_CLASSES` classes each cell shows its value;
    with more, cells are only shaded (darker: a larger share), panels grow
    with the class count and at most :data:`MAX_TICK_LABELS` class names
    label each axis.
    """
    plt = _plt()
    methods = [m for m in result.methods
               if ((result.folds["method"] == m) & (result.folds["protocol"] == protocol)
                   & (result.folds["error"] == "")).any()]
    labels = [str(c) for c in result.labels]
    side = _confusion_panel_inches(len(labels))
    ncol = min(len(methods), max(1, int(15 // side))) or 1
    nrow = int(np.ceil(len(methods) / ncol)) or 1
    fig, axes = plt.subplots(nrow, ncol, figsize=(side * ncol, (side + 0.1) * nrow + 0.6),
                             squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, m in zip(axes.ravel(), methods):
        _draw_confusion(ax, result.mean_confusion(protocol, m), labels, m)
    shading = ("each column sums to 1" if len(labels) <= ANNOTATE_MAX_CLASSES else
               "each column sums to 1; darker = larger share")
    fig.suptitle(f"Mean confusion ({protocol} protocol): rows = predicted class, "
                 f"columns = actual class; {shading}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_timings(result, path):
    """Training and classification time per fold (log scale)."""
    plt = _plt()
    summ = result.summary().reset_index()
    p = summ["protocol"].iloc[0]
    s = summ[summ["protocol"] == p]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, col, title in ((axes[0], "fit_time", "training"),
                           (axes[1], "predict_time", "classification")):
        ax.bar(s["method"], s[f"{col}_mean"], yerr=s[f"{col}_std"], capsize=3)
        ax.set_yscale("log")
        ax.set_ylabel("seconds per fold")
        ax.set_title(f"{title} time ({p} protocol, {int(s['n_folds'].max())} folds)")
        ax.tick_params(axis="x", rotation=30)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_scaling(scaling, path):
    """Log-log times versus features and samples (Fig. 15)."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    for r, study, xcol in ((0, "features", "n_features"), (1, "samples", "n_samples")):
        df = scaling[(scaling["study"] == study) & scaling["fit_time"].notna()]
        for c, col, title in ((0, "fit_time", "training"), (1, "predict_time", "classification")):
            ax = axes[r, c]
            for m, g in df.groupby("method", sort=False):
                ax.plot(g[xcol], g[col], marker="o", label=m)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("features" if study == "features" else "training = test rows")
            ax.set_ylabel("seconds")
            ax.set_title(f"{title} time vs {study}")
    handles, labels = axes[1, 0].get_legend_handles_labels()
    if not handles:
        handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 5) or 1, fontsize=8)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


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


def _zone_confusion(result, protocol, method, a, b):
    """Share of actual ``a`` predicted ``b`` plus actual ``b`` predicted ``a``, halved."""
    labels = [str(c) for c in result.labels]
    cm = result.mean_confusion(protocol, method)
    i, j = labels.index(a), labels.index(b)
    return 0.5 * (cm[j, i] + cm[i, j])


def _method_findings(result, p, s, svms):
    """Findings of the paper that do not involve the automaton."""
    out = []
    present = [m for m in svms if m in s.index]
    if present:
        best = s.loc[present, "accuracy_mean"].idxmax()
        verdict = "reproduced" if best in ("svm_poly3", "svm_rbf") else "NOT reproduced"
        out.append(f"- [{p}] polynomial and RBF kernels are the best SVMs: best is {best} "
                   f"({s.loc[best, 'accuracy_mean']:.3f}) — **{verdict}**.")
    if "ghmm" in s.index and len(s) > 1:
        worst = s["accuracy_mean"].idxmin()
        verdict = "reproduced" if worst == "ghmm" else "NOT reproduced"
        out.append(f"- [{p}] the GHMM has the worst accuracy: worst is {worst} "
                   f"({s.loc[worst, 'accuracy_mean']:.3f}; GHMM "
                   f"{_fmt(s.loc['ghmm', 'accuracy_mean'], s.loc['ghmm', 'accuracy_std'])}) — "
                   f"**{verdict}**.")
    if "adaboost" in s.index and len(s) > 1:
        rank = int((s["fit_time_mean"] < s.loc["adaboost", "fit_time_mean"]).sum()) + 1
        out.append(f"- [{p}] AdaBoost trains remarkably fast: rank {rank} of {len(s)} by fit "
                   f"time ({_fmt_time(s.loc['adaboost', 'fit_time_mean'])}) — "
                   f"**{'reproduced' if rank <= 2 else 'NOT reproduced'}** (criterion: top 2).")
    labels = [str(c) for c in result.labels]
    if "1" in labels and "4" in labels and len(labels) == 4:
        conf = {m: _zone_confusion(result, p, m, "1", "4") for m in s.index}
        best = min(conf, key=conf.get)
        text = ", ".join(f"{m} {v:.3f}" for m, v in conf.items())
        verdict = ("reproduced" if best == "ghmm" else "NOT reproduced"
                   if "ghmm" in conf else "not checkable (no GHMM)")
        out.append(f"- [{p}] only the GHMM separates open field (1) from sparse trees (4): "
                   f"mean 1<->4 confusion {text}; least confused {best} — **{verdict}**.")
    return out


def _findings(result, summ, reference="automaton"):
    """Check the paper's qualitative findings on the measured numbers."""
    out = []
    svms = [m for m in result.methods if m.startswith("svm_")]
    for p in dict.fromkeys(summ.index.get_level_values(0)):
        s = summ.loc[p]
        out += _method_findings(result, p, s, svms)
        if reference not in s.index:
            out.append(f"- [{p}] automaton not run: findings about it cannot be checked.")
            continue
        a = s.loc[reference]
        if svms and any(m in s.index for m in svms):
            best = s.loc[[m for m in svms if m in s.index], "accuracy_mean"]
            gap = best.max() - a["accuracy_mean"]
            verdict = ("reproduced" if abs(gap) <= 0.03 else
                       "NOT reproduced: the automaton is clearly better" if gap < 0 else
                       "NOT reproduced")
            out.append(f"- [{p}] automaton accuracy close to the best SVM ({best.idxmax()}): "
                       f"{a['accuracy_mean']:.3f} vs {best.max():.3f} (best SVM minus automaton "
                       f"{gap:+.3f}) — **{verdict}** (criterion: within 0.03).")
            slowest = s["fit_time_mean"].idxmax()
            verdict = "reproduced" if slowest in svms else "NOT reproduced"
            out.append(f"- [{p}] SVM training the slowest: slowest fit is {slowest} "
                       f"({_fmt_time(s.loc[slowest, 'fit_time_mean'])}; automaton "
                       f"{_fmt_time(a['fit_time_mean'])}) — **{verdict}**.")
        if "ghmm" in s.index:
            g = s.loc["ghmm"]
            verdict = ("reproduced" if g["predict_time_mean"] > a["predict_time_mean"]
                       else "NOT reproduced")
            out.append(f"- [{p}] GHMM classification slower than the automaton: "
                       f"{_fmt_time(g['predict_time_mean'])} vs "
                       f"{_fmt_time(a['predict_time_mean'])} per fold — **{verdict}**.")
        if np.isfinite(a["log_loss_mean"]):
            out.append(f"- [{p}] the automaton gives a confidence: log-loss "
                       f"{a['log_loss_mean']:.3f}, expected calibration error "
                       f"{a['ece_mean']:.3f}, Brier {a['brier_mean']:.3f} — **reproduced**.")
    if result.scaling is not None and len(result.scaling):
        sl = scaling_slopes(result.scaling).set_index("method")
        svm_sl = sl.loc[[m for m in sl.index if m.startswith("svm_")], "fit_slope"]
        rest = sl.loc[[m for m in sl.index if not m.startswith("svm_")], "fit_slope"]
        if len(svm_sl) and len(rest):
            verdict = ("reproduced" if np.nanmax(svm_sl) > np.nanmax(rest) else "NOT reproduced")
            out.append(f"- SVM training scaling the worst: steepest SVM log-log slope "
                       f"{np.nanmax(svm_sl):.2f} ({svm_sl.idxmax()}) vs steepest other "
                       f"{np.nanmax(rest):.2f} ({rest.idxmax()}) — **{verdict}**.")
    return out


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
              f"Seed {meta.get('random_state')}, {meta.get('n_repeats')} repetitions x 2 folds"
              f"{' (quick mode)' if meta.get('quick') else ''}; n_jobs={meta.get('n_jobs')}"
              f"{', Dask scheduler ' + meta['scheduler'] if meta.get('scheduler') else ''}; "
              f"{meta.get('machine')}, {meta.get('cpu_count')} CPUs, Python {meta.get('python')}, "
              f"scikit-learn {meta.get('sklearn')}, {meta.get('date_utc')} UTC.", ""]
    if (meta.get("n_jobs") or 1) != 1 or meta.get("scheduler"):
        lines += ["Fold times were measured with tasks running concurrently; compare them "
                  "with care.", ""]
    lines += ["## Methods", ""] + [f"- **{m}**: {d}" for m, d in result.methods.items()] + [""]
    for p in dict.fromkeys(summ.index.get_level_values(0)):
        text = PROTOCOL_TEXT.get(p, p)
        if p == "sequence" and meta.get("sequence_protocol_groups"):
            text += f" (here: whole {meta['sequence_protocol_groups']})"
        lines += [f"## Protocol `{p}`", "", text + ".", "",
                  "| method | accuracy | log-loss | ECE | Brier | fit time | predict time |",
                  "|---|---|---|---|---|---|---|"]
        for m, r in summ.loc[p].iterrows():
            lines.append(f"| {m} | {_fmt(r['accuracy_mean'], r['accuracy_std'])} | "
                         f"{_fmt(r['log_loss_mean'], r['log_loss_std'])} | "
                         f"{_fmt(r['ece_mean'], r['ece_std'])} | "
                         f"{_fmt(r['brier_mean'], r['brier_std'])} | "
                         f"{_fmt_time(r['fit_time_mean'])} | {_fmt_time(r['predict_time_mean'])} |")
        lines += ["", "Accuracy is the correct-classification rate over each test half "
                  "(mean ± std over folds); n/a: the method gives no probabilities.", ""]
    failed = result.folds[result.folds["error"] != ""]
    if len(failed):
        lines += ["## Failed folds", ""]
        for (p, m), g in failed.groupby(["protocol", "method"], sort=False):
            lines.append(f"- {p} / {m}: {len(g)} fold(s) — {g['error'].iloc[0]}")
        lines.append("")
    sig = result.significance()
    if len(sig):
        lines += ["## Significance: automaton vs each method (5x2cv paired t-test)", "",
                  "Dietterich (1998) t with n_repeats degrees of freedom, and Alpaydin's (1999) "
                  "combined F; mean diff = automaton minus method accuracy, averaged over "
                  "the ten folds. Dietterich's t uses only the first fold's difference in its "
                  "numerator, so its sign can differ from the mean difference; the F-test uses "
                  "all ten.", "",
                  "| protocol | method | mean diff | t | p (t) | F | p (F) |",
                  "|---|---|---|---|---|---|---|"]
        for _, r in sig.iterrows():
            lines.append(f"| {r['protocol']} | {r['method']} | {r['mean_diff']:+.4f} | "
                         f"{r['t']:.3f} | {r['p_t']:.3g} | {r['F']:.3f} | {r['p_F']:.3g} |")
        lines.append("")
    if result.scaling is not None and len(result.scaling):
        lines += ["## Scaling (Fig. 15)", "",
                  "Fit on n rows and classify n other rows; features replicated cyclically; "
                  "run serially.", "", "| method | fit slope | predict slope | largest n |",
                  "|---|---|---|---|"]
        for _, r in scaling_slopes(result.scaling).iterrows():
            lines.append(f"| {r['method']} | {r['fit_slope']:.2f} | {r['predict_slope']:.2f} | "
                         f"{r['largest_n']} |")
        lines += ["", "Slope of log time against log rows (1 = linear).", ""]
    lines += ["## The paper's findings, checked", ""] + _findings(result, summ) + [""]
    lines += ["## Figures", "", "![accuracy](accuracy.png)", ""]
    for p in dict.fromkeys(summ.index.get_level_values(0)):
        lines += [f"![confusion {p}](confusion_{p}.png)", ""]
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
        ``confusion_<protocol>.png``, ``timings.png`` and, with scaling,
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
    >>> sorted(paths)
    ['accuracy.png', 'confusion_paper.png', 'results.csv', 'results.json', 'summary.md', 'timings.png']
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    folds = result.folds.copy()
    folds["confusion"] = [json.dumps(c) for c in folds["confusion"]]
    paths["results.csv"] = out / "results.csv"
    folds.to_csv(paths["results.csv"], index=False)
    summ = result.summary().reset_index()
    doc = {"meta": result.meta, "labels": [str(c) for c in result.labels],
           "methods": result.methods, "summary": summ.to_dict(orient="records"),
           "significance": result.significance().to_dict(orient="records"),
           "mean_confusion": {p: {m: result.mean_confusion(p, m).tolist()
                                  for m in summ.loc[summ["protocol"] == p, "method"]}
                              for p in summ["protocol"].unique()},
           "confusion_orientation": "rows predicted, columns actual, columns sum to 1",
           "folds": result.folds.to_dict(orient="records")}
    if result.scaling is not None:
        paths["scaling.csv"] = out / "scaling.csv"
        result.scaling.to_csv(paths["scaling.csv"], index=False)
        doc["scaling"] = result.scaling.to_dict(orient="records")
    paths["results.json"] = out / "results.json"
    paths["results.json"].write_text(json.dumps(_clean(doc), indent=1, default=_jsonable))
    if len(summ):
        paths["accuracy.png"] = out / "accuracy.png"
        plot_accuracy(result, paths["accuracy.png"])
        for p in summ["protocol"].unique():
            paths[f"confusion_{p}.png"] = out / f"confusion_{p}.png"
            plot_confusions(result, p, paths[f"confusion_{p}.png"])
        paths["timings.png"] = out / "timings.png"
        plot_timings(result, paths["timings.png"])
    if result.scaling is not None and result.scaling["fit_time"].notna().any():
        paths["scaling.png"] = out / "scaling.png"
        plot_scaling(result.scaling, paths["scaling.png"])
    paths["summary.md"] = out / "summary.md"
    paths["summary.md"].write_text(markdown_summary(result) + "\n")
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
