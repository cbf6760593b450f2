"""The paper's study of the orchard: its findings, checked on a benchmark's tables.

The paper (Sec. 4.2) compares the automaton with four SVM kernels, AdaBoost
and a GHMM on the orchard's zones, and draws qualitative conclusions (which
kernel is best, which method is slowest, which one separates open field from
sparse trees, ...). :func:`paper_findings` checks each of them on the tables
of one run and says whether it is reproduced. It reads plain tables only, so
it does not depend on the harness that produced them.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .._format import duration, mean_std

#: The methods of the paper's comparison (Sec. 4.2.2); its findings are checked
#: among these only, other methods are reported beside them.
PAPER_METHODS = ("automaton", "automaton_topology", "svm_linear", "svm_poly3", "svm_rbf",
                 "svm_sigmoid", "adaboost", "ghmm")
#: The paper's SVM kernels.
PAPER_SVMS = ("svm_linear", "svm_poly3", "svm_rbf", "svm_sigmoid")
#: The automaton compared frame by frame (every test row its own sequence).
PER_FRAME_AUTOMATON = "automaton_per_frame"
#: Within this accuracy of the best SVM, the automaton counts as "close to it".
CLOSE_TO_BEST_SVM = 0.03


def _verdict(ok):
    return "reproduced" if ok else "NOT reproduced"


def _automaton_in_context(p, s, over_time):
    """Where the automaton ranks frame by frame and over time, and its lead over the SVMs."""
    out = []
    frame = [m for m in s.index if not over_time.get(m, False)]
    timed = [m for m in s.index if over_time.get(m, False)]
    if PER_FRAME_AUTOMATON in frame and len(frame) > 1:
        acc = s.loc[frame, "accuracy_mean"].sort_values(ascending=False)
        rank = list(acc.index).index(PER_FRAME_AUTOMATON) + 1
        out.append(f"- [{p}] compared frame by frame (no method sees the test sequence), "
                   f"the automaton ({PER_FRAME_AUTOMATON} {acc[PER_FRAME_AUTOMATON]:.3f}) "
                   f"ranks {rank} of {len(acc)}; best {acc.index[0]} {acc.iloc[0]:.3f}.")
    if "automaton" in timed and len(timed) > 1:
        acc = s.loc[timed, "accuracy_mean"].sort_values(ascending=False)
        rank = list(acc.index).index("automaton") + 1
        out.append(f"- [{p}] compared over time (every method filters the test sequence), "
                   f"the automaton ({acc['automaton']:.3f}) ranks {rank} of {len(acc)}; "
                   f"best {acc.index[0]} {acc.iloc[0]:.3f}.")
    svms = [m for m in PAPER_SVMS if m in s.index]
    if {"automaton", PER_FRAME_AUTOMATON} <= set(s.index) and svms:
        best = s.loc[svms, "accuracy_mean"].idxmax()
        a, pf, b = (s.loc["automaton", "accuracy_mean"],
                    s.loc[PER_FRAME_AUTOMATON, "accuracy_mean"], s.loc[best, "accuracy_mean"])
        out.append(f"- [{p}] the automaton's lead over the best SVM ({best}), {a - b:+.3f}, "
                   f"splits into {pf - b:+.3f} frame by frame (quantisation + counting "
                   f"against the SVM) and {a - pf:+.3f} from filtering over time.")
    return out


def _calibration(p, s):
    """The automaton's and the SVMs' probabilities among the methods that give them."""
    out = []
    s = s[np.isfinite(s["log_loss_mean"])]
    if "automaton" in s.index:
        ll = s["log_loss_mean"].sort_values()
        rank = list(ll.index).index("automaton") + 1
        out.append(f"- [{p}] the automaton ranks {rank} of {len(ll)} by log-loss "
                   f"({s.loc['automaton', 'log_loss_mean']:.3f}, ECE "
                   f"{s.loc['automaton', 'ece_mean']:.3f}).")
    svms = [m for m in PAPER_SVMS if m in s.index]
    if svms:
        out.append(f"- [{p}] the SVMs, sigmoid-calibrated inside the training fold: "
                   f"log-loss {s.loc[svms, 'log_loss_mean'].min():.3f} to "
                   f"{s.loc[svms, 'log_loss_mean'].max():.3f}, ECE "
                   f"{s.loc[svms, 'ece_mean'].min():.3f} to "
                   f"{s.loc[svms, 'ece_mean'].max():.3f}.")
    return out


def _zone_confusion(cm, labels, a, b):
    """Share of actual ``a`` predicted ``b`` plus actual ``b`` predicted ``a``, halved."""
    i, j = labels.index(a), labels.index(b)
    return 0.5 * (cm[j, i] + cm[i, j])


def _baselines(p, s, confusions, labels):
    """The paper's findings that do not involve the automaton."""
    out = []
    svms = [m for m in PAPER_SVMS if m in s.index]
    if svms:
        best = s.loc[svms, "accuracy_mean"].idxmax()
        out.append(f"- [{p}] polynomial and RBF kernels are the best SVMs: best is {best} "
                   f"({s.loc[best, 'accuracy_mean']:.3f}) — "
                   f"**{_verdict(best in ('svm_poly3', 'svm_rbf'))}**.")
    if "ghmm" in s.index and len(s) > 1:
        worst = s["accuracy_mean"].idxmin()
        out.append(f"- [{p}] the GHMM has the worst accuracy: worst is {worst} "
                   f"({s.loc[worst, 'accuracy_mean']:.3f}; GHMM "
                   f"{mean_std(s.loc['ghmm', 'accuracy_mean'], s.loc['ghmm', 'accuracy_std'])}) — "
                   f"**{_verdict(worst == 'ghmm')}**.")
    if "adaboost" in s.index and len(s) > 1:
        rank = int((s["fit_time_mean"] < s.loc["adaboost", "fit_time_mean"]).sum()) + 1
        out.append(f"- [{p}] AdaBoost trains remarkably fast: rank {rank} of {len(s)} by fit "
                   f"time ({duration(s.loc['adaboost', 'fit_time_mean'])}) — "
                   f"**{_verdict(rank <= 2)}** (criterion: top 2).")
    if "1" in labels and "4" in labels and len(labels) == 4:
        conf = {m: _zone_confusion(confusions[m], labels, "1", "4") for m in s.index
                if m in confusions}
        best = min(conf, key=conf.get)
        text = ", ".join(f"{m} {v:.3f}" for m, v in conf.items())
        verdict = _verdict(best == "ghmm") if "ghmm" in conf else "not checkable (no GHMM)"
        out.append(f"- [{p}] only the GHMM separates open field (1) from sparse trees (4): "
                   f"mean 1<->4 confusion {text}; least confused {best} — **{verdict}**.")
    return out


def _automaton_claims(p, s):
    """The paper's findings about the automaton against the baselines."""
    if "automaton" not in s.index:
        return [f"- [{p}] automaton not run: findings about it cannot be checked."]
    out = []
    a = s.loc["automaton"]
    svms = [m for m in PAPER_SVMS if m in s.index]
    if svms:
        best = s.loc[svms, "accuracy_mean"]
        gap = best.max() - a["accuracy_mean"]
        verdict = ("reproduced" if abs(gap) <= CLOSE_TO_BEST_SVM else
                   "NOT reproduced: the automaton is clearly better" if gap < 0 else
                   "NOT reproduced")
        out.append(f"- [{p}] automaton accuracy close to the best SVM ({best.idxmax()}): "
                   f"{a['accuracy_mean']:.3f} vs {best.max():.3f} (best SVM minus automaton "
                   f"{gap:+.3f}) — **{verdict}** (criterion: within {CLOSE_TO_BEST_SVM}; a "
                   "sequence model against frame classifiers: see the per-frame table for the "
                   "split).")
        slowest = s["fit_time_mean"].idxmax()
        out.append(f"- [{p}] SVM training the slowest: slowest fit is {slowest} "
                   f"({duration(s.loc[slowest, 'fit_time_mean'])}; automaton "
                   f"{duration(a['fit_time_mean'])}; SVM times include tuning and "
                   f"calibration) — **{_verdict(slowest in svms)}**.")
    if "ghmm" in s.index:
        g = s.loc["ghmm"]
        out.append(f"- [{p}] GHMM classification slower than the automaton: "
                   f"{duration(g['predict_time_mean'])} vs "
                   f"{duration(a['predict_time_mean'])} per fold — "
                   f"**{_verdict(g['predict_time_mean'] > a['predict_time_mean'])}**.")
    if np.isfinite(a["log_loss_mean"]):
        out.append(f"- [{p}] the automaton gives a confidence: log-loss "
                   f"{a['log_loss_mean']:.3f}, expected calibration error "
                   f"{a['ece_mean']:.3f}, Brier {a['brier_mean']:.3f} — **reproduced** "
                   "(how it compares: see the calibration findings).")
    return out


def _scaling_claim(slopes):
    sl = slopes.set_index("method")
    svm_sl = sl.loc[[m for m in PAPER_SVMS if m in sl.index], "fit_slope"]
    rest = sl.loc[[m for m in PAPER_METHODS if m in sl.index and m not in PAPER_SVMS],
                  "fit_slope"]
    if not (len(svm_sl) and len(rest) and svm_sl.notna().any() and rest.notna().any()):
        return []
    line = (f"- SVM training scaling the worst: steepest SVM log-log slope "
            f"{np.nanmax(svm_sl):.2f} ({svm_sl.idxmax()}) vs steepest other "
            f"{np.nanmax(rest):.2f} ({rest.idxmax()}) — "
            f"**{_verdict(np.nanmax(svm_sl) > np.nanmax(rest))}**.")
    return [line]


def paper_findings(summary: pd.DataFrame, confusions: dict, labels, over_time: dict,
                   slopes: pd.DataFrame | None = None) -> list[str]:
    """The paper's findings about the orchard, each checked on the tables of one run.

    Parameters
    ----------
    summary : pandas.DataFrame
        Indexed by (protocol, method), with columns ``accuracy_mean``,
        ``accuracy_std``, ``log_loss_mean``, ``ece_mean``, ``brier_mean``,
        ``fit_time_mean`` and ``predict_time_mean``.
    confusions : dict
        Protocol -> method -> mean confusion matrix (rows predicted, columns
        actual, each column summing to 1), classes in the order of ``labels``.
    labels : sequence
        The classes; the zones are ``"1"`` to ``"4"`` (open field, headland,
        dense trees, sparse trees).
    over_time : dict
        Method -> whether it filters the test sequence (``False``: each row
        on its own).
    slopes : pandas.DataFrame, default=None
        Log-log slopes of fit time against rows, columns ``method`` and
        ``fit_slope``, from a scaling study.

    Returns
    -------
    lines : list of str
        Markdown bullets, each ending with its verdict.

    Examples
    --------
    >>> import numpy as np
    >>> import pandas as pd
    >>> from skautomata.orchard import paper_findings
    >>> summary = pd.DataFrame(
    ...     {"accuracy_mean": [0.9, 0.8], "accuracy_std": [0.01, 0.02],
    ...      "log_loss_mean": [0.3, 0.5], "ece_mean": [0.02, 0.05], "brier_mean": [0.1, 0.2],
    ...      "fit_time_mean": [0.1, 0.5], "predict_time_mean": [0.01, 0.01]},
    ...     index=pd.MultiIndex.from_tuples([("paper", "automaton"), ("paper", "svm_rbf")]))
    >>> lines = paper_findings(summary, {"paper": {}}, ["a", "b"],
    ...                        {"automaton": True, "svm_rbf": False})
    >>> lines[0]
    '- [paper] the automaton ranks 1 of 2 by log-loss (0.300, ECE 0.020).'
    >>> [line.rsplit("**", 2)[-2] for line in lines if "— **" in line][:2]
    ['reproduced', 'NOT reproduced: the automaton is clearly better']
    """
    labels = [str(c) for c in labels]
    out = []
    for p in dict.fromkeys(summary.index.get_level_values(0)):
        s = summary.loc[p]
        out += _automaton_in_context(p, s, over_time) + _calibration(p, s)
        paper = s.loc[[m for m in s.index if m in PAPER_METHODS]]
        if len(paper):
            out += _baselines(p, paper, confusions.get(p, {}), labels)
            out += _automaton_claims(p, paper)
    if slopes is not None and len(slopes):
        out += _scaling_claim(slopes)
    return out
