"""One online update with the automaton over HistGradientBoosting, at frame rate.

The recommended model for your own table -- the automaton over a
``HistGradientBoostingClassifier`` (default parameters) on the orchard's
five raw signals, the tractor's motion as input -- updated one raw row at a
time by ``RecursiveObserver``: loaded from the safe model file and in
memory (both evaluate the trees in the compiled kernel), against the same
observer evaluating the classifier through scikit-learn's own single-row
``predict_proba`` (the path before the compiled trees), scikit-learn's
single-row ``predict_proba`` alone (the peer: with its default threads,
and limited to one thread), and the paper's quantised
joint model. The output weight and temporal strength are fixed (1) to keep
the fit short; they do not change the cost of an update. Usage::

    python benchmarks/bench_hgb_update.py
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier
from threadpoolctl import threadpool_limits

from _timing import FRAME_BUDGET_US, per_update_us

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import OnlineEncoder
from skautomata.datasets import load_orchard_signals
from skautomata.inference import RecursiveObserver, load_model, save_model
from skautomata.orchard import make_orchard_pipeline

def main():
    data = load_orchard_signals(as_frame=True)
    X = data.data.assign(moving=data.moving)
    ids = np.asarray(data.sequence_id)
    train = ids != 0
    hgb = StochasticAutomatonClassifier(
        output_model=HistGradientBoostingClassifier(random_state=0), input_features=["moving"],
        output_weight=1.0, temporal_strength=1.0)
    quantised = make_orchard_pipeline(adjacency=None, output_weight=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hgb.fit(X[train], data.target[train], sequence_ids=ids[train])
        quantised.fit(X[train], data.target[train],
                      stochasticautomatonclassifier__sequence_ids=ids[train])
    classifier = hgb.behaviour_.output_model.estimator_
    n_trees = sum(len(iteration) for iteration in classifier._predictors)
    rows = list(X[~train].to_numpy()[:2000])
    slow_rows = rows[:50]
    loaded = load_model(save_model(hgb, Path(tempfile.mkdtemp()) / "hgb.npz"))
    in_memory = RecursiveObserver(hgb)
    through_sklearn = RecursiveObserver(hgb)
    through_sklearn._encoder = OnlineEncoder(hgb.behaviour_.output_model)
    joint = RecursiveObserver(quantised)
    for obs in (loaded, in_memory, through_sklearn, joint):
        obs.update(rows[0])  # compile / load the kernels

    def sklearn_row(row):
        return classifier.predict_proba(row[None, :5])

    results = {
        "HGB automaton, loaded from the model file (compiled trees)":
            per_update_us(loaded.update, rows),
        "HGB automaton, in memory (compiled trees)": per_update_us(in_memory.update, rows),
        "HGB automaton through scikit-learn's predict_proba (before)":
            per_update_us(through_sklearn.update, slow_rows),
        "quantised joint automaton (the paper's)": per_update_us(joint.update, rows),
        "peer: scikit-learn HistGradientBoosting predict_proba, one row":
            per_update_us(sklearn_row, slow_rows),
    }
    with threadpool_limits(1):
        results["peer, limited to one thread (threadpool_limits(1))"] = \
            per_update_us(sklearn_row, slow_rows)
    expected = hgb.predict_proba(X[~train][:len(rows)])
    loaded.reset()
    online = np.array([loaded.update(row).copy() for row in rows])
    print(f"one update from a raw row (5 signals + motion, 4 zones), HistGradientBoosting of "
          f"{classifier.n_iter_} iterations x {len(classifier._predictors[0])} trees = {n_trees} "
          f"trees; median of 5 passes over {len(rows)} rows ({len(slow_rows)} for the slow ones); "
          f"frame budget of a 70 Hz laser: {FRAME_BUDGET_US:.0f} us")
    for name, us in results.items():
        print(f"  {name:64s} {us:8.1f} us   {us / FRAME_BUDGET_US:.4f} of the frame budget")
    ours = results["HGB automaton, loaded from the model file (compiled trees)"]
    for name in ("peer: scikit-learn HistGradientBoosting predict_proba, one row",
                 "peer, limited to one thread (threadpool_limits(1))"):
        print(f"  a whole update with the compiled trees is {results[name] / ours:.0f}x faster "
              f"than the {name.split(':')[0]} ({results[name]:.0f} us)")
    print(f"  loaded observer against the batch predict_proba: max difference "
          f"{np.max(np.abs(online - expected)):.1e}")


if __name__ == "__main__":
    main()
