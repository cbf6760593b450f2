"""Batch inference on two cores (``n_jobs=2``) against one (``n_jobs=1``), in the same run.

Run: python benchmarks/bench_n_jobs.py [--sequences 200] [--steps 5000] [--repeats 5]

An automaton with four states and three independent 4-level output columns
filters (``predict_proba``), smooths and decodes 200 sequences of 5,000
steps, then one sequence of the same total length. Each line prints the
median time with ``n_jobs=1`` and with ``n_jobs=2`` and their ratio.
Targets: the filter on many sequences at least 1.6x faster with two jobs,
and no slower on one sequence. The results are checked to be equal.
A loaded machine (other processes on the second core) shows less gain.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from _timing import median_time

from skautomata import StochasticAutomatonClassifier


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sequences", type=int, default=200)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    n = args.sequences * args.steps
    y = np.repeat(rng.integers(0, 4, n // 50 + 1), 50)[:n]
    X = np.where(rng.random((n, 3)) < 0.7, y[:, None], rng.integers(0, 4, (n, 3)))
    model = StochasticAutomatonClassifier(output_model="independent", output_weight=0.5)
    model.fit(X[:100_000], y[:100_000])
    print(f"{args.sequences} x {args.steps} steps, 4 states; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'call':<34}{'n_jobs=1':>10}{'n_jobs=2':>10}{'ratio':>8}")
    layouts = {"many": np.repeat(np.arange(args.sequences), args.steps), "one": None}
    for name, method in [("predict_proba", "predict_proba"),
                         ("predict_proba_smoothed", "predict_proba_smoothed"),
                         ("predict_viterbi", "predict_viterbi")]:
        for layout, ids in layouts.items():
            times, results = {}, {}
            for n_jobs in (1, 2):
                model.set_params(n_jobs=n_jobs)
                call = getattr(model, method)
                times[n_jobs] = median_time(lambda: call(X, sequence_ids=ids), args.repeats)
                results[n_jobs] = call(X, sequence_ids=ids)
            assert np.array_equal(results[1], results[2]), "n_jobs changed the results"
            label = f"{name} ({'one sequence' if ids is None else f'{args.sequences} seq.'})"
            print(f"{label:<34}{times[1] * 1e3:>8.0f}ms{times[2] * 1e3:>8.0f}ms"
                  f"{times[1] / times[2]:>7.2f}x")


if __name__ == "__main__":
    main()
