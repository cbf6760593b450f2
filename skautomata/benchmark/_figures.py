"""The report's PNG figures (Fig. 13-15 of the paper, and reliability diagrams)."""

from __future__ import annotations

import numpy as np

from .._files import save_figure
from ..metrics import pooled_reliability
from ..plotting import ReliabilityDisplay


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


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
    save_figure(fig, path, dpi=110)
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
    save_figure(fig, path, dpi=110)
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
    save_figure(fig, path, dpi=110)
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
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def _mean_fold_ece(result, protocol):
    """Method -> the mean over the successful folds of ``protocol`` of each fold's ECE.

    The one ECE the report names: the table's mean, also in the reliability legend.
    """
    summary = result.summary()
    if protocol not in summary.index.get_level_values(0):
        return {}
    return summary.loc[protocol, "ece_mean"].to_dict()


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

    Left: methods that classify each frame on its own; then methods that
    filter over the test sequence (``MethodInfo.over_time``); right, when
    there are any, the offline methods (``MethodInfo.offline``). Drawn by
    :class:`skautomata.plotting.ReliabilityDisplay` from the per-fold bin sums
    kept by the runner (:func:`~skautomata.metrics.reliability_bins`), so
    the pooled bins are exact without storing the probabilities. The legend's
    ECE is the report table's: each fold's top-label ECE, averaged over the
    folds (not the ECE of the pooled bins, which weights the folds by rows).

    Parameters
    ----------
    result : BenchmarkResult
        With the ``reliability`` column of :attr:`BenchmarkResult.folds`.
    protocol : str
        Which protocol's folds to pool.
    path : str or Path
        The PNG written.
    """
    plt = _plt()
    pooled = _pooled_bins(result, protocol)
    fold_ece = _mean_fold_ece(result, protocol)
    info = {m: result.methods[m] for m in pooled}
    groups = (("per frame", [m for m in pooled if not info[m].over_time and not info[m].offline]),
              ("over time (filtering the test sequence)",
               [m for m in pooled if info[m].over_time and not info[m].offline]),
              ("offline (the whole test sequence)", [m for m in pooled if info[m].offline]))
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
                               [fold_ece.get(m, np.nan) for m in names]).plot(ax=ax,
                                                                             count_ax=cax)
            # the legend under the panels, where it hides no point
            handles, labels = ax.get_legend_handles_labels()
            ax.get_legend().remove()
            cax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.42),
                       ncol=2, fontsize=7, frameon=False)
        ax.set_title(f"{title}", fontsize=10)
    fig.suptitle(f"Reliability ({protocol} protocol): test rows of all folds pooled; below "
                 f"the diagonal = over-confident; bins of fewer than {RELIABILITY_MIN_ROWS} rows "
                 "not drawn\nECE: top-label, 10 bins, per fold and averaged over the folds, as "
                 "in the report's table", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
