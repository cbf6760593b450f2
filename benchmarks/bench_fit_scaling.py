"""How fit and predict grow with rows, signals and states: time, peak memory, log-log slopes.

Run: python benchmarks/bench_fit_scaling.py [--rows 1e4,1e5,1e6,1e7] [--signals 5,24]
     [--states 4,32] [--out scaling-fit]

Every measurement runs in a fresh process (so that its peak resident memory
is its own): quantised signals of 5 levels with sticky states (runs of 50
steps, 100 sequences), the automaton with its defaults (``"auto"``: output
weight, temporal strength and back-off chosen on held-out folds) and at a
fixed output weight, then ``predict_proba`` on the same rows. It prints a
table (CSV in ``--out``), the log-log slope of each time against the rows
(1 = linear), and draws ``scaling.png``. For scale, AdaBoost with 10 stumps
(``--peer``, default on up to 10^6 rows) is fitted on the same rows.
Targets: the default fit at most 1.3x the fixed-weight fit at 1.37 M rows,
and 10^7 rows x 5 signals fitted in at most 30 s within 2 GB.

Before the table, the paper's fold size (``--paper-fold``, on by default):
the orchard pipeline (quantiser and automaton, :func:`make_orchard_pipeline`)
fitted on 1,141 rows x 5 signals of one tour, with its defaults and at a
fixed output weight, next to AdaBoost with 10 stumps on the same rows
(median of ``--repeats`` fits in one process), and the automaton's part of
the two pipeline fits (the automaton alone on the quantised table).
Target: the default fit faster than AdaBoost's.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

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
    weight = "auto" if what == "auto" else 0.5
    output_model = "independent" if signals > 8 else "joint"
    model = StochasticAutomatonClassifier(output_weight=weight, output_model=output_model)
    model.fit(X[:2000], y[:2000], sequence_ids=ids[:2000])  # compiled kernels loaded
    t0 = time.perf_counter(); model.fit(X, y, sequence_ids=ids)
    out["fit"] = time.perf_counter() - t0
    t0 = time.perf_counter(); model.predict_proba(X, sequence_ids=ids)
    out["predict"] = time.perf_counter() - t0
out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
out["data_mb"] = (X.nbytes + y.nbytes + ids.nbytes) / 2**20
print(json.dumps(out))
"""


def paper_fold(repeats):
    """Default and fixed-weight fit of the orchard pipeline on 1,141 rows x 5 signals, and
    AdaBoost's on the same rows; prints the times and the ratios against AdaBoost."""
    from _timing import median_time
    from sklearn.base import clone
    from sklearn.ensemble import AdaBoostClassifier
    from sklearn.tree import DecisionTreeClassifier

    from skautomata.datasets import ORCHARD_SIGNALS, load_orchard_signals
    from skautomata.orchard import make_orchard_pipeline

    frame = load_orchard_signals(as_frame=True).frame
    tour = frame[frame["tour_id"] == 2].iloc[:1141]  # a part of a tour that has every zone
    X, y = tour[list(ORCHARD_SIGNALS) + ["moving"]], tour["zone"].to_numpy()
    signals = np.nan_to_num(tour[list(ORCHARD_SIGNALS)].to_numpy(), nan=-1.0)
    times = {
        "default ('auto')": median_time(lambda: make_orchard_pipeline().fit(X, y), repeats),
        "fixed weight (1.0)": median_time(
            lambda: make_orchard_pipeline(output_weight=1.0).fit(X, y), repeats),
        "AdaBoost, 10 stumps": median_time(
            lambda: AdaBoostClassifier(DecisionTreeClassifier(max_depth=1), n_estimators=10,
                                       random_state=0).fit(signals, y), repeats),
    }
    # the automaton alone, on the quantised table the pipeline hands it
    fitted = make_orchard_pipeline().fit(X, y)
    quantised, automaton = fitted[:-1].transform(X), fitted[-1]
    alone = {weight: median_time(lambda w=weight: clone(automaton).set_params(
        output_weight=w).fit(quantised, y), repeats) for weight in ("auto", 1.0)}
    peer = times["AdaBoost, 10 stumps"]
    print(f"paper's fold size, {len(y):,} orchard rows x {len(ORCHARD_SIGNALS)} signals "
          f"(median of {repeats} fits):")
    for name, t in times.items():
        print(f"  {name:22s} {t * 1e3:7.1f} ms   / AdaBoost {t / peer:5.2f}x")
    print(f"  of which the automaton: default {alone['auto'] * 1e3:.1f} ms, fixed weight "
          f"{alone[1.0] * 1e3:.1f} ms (default / fixed {alone['auto'] / alone[1.0]:.2f}x)")
    print("  target: the default fit below AdaBoost's (ratio < 1)\n")


def _measure(rows, signals, states, what):
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(rows), str(signals), str(states),
                           what], capture_output=True, text=True, check=True)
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
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if args.paper_fold:
        paper_fold(args.repeats)
    header = f"{'rows':>10} {'signals':>7} {'states':>6} {'method':>9} {'fit s':>8} " \
             f"{'predict s':>9} {'peak MB':>8} {'data MB':>8}"
    print(header)
    records = []
    for signals in args.signals:
        for states in args.states:
            for rows in args.rows:
                methods = ["auto", "fixed"] + (["adaboost"] if rows <= args.peer_up_to else [])
                for what in methods:
                    r = _measure(rows, signals, states, what)
                    r.update(rows=rows, signals=signals, states=states, method=what)
                    records.append(r)
                    print(f"{rows:>10} {signals:>7} {states:>6} {what:>9} {r['fit']:>8.2f} "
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
        print("\ndefault ('auto') fit / fixed-weight fit:")
        print((ratio["auto"] / ratio["fixed"]).round(2).to_string())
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
