"""Observer throughput against hmmlearn, and fit/predict time against AdaBoost and an RBF SVC.

Run: python benchmarks/bench_observer.py [--steps 1000000] [--repeats 5] [--states 2,4,8,16]

1. For 2, 4, 8 and 16 states, an automaton whose L factorises (independent
   outputs, one output column of 16 symbols) is copied into hmmlearn's
   CategoricalHMM; the joint automaton (the paper's, two 4-level columns of
   the same symbols) runs on the same data. On one 1,000,000-step sequence
   we time our causal filter (``predict_proba``, everything included:
   validation, symbol encoding, compiled forward pass), smoother and Viterbi
   against hmmlearn's ``score``, ``predict_proba`` and ``decode``.
   Targets at 4 states: filter >= 10x, smoother and Viterbi >= 5x.
2. Quantiser + automaton fit and predict on 1,141 x 5 samples (the paper's
   fold size) next to AdaBoost with 10 stumps and an RBF SVC.
   Target: faster than both at fit and at predict.

Times are the median of ``--repeats`` runs in this process, after one
warm-up call (numba's compiled kernels load from the on-disk cache).
"""

from __future__ import annotations

import argparse

import numpy as np
from hmmlearn.hmm import CategoricalHMM
from sklearn.ensemble import AdaBoostClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier

from _timing import median_time

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier


def _models(n_states, rng, n_train=20000):
    """A sticky chain with two 4-level output columns, its two automata and hmmlearn's copy.

    hmmlearn's CategoricalHMM gets the independent automaton's parameters over
    the joint symbols (one output column of 16 values), so both libraries run
    the same arithmetic per step; the joint automaton is timed on the same data.
    """
    reference = CategoricalHMM(n_components=n_states, n_features=16, random_state=0)
    reference.startprob_ = np.full(n_states, 1 / n_states)
    reference.transmat_ = 0.9 * np.eye(n_states) + 0.1 / n_states
    reference.emissionprob_ = rng.dirichlet(np.ones(16), size=n_states)
    symbols, y = reference.sample(n_train, random_state=1)
    one = StochasticAutomatonClassifier(output_model="independent",
                                        output_weight=1.0).fit(symbols, y)
    joint = StochasticAutomatonClassifier(output_model="joint", output_weight=1.0)
    joint.fit(np.column_stack([symbols[:, 0] // 4, symbols[:, 0] % 4]), y)
    hmm = CategoricalHMM(n_components=n_states, n_features=len(one.output_values_[0]) + 1)
    hmm.startprob_ = one.initial_distribution_
    hmm.transmat_ = one.transition_matrix_[0]
    hmm.emissionprob_ = one.emission_probabilities_[0].T
    return reference, one, joint, hmm


def observer_throughput(n_steps, repeats, rng, states=(2, 4, 8, 16)):
    """Filter, smoother and Viterbi against hmmlearn, both output models, several state counts."""
    print(f"observer, {n_steps:,} steps (median of {repeats}); ratio = hmmlearn time / ours")
    print(f"  {'states':>6} {'model':11} {'filter':>9} {'ratio':>6} {'smoother':>9} {'ratio':>6} "
          f"{'Viterbi':>9} {'ratio':>6}   hmmlearn score / predict_proba / decode")
    ratios = {}
    for n_states in states:
        reference, one, joint, hmm = _models(n_states, rng)
        X, _ = reference.sample(n_steps, random_state=2)
        assert np.isclose(one.score_samples(X[:5000]).sum(), hmm.score(X[:5000]))
        theirs = [median_time(lambda: hmm.score(X), repeats),
                  median_time(lambda: hmm.predict_proba(X), repeats),
                  median_time(lambda: hmm.decode(X), repeats)]
        X_joint = np.column_stack([X[:, 0] // 4, X[:, 0] % 4])
        for name, model, data in (("independent", one, X), ("joint", joint, X_joint)):
            ours = [median_time(lambda: model.predict_proba(data), repeats),
                    median_time(lambda: model.predict_proba_smoothed(data), repeats),
                    median_time(lambda: model.predict_viterbi(data), repeats)]
            r = [t / o for t, o in zip(theirs, ours)]
            ratios[(n_states, name)] = r
            print(f"  {n_states:>6} {name:11} {ours[0] * 1e3:7.1f}ms {r[0]:5.1f}x "
                  f"{ours[1] * 1e3:7.1f}ms {r[1]:5.1f}x {ours[2] * 1e3:7.1f}ms {r[2]:5.1f}x   "
                  f"{theirs[0] * 1e3:.0f} / {theirs[1] * 1e3:.0f} / {theirs[2] * 1e3:.0f} ms")
    print("  targets at 4 states: filter >= 10x, smoother >= 5x, Viterbi >= 5x")
    return ratios


def small_fit_predict(repeats, rng):
    n, n_states = 1141, 4
    y = np.repeat(np.arange(n_states), n // n_states + 1)[:n]
    X = rng.normal(size=(n, 5)) + y[:, None] * np.array([1.0, -0.5, 0.8, 0.3, 1.2])
    methods = {
        "quantiser + automaton": make_pipeline(OptimisedQuantiser(),
                                               StochasticAutomatonClassifier()),
        "AdaBoost (10 stumps)": AdaBoostClassifier(DecisionTreeClassifier(max_depth=1),
                                                   n_estimators=10, random_state=0),
        "SVC (RBF)": make_pipeline(StandardScaler(), SVC(kernel="rbf")),
    }
    print(f"fit / predict on {n} x 5 samples, {n_states} states (median of {repeats}):")
    results = {}
    for name, model in methods.items():
        fit = median_time(lambda: model.fit(X, y), repeats)
        predict = median_time(lambda: model.predict(X), repeats)
        results[name] = (fit, predict)
        print(f"  {name:24s} fit {fit * 1e3:8.2f} ms   predict {predict * 1e3:8.2f} ms")
    ours = results["quantiser + automaton"]
    for name in list(methods)[1:]:
        fit, predict = results[name]
        print(f"  vs {name:21s} fit ratio {fit / ours[0]:6.2f} x   predict ratio "
              f"{predict / ours[1]:6.2f} x   (target > 1)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--states", default="2,4,8,16")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    observer_throughput(args.steps, args.repeats, rng,
                        tuple(int(s) for s in args.states.split(",")))
    small_fit_predict(args.repeats, rng)


if __name__ == "__main__":
    main()
