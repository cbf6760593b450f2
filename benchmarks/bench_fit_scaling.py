"""How fit and predict grow with rows, signals and states: time, peak memory, log-log slopes.

Run: python benchmarks/bench_fit_scaling.py [--rows 1e4,1e5,1e6,1e7] [--signals 5,24]
     [--states 4,32] [--refits 5] [--out scaling-fit]

Every measurement runs in a fresh process (so that its peak resident memory
is its own): quantised signals of 5 levels with sticky states (runs of 50
steps, 100 sequences), the automaton with its defaults (``"auto"``: output
weight, temporal strength and back-off chosen on held-out folds) and at a
fixed output weight, then ``predict_proba`` on the same rows; and up to 2 M
rows (``--refit-up-to``) both fits again in one more process, alternated
``--refits`` times after a first fit of each, each in turn first and second
(``refit``: their medians, the
memory already mapped, as in repeated fits, without the one-time cost of a
first large fit, which narrows the ratio of the first fits, and paired
against the machine's load). It prints a
table (CSV in ``--out``), the log-log slope of each time against the rows
(1 = linear), and draws ``scaling.png``. For scale, AdaBoost with 10 stumps
(up to ``--peer-up-to`` rows, default 1.37 M) is fitted on the same rows.
Targets: the default fit at most 1.3x the fixed-weight fit at 1.37 M rows,
and 10^7 rows x 5 signals fitted in at most 30 s within 2 GB.

Before the table, the paper's fold size (``--paper-fold``, on by default):
1,141 rows x 5 signals of one orchard tour, every fit next to AdaBoost with
10 stumps given the same information, interleaved (median of ``--repeats``
rounds in one process): the paper's comparison as ``skautomata benchmark``
fits it (quantiser and automaton on the five signals; AdaBoost behind the
median imputation and missing indicators it needs for NaN), the same with
the motion input driving the orchard topology (AdaBoost reads the motion as
a feature), and :func:`make_orchard_pipeline` on the DataFrame (its
ColumnTransformer with pandas output), with AdaBoost alone on the signals
with NaN replaced beforehand (untimed) for scale.
Target: the paper's default fit at most 0.7x AdaBoost's (:data:`PAPER_FOLD_TARGET`).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

#: The paper's default fit (quantiser and automaton, ``"auto"``) over AdaBoost's at its fold size.
PAPER_FOLD_TARGET = 0.7

_CHILD = r"""
import json, resource, sys, time
import numpy as np
rows, signals, states, what = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
rng = np.random.default_rng(0)
y = np.repeat(rng.integers(0, states, rows // 50 + 1), 50)[:rows]
X = np.where(rng.random((rows, signals)) < 0.4, y[:, None] % 5,
             rng.integers(0, 5, (rows, signals))).astype(np.int64)
ids = np.repeat(np.arange(100), rows // 100 + 1)[:rows]
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
out = {}
if what == "adaboost":
    from sklearn.ensemble import AdaBoostClassifier
    from sklearn.tree import DecisionTreeClassifier
    model = AdaBoostClassifier(DecisionTreeClassifier(max_depth=1), n_estimators=10)
    t0 = time.perf_counter(); model.fit(X, y); out["fit"] = time.perf_counter() - t0
else:
    from skautomata import StochasticAutomatonClassifier
    output_model = "independent" if signals > 8 else "joint"
    weights = {"auto": "auto", "fixed": 0.5}
    models = {name: StochasticAutomatonClassifier(output_weight=weights[name],
                                                  output_model=output_model)
              for name in (weights if what == "paired" else [what])}
    warm = min(rows, 20_000)  # the compiled kernels loaded, the variants of these sizes too
    for model in models.values():
        model.fit(X[:warm], y[:warm], sequence_ids=ids[:warm])
        model.predict_proba(X[:warm], sequence_ids=ids[:warm])
    if what == "paired":  # refits of both, alternated: the memory mapped, as in repeated fits
        times = {name: [] for name in models}
        for model in models.values():
            model.fit(X, y, sequence_ids=ids)
        for i in range(int(sys.argv[5])):
            # in turn first and second (ABBA): neither fit always follows the other
            for name in (list(models) if i % 2 == 0 else list(models)[::-1]):
                t0 = time.perf_counter(); models[name].fit(X, y, sequence_ids=ids)
                times[name].append(time.perf_counter() - t0)
        out = {name: float(np.median(t)) for name, t in times.items()}
        print(json.dumps(out)); sys.exit()
    model = models[what]
    t0 = time.perf_counter(); model.fit(X, y, sequence_ids=ids)
    out["fit"] = time.perf_counter() - t0
    t0 = time.perf_counter(); model.predict_proba(X, sequence_ids=ids)
    out["predict"] = time.perf_counter() - t0
out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
out["data_mb"] = (X.nbytes + y.nbytes + ids.nbytes) / 2**20
print(json.dumps(out))
"""


def paper_fold(repeats):
    """The fits at the paper's fold size (1,141 orchard rows x 5 signals of one tour), each
    next to AdaBoost's with the same information; prints the times and the ratios."""
    import sklearn
    from _timing import interleaved_medians
    from sklearn.base import clone
    from sklearn.ensemble import AdaBoostClassifier
    from sklearn.tree import DecisionTreeClassifier

    from skautomata.benchmark import make_methods
    from skautomata.datasets import ORCHARD_SIGNALS, ZONE_NAMES, load_orchard_signals
    from skautomata.orchard import make_orchard_pipeline

    frame = load_orchard_signals(as_frame=True).frame
    tour = frame[frame["tour_id"] == 2].iloc[:1141]  # a part of a tour that has every zone
    X, y = tour[list(ORCHARD_SIGNALS) + ["moving"]], tour["zone"].to_numpy()
    signals, with_input = X.to_numpy()[:, :-1], X.to_numpy()
    with sklearn.config_context(enable_metadata_routing=True):
        # as `skautomata benchmark` fits them: AdaBoost behind median imputation with a
        # missing indicator (it cannot read NaN); with the input, it reads the motion too
        paper = {m.name: m.estimator for m in make_methods(["automaton", "adaboost"],
                                                           has_nan=True)}
        topology = {m.name: m.estimator for m in make_methods(
            ["automaton_topology", "adaboost"], has_nan=True, n_signals=len(ORCHARD_SIGNALS),
            n_inputs=2, classes=sorted(ZONE_NAMES))}
        fits = {
            "paper": lambda: clone(paper["automaton"]).fit(signals, y),
            "paper, weight 1": lambda: clone(paper["automaton"]).set_params(
                automaton__output_weight=1.0).fit(signals, y),
            "paper AdaBoost": lambda: clone(paper["adaboost"]).fit(signals, y),
            "topology": lambda: clone(topology["automaton_topology"]).fit(with_input, y),
            "topology AdaBoost": lambda: clone(topology["adaboost"]).fit(with_input, y),
            "frame": lambda: make_orchard_pipeline().fit(X, y),
            "frame, weight 1": lambda: make_orchard_pipeline(output_weight=1.0).fit(X, y),
            "frame AdaBoost": lambda: clone(topology["adaboost"]).fit(X, y),
            "bare AdaBoost": lambda: AdaBoostClassifier(
                DecisionTreeClassifier(max_depth=1), n_estimators=10,
                random_state=0).fit(np.nan_to_num(signals, nan=-1.0), y),
        }
        t = interleaved_medians(fits, repeats)
    print(f"paper's fold size, {len(y):,} orchard rows x {len(ORCHARD_SIGNALS)} signals "
          f"(median of {repeats} interleaved fits):")
    rows = [
        ("the paper's comparison (the five signals; as `skautomata benchmark` fits them)",
         [("automaton, defaults ('auto')", "paper"),
          ("automaton, output weight 1", "paper, weight 1"),
          ("AdaBoost, 10 stumps + imputer", "paper AdaBoost")], "paper AdaBoost"),
        ("with the motion input (orchard topology; AdaBoost reads the motion as a feature)",
         [("automaton_topology, defaults", "topology"),
          ("AdaBoost, 10 stumps + imputer", "topology AdaBoost")], "topology AdaBoost"),
        ("make_orchard_pipeline on the DataFrame (ColumnTransformer, pandas output)",
         [("defaults ('auto')", "frame"), ("output weight 1", "frame, weight 1"),
          ("AdaBoost + imputer, same DataFrame", "frame AdaBoost")], "frame AdaBoost"),
        ("AdaBoost alone on the signals, NaN replaced by -1 beforehand (untimed)",
         [("the paper's automaton, defaults", "paper"),
          ("make_orchard_pipeline, defaults", "frame"),
          ("AdaBoost, 10 stumps", "bare AdaBoost")], "bare AdaBoost"),
    ]
    for title, entries, peer in rows:
        print(f"  {title}:")
        for label, key in entries:
            print(f"    {label:36s} {t[key] * 1e3:6.1f} ms   / AdaBoost {t[key] / t[peer]:5.2f}x")
    ratio = t["paper"] / t["paper AdaBoost"]
    verdict = "met" if ratio <= PAPER_FOLD_TARGET else "NOT met"
    print(f"  target: the paper's default fit at most {PAPER_FOLD_TARGET:g}x AdaBoost's -> "
          f"{ratio:.2f}x, {verdict}\n")


def _measure(rows, signals, states, what, refits=0):
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(rows), str(signals), str(states),
                           what, str(refits)], capture_output=True, text=True, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _ints(text):
    return [int(float(v)) for v in text.split(",")]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=_ints, default=[10_000, 100_000, 1_370_000, 10_000_000])
    parser.add_argument("--signals", type=_ints, default=[5, 24])
    parser.add_argument("--states", type=_ints, default=[4, 32])
    parser.add_argument("--peer-up-to", type=int, default=1_370_000)
    parser.add_argument("--out", type=Path, default=Path("scaling-fit"))
    parser.add_argument("--paper-fold", action=argparse.BooleanOptionalAction, default=True)
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--refits", type=int, default=5)
    parser.add_argument("--refit-up-to", type=int, default=2_000_000)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if args.paper_fold:
        paper_fold(args.repeats)
    header = f"{'rows':>10} {'signals':>7} {'states':>6} {'method':>9} {'fit s':>8} " \
             f"{'refit s':>8} {'predict s':>9} {'peak MB':>8} {'data MB':>8}"
    print(header)
    records = []
    for signals in args.signals:
        for states in args.states:
            for rows in args.rows:
                methods = ["auto", "fixed"] + (["adaboost"] if rows <= args.peer_up_to else [])
                paired = _measure(rows, signals, states, "paired", args.refits) \
                    if rows <= args.refit_up_to else {}
                for what in methods:
                    r = _measure(rows, signals, states, what)
                    r.update(rows=rows, signals=signals, states=states, method=what)
                    if what in paired:
                        r["refit"] = paired[what]
                    records.append(r)
                    print(f"{rows:>10} {signals:>7} {states:>6} {what:>9} {r['fit']:>8.2f} "
                          f"{r.get('refit', float('nan')):>8.2f} "
                          f"{r.get('predict', float('nan')):>9.2f} {r['peak_mb']:>8.0f} "
                          f"{r['data_mb']:>8.0f}", flush=True)
    import pandas as pd

    table = pd.DataFrame(records)
    table.to_csv(args.out / "scaling.csv", index=False)
    print("\nlog-log slope of time against rows (1 = linear):")
    for (signals, states, method), part in table.groupby(["signals", "states", "method"]):
        if len(part) > 1:
            slope = np.polyfit(np.log(part["rows"]), np.log(part["fit"]), 1)[0]
            print(f"  {method:>9} fit, {signals} signals, {states} states: {slope:.2f}")
    ratio = table.pivot_table(index=["rows", "signals", "states"], columns="method",
                              values="fit")
    if {"auto", "fixed"} <= set(ratio.columns):
        print("\ndefault ('auto') fit / fixed-weight fit (first fit; median of the refits, "
              "alternated in one process):")
        refit = table.pivot_table(index=["rows", "signals", "states"], columns="method",
                                  values="refit") if "refit" in table else None
        both = pd.DataFrame({"first": ratio["auto"] / ratio["fixed"]})
        if refit is not None and {"auto", "fixed"} <= set(refit.columns):
            both["refit"] = refit["auto"] / refit["fixed"]
        print(both.round(2).to_string())
    if {"auto", "adaboost"} <= set(ratio.columns):
        print("\ndefault ('auto') fit / AdaBoost (10 stumps) fit:")
        print((ratio["auto"] / ratio["adaboost"]).dropna().round(2).to_string())
    _plot(table, args.out / "scaling.png")
    print(f"\nwritten: {args.out / 'scaling.csv'}, {args.out / 'scaling.png'}")


def _plot(table, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_time, ax_mem) = plt.subplots(1, 2, figsize=(10, 4))
    for (signals, states, method), part in table.groupby(["signals", "states", "method"]):
        label = f"{method}, {signals} signals, {states} states"
        ax_time.loglog(part["rows"], part["fit"], marker="o", label=label)
        ax_mem.loglog(part["rows"], part["peak_mb"], marker="o", label=label)
    ax_time.set(xlabel="rows", ylabel="fit time (s)", title="fit time")
    ax_mem.set(xlabel="rows", ylabel="peak resident memory (MB)", title="peak memory")
    ax_time.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
