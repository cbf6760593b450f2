"""Command line: ``skautomata benchmark``.

Examples
--------
Run the paper's comparison on the built-in orchard signal table::

    skautomata benchmark --out report

On your own table (one row per time step, rows in time order per sequence)::

    skautomata benchmark --data log.csv --target zone --sequence tour --input motion
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from ._data import UserDataError, check_table, decimate, load_default_table, read_csv_table
from ._methods import DEFAULT_METHODS

#: Column roles of the built-in orchard table, tried in order.
_DEFAULT_ROLES = {"target": ("zone", "state", "target"),
                  "sequence": ("tour", "tour_id", "sequence", "sequence_id"),
                  "input": ("motion", "moving", "input", "u")}


#: Finished tasks of a run in progress, in the report folder (removed once the report is written).
CHECKPOINT_NAME = "partial-results.jsonl"


def _check_out_dir(path):
    """Create the report folder and make sure a file can be written in it.

    Raises
    ------
    UserDataError
        If ``path`` is an existing file, cannot be created or is not writable.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UserDataError(f"--out {str(path)!r} is an existing file, not a folder; "
                            "give a folder for the report")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise UserDataError(f"--out {str(path)!r}: cannot write the report there "
                            f"({exc.strerror or type(exc).__name__})") from None
    return out


def _int_list(text):
    try:
        vals = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}")
    if not vals or min(vals) < 1:
        raise argparse.ArgumentTypeError(f"expected positive integers, got {text!r}")
    return vals


def _str_list(text):
    return [v.strip() for v in text.split(",") if v.strip()]


def build_parser():
    """The argument parser of the ``skautomata`` console script.

    Returns
    -------
    parser : argparse.ArgumentParser

    Examples
    --------
    >>> from skautomata.benchmark.cli import build_parser
    >>> args = build_parser().parse_args(["benchmark", "--quick", "--methods", "svm_rbf,ghmm"])
    >>> args.quick, args.methods
    (True, ['svm_rbf', 'ghmm'])
    """
    parser = argparse.ArgumentParser(prog="skautomata", description=(
        "Stochastic-automaton classification with optimised signal quantisation."))
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("benchmark", help="compare the automaton with SVMs, AdaBoost, GHMM, ...",
                       description=(
                           "Compare methods under the paper's 5x2 random-sampling CV and a "
                           "sequence-aware 5x2 CV; write a report folder (summary.md, PNG "
                           "figures, results.csv/json). Default data: the built-in orchard "
                           "signal table."))
    d = b.add_argument_group("data")
    d.add_argument("--data", metavar="FILE.csv", help="your table (default: built-in orchard)")
    d.add_argument("--target", metavar="COL", help="column of state labels")
    d.add_argument("--sequence", metavar="COL",
                   help="column of sequence ids (default: one sequence in row order)")
    d.add_argument("--input", metavar="COL",
                   help="discrete input column (e.g. motion), never quantised")
    d.add_argument("--still", metavar="VALUE",
                   help="input value meaning 'standing still' (default: the smallest)")
    d.add_argument("--columns", type=_str_list, metavar="C1,C2",
                   help="signal columns (default: all others)")
    d.add_argument("--drop", type=_str_list, default=[], metavar="C1,C2",
                   help="columns to ignore (e.g. a timestamp)")
    r = b.add_argument_group("run")
    r.add_argument("--protocol", choices=("paper", "sequence", "both"), default="both")
    r.add_argument("--methods", type=_str_list, metavar="M1,M2",
                   help=f"built-ins: {', '.join(DEFAULT_METHODS)}; or a class path such as "
                        "sklearn.ensemble.RandomForestClassifier (default: all built-ins)")
    r.add_argument("--repeats", type=int, default=5, help="repetitions of 2-fold CV (5)")
    r.add_argument("--features", type=_int_list, default=[5, 10, 15], metavar="5,10,15",
                   help="feature counts of the scaling study (signals replicated)")
    r.add_argument("--sizes", type=_int_list, metavar="N1,N2",
                   help="sample counts of the scaling study (default 1000,...,100000; "
                        "quick: 200,400,800)")
    r.add_argument("--time-budget", type=float, metavar="S",
                   help="seconds per scaling measurement (default 60; quick: 5)")
    r.add_argument("--no-scaling", action="store_true", help="skip the scaling study")
    r.add_argument("--quick", action="store_true",
                   help="at most 500 rows, small grids, small scaling study")
    r.add_argument("--seed", type=int, default=0, help="seed of splits and estimators")
    r.add_argument("--n-jobs", type=int, default=1, help="joblib workers (-1: all CPUs)")
    r.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler, e.g. tcp://host:8786 (needs skautomata[distributed])")
    r.add_argument("--out", default="benchmark-report", metavar="DIR",
                   help="report folder, checked before any work; finished tasks are kept in "
                        f"DIR/{CHECKPOINT_NAME} as they come, so that a rerun with the same "
                        "settings resumes an interrupted run")
    r.add_argument("--quiet", action="store_true", help="no progress lines")
    return parser


def _default_data(args):
    table = load_default_table()
    if table is None:
        raise UserDataError("the built-in orchard table (skautomata.datasets."
                            "load_orchard_signals) is not available; pass --data FILE.csv "
                            "--target COL")
    frame, signals = table
    cols = list(frame.columns)

    def pick(role, given):
        if given is not None:
            return given
        return next((c for c in _DEFAULT_ROLES[role] if c in cols), None)

    target = pick("target", args.target)
    if target is None:
        raise UserDataError(f"cannot tell the target column of the built-in table ({cols}); "
                            "pass --target")
    sequence = pick("sequence", args.sequence)
    inp = pick("input", args.input)
    columns = args.columns or ([c for c in signals if c not in args.drop] or None)
    return check_table(frame, target=target, sequence=sequence, input=inp,
                       columns=columns, drop=args.drop, name="built-in orchard table")


def _still_value(args, data):
    """The input value meaning "standing still": ``--still``, else the smallest value.

    ``None`` without an input column.
    """
    if data.input_values is None:
        if args.still is not None:
            raise UserDataError("--still needs an input column (--input)")
        return None
    import numpy as np

    levels = np.unique(data.input_values)
    if args.still is None:
        return levels[0]
    match = [v for v in levels if str(v) == args.still]
    if not match:
        raise UserDataError(f"--still {args.still!r} is not a value of the input column "
                            f"(values: {', '.join(map(str, levels))})")
    return match[0]


def _still_level(data, still_value):
    """Position of the still value among the sorted input values (-1: none left)."""
    if still_value is None:
        return 0
    import numpy as np

    where = np.flatnonzero(np.unique(data.input_values) == still_value)
    return int(where[0]) if where.size else -1


def _run(args):
    from ._report import write_report
    from ._runner import run_benchmark
    from ._scaling import run_scaling

    out = _check_out_dir(args.out)
    if args.data is None:
        data = _default_data(args)
    else:
        if args.target is None:
            raise UserDataError("--data needs --target COL (the column of state labels)")
        data = read_csv_table(args.data, target=args.target, sequence=args.sequence,
                              input=args.input, columns=args.columns, drop=args.drop)
    if args.repeats < 1:
        raise UserDataError("--repeats must be at least 1")
    still_value = _still_value(args, data)
    if args.quick:
        data = decimate(data, 500, still=still_value)
    still_level = _still_level(data, still_value)
    t0 = time.perf_counter()
    try:
        result = run_benchmark(data.X, data.y, data.sequence_ids, input_values=data.input_values,
                               methods=args.methods, protocol=args.protocol,
                               n_repeats=args.repeats, quick=args.quick,
                               random_state=args.seed, n_jobs=args.n_jobs,
                               scheduler=args.scheduler, verbose=not args.quiet,
                               still_level=still_level, data_name=data.name,
                               checkpoint=out / CHECKPOINT_NAME)
    except ValueError as exc:  # unknown method names, a checkpoint of other settings, ...
        raise UserDataError(str(exc).splitlines()[0]) from None
    except ImportError as exc:  # --scheduler without the optional extra
        raise UserDataError(str(exc).splitlines()[0]) from None
    except (OSError, TimeoutError) as exc:
        if args.scheduler is None:
            raise
        raise UserDataError(f"cannot use the Dask scheduler {args.scheduler!r}: "
                            f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                            ) from None
    if not args.no_scaling:
        import numpy as np

        from ._methods import make_methods

        sizes = args.sizes or ([200, 400, 800] if args.quick else
                               [1000, 3000, 10000, 30000, 100000])
        budget = args.time_budget or (5.0 if args.quick else 60.0)
        inp = None
        if data.input_values is not None:
            inp = np.unique(data.input_values, return_inverse=True)[1].astype(float)
        methods = make_methods(args.methods, classes=np.unique(data.y),
                               n_signals=data.X.shape[1],
                               n_inputs=0 if inp is None else int(inp.max()) + 1,
                               still_level=still_level, has_nan=bool(np.isnan(data.X).any()),
                               quick=args.quick, random_state=args.seed)
        result.scaling = run_scaling(methods, data.X, data.y, data.sequence_ids, inp,
                                     feature_counts=args.features, sample_sizes=sizes,
                                     time_budget=budget, random_state=args.seed,
                                     verbose=not args.quiet)
    paths = write_report(result, out)
    (out / CHECKPOINT_NAME).unlink(missing_ok=True)  # everything is in results.json now
    if not args.quiet:
        print(f"report written to {paths['summary.md'].parent} "
              f"({time.perf_counter() - t0:.0f}s)", file=sys.stderr)
        summ = result.summary()
        for (p, m), row in summ.iterrows():
            print(f"{p:<8} {m:<20} accuracy {row['accuracy_mean']:.3f} ± "
                  f"{row['accuracy_std']:.3f}  fit {row['fit_time_mean']:.3f}s  "
                  f"predict {row['predict_time_mean']:.3f}s")
    return 0


def main(argv=None):
    """Entry point of the ``skautomata`` console script.

    Parameters
    ----------
    argv : list of str, default=None
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    status : int
        0 on success, 2 on a usage or data error (one line on stderr).

    Examples
    --------
    >>> from skautomata.benchmark.cli import main
    >>> main(["benchmark", "--data", "no-such-file.csv", "--target", "zone", "--quiet"])
    2
    """
    args = build_parser().parse_args(argv)
    if args.command == "benchmark":
        try:
            return _run(args)
        except UserDataError as exc:
            print(f"skautomata benchmark: error: {exc}", file=sys.stderr)
            return 2
    return 2  # pragma: no cover - argparse requires a command


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
