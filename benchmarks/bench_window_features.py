"""WindowFeatures against the same features computed by pandas, in the same run.

Run: python benchmarks/bench_window_features.py [--rows 1000000] [--columns 5]
     [--sequences 100] [--repeats 3]

Data: rows x columns of noise with 1% missing readings, in sequences of equal
length laid end to end. For each set of statistics, windows (5, 15): the time
of ``WindowFeatures.fit_transform`` (compiled, one core) and of pandas'
``df.groupby(ids).rolling(k, min_periods=1).<stat>()`` (``diff(k)`` and
``ewm(span=k, adjust=False).mean()`` for those two) for every window, each
brought back to row order (as the transformer returns it), and the ratio
pandas / skautomata (above 1: skautomata is faster). Median of ``--repeats``
interleaved rounds after a warm-up call each (the compiled kernel loads from
the disk cache). The one-row update of ``WindowStream`` is timed too.
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from _timing import interleaved_medians, per_update_us
from skautomata.preprocessing import WindowFeatures

WINDOWS = (5, 15)
CASES = {
    "mean": ("mean",),
    "std": ("std",),
    "min, max": ("min", "max"),
    "diff": ("diff",),
    "ewm": ("ewm",),
    "mean, std, diff (default)": ("mean", "std", "diff"),
}


def pandas_features(df, ids, statistics):
    """The same columns with pandas, per window, in row order."""
    grouped = df.groupby(ids, sort=False)
    blocks = []
    for k in WINDOWS:
        rolling = grouped.rolling(k, min_periods=1)
        for stat in statistics:
            if stat == "diff":
                block = grouped.diff(k)
            elif stat == "ewm":
                block = grouped.ewm(span=k, adjust=False).mean().droplevel(0).sort_index()
            else:
                block = getattr(rolling, stat)().droplevel(0).sort_index()
            blocks.append(block.to_numpy())
    return np.hstack(blocks)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=1_000_000)
    parser.add_argument("--columns", type=int, default=5)
    parser.add_argument("--sequences", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    X = rng.normal(size=(args.rows, args.columns)).cumsum(axis=0)
    X[rng.random(X.shape) < 0.01] = np.nan
    ids = np.repeat(np.arange(args.sequences), -(-args.rows // args.sequences))[:args.rows]
    df = pd.DataFrame(X, columns=[f"s{j}" for j in range(args.columns)])
    print(f"{args.rows} rows x {args.columns} columns, {args.sequences} sequences, windows "
          f"{WINDOWS}, min_periods=1; median of {args.repeats} interleaved rounds")
    print(f"  {'statistics':28s} {'skautomata':>11s} {'pandas':>9s} {'ratio':>7s}")
    for label, statistics in CASES.items():
        wf = WindowFeatures(WINDOWS, statistics=statistics, keep_original=False)
        ours = wf.fit_transform(X, sequence_ids=ids)
        theirs = pandas_features(df, ids, statistics)
        # the same features, column by column (pandas' per-window blocks of all columns)
        order = np.arange(ours.shape[1]).reshape(args.columns, len(WINDOWS), len(statistics))
        assert np.allclose(ours[:, order.transpose(1, 2, 0).ravel()], theirs, rtol=1e-6,
                           atol=1e-6, equal_nan=True)
        times = interleaved_medians({
            "ours": lambda: wf.fit_transform(X, sequence_ids=ids),
            "pandas": lambda: pandas_features(df, ids, statistics)}, args.repeats)
        print(f"  {label:28s} {times['ours']:9.3f} s {times['pandas']:7.3f} s "
              f"{times['pandas'] / times['ours']:6.1f}x")
    wf = WindowFeatures(WINDOWS).fit(X)
    stream = wf.stream()
    rows = list(X[:20_000])
    stream.update(rows[0])
    print(f"  WindowStream.update, one row of {args.columns} columns, default statistics: "
          f"{per_update_us(stream.update, rows):.1f} us")


if __name__ == "__main__":
    main()
