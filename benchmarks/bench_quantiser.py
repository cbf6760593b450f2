"""Quantiser fit time on 200,000 rows x 5 features x 4 classes, against peers in the same run.

Run: python benchmarks/bench_quantiser.py [--rows 200000] [--repeats 3] [--small-repeats 30]

Target: fit in under 2 s on one core. Printed next to it, on the
same data: scikit-learn's KBinsDiscretizer (unsupervised, quantile bins) and
a decision-tree discretiser (one tree per feature, as many leaves as our
levels) -- the best supervised peer in our notes. Quality: accuracy of the
dominant class of each level on held-out rows, per feature, averaged.

Small fits: the paper's fold size (the first 1,141 rows of orchard tour 2,
5 signals, 4 zones, as a DataFrame), where per-call overhead rather than
the density work sets the time; KBinsDiscretizer fits the same rows (its
missing readings filled with the column median beforehand).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from sklearn.preprocessing import KBinsDiscretizer
from sklearn.tree import DecisionTreeClassifier

from _timing import median_time
from skautomata import OptimisedQuantiser
from skautomata.datasets import ORCHARD_SIGNALS, load_orchard_signals


def make_data(n, rng):
    y = rng.integers(0, 4, n)
    centres = np.array([[0.0, 1.0, 2.5, 4.0], [3.0, 0.0, 1.0, 2.0], [0.0, 0.0, 2.0, 2.0],
                        [1.0, 3.0, 1.0, 3.0], [0.0, 1.5, 3.0, 4.5]])
    X = centres[:, y].T + rng.normal(size=(n, 5))
    X[:, 2] += np.where(y == 1, rng.exponential(3.0, n), 0.0)  # a skewed class
    return X, y


def timed(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def majority_accuracy(train_levels, y, test_levels, y_test):
    accs = []
    for j in range(train_levels.shape[1]):
        n_levels = int(max(train_levels[:, j].max(), test_levels[:, j].max())) + 1
        counts = np.zeros((n_levels, 4))
        np.add.at(counts, (train_levels[:, j], y), 1)
        accs.append(np.mean(counts.argmax(axis=1)[test_levels[:, j]] == y_test))
    return float(np.mean(accs))


def small_fit(repeats):
    """Print the fit time at the paper's fold size, next to KBinsDiscretizer's."""
    frame = load_orchard_signals(as_frame=True).frame
    fold = frame[frame["tour_id"] == 2].iloc[:1141]
    X, y = fold[list(ORCHARD_SIGNALS)], fold["zone"].to_numpy()
    filled = X.fillna(X.median())  # KBinsDiscretizer takes no NaN (our NaN level)
    ours = median_time(lambda: OptimisedQuantiser().fit(X, y), repeats)
    with warnings.catch_warnings():  # tied readings: "bins whose width are too small"
        warnings.simplefilter("ignore", UserWarning)
        kbins = median_time(lambda: KBinsDiscretizer(
            n_bins=5, encode="ordinal", strategy="quantile",
            quantile_method="averaged_inverted_cdf").fit(filled), repeats)
    print(f"fit on {len(y):,} rows x {X.shape[1]} signals x {len(np.unique(y))} zones "
          f"(median of {repeats}): OptimisedQuantiser {ours * 1e3:.2f} ms, "
          f"KBinsDiscretizer (quantile) {kbins * 1e3:.2f} ms ({ours / kbins:.1f}x)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=200_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--small-repeats", type=int, default=30)
    args = parser.parse_args(argv)
    small_fit(args.small_repeats)
    rng = np.random.default_rng(0)
    X, y = make_data(args.rows, rng)
    X_test, y_test = make_data(50_000, rng)

    ours_time, ours = timed(lambda: OptimisedQuantiser().fit(X, y), args.repeats)
    levels = ours.n_levels_
    kb_time, kb = timed(lambda: KBinsDiscretizer(
        n_bins=int(levels.max()), encode="ordinal", strategy="quantile",
        quantile_method="averaged_inverted_cdf").fit(X), args.repeats)

    def tree_discretiser():
        return [DecisionTreeClassifier(max_leaf_nodes=max(int(n), 2), random_state=0)
                .fit(X[:, [j]], y) for j, n in enumerate(levels)]
    tree_time, trees = timed(tree_discretiser, args.repeats)

    def tree_levels(data):
        return np.column_stack([t.apply(data[:, [j]]) for j, t in enumerate(trees)])

    rows = [
        ("OptimisedQuantiser", ours_time,
         majority_accuracy(ours.transform(X), y, ours.transform(X_test), y_test)),
        ("KBinsDiscretizer (quantile)", kb_time,
         majority_accuracy(kb.transform(X).astype(int), y, kb.transform(X_test).astype(int),
                           y_test)),
        ("decision-tree discretiser", tree_time,
         majority_accuracy(tree_levels(X), y, tree_levels(X_test), y_test)),
    ]
    print(f"fit on {args.rows:,} rows x 5 features x 4 classes (median of {args.repeats}); "
          f"our levels per feature: {levels.tolist()}")
    for name, seconds, acc in rows:
        print(f"  {name:28s} {seconds:7.3f} s   held-out dominant-class accuracy {acc:.3f}")
    print(f"  target: OptimisedQuantiser under 2 s -> {ours_time:.3f} s "
          f"({2.0 / ours_time:.1f}x margin); vs decision tree {tree_time / ours_time:.2f}x")


if __name__ == "__main__":
    main()
