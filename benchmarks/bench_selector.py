"""The model selector's cost against a single HistGradientBoosting fit, and what it buys.

Run: python benchmarks/bench_selector.py [--repeats 3] [--rows 100000]

On the built-in orchard table (tours 1-5 for training, tour 0 held out),
where the data home has them the wall-following and occupancy sequences
(first half of the blocks for training, the rest held out), and a synthetic
table of ``--rows`` rows (five noisy signals of four sticky states, 100
sequences; first half for training), the same run times
``SequenceModelSelector().fit`` and ``HistGradientBoostingClassifier().fit``
on the same rows, on one core (``n_jobs=None``, every thread pool limited to
one thread) and on all cores (the defaults), and prints the ratio (targets:
at most 5 on one core, at most 3 on all) with the held-out accuracy and
log-loss of the selector's choice, of the frame classifier alone and of the
automaton over it. Each data set's choice is printed twice, with every
candidate's mean held-out score: scored as the selector scores it (an
automaton from its own cross-fit) and fold by fold (every candidate fitted
on every fold's training rows, its choices made inside: each candidate
behind a step of its own, which the selector cannot see through), the way
every candidate was scored before the cross-fit was shared; the fold-by-fold
fit is timed too (once, on one core). The last two lines of each data set time the
classifier fits that nested held-out scores of the automaton over gradient
boosting cannot do without (on one core: one fit on the rows outside each of
the 3 folds, one on the rows outside each pair of folds), the floor of its
cost whatever else is shared, and the same fits on every core (joblib
processes, each fit on its share of the cores), against the all-cores fit.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from joblib import Parallel, delayed
from sklearn.base import clone
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer
from threadpoolctl import threadpool_limits
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.metrics import log_loss

from skautomata import StochasticAutomatonClassifier
from skautomata._sequences import held_out_folds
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


def _synthetic(rows):
    rng = np.random.default_rng(0)
    y = np.repeat(rng.integers(0, 4, rows // 40 + 1), 40)[:rows]
    X = rng.normal(y[:, None] * np.array([1.0, 0.6, 0.3, 0.0, -0.5]), 1.5, (rows, 5))
    ids = np.arange(rows) * 100 // rows                # 100 contiguous sequences
    return f"synthetic {rows:.0e}", X, y, ids, ids < 50, None


def _time(fit, repeats, one_core=False):
    times = []
    for _ in range(repeats):
        with threadpool_limits(1 if one_core else None):
            start = time.perf_counter()
            model = fit()
            times.append(time.perf_counter() - start)
    return model, float(np.median(times))


def _fold_by_fold(selector, X):
    """The selector's candidates each behind a step of its own: fitted on every fold."""
    candidates = selector._candidates(X)
    return {name: make_pipeline(FunctionTransformer(), model)
            for name, model in candidates.items()}


def _nested_fits(X, y, ids, cv=3, n_jobs=None):
    """The classifier fits that nested held-out scores need at least, on the selector's
    folds: one on the rows outside each fold, one on the rows outside each pair of folds;
    on ``n_jobs`` joblib processes (None: one after the other, here)."""
    folds, _ = held_out_folds(ids, len(y), cv)
    fold = np.empty(len(y), dtype=np.int64)
    for f, (_, test) in enumerate(folds):
        fold[test] = f
    parts = [[f] for f in range(cv)] + [[j, k] for j in range(cv) for k in range(j + 1, cv)]
    take = (lambda rows: X[rows]) if isinstance(X, np.ndarray) else \
        (lambda rows: X.iloc[rows])

    def fit_one(part):
        rows = np.flatnonzero(~np.isin(fold, part))
        return HistGradientBoostingClassifier().fit(take(rows), y[rows])

    def fit_all():
        if n_jobs is None:
            return [fit_one(part) for part in parts]
        return Parallel(n_jobs=n_jobs)(delayed(fit_one)(part) for part in parts)
    return len(parts), fit_all


def _choice(selector):
    results = selector.cv_results_
    scores = ", ".join(f"{name} {score:.4f}" for name, score in
                       zip(results["candidate"], results["mean_test_score"]))
    return f"{selector.best_name_} ({scores})"


def _scores(model, X, y, ids):
    kwargs = {} if isinstance(model, HistGradientBoostingClassifier) else {"sequence_ids": ids}
    proba = model.predict_proba(X, **kwargs)
    accuracy = float(np.mean(np.asarray(model.classes_)[proba.argmax(axis=1)] == y))
    return accuracy, float(log_loss(y, proba, labels=model.classes_))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rows", type=float, default=1e5)
    args = parser.parse_args(argv)
    sets = [_orchard()]
    for name, load in (("wall_following", load_wall_following), ("occupancy", load_occupancy)):
        try:
            sets.append(_blocks(name, load))
        except DataDownloadError as exc:
            print(f"{name}: skipped ({str(exc)[:80]}...)")
    sets.append(_synthetic(int(args.rows)))
    print(f"{'data':17s} {'model':34s} {'fit s':>7s} {'x HGB':>6s} {'accuracy':>9s} "
          f"{'log-loss':>9s}")
    choices = []
    for name, X, y, ids, train, inputs in sets:
        take = (lambda rows: X[rows]) if isinstance(X, np.ndarray) else \
            (lambda rows: X.iloc[np.flatnonzero(rows)])
        Xtr, Xte, ytr, yte = take(train), take(~train), y[train], y[~train]
        raw_tr = Xtr if inputs is None else Xtr.drop(columns=inputs)
        raw_te = Xte if inputs is None else Xte.drop(columns=inputs)
        rows = []
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for cores, one_core, n_jobs in (("1 core", True, None), ("all cores", False, -1)):
                hgb, t_hgb = _time(lambda: clone(HistGradientBoostingClassifier()).fit(
                    raw_tr, ytr), args.repeats, one_core)
                over, t_over = _time(lambda: StochasticAutomatonClassifier(
                    output_model=HistGradientBoostingClassifier(), input_features=inputs,
                    n_jobs=n_jobs).fit(Xtr, ytr, sequence_ids=ids[train]), args.repeats,
                    one_core)
                selector, t_sel = _time(lambda: SequenceModelSelector(
                    input_features=inputs, n_jobs=n_jobs).fit(Xtr, ytr,
                                                              sequence_ids=ids[train]),
                    args.repeats, one_core)
                rows += [(f"HistGradientBoosting, {cores}", hgb, t_hgb, t_hgb, raw_te),
                         (f"automaton over it, {cores}", over, t_over, t_hgb, Xte),
                         (f"selector, {cores}", selector, t_sel, t_hgb, Xte)]
            folded, t_folded = _time(lambda: SequenceModelSelector(
                _fold_by_fold(selector, Xtr), n_jobs=None).fit(Xtr, ytr,
                                                               sequence_ids=ids[train]),
                1, True)
            rows.append(("selector fold by fold, 1 core", folded, t_folded, rows[0][3], Xte))
            n_fits, fit_all = _nested_fits(raw_tr, ytr, ids[train])
            _, t_nested = _time(fit_all, args.repeats, True)
            _, fit_all = _nested_fits(raw_tr, ytr, ids[train], n_jobs=-1)
            _, t_nested_all = _time(fit_all, args.repeats)
        for label, model, seconds, t_hgb, X_test in rows:
            accuracy, loss = _scores(model, X_test, yte, ids[~train])
            print(f"{name:17s} {label:34s} {seconds:7.2f} {seconds / t_hgb:6.1f} "
                  f"{accuracy:9.3f} {loss:9.3f}")
        print(f"{name:17s} {f'its {n_fits} nested-score fits, 1 core':34s} {t_nested:7.2f} "
              f"{t_nested / rows[0][3]:6.1f}")
        print(f"{name:17s} {f'its {n_fits} nested-score fits, all cores':34s} "
              f"{t_nested_all:7.2f} {t_nested_all / rows[3][3]:6.1f}")
        choices.append((name, _choice(selector), _choice(folded)))
    print()
    for name, shared, folded in choices:
        print(f"{name}: chosen {shared}")
        print(f"{'':{len(name)}s}  fold by fold: {folded}")


if __name__ == "__main__":
    main()
