"""The cost of explain() against predict_proba, in the same run.

The orchard pipeline (quantiser on the five signals, the motion input) is
fitted on tours 1-5 of the built-in signal table, for the joint and the
independent output model; both methods then run on the automaton's own
input (the quantised rows of all six tours, as one batch of six sequences,
repeated to about 100,000 steps), timed alternately so that a slow spell of
a shared machine falls on all of them alike: predict_proba, explain with
``leave_out=False``, explain as it is called by default (``leave_out=True``:
the beliefs with each signal left out are computed when first read) and
explain followed by reading ``without`` (the left-out filters, all signals
in one compiled pass), in rounds in one order and then in the reverse
order. The joint model has no per-signal terms: its three explain rows do
the same work.

    python benchmarks/bench_explain.py [--repeats 5] [--steps 100000]
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np
import pandas as pd
from _timing import interleaved_medians

from skautomata.datasets import load_orchard_signals
from skautomata.orchard import make_orchard_pipeline


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--steps", type=int, default=100_000)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    data = load_orchard_signals(as_frame=True)
    X = data.data.assign(moving=data.moving)
    tours = np.asarray(data.sequence_id)
    zones = np.asarray(data.target)
    train = tours != 0
    copies = max(1, int(np.ceil(args.steps / len(X))))
    rows = []
    for output_model in ("joint", "independent"):
        model = make_orchard_pipeline(adjacency=None, output_model=output_model,
                                      output_weight=1.0, temporal_strength=1.0)
        model.fit(X[train], zones[train],
                  stochasticautomatonclassifier__sequence_ids=tours[train])
        automaton = model[-1]
        Xt = pd.concat([model[:-1].transform(X)] * copies, ignore_index=True)
        ids = np.concatenate([tours + 10 * c for c in range(copies)])
        calls = {"predict_proba": lambda: automaton.predict_proba(Xt, ids),
                 "explain, leave_out=False": lambda: automaton.explain(Xt, ids,
                                                                       leave_out=False),
                 "explain (default)": lambda: automaton.explain(Xt, ids),
                 "explain, then .without": lambda: automaton.explain(Xt, ids).without}
        # a call runs slower right after another explain (the allocator hands back the large
        # arrays it just freed page by page): the rounds run in both orders, their medians
        # averaged, so that no method always takes that place
        forward = interleaved_medians(calls, args.repeats)
        backward = interleaved_medians(dict(reversed(calls.items())), args.repeats)
        times = {name: (forward[name] + backward[name]) / 2 for name in calls}
        base = times["predict_proba"]
        for name, seconds in times.items():
            rows.append({"output model": output_model, "method": name, "steps": len(Xt),
                         "ms": 1e3 * seconds, "x predict_proba": seconds / base})
    print(pd.DataFrame(rows).to_string(index=False, float_format=lambda v: f"{v:.3g}"))


if __name__ == "__main__":
    main()
