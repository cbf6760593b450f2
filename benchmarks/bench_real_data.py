"""The automaton against frame classifiers on real sequential data (issue 8).

Data (from the shared data folder, see ``../shared/data/README.md``):

``wall_following``
    UCI Wall-Following Robot Navigation: 24 ultrasonic ranges, 4 actions,
    one recording of 5,456 rows cut into contiguous blocks of 500 rows.
``occupancy``
    UCI Occupancy Detection: 5 signals, room occupied or not; the three
    files (training, test, test2: 20,560 rows) are separate recordings,
    each cut into contiguous blocks of 1,000 rows (no block straddles two
    files).

Protocol: blocked 5x2 cross-validation (:func:`skautomata.benchmark.blocked_splits`):
the blocks are split into two halves by ``GroupKFold(2, shuffle=True)`` for
five seeds; every method is trained on one half and tested on the other.
Sequence models get ``sequence_ids`` = block id in ``fit`` and in
``predict_proba`` (each block is its own sequence, filtered causally from
its first row). Every method sees the same columns (all signals; the data
have no NaN). One ``random_state`` seeds the splits and every estimator.
Every method runs single-threaded by default (``--threads``), so that fit
times compare.

Methods (a dict of builders; a method whose construction or fit raises
``TypeError``/``ValueError`` -- e.g. an API that is not there yet -- is
reported as skipped and the run goes on):

* frame classifiers: ``hgb`` (HistGradientBoosting), ``svm_rbf`` and
  ``svm_linear`` (standardised features, sigmoid-calibrated
  ``CalibratedClassifierCV(..., ensemble=False)``, default C),
  ``adaboost`` (10 stumps);
* the paper's pipeline ``OptimisedQuantiser() -> StochasticAutomatonClassifier()``:
  ``automaton_paper`` (joint, ``output_weight=1``: the paper's automaton),
  ``automaton_joint`` and ``automaton_independent`` (the defaults,
  ``output_weight="auto"``);
* the automaton over a frame classifier on the raw signals, the same
  estimator as the frame baseline of that name:
  ``StochasticAutomatonClassifier(output_model=<frame classifier>)``,
  ``automaton_hgb`` and ``automaton_svm_linear`` (``output_weight="auto"``),
  ``automaton_hgb_w1`` (``output_weight=1``).

Printed per data set: accuracy, log-loss and expected calibration error
(mean ± std over the folds), fit time, and for every automaton row the mean
paired difference against the best frame baseline (by accuracy) of the same
run. Usage::

    python benchmarks/bench_real_data.py            # full run
    python benchmarks/bench_real_data.py --quick    # smoke run, under a minute
    python benchmarks/bench_real_data.py --data-dir path/to/data --datasets occupancy
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from sklearn.calibration import CalibratedClassifierCV
from sklearn.exceptions import ConvergenceWarning
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC, LinearSVC
from threadpoolctl import threadpool_limits

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.automaton import UnseenSymbolWarning
from skautomata.benchmark import (blocked_splits, expected_calibration_error, make_methods,
                                  multiclass_log_loss)
from skautomata.datasets import get_data_home, load_occupancy, load_wall_following

#: Rows per block of the blocked protocol (the issue's choice), and in --quick runs.
BLOCK_SIZES = {"wall_following": 500, "occupancy": 1000}
QUICK_BLOCK_SIZE = 250
QUICK_MAX_ROWS = 2500


@dataclass
class MethodResult:
    """Per-fold scores of one method on one data set."""

    name: str
    kind: str
    accuracy: list = field(default_factory=list)
    log_loss: list = field(default_factory=list)
    ece: list = field(default_factory=list)
    fit_time: list = field(default_factory=list)
    skipped: str | None = None


# --------------------------------------------------------------------------- data


def load_dataset(name, data_dir=None, max_rows=None):
    """Signals, labels and recording ids of a shared data set, in time order.

    Parameters
    ----------
    name : {"wall_following", "occupancy"}
        Data set.
    data_dir : str or Path, optional
        The shared data folder (default: :func:`skautomata.datasets.get_data_home`).
    max_rows : int, optional
        Keep only the first ``max_rows`` rows (a smoke run).

    Returns
    -------
    X : ndarray of shape (n, n_signals)
    y : ndarray of shape (n,)
    recordings : ndarray of shape (n,) or None
        Separate recordings (occupancy files); blocks never straddle two.

    Examples
    --------
    >>> if (get_data_home() / "wall_following").is_dir():
    ...     X, y, rec = load_dataset("wall_following", max_rows=10)
    ...     print(X.shape, rec)
    ... else:
    ...     print((10, 24), None)
    (10, 24) None
    """
    folder = get_data_home(data_dir)
    if name == "wall_following":
        b = load_wall_following(folder / "wall_following")
        X, y, rec = np.asarray(b.data), np.asarray(b.target), None
    elif name == "occupancy":
        b = load_occupancy(folder / "occupancy", subset="all")
        X, y, rec = np.asarray(b.data), np.asarray(b.target), np.asarray(b.sequence_ids)
    else:
        raise ValueError(f"unknown data set {name!r}: use one of {', '.join(BLOCK_SIZES)}")
    if max_rows is not None:
        X, y = X[:max_rows], y[:max_rows]
        rec = None if rec is None else rec[:max_rows]
    return X, y, rec


# --------------------------------------------------------------------------- methods


def _calibrated_svm(svm):
    return make_pipeline(StandardScaler(), CalibratedClassifierCV(svm, ensemble=False))


def method_builders(*, quick=False, random_state=0):
    """The compared methods: ``name -> (kind, build)``.

    ``kind`` is ``"frame"`` (a per-row classifier), ``"quantised"`` (the
    paper's pipeline: quantiser then automaton, ids routed to the automaton)
    or ``"sequence"`` (an automaton on the raw signals). ``build()`` returns
    an unfitted estimator.

    Parameters
    ----------
    quick : bool, default=False
        Smaller gradient boosting (a smoke run).
    random_state : int, default=0
        Seed of every randomised estimator.

    Returns
    -------
    builders : dict

    Examples
    --------
    >>> builders = method_builders(quick=True)
    >>> builders["hgb"][0], builders["automaton_joint"][0]
    ('frame', 'quantised')
    """
    rs = random_state

    def registry(name):
        (method,) = make_methods([name], quick=quick, random_state=rs)
        return method.estimator

    def paper(output_model, weight="auto"):
        return make_pipeline(OptimisedQuantiser(),
                             StochasticAutomatonClassifier(output_model=output_model,
                                                           output_weight=weight))

    def over(frame, weight="auto"):
        # the same classifier as the frame baseline of that name, filtered over time
        return StochasticAutomatonClassifier(output_model=frame(), output_weight=weight)

    frames = {
        "hgb": lambda: registry("hgb"),
        "svm_rbf": lambda: _calibrated_svm(SVC(kernel="rbf", random_state=rs)),
        "svm_linear": lambda: _calibrated_svm(LinearSVC(random_state=rs)),
        "adaboost": lambda: registry("adaboost"),
    }
    return {
        **{name: ("frame", make) for name, make in frames.items()},
        "automaton_paper": ("quantised", lambda: paper("joint", 1.0)),
        "automaton_joint": ("quantised", lambda: paper("joint")),
        "automaton_independent": ("quantised", lambda: paper("independent")),
        "automaton_hgb": ("sequence", lambda: over(frames["hgb"])),
        "automaton_hgb_w1": ("sequence", lambda: over(frames["hgb"], 1.0)),
        "automaton_svm_linear": ("sequence", lambda: over(frames["svm_linear"])),
    }


def _fit_predict(kind, est, X_train, y_train, ids_train, X_test, ids_test):
    if kind == "frame":
        est.fit(X_train, y_train)
        t = time.perf_counter()
        return est.predict_proba(X_test), est.classes_, t
    if kind == "quantised":
        est.fit(X_train, y_train, stochasticautomatonclassifier__sequence_ids=ids_train)
        t = time.perf_counter()
        Xq = est[:-1].transform(X_test)
        return est[-1].predict_proba(Xq, sequence_ids=ids_test), est[-1].classes_, t
    est.fit(X_train, y_train, sequence_ids=ids_train)
    t = time.perf_counter()
    return est.predict_proba(X_test, sequence_ids=ids_test), est.classes_, t


def _aligned(proba, classes, labels):
    """Probabilities with one column per label of the whole data (0 for unseen classes)."""
    out = np.zeros((proba.shape[0], len(labels)))
    out[:, np.searchsorted(labels, classes)] = proba
    return out


# --------------------------------------------------------------------------- run


def run_dataset(name, X, y, recordings, *, block_size, n_repeats=5, random_state=0,
                quick=False, methods=None, log=print):
    """All methods on one data set under blocked 5x2 CV.

    Parameters
    ----------
    name : str
        Data set name (for the progress lines).
    X, y : ndarray
        Signals and labels in time order.
    recordings : ndarray or None
        Separate recordings (blocks never straddle two).
    block_size : int
        Rows per block.
    n_repeats : int, default=5
        Repetitions of the 2-fold split.
    random_state : int, default=0
        Seed of the splits and of every estimator.
    quick : bool, default=False
        Smaller models.
    methods : sequence of str, optional
        Subset of :func:`method_builders` (default: all).
    log : callable, default=print
        Receives one progress line per finished fold.

    Returns
    -------
    results : list of MethodResult

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1, 0, 1], 25)
    >>> X = y[:, None] + rng.normal(scale=0.3, size=(100, 2))
    >>> results = run_dataset("toy", X, y, None, block_size=10, n_repeats=1,
    ...                       methods=["adaboost"], log=lambda line: None)
    >>> [len(r.accuracy) for r in results], min(results[0].accuracy) > 0.8
    ([2], True)
    """
    splits, blocks = blocked_splits(len(y), block_size, sequence_ids=recordings,
                                    n_repeats=n_repeats, random_state=random_state)
    labels = np.unique(y)
    builders = method_builders(quick=quick, random_state=random_state)
    names = list(builders) if methods is None else list(methods)
    unknown = sorted(set(names) - set(builders))
    if unknown:
        raise ValueError(f"unknown methods {unknown}: use some of {', '.join(builders)}")
    log(f"[{name}] {len(y)} rows x {X.shape[1]} signals, {len(labels)} classes, "
        f"{int(blocks.max()) + 1} blocks of {block_size} rows, {len(splits)} folds")
    results = []
    for mname in names:
        kind, build = builders[mname]
        res = MethodResult(mname, kind)
        results.append(res)
        for k, split in enumerate(splits):
            tr, te = split.train, split.test
            start = time.perf_counter()
            try:
                est = build()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ConvergenceWarning)
                    # expected with 24 columns; the table says how the joint model does
                    warnings.simplefilter("ignore", UnseenSymbolWarning)
                    proba, classes, fitted = _fit_predict(
                        kind, est, X[tr], y[tr], blocks[tr], X[te], blocks[te])
            except (TypeError, ValueError) as exc:
                res.skipped = f"{type(exc).__name__}: {exc}".splitlines()[0][:160]
            except Exception as exc:  # a broken method must not stop the others
                res.skipped = f"failed, {type(exc).__name__}: {exc}".splitlines()[0][:160]
            if res.skipped is not None:
                log(f"[{name}] {mname:<22} skipped: {res.skipped}")
                break
            p = _aligned(np.asarray(proba, dtype=float), np.asarray(classes), labels)
            pred = labels[np.argmax(p, axis=1)]
            res.accuracy.append(float(np.mean(pred == y[te])))
            res.log_loss.append(multiclass_log_loss(y[te], p, labels))
            res.ece.append(expected_calibration_error(y[te], p, labels))
            res.fit_time.append(fitted - start)
            log(f"[{name}] {mname:<22} fold {k + 1:>2}/{len(splits)}  "
                f"acc {res.accuracy[-1]:.3f}  log-loss {res.log_loss[-1]:.3f}  "
                f"ECE {res.ece[-1]:.3f}  fit {res.fit_time[-1]:.2f} s")
    return results


def best_frame(results):
    """The frame baseline with the highest mean accuracy (ties: lower log-loss)."""
    frames = [r for r in results if r.kind == "frame" and r.skipped is None and r.accuracy]
    if not frames:
        return None
    return max(frames, key=lambda r: (np.mean(r.accuracy), -np.mean(r.log_loss)))


def format_table(name, results):
    """The table of one data set, as text (one row per method).

    Parameters
    ----------
    name : str
        Data set name (title).
    results : list of MethodResult
        As returned by :func:`run_dataset`.

    Returns
    -------
    text : str

    Examples
    --------
    >>> r = MethodResult("hgb", "frame", [0.9, 1.0], [0.2, 0.1], [0.05, 0.0], [1.0, 1.0])
    >>> print(format_table("demo", [r]).splitlines()[0])
    demo (blocked CV, 2 folds; best frame baseline: hgb)
    """
    best = best_frame(results)
    n_folds = max((len(r.accuracy) for r in results), default=0)
    lines = [f"{name} (blocked CV, {n_folds} folds; best frame baseline: "
             f"{best.name if best else 'none'})",
             f"{'method':<23}{'accuracy':>16}{'log-loss':>16}{'ECE':>16}{'fit s':>8}"
             f"{'Δacc vs best':>14}{'Δlog-loss':>11}"]
    for r in results:
        if r.skipped is not None:
            lines.append(f"{r.name:<23}skipped: {r.skipped}")
            continue

        def ms(v):
            return f"{np.mean(v):.3f} ± {np.std(v):.3f}"

        row = (f"{r.name:<23}{ms(r.accuracy):>16}{ms(r.log_loss):>16}{ms(r.ece):>16}"
               f"{np.mean(r.fit_time):>8.2f}")
        if r.kind != "frame" and best is not None and len(r.accuracy) == len(best.accuracy):
            dacc = np.mean(np.subtract(r.accuracy, best.accuracy))
            dll = np.mean(np.subtract(r.log_loss, best.log_loss))
            row += f"{dacc:>+14.3f}{dll:>+11.3f}"
        lines.append(row)
    return "\n".join(lines)


def main(argv=None):
    """Command line: run the comparison and print one table per data set.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    status : int
        0, or 2 when a requested data set is not found.

    Examples
    --------
    >>> main(["--quick", "--datasets", "wall_following"])  # doctest: +SKIP
    0
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help=f"smoke run: first {QUICK_MAX_ROWS} rows, blocks of "
                             f"{QUICK_BLOCK_SIZE}, one repetition, smaller boosting")
    parser.add_argument("--data-dir", default=None,
                        help="the shared data folder (default: ../shared/data beside the "
                             "project, or $SKAUTOMATA_DATA)")
    parser.add_argument("--datasets", nargs="+", default=list(BLOCK_SIZES),
                        choices=list(BLOCK_SIZES))
    parser.add_argument("--methods", nargs="+", default=None,
                        help="subset of: " + ", ".join(method_builders()))
    parser.add_argument("--max-rows", type=int, default=None,
                        help="keep the first N rows of each data set")
    parser.add_argument("--block-size", type=int, default=None,
                        help="rows per block (default: 500 wall-following, 1000 occupancy)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="repetitions of the 2-fold split (default 5; 1 with --quick)")
    parser.add_argument("--random-state", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1,
                        help="BLAS/OpenMP threads per method (default 1: comparable fit "
                             "times, and no busy-waiting threads on a shared machine)")
    args = parser.parse_args(argv)
    with threadpool_limits(limits=args.threads):
        return _run(args)


def _run(args):
    """The body of :func:`main`, inside the thread limit."""
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 5)
    max_rows = args.max_rows if args.max_rows is not None else (
        QUICK_MAX_ROWS if args.quick else None)
    tables = []
    for name in args.datasets:
        try:
            X, y, rec = load_dataset(name, args.data_dir, max_rows)
        except ValueError as exc:
            print(f"[{name}] data not available: {exc}", file=sys.stderr)
            return 2
        block = args.block_size or (QUICK_BLOCK_SIZE if args.quick else BLOCK_SIZES[name])
        results = run_dataset(name, X, y, rec, block_size=block, n_repeats=repeats,
                              random_state=args.random_state, quick=args.quick,
                              methods=args.methods,
                              log=lambda line: print(line, flush=True))
        title = name + (" [--quick]" if args.quick else "")
        tables.append(format_table(title, results))
        print("\n" + tables[-1] + "\n", flush=True)
    if len(tables) > 1:
        print("\n\n".join(tables))
    return 0


if __name__ == "__main__":
    sys.exit(main())
