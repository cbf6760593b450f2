"""Partially labelled fitting: what the unlabelled steps add, and what they cost.

Every comparison fits the same model four ways on the same training rows
and scores it on the same held-out sequences (causal filter, accuracy and
log-loss over all classes):

``labelled-only``
    only the labelled sequences (the unlabelled ones dropped);
``partial``
    the labelled sequences plus the unlabelled ones with ``y = -1`` (``"?"``
    among string labels), named by ``unlabelled=`` on the quantiser and the
    automaton: EM over the unlabelled steps, the weight of their evidence
    (``unlabelled_weight="auto"``) chosen on labelled sequences held out
    whole (with fewer labelled sequences than ``cv``, as in every comparison
    here, weight 0: the labelled-only fit);
``full``
    every training sequence labelled (the ceiling);
``fixed``
    as ``partial`` at ``unlabelled_weight=0.25`` (:data:`FIXED_WEIGHT`), a number
    instead of ``"auto"``: EM always runs, what a user who gives a weight gets.

1. Orchard: the built-in table (six tours) with the paper's pipeline
   ``make_orchard_pipeline(unlabelled=-1)`` (defaults otherwise). Rotation r:
   tour r is the test tour, tour (r + 1) mod 6 is labelled, the other four
   are unlabelled.
   Printed per rotation and as means: the gap (full - labelled-only), the
   gain (partial - labelled-only), gain / gap, and the worst rotation's gain.
   Targets: no rotation's partial accuracy more than 0.01 below labelled-only
   (:data:`MAX_DROP`), and a mean accuracy gain of at least half the mean gap
   (:data:`MIN_GAP_CLOSED`).
2. The two real UCI sequences of ``skautomata benchmark`` (wall-following
   and occupancy, cut into contiguous blocks of the benchmark's sizes, each
   block a sequence) with the benchmark's ``automaton`` method (quantiser ->
   automaton, routed ``sequence_ids``). One 2-fold split of whole blocks, as
   the benchmark's sequence protocol (:func:`skautomata.benchmark.sequence_splits`);
   in the training half 10 % of the blocks (at least 1) keep their labels
   and the other training blocks are unlabelled. The labelled blocks are
   drawn with seeds 0, 1, ... (three distinct sets per fold by default; a
   seed repeating an earlier set is skipped, and a draw whose blocks miss a
   class of the training half is drawn again: no model learns a state nobody
   labelled). Printed per fold and draw, and as means; the same drop target.
3. Cost: the fit time on the orchard table (tour 0 held out, tour 1
   labelled) of the partial fit, as a ratio to the labelled-only fit and to
   the fully labelled fit, median of a few runs. Target: partial fit < 5 s.

Fit times in the tables are single fits, after a warm-up fit (the compiled
kernels load from the disk cache). Usage::

    python benchmarks/bench_partial_labels.py            # full run, about a minute
    python benchmarks/bench_partial_labels.py --quick    # 2 rotations, 1 fold x 1 draw
    python benchmarks/bench_partial_labels.py --json results.json
    python benchmarks/bench_partial_labels.py --rst docs/user_guide/partial_labels_results.inc

``--rst`` writes the tables the user guide includes (its partial-labels page).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
import sklearn
from sklearn.base import clone

from _timing import median_time
from skautomata.benchmark import fixed_size_blocks, make_methods, sequence_splits
from skautomata.benchmark import REAL_DATA
from skautomata.datasets import load_occupancy, load_orchard_signals, load_wall_following
from skautomata.metrics import multiclass_log_loss
from skautomata.orchard import make_orchard_pipeline

SETTINGS = ("labelled", "partial", "full", "fixed")
#: The unlabelled weight of the ``fixed`` setting (the partial fit at a number, not ``"auto"``).
FIXED_WEIGHT = 0.25
#: Share of the training blocks of the real data that keep their labels.
LABELLED_SHARE = 0.10
#: Partial fit on the orchard table, seconds.
TARGET_PARTIAL_FIT_S = 5.0
#: Largest accuracy drop of partial labels below labelled-only, in any rotation or draw.
MAX_DROP = 0.01
#: Least share of the mean accuracy gap (full - labelled-only) the mean gain must close.
MIN_GAP_CLOSED = 0.5


@dataclass
class Task:
    """A model to fit and how it takes the sequence ids."""

    estimator: object
    fit_key: str       # name of the sequence ids in ``fit``
    routed: bool       # fit and predict inside enable_metadata_routing


def unlabelled_marker(y):
    """The mark of an unlabelled step: -1 among numbers, ``"?"`` among strings."""
    return -1 if np.asarray(y).dtype.kind in "iuf" else "?"


def unlabelled_marks(y, unlabelled):
    """``y`` with the rows ``unlabelled`` set to :func:`unlabelled_marker`."""
    out = np.array(y)
    out[unlabelled] = unlabelled_marker(out)
    return out


def with_every(estimator, name, value):
    """A clone of ``estimator`` whose every step taking parameter ``name`` gets ``value``."""
    keys = [k for k in estimator.get_params() if k.split("__")[-1] == name]
    if not keys:
        raise TypeError(f"{type(estimator).__name__} has no step with a {name!r} parameter")
    return clone(estimator).set_params(**dict.fromkeys(keys, value))


def with_marker(estimator, marker):
    """A clone of ``estimator`` whose every step taking ``unlabelled`` gets ``marker``."""
    return with_every(estimator, "unlabelled", marker)


def fit_and_score(task, X, y, seq, train, test, labelled):
    """Fit the settings on ``train`` (``labelled``: the rows keeping their labels) and
    score each on ``test``; one dict per setting."""
    rows = {"labelled": train & labelled, "partial": train, "full": train, "fixed": train}
    marked = unlabelled_marks(y, ~labelled)[train]
    targets = {"labelled": y[train & labelled], "partial": marked, "full": y[train],
               "fixed": marked}
    classes = np.unique(y)
    out = {}
    for setting in SETTINGS:
        model = with_marker(task.estimator, unlabelled_marker(y))
        if setting == "fixed":
            model = with_every(model, "unlabelled_weight", FIXED_WEIGHT)
        r = rows[setting]
        with sklearn.config_context(enable_metadata_routing=task.routed):
            start = time.perf_counter()
            model.fit(_take(X, r), targets[setting], **{task.fit_key: seq[r]})
            fit_s = time.perf_counter() - start
            proba = model.predict_proba(_take(X, test), sequence_ids=seq[test])
        sac = model[-1]
        if not np.array_equal(sac.classes_, classes):
            raise RuntimeError(f"{setting} fit learned classes {sac.classes_.tolist()}, "
                               f"not {classes.tolist()}")
        out[setting] = {
            "accuracy": float(np.mean(classes[proba.argmax(axis=1)] == y[test])),
            "log_loss": multiclass_log_loss(y[test], proba, classes),
            "fit_s": fit_s, "unlabelled_weight": float(sac.unlabelled_weight_),
            "n_iter": int(sac.n_iter_), "converged": bool(getattr(sac, "converged_", True)),
            "grid_log_loss": getattr(sac, "unlabelled_weight_log_loss_", None),
            "held_out_accuracy": getattr(sac, "unlabelled_weight_accuracy_", None)}
    return out


def _take(X, rows):
    return X[rows] if isinstance(X, np.ndarray) else X.loc[rows]


def _row(scores, **keys):
    row = dict(keys)
    for s in SETTINGS:
        row[f"acc {s}"] = scores[s]["accuracy"]
    for s in SETTINGS:
        row[f"loss {s}"] = scores[s]["log_loss"]
    for s in SETTINGS:
        row[f"fit s {s}"] = scores[s]["fit_s"]
    p = scores["partial"]
    row["weight"] = p["unlabelled_weight"]
    row["EM iter"] = p["n_iter"]
    row["converged"] = p["converged"]
    grid = p["grid_log_loss"]
    row["held-out loss per weight"] = "" if grid is None else " ".join(f"{v:.3f}" for v in grid)
    acc = p["held_out_accuracy"]
    row["held-out acc 0 / best"] = "" if acc is None else " ".join(f"{v:.3f}" for v in acc)
    return row


# ---------------------------------------------------------------- orchard


def orchard_table():
    data = load_orchard_signals(as_frame=True)
    X = data.data.assign(moving=data.moving)
    return X, np.asarray(data.target), np.asarray(data.sequence_id)


def orchard_task():
    return Task(make_orchard_pipeline(), "stochasticautomatonclassifier__sequence_ids", False)


def orchard_rotations(rotations, verbose=True):
    """One row per rotation: test tour r, labelled tour (r + 1) mod n, the rest unlabelled."""
    X, y, seq = orchard_table()
    tours = np.unique(seq)
    task = orchard_task()
    rows = []
    for r in rotations:
        test_tour, labelled_tour = tours[r], tours[(r + 1) % len(tours)]
        test = seq == test_tour
        scores = fit_and_score(task, X, y, seq, ~test, test, seq == labelled_tour)
        rows.append(_row(scores, rotation=int(r), test=int(test_tour),
                         labelled=int(labelled_tour)))
        if verbose:
            print(f"  rotation {r} done", file=sys.stderr, flush=True)
    return pd.DataFrame(rows)


# ---------------------------------------------------------------- real data


def real_data(name):
    """Signals, labels and block ids of a shared data set, as ``skautomata benchmark``
    cuts it (every block its own sequence; blocks never straddle two recordings)."""
    if name == "wall_following":
        b = load_wall_following()
        X, y, files = b.data, np.asarray(b.target).astype(str), None
    else:
        b = load_occupancy(subset="all")
        X, y, files = b.data, np.asarray(b.target), np.asarray(b.sequence_ids)
    blocks = fixed_size_blocks(len(y), REAL_DATA[name], sequence_ids=files)
    return np.asarray(X, dtype=float), y, blocks


def labelled_draws(blocks, y, train, n_draws, share=LABELLED_SHARE, max_seeds=200):
    """Up to ``n_draws`` distinct sets of labelled training blocks: ``share`` of them (at
    least 1), drawn with seeds 0, 1, ...; a seed draws again until its blocks hold every
    class of the training half, and a seed whose set repeats an earlier one is skipped.

    Returns a list of (seed, labelled rows, draws of that seed).
    """
    candidates = np.unique(blocks[train])
    k = max(1, int(round(share * len(candidates))))
    n_classes = len(np.unique(y[train]))
    found, seen = [], set()
    for seed in range(max_seeds):
        rng = np.random.default_rng(seed)
        for draw in range(1, 201):
            chosen = np.sort(rng.choice(candidates, size=k, replace=False))
            rows = train & np.isin(blocks, chosen)
            if len(np.unique(y[rows])) == n_classes:
                break
        else:
            continue
        if tuple(chosen) not in seen:
            seen.add(tuple(chosen))
            found.append((seed, rows, draw))
        if len(found) == n_draws:
            break
    if not found:
        raise RuntimeError(f"no draw of {k} training blocks holds every class")
    return found


def real_data_runs(name, folds, n_seeds, verbose=True):
    X, y, blocks = real_data(name)
    n = len(y)
    splits, kind = sequence_splits(blocks, n, n_repeats=1, random_state=0)
    method = make_methods(["automaton"], classes=np.unique(y), n_signals=X.shape[1])[0]
    task = Task(method.estimator, "sequence_ids", True)
    rows = []
    for split in splits[:folds]:
        train = np.zeros(n, dtype=bool)
        train[split.train] = True
        test = np.zeros(n, dtype=bool)
        test[split.test] = True
        for seed, labelled, draws in labelled_draws(blocks, y, train, n_seeds):
            scores = fit_and_score(task, X, y, blocks, train, test, labelled)
            rows.append(_row(scores, fold=split.fold, seed=seed,
                             blocks=f"{len(np.unique(blocks[labelled]))}/"
                                    f"{len(np.unique(blocks[train]))}",
                             **{"% rows": 100 * labelled.sum() / train.sum()}, draws=draws))
            if verbose:
                print(f"  {name} fold {split.fold} seed {seed} done", file=sys.stderr,
                      flush=True)
    return pd.DataFrame(rows), kind


# ---------------------------------------------------------------- summary and cost


def summary(table, names):
    """Means, the gap full - labelled-only, the gain partial - labelled-only, and the worst
    row's gain (``names``: what each row is), for accuracy and log-loss (a gain in log-loss
    is a decrease)."""
    out = {}
    for metric, sign in (("acc", 1), ("loss", -1)):
        lab, part, full = (table[f"{metric} {s}"] for s in ("labelled", "partial", "full"))
        gain, gap = sign * (part - lab), sign * (full - lab)
        worst = int(np.argmin(gain.to_numpy()))
        out[metric] = {"labelled": lab.mean(), "partial": part.mean(), "full": full.mean(),
                       "gap": gap.mean(), "gain": gain.mean(),
                       "gain_over_gap": gain.mean() / gap.mean() if gap.mean() > 0 else None,
                       "worst_gain": gain.iloc[worst], "worst_gap": gap.iloc[worst],
                       "worst": names[worst]}
    drop = table["acc labelled"] - table["acc partial"]
    out["worst_drop"] = float(drop.max())
    fixed_gain = table["acc fixed"] - table["acc labelled"]
    gap = out["acc"]["gap"]
    out["fixed"] = {"partial": table["acc fixed"].mean(), "gain": fixed_gain.mean(),
                    "gain_over_gap": fixed_gain.mean() / gap if gap > 0 else None,
                    "worst_drop": float(-fixed_gain.min())}
    out["drop_met"] = bool(drop.max() <= MAX_DROP)
    ratio = out["acc"]["gain_over_gap"]
    out["gap_closed_met"] = ratio is None or ratio >= MIN_GAP_CLOSED
    for s in SETTINGS:
        out[f"fit_s {s}"] = table[f"fit s {s}"].mean()
    out["weights chosen"] = table["weight"].value_counts().sort_index().to_dict()
    return out


def format_summary(summ):
    lines = []
    for metric, label in (("acc", "accuracy"), ("loss", "log-loss")):
        m = summ[metric]
        ratio = f"{m['gain'] / m['gap']:.2f}" if m["gap"] > 0 else "n/a (gap <= 0)"
        lines.append(f"mean {label:<9} labelled-only {m['labelled']:.3f}   partial "
                     f"{m['partial']:.3f}   full {m['full']:.3f}   | gap (full - labelled-only) "
                     f"{m['gap']:+.3f}   gain (partial - labelled-only) {m['gain']:+.3f}   "
                     f"gain/gap {ratio}")
        lines.append(f"  worst for partial ({label}): gain {m['worst_gain']:+.3f} "
                     f"({m['worst']}; full labels there {m['worst_gap']:+.3f})")
    verdict = {True: "met", False: "NOT met"}
    lines.append(f"target: no partial accuracy more than {MAX_DROP:g} below labelled-only -> "
                 f"worst drop {summ['worst_drop']:+.3f}, {verdict[summ['drop_met']]}")
    ratio = summ["acc"]["gain_over_gap"]
    lines.append(f"target: mean gain >= {MIN_GAP_CLOSED:g} x mean gap -> "
                 + ("n/a (gap <= 0)" if ratio is None else
                    f"{ratio:.2f}, {verdict[summ['gap_closed_met']]}"))
    fixed = summ["fixed"]
    lines.append(f"at unlabelled_weight={FIXED_WEIGHT:g} (fixed): mean accuracy "
                 f"{fixed['partial']:.3f}, gain {fixed['gain']:+.3f}, worst drop "
                 f"{fixed['worst_drop']:+.3f}")
    lines.append("mean fit s: " + "   ".join(f"{s} {summ[f'fit_s {s}']:.2f}" for s in SETTINGS))
    lines.append("unlabelled_weight_ chosen: " + ", ".join(
        f"{w:g} x{c}" for w, c in summ["weights chosen"].items()))
    return "\n".join(lines)


def orchard_cost(repeats):
    """Median fit seconds on the orchard table (tour 0 held out, tour 1 labelled)."""
    X, y, seq = orchard_table()
    train, labelled = seq != 0, seq == 1
    key = "stochasticautomatonclassifier__sequence_ids"
    model = make_orchard_pipeline(unlabelled=-1)
    fixed = make_orchard_pipeline(unlabelled=-1, unlabelled_weight=1.0)
    cases = {"labelled-only": (model, train & labelled, y),
             "partial (unlabelled_weight='auto')": (model, train,
                                                    unlabelled_marks(y, ~labelled)),
             "partial (unlabelled_weight=1, no choice)": (fixed, train,
                                                          unlabelled_marks(y, ~labelled)),
             "full": (model, train, y)}
    times = {}
    for name, (est, rows, target) in cases.items():
        times[name] = median_time(
            lambda est=est, rows=rows, target=target: clone(est).fit(
                X.loc[rows], target[rows], **{key: seq[rows]}), repeats)
    return times


def format_cost(times):
    base = times["labelled-only"]
    lines = [f"{'fit on 5 tours (tour 0 held out)':<44}{'median s':>10}{'x labelled-only':>17}"
             f"{'x full':>9}"]
    for name, t in times.items():
        lines.append(f"{name:<44}{t:>10.2f}{t / base:>17.1f}{t / times['full']:>9.1f}")
    partial = times["partial (unlabelled_weight='auto')"]
    verdict = "met" if partial < TARGET_PARTIAL_FIT_S else "NOT met"
    lines.append(f"target: partial fit < {TARGET_PARTIAL_FIT_S:g} s -> {partial:.2f} s, {verdict}")
    return "\n".join(lines)


def rst_tables(results):
    """The user guide's tables (reStructuredText): accuracy per orchard rotation and per real
    data draw, the gap closed and the worst drop, from :func:`main`'s results."""
    def table(header, rows):
        widths = [max(len(str(c)) for c in col) for col in zip(header, *rows)]
        rule = "  ".join("=" * w for w in widths)

        def line(cells):
            return "  ".join(str(c).ljust(w) for c, w in zip(cells, widths)).rstrip()
        return [rule, line(header), rule, *map(line, rows), rule, ""]

    def verdicts(summ):
        acc, fixed = summ["acc"], summ["fixed"]
        ratio = acc["gain_over_gap"]
        return [f"Mean accuracy: labelled-only {acc['labelled']:.3f}, partial "
                f"{acc['partial']:.3f}, all labelled {acc['full']:.3f}; the gain closes "
                + ("no gap (all labels do not beat labelled-only)" if ratio is None
                   else f"{ratio:.2f} of the gap") + f". Worst drop of partial below "
                f"labelled-only: {summ['worst_drop']:+.3f} (target at most {MAX_DROP:g}). "
                f"Weight chosen: " + ", ".join(f"{w:g} x{c}" for w, c in
                                               summ["weights chosen"].items()) + ". "
                f"At unlabelled_weight={FIXED_WEIGHT:g} (EM always): mean "
                f"{fixed['partial']:.3f}, " + (
                    "" if fixed["gain_over_gap"] is None else
                    f"the gain closes {fixed['gain_over_gap']:.2f} of the gap, ")
                + f"worst drop {fixed['worst_drop']:+.3f}.", ""]

    at_fixed = f"weight {FIXED_WEIGHT:g}"
    header = ("rotation", "test tour", "labelled tour", "labelled-only", "partial",
              "all labelled", "weight", at_fixed)
    orchard = results["orchard"]
    rows = [(r["rotation"], r["test"], r["labelled"], f"{r['acc labelled']:.3f}",
             f"{r['acc partial']:.3f}", f"{r['acc full']:.3f}", f"{r['weight']:g}",
             f"{r['acc fixed']:.3f}") for r in orchard["rotations"]]
    out = [".. generated by benchmarks/bench_partial_labels.py --rst; do not edit", "",
           "Orchard, accuracy on the test tour:", "", *table(header, rows),
           *verdicts(orchard["summary"])]
    for name, res in results["real_data"].items():
        header = ("fold", "seed", "labelled blocks", "labelled-only", "partial",
                  "all labelled", "weight", at_fixed)
        rows = [(r["fold"], r["seed"], r["blocks"], f"{r['acc labelled']:.3f}",
                 f"{r['acc partial']:.3f}", f"{r['acc full']:.3f}", f"{r['weight']:g}",
                 f"{r['acc fixed']:.3f}") for r in res["runs"]]
        out += [f"{name}, {LABELLED_SHARE:.0%} of the training blocks labelled, accuracy on "
                "the held-out blocks:", "", *table(header, rows), *verdicts(res["summary"])]
    return "\n".join(out)


def _fmt(table):
    return table.to_string(index=False, float_format=lambda v: f"{v:.3f}")


def main(argv=None):
    """Command line: run the three comparisons and print their tables.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    status : int
        0.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="2 orchard rotations, one fold and one seed per real data set, "
                             "one timing run")
    parser.add_argument("--seeds", type=int, default=None,
                        help="distinct draws of the labelled blocks per fold (default 3; 1 with "
                             "--quick)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="timing runs of the cost section (default 3; 1 with --quick)")
    parser.add_argument("--datasets", nargs="*", default=list(REAL_DATA),
                        choices=list(REAL_DATA), help="real data sets (none: orchard only)")
    parser.add_argument("--json", default=None, metavar="PATH", help="also write the results")
    parser.add_argument("--rst", default=None, metavar="PATH",
                        help="also write the user guide's tables (reStructuredText)")
    args = parser.parse_args(argv)
    rotations = range(2) if args.quick else range(6)
    n_seeds = args.seeds if args.seeds is not None else (1 if args.quick else 3)
    folds = 1 if args.quick else 2
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 3)
    results = {"quick": bool(args.quick)}
    pd.set_option("display.width", 250)

    with warnings.catch_warnings():
        # unseen output tuples and EM stopping at max_iter are expected here; the tables
        # report the chosen weight, EM's iterations and whether it converged
        warnings.simplefilter("ignore")
        X, y, seq = orchard_table()  # warm-up: the compiled kernels load once
        fit_and_score(orchard_task(), X, y, seq, seq != 0, seq == 0, seq == 1)

        table = orchard_rotations(rotations)
        summ = summary(table, [f"rotation {r}" for r in table["rotation"]])
        print("\n1. Orchard, make_orchard_pipeline(unlabelled=-1): test tour r, labelled tour "
              "r+1, the other 4 tours unlabelled (partial) / dropped (labelled-only) / "
              "labelled (full)"
              + (" [--quick]" if args.quick else ""))
        print(_fmt(table))
        print(format_summary(summ))
        results["orchard"] = {"rotations": table.to_dict("records"), "summary": summ}

        results["real_data"] = {}
        for name in args.datasets:
            table, kind = real_data_runs(name, folds, n_seeds)
            summ = summary(table, [f"fold {f} seed {s}" for f, s in
                                   zip(table["fold"], table["seed"])])
            print(f"\n2. {name}: blocks of {REAL_DATA[name]} rows as sequences, 2-fold split "
                  f"of whole {kind} (seed 0), benchmark's automaton method; "
                  f"{LABELLED_SHARE:.0%} of the training blocks (at least 1) labelled")
            print(_fmt(table))
            print(format_summary(summ))
            results["real_data"][name] = {"runs": table.to_dict("records"), "summary": summ}

        times = orchard_cost(repeats)
    print(f"\n3. Cost on the orchard table (median of {repeats} fit"
          + "s" * (repeats != 1) + ", after a warm-up)")
    print(format_cost(times))
    results["cost_s"] = times
    if args.rst:
        with open(args.rst, "w", encoding="utf-8") as f:
            f.write(rst_tables(results) + "\n")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(results, f, indent=2, default=_plain)
    return 0


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


if __name__ == "__main__":
    sys.exit(main())
