"""The model selector's cost against a single HistGradientBoosting fit, and what it buys.

Run: python benchmarks/bench_selector.py [--repeats 3]

On the built-in orchard table (tours 1-5 for training, tour 0 held out) and,
where the data home has them, the wall-following and occupancy sequences
(first half of the blocks for training, the rest held out), the same run
times ``SequenceModelSelector().fit`` (every default candidate on 3 folds of
whole training sequences, then the refit of the chosen one) and
``HistGradientBoostingClassifier().fit`` on the same rows, and prints the
ratio with the held-out accuracy and log-loss of the selector's choice, of
the frame classifier alone and of the automaton over it.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from sklearn.base import clone
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.metrics import log_loss

from skautomata import StochasticAutomatonClassifier
from skautomata.datasets import DataDownloadError, load_occupancy, load_orchard_signals
from skautomata.datasets import load_wall_following
from skautomata.model_selection import SequenceModelSelector


def _orchard():
    data = load_orchard_signals(as_frame=True)
    X = data.data.assign(moving=data.moving)
    ids = np.asarray(data.sequence_id)
    train = ids != 0
    return "orchard", X, np.asarray(data.target), ids, train, ["moving"]


def _blocks(name, load):
    data = load()
    X, y = np.asarray(data.data, dtype=float), np.asarray(data.target)
    ids = np.arange(len(y)) * 10 // len(y)            # ten contiguous blocks
    return name, X, y, ids, ids < 5, None


def _time(fit, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        model = fit()
        times.append(time.perf_counter() - start)
    return model, float(np.median(times))


def _scores(model, X, y, ids):
    kwargs = {} if isinstance(model, HistGradientBoostingClassifier) else {"sequence_ids": ids}
    proba = model.predict_proba(X, **kwargs)
    accuracy = float(np.mean(np.asarray(model.classes_)[proba.argmax(axis=1)] == y))
    return accuracy, float(log_loss(y, proba, labels=model.classes_))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    sets = [_orchard()]
    for name, load in (("wall_following", load_wall_following), ("occupancy", load_occupancy)):
        try:
            sets.append(_blocks(name, load))
        except DataDownloadError as exc:
            print(f"{name}: skipped ({str(exc)[:80]}...)")
    print(f"{'data':15s} {'model':28s} {'fit s':>7s} {'x HGB':>6s} {'accuracy':>9s} "
          f"{'log-loss':>9s}")
    for name, X, y, ids, train, inputs in sets:
        take = (lambda rows: X[rows]) if isinstance(X, np.ndarray) else \
            (lambda rows: X.iloc[np.flatnonzero(rows)])
        Xtr, Xte, ytr, yte = take(train), take(~train), y[train], y[~train]
        raw_tr = Xtr if inputs is None else Xtr.drop(columns=inputs)
        raw_te = Xte if inputs is None else Xte.drop(columns=inputs)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            hgb, t_hgb = _time(lambda: clone(HistGradientBoostingClassifier()).fit(raw_tr, ytr),
                               args.repeats)
            over, t_over = _time(lambda: StochasticAutomatonClassifier(
                output_model=HistGradientBoostingClassifier(), input_features=inputs).fit(
                    Xtr, ytr, sequence_ids=ids[train]), args.repeats)
            selector, t_sel = _time(lambda: SequenceModelSelector(input_features=inputs).fit(
                Xtr, ytr, sequence_ids=ids[train]), args.repeats)
        rows = [("HistGradientBoosting alone", hgb, t_hgb, raw_te),
                ("automaton over it", over, t_over, Xte),
                (f"selector ({selector.best_name_})", selector, t_sel, Xte)]
        for label, model, seconds, X_test in rows:
            accuracy, loss = _scores(model, X_test, yte, ids[~train])
            print(f"{name:15s} {label:28s} {seconds:7.2f} {seconds / t_hgb:6.1f} "
                  f"{accuracy:9.3f} {loss:9.3f}")


if __name__ == "__main__":
    main()
