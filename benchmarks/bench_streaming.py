"""One online update of a quantiser + automaton pipeline, from raw signal values.

Prints the time of ``RecursiveObserver.update`` (Python, one core) for the
joint and the independent output model against the 14 ms frame budget of a
70 Hz laser, and against the same update done with hmmlearn: the quantised
symbol looked up by the pipeline's quantiser, then ``CategoricalHMM`` scoring
one step from the carried belief (hmmlearn has no online update, so the
prediction is passed as ``startprob_``). Usage::

    python benchmarks/bench_streaming.py
"""

from __future__ import annotations

import warnings

from hmmlearn.hmm import CategoricalHMM
from sklearn.pipeline import make_pipeline

from _timing import FRAME_BUDGET_US, per_update_us

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import make_quantisation_demo
from skautomata.inference import RecursiveObserver

def hmmlearn_update(pipe):
    """The same online step with hmmlearn: quantise, one-step forward from the belief."""
    automaton = pipe[-1]
    emission = automaton.behaviour_.output_model
    hmm = CategoricalHMM(n_components=len(automaton.classes_))
    hmm.transmat_ = automaton.transition_matrix_[0]
    hmm.emissionprob_ = emission.tables[0].T / emission.tables[0].T.sum(axis=1, keepdims=True)
    hmm.n_features = hmm.emissionprob_.shape[1]
    belief = {"prediction": automaton.initial_distribution_.copy()}
    quantiser = pipe[0]

    def update(row):
        level = quantiser.transform(row[None])
        hmm.startprob_ = belief["prediction"]
        post = hmm.predict_proba(level[:, :1])
        belief["prediction"] = post[0] @ hmm.transmat_
        return post[0]
    return update


def main():
    X, y = make_quantisation_demo(6000, random_state=0)
    rows = list(X[4000:6000])
    print(f"one update from raw signals (2 signals, 3 states), {len(rows)} rows, "
          f"median of 5 passes; frame budget of a 70 Hz laser: {FRAME_BUDGET_US:.0f} us")
    for output_model in ("joint", "independent"):
        pipe = make_pipeline(OptimisedQuantiser(),
                             StochasticAutomatonClassifier(output_model=output_model))
        pipe.fit(X[:4000], y[:4000])
        obs = RecursiveObserver(pipe)
        obs.update(rows[0])  # compile / load the kernel
        us = per_update_us(obs.update, rows)
        print(f"  skautomata RecursiveObserver.update ({output_model:11s}) {us:7.1f} us   "
              f"{us / FRAME_BUDGET_US:.4f} of the frame budget")
    one_column = make_pipeline(OptimisedQuantiser(),
                               StochasticAutomatonClassifier(output_model="independent"))
    one_column.fit(X[:4000, :1], y[:4000])
    ours = RecursiveObserver(one_column)
    ours.update(X[4000, :1])
    rows1 = list(X[4000:6000, :1])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = hmmlearn_update(one_column)
        ref(rows1[0])
        theirs = per_update_us(ref, rows1)
    mine = per_update_us(ours.update, rows1)
    print(f"  one signal, independent: skautomata {mine:.1f} us, hmmlearn {theirs:.1f} us, "
          f"ratio {theirs / mine:.1f}x")


if __name__ == "__main__":
    main()
