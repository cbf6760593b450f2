"""The automaton against frame classifiers on real sequential data, through the harness.

Data (the copies that ship with the package; ``--data-dir`` reads another folder):

``wall_following``
    UCI Wall-Following Robot Navigation: 24 ultrasonic ranges, 4 actions,
    one recording of 5,456 rows cut into contiguous blocks of 500 rows.
``occupancy``
    UCI Occupancy Detection: 5 signals, room occupied or not; the three
    files (20,560 rows) are separate recordings, each cut into contiguous
    blocks of 1,000 rows (no block straddles two files).

Every block is a sequence, and :func:`skautomata.benchmark.run_benchmark`
compares the methods under its sequence-aware 5x2 protocol (whole blocks on
either side, each filtered causally from its first row), single-threaded.
Methods, all in the same run on the same folds: built-in ones of the harness
(frame classifiers, the automaton, the automaton over a frame classifier, the
model selector, and the offline methods: the automaton's smoother and the
linear-chain CRF, the latter skipped with a note without the optional extra
``pip install skautomata[crf]``) and, from :func:`extra_methods`, the paper's
pipeline with its other output models and weights.

Printed per data set: the harness's accuracy, log-loss, ECE and fit time per
method, causal methods first, then the offline ones; for every method that
uses the sequence (causally or offline), its mean paired accuracy difference
against the best frame classifier of the run; and how many folds chose each of
the model selector's candidates. ``--out DIR`` also
writes the harness's report folder of each data set. Usage::

    python benchmarks/bench_real_data.py            # full run
    python benchmarks/bench_real_data.py --quick    # smoke run, under a minute
    python benchmarks/bench_real_data.py --data-dir path/to/data --datasets occupancy
"""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np
import sklearn
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.benchmark import Method, fixed_size_blocks, run_benchmark, write_report
from skautomata.datasets import get_data_home, load_occupancy, load_wall_following

#: Rows per block of each data set, and in --quick runs.
BLOCK_SIZES = {"wall_following": 500, "occupancy": 1000}
QUICK_BLOCK_SIZE = 250
QUICK_MAX_ROWS = 2500
#: Built-in methods of the harness compared here.
BUILTIN = ("hgb", "svm_rbf", "svm_linear", "adaboost", "automaton", "hgb_over_time",
           "svm_linear_over_time", "selector", "automaton_smoother", "crf")


def load_dataset(name, data_dir=None, max_rows=None):
    """Signals, labels and recording ids of a shared data set, in time order.

    Parameters
    ----------
    name : {"wall_following", "occupancy"}
        Data set.
    data_dir : str or Path, optional
        A folder holding ``wall_following/`` and ``occupancy/``; default: the
        copies that ship with the package.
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
    >>> X, y, rec = load_dataset("wall_following", max_rows=10)
    >>> print(X.shape, rec)
    (10, 24) None
    """
    folder = None if data_dir is None else get_data_home(data_dir)
    if name == "wall_following":
        b = load_wall_following(None if folder is None else folder / "wall_following")
        X, y, rec = np.asarray(b.data), np.asarray(b.target), None
    elif name == "occupancy":
        b = load_occupancy(None if folder is None else folder / "occupancy", subset="all")
        X, y, rec = np.asarray(b.data), np.asarray(b.target), np.asarray(b.sequence_ids)
    else:
        raise ValueError(f"unknown data set {name!r}: use one of {', '.join(BLOCK_SIZES)}")
    if max_rows is not None:
        X, y = X[:max_rows], y[:max_rows]
        rec = None if rec is None else rec[:max_rows]
    return X, y, rec


def _paper_pipeline(output_model, weight="auto"):
    automaton = StochasticAutomatonClassifier(output_model=output_model, output_weight=weight)
    with sklearn.config_context(enable_metadata_routing=True):
        automaton = automaton.set_fit_request(sequence_ids=True).set_predict_request(
            sequence_ids=True).set_predict_proba_request(sequence_ids=True)
    return make_pipeline(OptimisedQuantiser(), automaton)


def extra_methods():
    """The paper's pipeline with other output models and weights, as harness methods.

    Returns
    -------
    methods : list of Method
        ``automaton_paper`` (joint counts, ``output_weight=1``: the paper's
        automaton) and ``automaton_independent`` (independent columns,
        ``output_weight="auto"``), both filtering over time.

    Examples
    --------
    >>> [(m.name, m.over_time) for m in extra_methods()]
    [('automaton_paper', True), ('automaton_independent', True)]
    """
    common = {"sequence": True, "over_time": True, "nan_handling": "own level"}
    return [Method("automaton_paper", _paper_pipeline("joint", 1.0), **common,
                   description="OptimisedQuantiser -> StochasticAutomatonClassifier(joint "
                               "counts, output_weight=1): the paper's automaton"),
            Method("automaton_independent", _paper_pipeline("independent"), **common,
                   description="OptimisedQuantiser -> StochasticAutomatonClassifier("
                               "independent columns, output_weight='auto')")]


def run_dataset(name, X, y, recordings, *, block_size, n_repeats=5, random_state=0,
                quick=False, methods=None, n_jobs=1, verbose=False):
    """Every method on one data set, each block a sequence, through :func:`run_benchmark`.

    Parameters
    ----------
    name : str
        Data set name (in the report).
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
    methods : sequence, default=None
        Harness method names or :class:`Method` objects (default:
        :data:`BUILTIN` and :func:`extra_methods`).
    n_jobs : int, default=1
        joblib workers over the folds.
    verbose : bool, default=False
        The harness's progress lines.

    Returns
    -------
    result : BenchmarkResult

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1, 0, 1, 0, 1], 20)
    >>> X = y[:, None] + rng.normal(scale=0.3, size=(120, 2))
    >>> res = run_dataset("toy", X, y, None, block_size=20, n_repeats=1, methods=["adaboost"])
    >>> len(res.folds), bool(res.folds["accuracy"].min() > 0.8)
    (2, True)
    """
    blocks = fixed_size_blocks(len(y), block_size, sequence_ids=recordings)
    methods = list(BUILTIN) + extra_methods() if methods is None else list(methods)
    return run_benchmark(X, y, blocks, methods=methods, protocol="sequence",
                         n_repeats=n_repeats, quick=quick, random_state=random_state,
                         n_jobs=n_jobs, verbose=verbose,
                         data_name=f"{name}: {len(y)} rows in blocks of {block_size} rows")


def format_table(title, result):
    """One row per method: its scores, or the first error of a method that failed.

    Parameters
    ----------
    title : str
        First line.
    result : BenchmarkResult
        From :func:`run_dataset`.

    Returns
    -------
    text : str
    """
    summ = result.summary().loc["sequence"] if len(result.summary()) else None
    ok = result.folds[result.folds["error"] == ""]
    acc = ok.pivot_table(index=["repeat", "fold"], columns="method", values="accuracy")
    frames = [m for m, info in result.methods.items()
              if not info.sequence and summ is not None and m in summ.index]
    best = max(frames, key=lambda m: summ.loc[m, "accuracy_mean"]) if frames else None
    lines = [f"{title} (sequence protocol, {len(acc)} folds; best frame classifier: "
             f"{best or 'none'})",
             f"{'method':<23}{'accuracy':>16}{'log-loss':>16}{'ECE':>16}{'fit s':>8}"
             f"{'Δacc vs best':>14}"]
    # causal methods first, then the offline ones (they see the whole test sequence)
    order = sorted(result.methods.items(), key=lambda item: item[1].offline)
    for k, (m, info) in enumerate(order):
        if info.offline and (k == 0 or not order[k - 1][1].offline):
            lines.append("offline (each test row from its whole test sequence):")
        if summ is None or m not in summ.index:
            errors = result.folds.loc[result.folds["method"] == m, "error"]
            lines.append(f"{m:<23}failed: {errors.iloc[0] if len(errors) else 'not run'}")
            continue
        r = summ.loc[m]
        row = "".join(f"{r[f'{c}_mean']:.3f} ± {r[f'{c}_std']:.3f}".rjust(16)
                      for c in ("accuracy", "log_loss", "ece"))
        row = f"{m:<23}{row}{r['fit_time_mean']:>8.2f}"
        if (info.over_time or info.offline) and best is not None:
            row += f"{(acc[m] - acc[best]).mean():>+14.3f}"
        lines.append(row)
    choices = result.choices()
    for m, g in choices.groupby("method", sort=False):
        counts = [f"{r['chosen']} in {r['n_folds']} fold" + "s" * (r["n_folds"] != 1)
                  for _, r in g.iterrows()]
        lines.append(f"{m} chose: " + ", ".join(counts))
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
                             f"{QUICK_BLOCK_SIZE}, one repetition, smaller models")
    parser.add_argument("--data-dir", default=None,
                        help="the shared data folder (default: ../shared/data beside the "
                             "project, or $SKAUTOMATA_DATA)")
    parser.add_argument("--datasets", nargs="+", default=list(BLOCK_SIZES),
                        choices=list(BLOCK_SIZES))
    parser.add_argument("--methods", nargs="+", default=None,
                        help="harness method names (default: " + ", ".join(BUILTIN)
                             + " and the paper's pipeline variants)")
    parser.add_argument("--max-rows", type=int, default=None,
                        help="keep the first N rows of each data set")
    parser.add_argument("--block-size", type=int, default=None,
                        help="rows per block (default: 500 wall-following, 1000 occupancy)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="repetitions of the 2-fold split (default 5; 1 with --quick)")
    parser.add_argument("--random-state", type=int, default=0)
    parser.add_argument("--n-jobs", type=int, default=1, help="joblib workers over the folds")
    parser.add_argument("--out", default=None, help="write a report folder per data set here")
    args = parser.parse_args(argv)
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 5)
    max_rows = args.max_rows if args.max_rows is not None else (
        QUICK_MAX_ROWS if args.quick else None)
    for name in args.datasets:
        try:
            X, y, rec = load_dataset(name, args.data_dir, max_rows)
        except ValueError as exc:
            print(f"[{name}] data not available: {exc}", file=sys.stderr)
            return 2
        block = args.block_size or (QUICK_BLOCK_SIZE if args.quick else BLOCK_SIZES[name])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the harness's report lists what went wrong
            result = run_dataset(name, X, y, rec, block_size=block, n_repeats=repeats,
                                 random_state=args.random_state, quick=args.quick,
                                 methods=args.methods, n_jobs=args.n_jobs, verbose=True)
        if args.out is not None:
            write_report(result, f"{args.out}/{name}")
        print("\n" + format_table(name + (" [--quick]" if args.quick else ""), result) + "\n",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
