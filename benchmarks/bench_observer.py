"""Observer throughput against hmmlearn, and fit/predict time against AdaBoost and an RBF SVC.

Run: python benchmarks/bench_observer.py [--steps 1000000] [--repeats 5]

1. One 4-state automaton whose L factorises (independent outputs, one output
   column of 8 levels, no inputs) is copied into hmmlearn's CategoricalHMM.
   On the same 1,000,000-step sequence we time our causal filter
   (``predict_proba``, everything included: validation, symbol encoding,
   compiled forward pass) against hmmlearn's compiled forward pass
   (``CategoricalHMM.score``). Target: at least 10x hmmlearn's throughput.
2. Quantiser + automaton fit and predict on 1,141 x 5 samples (the paper's
   fold size) next to AdaBoost with 10 stumps and an RBF SVC.
   Target: faster than both at fit and at predict.

Times are the median of ``--repeats`` runs in this process, after one
warm-up call (numba's compiled kernels load from the on-disk cache).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from hmmlearn.hmm import CategoricalHMM
from sklearn.ensemble import AdaBoostClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier


def median_time(fn, repeats):
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def observer_throughput(n_steps, repeats, rng):
    reference = CategoricalHMM(n_components=4, n_features=8, random_state=0)
    reference.startprob_ = np.full(4, 0.25)
    reference.transmat_ = 0.9 * np.eye(4) + 0.025
    reference.emissionprob_ = rng.dirichlet(np.ones(8), size=4)
    X_train, y_train = reference.sample(20000, random_state=1)
    automaton = StochasticAutomatonClassifier(output_model="independent",
                                              output_weight=1.0).fit(X_train, y_train)
    R = len(automaton.output_values_[0])
    hmm = CategoricalHMM(n_components=4, n_features=R + 1)
    hmm.startprob_ = automaton.initial_distribution_
    hmm.transmat_ = automaton.transition_matrix_[0]
    hmm.emissionprob_ = automaton.emission_probabilities_[0].T
    X, _ = reference.sample(n_steps, random_state=2)

    ours = median_time(lambda: automaton.predict_proba(X), repeats)
    theirs = median_time(lambda: hmm.score(X), repeats)
    # same model, same numbers: the filtered log-likelihood equals hmmlearn's score
    assert np.isclose(automaton.score_samples(X[:5000]).sum(), hmm.score(X[:5000]))
    print(f"observer, {n_steps:,} steps, 4 states:")
    print(f"  skautomata predict_proba  {ours * 1e3:8.1f} ms  {n_steps / ours / 1e6:7.1f} M steps/s")
    print(f"  hmmlearn score (forward)  {theirs * 1e3:8.1f} ms  {n_steps / theirs / 1e6:7.1f} M steps/s")
    print(f"  throughput ratio          {theirs / ours:8.1f} x   (target >= 10)")
    return theirs / ours


def small_fit_predict(repeats, rng):
    n, n_states = 1141, 4
    y = np.repeat(np.arange(n_states), n // n_states + 1)[:n]
    X = rng.normal(size=(n, 5)) + y[:, None] * np.array([1.0, -0.5, 0.8, 0.3, 1.2])
    methods = {
        "quantiser + automaton": make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier()),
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
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    observer_throughput(args.steps, args.repeats, rng)
    small_fit_predict(args.repeats, rng)


if __name__ == "__main__":
    main()
