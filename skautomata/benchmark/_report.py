"""Report folder: Markdown summary, PNG figures, JSON and CSV of raw results."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ._methods import OVER_TIME_SUFFIX, PER_FRAME_SUFFIX, temporal_pairs
from ._metrics import paired_ttest_5x2cv, pooled_reliability

#: The methods of the paper's comparison (Sec. 4.2.2); the paper's findings are
#: checked among these only, the added variants are reported beside them.
PAPER_METHODS = ("automaton", "automaton_topology", "svm_linear", "svm_poly3", "svm_rbf",
                 "svm_sigmoid", "adaboost", "ghmm")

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
    """Training and classification time per fold (log scale), one horizontal bar per method."""
    plt = _plt()
    summ = result.summary().reset_index()
    p = summ["protocol"].iloc[0]
    s = summ[summ["protocol"] == p]
    names = list(s["method"])
    pos = np.arange(len(names))
    fig, axes = plt.subplots(1, 2, figsize=(11, max(3.0, 0.32 * len(names) + 1.4)),
                             sharey=True)
    for ax, col, title in ((axes[0], "fit_time", "training"),
                           (axes[1], "predict_time", "classification")):
        ax.barh(pos, s[f"{col}_mean"], xerr=s[f"{col}_std"].fillna(0), capsize=3)
        ax.set_xscale("log")
        from matplotlib.ticker import NullFormatter

        ax.xaxis.set_minor_formatter(NullFormatter())  # decades only: no crowded labels
        ax.set_xlabel("seconds per fold")
        ax.set_title(f"{title} time ({p} protocol, {int(s['n_folds'].max())} folds)",
                     fontsize=10)
        ax.grid(axis="x", which="major", alpha=0.3)
    axes[0].set_yticks(pos, names, fontsize=8)
    axes[0].invert_yaxis()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plain_ticks(axis, ticks):
    """Ticks at the measured values, labelled as plain integers (5, 10, 15; 1000, ...)."""
    from matplotlib.ticker import NullFormatter, NullLocator

    axis.set_minor_locator(NullLocator())
    axis.set_minor_formatter(NullFormatter())
    axis.set_ticks(ticks, [f"{int(t)}" for t in ticks])


def plot_scaling(scaling, path):
    """Log-log times versus features and samples (Fig. 15)."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    for r, study, xcol in ((0, "features", "n_features"), (1, "samples", "n_samples")):
        df = scaling[(scaling["study"] == study) & scaling["fit_time"].notna()]
        for c, col, title in ((0, "fit_time", "training"), (1, "predict_time", "classification")):
            ax = axes[r, c]
            for k, (m, g) in enumerate(df.groupby("method", sort=False)):
                # ten colours, then the next line style: no two methods look alike
                ax.plot(g[xcol], g[col], marker="os^D"[k // 10 % 4],
                        linestyle=("-", "--", ":", "-.")[k // 10 % 4], label=m)
            ax.set_xscale("log")
            ax.set_yscale("log")
            if len(df):
                _plain_ticks(ax.xaxis, sorted(df[xcol].unique()))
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


def _filters_over_time(name):
    """Whether a built-in method's prediction uses the test sequence (True) or one frame."""
    return (name in ("automaton", "automaton_topology", "ghmm")
            or name.endswith(OVER_TIME_SUFFIX))


def _pooled_bins(result, protocol):
    """Method -> reliability bins summed over the successful folds of ``protocol``."""
    out = {}
    if "reliability" not in result.folds:
        return out
    sel = result.folds[(result.folds["protocol"] == protocol) & (result.folds["error"] == "")]
    for m in result.methods:
        bins = [np.asarray(b, dtype=float) for b in sel.loc[sel["method"] == m, "reliability"]
                if isinstance(b, (list, np.ndarray))]
        if bins:
            out[m] = np.sum(bins, axis=0)
    return out


#: Reliability bins with fewer pooled rows are counted (ECE, count panel) but not drawn.
RELIABILITY_MIN_ROWS = 10


def plot_reliability(result, protocol, path):
    """Reliability diagrams of every method with probabilities, test rows of all folds pooled.

    Left: methods that classify each frame on its own (frame classifiers and
    the ``*_per_frame`` versions); right: methods that filter over the test
    sequence. Drawn by :class:`skautomata.plotting.ReliabilityDisplay` from
    the per-fold bin sums kept by the runner (:func:`reliability_bins`), so
    the pooled bins are exact without storing the probabilities.

    Parameters
    ----------
    result : BenchmarkResult
        With the ``reliability`` column of :attr:`BenchmarkResult.folds`.
    protocol : str
        Which protocol's folds to pool.
    path : str or Path
        The PNG written.
    """
    from skautomata.plotting import ReliabilityDisplay

    plt = _plt()
    pooled = _pooled_bins(result, protocol)
    groups = (("per frame", [m for m in pooled if not _filters_over_time(m)]),
              ("over time (filtering the test sequence)",
               [m for m in pooled if _filters_over_time(m)]))
    groups = [(t, ms) for t, ms in groups if ms] or [("no probabilities", [])]
    n_legend = max(len(ms) for _, ms in groups)
    fig, axes = plt.subplots(2, len(groups),
                             figsize=(5.6 * len(groups), 6.6 + 0.22 * ((n_legend + 1) // 2)),
                             sharex=True, squeeze=False, gridspec_kw={"height_ratios": [3, 1]})
    for k, (title, names) in enumerate(groups):
        ax, cax = axes[0, k], axes[1, k]
        if names:
            stats = [pooled_reliability(pooled[m]) for m in names]
            acc, conf = [], []
            for a, c, n, _ in stats:  # a bin of a handful of rows is noise: not drawn
                few = n < RELIABILITY_MIN_ROWS
                acc.append(np.where(few, np.nan, a))
                conf.append(np.where(few, np.nan, c))
            n_bins = pooled[names[0]].shape[1]
            ReliabilityDisplay(acc, conf, [st[2] for st in stats],
                               np.linspace(0.0, 1.0, n_bins + 1), names,
                               [st[3] for st in stats]).plot(ax=ax, count_ax=cax)
            # the legend under the panels, where it hides no point
            handles, labels = ax.get_legend_handles_labels()
            ax.get_legend().remove()
            cax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.42),
                       ncol=2, fontsize=7, frameon=False)
        ax.set_title(f"{title}", fontsize=10)
    fig.suptitle(f"Reliability ({protocol} protocol): test rows of all folds pooled; below "
                 f"the diagonal = over-confident; bins of fewer than {RELIABILITY_MIN_ROWS} rows "
                 "not drawn (ECE counts them)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def temporal_table(result):
    """What filtering over time adds: each model per frame against over time.

    Pairs come from :func:`temporal_pairs`: a sequence model against its
    ``*_per_frame`` version (every test row its own sequence), a frame
    classifier against its ``*_over_time`` version (the automaton's observer
    over its posteriors). Both members of a pair are scored on the same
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
    pairs = temporal_pairs(result.methods)
    for protocol, df in ok.groupby("protocol", sort=False):
        acc = df.pivot_table(index=["repeat", "fold"], columns="method", values="accuracy")
        ll = df.groupby("method")["log_loss"].mean()
        for base, pf, ot in pairs:
            if pf not in acc or ot not in acc:
                continue
            both = acc[[pf, ot]].dropna()
            if not len(both):
                continue
            gain = both[ot] - both[pf]
            n_rep = both.index.get_level_values(0).nunique()
            p_f = np.nan
            if len(both) == 2 * n_rep and n_rep >= 1:
                p_f = paired_ttest_5x2cv(both[ot].to_numpy().reshape(n_rep, 2),
                                         both[pf].to_numpy().reshape(n_rep, 2))["p_F"]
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


def _motion_text(name, has_input):
    if not has_input:
        return "—"
    if name == "automaton_topology":
        return "drives the transitions"
    base = _base_name(name)
    if base.startswith("svm_") or base in ("adaboost", "hgb"):
        return "feature column"
    return "not read"


def _base_name(name):
    for suffix in (OVER_TIME_SUFFIX, PER_FRAME_SUFFIX):
        if name.endswith(suffix):
            return name[:-len(suffix)]
    return name


def _missing_text(name, methods):
    base = _base_name(name)
    if "missing indicator" in methods.get(base, methods.get(name, "")):
        return "median + missing indicator"
    if base.startswith("automaton"):
        return "own level"
    if base == "hgb":
        return "native"
    return "as the estimator does"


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
    has_nan = any("missing indicator" in d for d in result.methods.values())
    lines = ["| method | missing values (NaN) | motion input | test rows classified |",
             "|---|---|---|---|"]
    for m in result.methods:
        ctx = ("over the test sequence (causal filter)" if _filters_over_time(m)
               else "each row on its own")
        nan = _missing_text(m, result.methods) if has_nan else "—"
        lines.append(f"| {m} | {nan} | {_motion_text(m, has_input)} | {ctx} |")
    return lines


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


def _temporal_findings(result, temporal):
    """Claims read off the per-frame / over-time table."""
    out = []
    summ = result.summary()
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
        s = summ.loc[p]
        frame = [m for m in s.index if not _filters_over_time(m)]
        timed = [m for m in s.index if _filters_over_time(m)]
        if "automaton_per_frame" in frame and len(frame) > 1:
            acc = s.loc[frame, "accuracy_mean"].sort_values(ascending=False)
            rank = list(acc.index).index("automaton_per_frame") + 1
            out.append(f"- [{p}] compared frame by frame (no method sees the test sequence), "
                       f"the automaton (automaton_per_frame {acc['automaton_per_frame']:.3f}) "
                       f"ranks {rank} of {len(acc)}; best {acc.index[0]} {acc.iloc[0]:.3f}.")
        if "automaton" in timed and len(timed) > 1:
            acc = s.loc[timed, "accuracy_mean"].sort_values(ascending=False)
            rank = list(acc.index).index("automaton") + 1
            out.append(f"- [{p}] compared over time (every method filters the test sequence), "
                       f"the automaton ({acc['automaton']:.3f}) ranks {rank} of {len(acc)}; "
                       f"best {acc.index[0]} {acc.iloc[0]:.3f}.")
        svms = [m for m in s.index if m.startswith("svm_") and not m.endswith(OVER_TIME_SUFFIX)]
        if {"automaton", "automaton_per_frame"} <= set(s.index) and svms:
            best = s.loc[svms, "accuracy_mean"].idxmax()
            a, pf, b = (s.loc["automaton", "accuracy_mean"],
                        s.loc["automaton_per_frame", "accuracy_mean"],
                        s.loc[best, "accuracy_mean"])
            out.append(f"- [{p}] the automaton's lead over the best SVM ({best}), {a - b:+.3f}, "
                       f"splits into {pf - b:+.3f} frame by frame (quantisation + counting "
                       f"against the SVM) and {a - pf:+.3f} from filtering over time.")
    return out


def _calibration_findings(result, summ, temporal):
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
        text = (f"- [{p}] calibration: lowest log-loss {ll.index[0]} {ll.iloc[0]:.3f}, highest "
                f"{ll.index[-1]} {ll.iloc[-1]:.3f}; lowest ECE {ece.index[0]} "
                f"{ece.iloc[0]:.3f}, highest {ece.index[-1]} {ece.iloc[-1]:.3f}")
        if "automaton" in s.index:
            rank = list(ll.index).index("automaton") + 1
            text += (f"; the automaton ranks {rank} of {len(ll)} by log-loss "
                     f"({s.loc['automaton', 'log_loss_mean']:.3f}, ECE "
                     f"{s.loc['automaton', 'ece_mean']:.3f})")
        out.append(text + (f"; no probabilities: {', '.join(missing)}" if missing else "") + ".")
        svms = [m for m in s.index if m.startswith("svm_") and not m.endswith(OVER_TIME_SUFFIX)]
        if svms:
            out.append(f"- [{p}] the SVMs, sigmoid-calibrated inside the training fold: "
                       f"log-loss {s.loc[svms, 'log_loss_mean'].min():.3f} to "
                       f"{s.loc[svms, 'log_loss_mean'].max():.3f}, ECE "
                       f"{s.loc[svms, 'ece_mean'].min():.3f} to "
                       f"{s.loc[svms, 'ece_mean'].max():.3f}.")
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


def _method_findings(result, p, s, svms):
    """Findings of the paper that do not involve the automaton (its methods only)."""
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


def _paper_findings(result, summ, reference="automaton"):
    """The paper's qualitative findings, checked among the paper's methods."""
    out = []
    svms = [m for m in result.methods if m.startswith("svm_") and m in PAPER_METHODS]
    for p in dict.fromkeys(summ.index.get_level_values(0)):
        s = summ.loc[p]
        s = s.loc[[m for m in s.index if m in PAPER_METHODS]]
        if not len(s):
            continue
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
                       f"{gap:+.3f}) — **{verdict}** (criterion: within 0.03; a sequence model "
                       "against frame classifiers: see the per-frame table for the split).")
            slowest = s["fit_time_mean"].idxmax()
            verdict = "reproduced" if slowest in svms else "NOT reproduced"
            out.append(f"- [{p}] SVM training the slowest: slowest fit is {slowest} "
                       f"({_fmt_time(s.loc[slowest, 'fit_time_mean'])}; automaton "
                       f"{_fmt_time(a['fit_time_mean'])}; SVM times include tuning and "
                       "calibration) — **" + verdict + "**.")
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
                       f"{a['ece_mean']:.3f}, Brier {a['brier_mean']:.3f} — **reproduced** "
                       "(how it compares: see the calibration findings).")
    if result.scaling is not None and len(result.scaling):
        sl = scaling_slopes(result.scaling).set_index("method")
        sl = sl.loc[[m for m in sl.index if m in PAPER_METHODS]]
        svm_sl = sl.loc[[m for m in sl.index if m.startswith("svm_")], "fit_slope"]
        rest = sl.loc[[m for m in sl.index if not m.startswith("svm_")], "fit_slope"]
        if len(svm_sl) and len(rest) and svm_sl.notna().any() and rest.notna().any():
            verdict = ("reproduced" if np.nanmax(svm_sl) > np.nanmax(rest) else "NOT reproduced")
            out.append(f"- SVM training scaling the worst: steepest SVM log-log slope "
                       f"{np.nanmax(svm_sl):.2f} ({svm_sl.idxmax()}) vs steepest other "
                       f"{np.nanmax(rest):.2f} ({rest.idxmax()}) — **{verdict}**.")
    return out


def _quick_caveat(meta):
    if not meta.get("quick"):
        return []
    return [f"> **Quick mode**: every claim below rests on about {meta.get('n_samples')} rows "
            "(a decimated table), small SVM grids and short boosting; differences of a few "
            "points are within the noise. Decimation keeps every k-th row, so consecutive "
            "rows are k steps apart and filtering over time has less to work with than on "
            "the whole table. Run without `--quick` before drawing conclusions.",
            ""]


def _findings(result, summ, reference="automaton"):
    """Every claim of the findings section, each read off a table of the same run.

    Three groups: what temporal filtering contributes (the per-frame /
    over-time table), calibration (the log-loss and ECE columns) and the
    paper's findings (among the paper's methods).

    Returns
    -------
    lines : list of str
        Markdown, with a caveat first in quick mode.
    """
    temporal = temporal_table(result)
    out = _quick_caveat(result.meta)
    tf = _temporal_findings(result, temporal)
    if tf:
        out += ["### Per frame against over time", ""] + tf + [""]
    cf = _calibration_findings(result, summ, temporal)
    if cf:
        out += ["### Calibration", ""] + cf + [""]
    pf = _paper_findings(result, summ, reference)
    if pf:
        out += ["### The paper's findings", ""] + pf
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
              f"scikit-learn {meta.get('sklearn')}.",
              f"Report written {time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC "
              f"(cross-validation finished {meta.get('date_utc')} UTC)"
              + (f"; SVM tuning: {'exhaustive grid search' if meta.get('full') else 'successive halving'}"
                 if "full" in meta else "") + ".", ""]
    if (meta.get("n_jobs") or 1) != 1 or meta.get("scheduler"):
        lines += ["Fold times were measured with tasks running concurrently; compare them "
                  "with care.", ""]
    lines += ["## Methods", ""] + [f"- **{m}**: {d}" for m, d in result.methods.items()] + [""]
    left = meta.get("left_out") or {}
    if left.get("methods"):
        lines += [f"Not run on this data set: {', '.join(left['methods'])} "
                  f"({left.get('why', 'left out')}).", ""]
    lines += ["What each method reads (the same signals for all):", ""] + inputs_table(result)
    lines += ["", "`*_per_frame`: the same fitted model, every test row its own sequence; "
              "`*_over_time`: the automaton's observer over that frame classifier's "
              "posteriors. Each pair isolates what filtering over the test sequence adds.", ""]
    temporal = temporal_table(result)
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
                  "(mean ± std over folds); log-loss, ECE (top-label, 10 bins) and Brier from "
                  "each method's test probabilities; n/a: the method gives no probabilities.",
                  ""]
        t = temporal[temporal["protocol"] == p]
        if len(t):
            lines += [f"Per frame against over time (`{p}` protocol): the difference is what "
                      "filtering the test sequence contributes, paired over the same folds.", "",
                      "| model | per frame | accuracy per frame | over time | accuracy over "
                      "time | difference | per-frame errors removed | log-loss per frame → "
                      "over time |", "|---|---|---|---|---|---|---|---|"]
            for _, r in t.iterrows():
                removed = (f"{100 * r['errors_removed']:.0f} %"
                           if np.isfinite(r["errors_removed"]) else "n/a")
                lines.append(f"| {r['method']} | {r['per_frame']} | "
                             f"{_fmt(r['acc_frame_mean'], r['acc_frame_std'])} | "
                             f"{r['over_time']} | {_fmt(r['acc_time_mean'], r['acc_time_std'])} | "
                             f"{r['gain_mean']:+.3f} ± {r['gain_std']:.3f} | {removed} | "
                             f"{_fmt(r['ll_frame'], np.nan)} → {_fmt(r['ll_time'], np.nan)} |")
            lines.append("")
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
    >>> sorted(paths)
    ['accuracy.png', 'confusion_paper.png', 'reliability_paper.png', 'results.csv', 'results.json', 'summary.md', 'timings.png']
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
    folds.to_csv(paths["results.csv"], index=False)
    summ = result.summary().reset_index()
    doc = {"meta": result.meta, "labels": [str(c) for c in result.labels],
           "methods": result.methods, "summary": summ.to_dict(orient="records"),
           "significance": result.significance().to_dict(orient="records"),
           "mean_confusion": {p: {m: result.mean_confusion(p, m).tolist()
                                  for m in summ.loc[summ["protocol"] == p, "method"]}
                              for p in summ["protocol"].unique()},
           "confusion_orientation": "rows predicted, columns actual, columns sum to 1",
           "per_frame_vs_over_time": temporal_table(result).to_dict(orient="records"),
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
            if _pooled_bins(result, p):
                paths[f"reliability_{p}.png"] = out / f"reliability_{p}.png"
                plot_reliability(result, p, paths[f"reliability_{p}.png"])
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
