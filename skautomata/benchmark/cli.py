"""Command line: ``skautomata benchmark``.

Examples
--------
Run the paper's comparison on the built-in orchard signal table and the shared real
sequences (wall-following, occupancy), each in its own folder of the report::

    skautomata benchmark --out report

On your own table (one row per time step, rows in time order per sequence)::

    skautomata benchmark --data log.csv --target zone --sequence tour --input motion
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import shlex
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

from ._data import (
    BenchmarkData,
    UserDataError,
    check_table,
    decimate,
    load_default_table,
    ordinal,
    _split_list,
    read_csv_table,
)
from ._methods import DEFAULT_METHODS

#: Column roles of the built-in orchard table, tried in order.
_DEFAULT_ROLES = {"target": ("zone", "state", "target"),
                  "sequence": ("tour", "tour_id", "sequence", "sequence_id"),
                  "input": ("motion", "moving", "input", "u")}


#: Folder of the finished tasks of a run in progress (a :class:`joblib.Memory`), in the
#: report folder; removed once the report is written.
CHECKPOINT_NAME = "partial-results"

#: List of the files a run wrote into the report folder, so that the next run removes them.
MANIFEST_NAME = ".skautomata-report"

#: Files that :func:`write_report` writes (removed from a report folder without a manifest).
_REPORT_FILES = ("summary.md", "results.csv", "results.json", "scaling.csv", "accuracy.png",
                 "confusion_paper.png", "confusion_sequence.png", "timings.png", "scaling.png")

#: Sub-folders of the default run: the orchard table and the shared real sequences.
DATASET_FOLDERS = ("orchard", "wall_following", "occupancy")

#: Real sequences of the default run: folder -> rows per block of the sequence protocol
#: (at the recording's own time step; the blocks shrink with the rows when decimated).
REAL_DATA = {"wall_following": 500, "occupancy": 1000}

#: Rows kept of each table in the default run (every k-th row, a coarser time step), so that
#: the main job fits a coffee break; ``--full`` keeps every row. The orchard keeps the paper's
#: 2,281 frames (one tour in the paper; here every 6th frame of six tours).
DEFAULT_MAX_ROWS = {"orchard": 2281, "wall_following": 2728, "occupancy": 3500}

#: Built-in methods left out of the real sequences in the default and quick runs (``--full``
#: and ``--methods`` run them): the paper's comparison of four SVM kernels is the orchard
#: table's; on the real sequences the linear and RBF SVMs stay, and what filtering adds to a
#: frame classifier is measured on HistGradientBoosting (``hgb_over_time``). The model
#: selector fits its four candidates on three folds of every training fold (on the
#: wall-following table about 14 times the fit time of ``hgb``): the orchard's run shows it.
REAL_DATA_LEFT_OUT = ("svm_poly3", "svm_sigmoid", "svm_rbf_over_time", "selector")

#: Defaults of the scaling study: (sizes, seconds per measurement, seconds for the study).
_SCALING = {"quick": ([200, 400, 800], 5.0, 30.0),
            "default": ([1000, 3000, 10000, 30000], 10.0, 30.0),
            "full": ([1000, 3000, 10000, 30000, 100000], 60.0, None)}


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


def _names(text):
    """A non-empty comma-separated list of names (``--methods``, ``--columns``)."""
    names = _split_list(text)
    if not names:
        raise argparse.ArgumentTypeError(f"expected one name or more, got {text!r}")
    return names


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
    from skautomata import __version__

    parser = argparse.ArgumentParser(prog="skautomata", description=(
        "Stochastic-automaton classification with optimised signal quantisation."))
    parser.add_argument("--version", action="version", version=f"skautomata {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("benchmark", help="compare the automaton with SVMs, AdaBoost, GHMM, ...",
                       description=(
                           "Compare methods under the paper's 5x2 random-sampling CV and a "
                           "sequence-aware 5x2 CV; write a report folder (summary.md, PNG "
                           "figures, results.csv/json). Default data: the built-in orchard "
                           "signal table, then the real sequences of the data home "
                           "(wall-following, occupancy) under the sequence-aware protocol, "
                           "each in its own sub-folder; --data FILE.csv: only that table."))
    d = b.add_argument_group("data")
    d.add_argument("--data", metavar="FILE.csv",
                   help="your table, then the only one compared (default: built-in orchard "
                        "table and the real sequences)")
    d.add_argument("--no-real-data", action="store_true",
                   help="only the orchard table: leave out the wall-following and occupancy "
                        "sequences")
    d.add_argument("--target", metavar="COL", help="column of state labels")
    d.add_argument("--sequence", metavar="COL",
                   help="column of sequence ids (default: one sequence in row order)")
    d.add_argument("--input", metavar="COL",
                   help="discrete input column (e.g. motion), never quantised")
    d.add_argument("--still", metavar="VALUE",
                   help="input value meaning 'standing still' (default: the smallest)")
    d.add_argument("--columns", type=_names, metavar="C1,C2",
                   help="signal columns (default: all others)")
    d.add_argument("--drop", type=_split_list, default=[], metavar="C1,C2",
                   help="columns to ignore (e.g. a timestamp)")
    r = b.add_argument_group("run")
    r.add_argument("--protocol", choices=("paper", "sequence", "both"), default="both",
                   help="paper: 5 x stratified random 2-fold CV as in the paper (optimistic: "
                        "neighbouring frames on both sides); sequence: 5 x 2-fold over whole "
                        "sequences (contiguous blocks when fewer than 6); both (default: "
                        "%(default)s). The real sequences always use the sequence protocol")
    r.add_argument("--methods", type=_names, metavar="M1,M2",
                   help=f"built-ins: {', '.join(DEFAULT_METHODS)}; or a class path such as "
                        "sklearn.ensemble.RandomForestClassifier, whose module is imported "
                        "(name only modules you trust; default: all built-ins)")
    r.add_argument("--repeats", type=int, default=5, help="repetitions of 2-fold CV (5)")
    r.add_argument("--features", type=_int_list, default=[5, 10, 15], metavar="5,10,15",
                   help="feature counts of the scaling study (signals replicated)")
    r.add_argument("--sizes", type=_int_list, metavar="N1,N2",
                   help="sample counts of the scaling study (default 1000,3000,10000,30000; "
                        "full: up to 100000; quick: 200,400,800)")
    r.add_argument("--time-budget", type=float, metavar="S",
                   help="seconds allowed for one scaling measurement (default 10; full: 60; "
                        "quick: 5): a measurement predicted from the smaller ones to take "
                        "longer is skipped, not started")
    r.add_argument("--scaling-budget", type=float, metavar="S",
                   help="seconds allowed for the whole scaling study (default 30; full: no "
                        "limit; quick: 30)")
    r.add_argument("--no-scaling", action="store_true", help="skip the scaling study")
    r.add_argument("--quick", action="store_true",
                   help="at most 500 rows per table, small grids, small scaling study")
    r.add_argument("--max-rows", type=int, metavar="N",
                   help="keep every k-th row so that at most N rows remain per table "
                        "(default: orchard 2281, the paper's frame count; wall-following "
                        "2728; occupancy 3500; your --data table: all; quick: 500; full: all)")
    r.add_argument("--full", action="store_true",
                   help="the exhaustive run: every row of every table, exhaustive SVM grid "
                        "searches on 3 inner folds, over-time methods re-tuning their SVM in "
                        "each of their 3 inner folds, every method on the real sequences, "
                        "scaling sizes up to 100000 at 60 s per measurement (hours on 2 "
                        "cores)")
    r.add_argument("--seed", type=int, default=0, help="seed of splits and estimators")
    r.add_argument("--n-jobs", type=int, default=-1,
                   help="joblib workers of the cross-validation (default: %(default)s, all "
                        "CPUs; results are the same for every value)")
    r.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler, e.g. tcp://host:8786 (needs skautomata[distributed])")
    r.add_argument("--out", default="benchmark-report", metavar="DIR",
                   help="report folder (default: %(default)s), checked before any work; the "
                        "files of an earlier report there are removed first; finished tasks "
                        f"are kept in {CHECKPOINT_NAME} folders as they come, so that a rerun "
                        "with the same settings resumes an interrupted run")
    r.add_argument("--quiet", action="store_true",
                   help="no progress bar or lines (warnings and the final table still shown)")
    _add_replay_parser(sub)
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
    data = check_table(frame, target=target, sequence=sequence, input=inp,
                       columns=columns, drop=args.drop, name="built-in orchard table")
    return dataclasses.replace(data, orchard=True)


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


def clear_report(out, protect=()):
    """Remove the files an earlier run of this tool wrote into ``out`` (not checkpoints).

    Only the files listed in the folder's manifest (:data:`MANIFEST_NAME`),
    which a finished run writes, are removed, in ``out`` and its data-set
    sub-folders; the ``partial-results`` folders of finished tasks are kept,
    so that an interrupted run resumes. A file named like a report file that
    no manifest lists was not written by this tool (a user's ``results.csv``,
    say): the folder is refused, and nothing is touched, rather than risk it.

    Parameters
    ----------
    out : Path
        The report folder.
    protect : iterable of Path, default=()
        Files that must never be removed (the run's input tables): refused if
        the manifest lists one.

    Returns
    -------
    removed : list of Path
        The files removed.

    Raises
    ------
    UserDataError
        A report-like file that no manifest lists, or a protected file listed.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from skautomata.benchmark.cli import MANIFEST_NAME, clear_report
    >>> out = Path(tempfile.mkdtemp())
    >>> _ = (out / "scaling.csv").write_text("old"), (out / "notes.txt").write_text("mine")
    >>> _ = (out / MANIFEST_NAME).write_text("scaling.csv\n")
    >>> [p.name for p in clear_report(out)], sorted(p.name for p in out.iterdir())
    (['scaling.csv'], ['notes.txt'])
    """
    out = Path(out)
    manifest = out / MANIFEST_NAME
    listed = []
    if manifest.is_file():
        for line in manifest.read_text().splitlines():
            rel = Path(line.strip())
            if line.strip() and not rel.is_absolute() and ".." not in rel.parts:
                listed.append(out / rel)
    known = {p.resolve() for p in listed}
    protected = {Path(p).resolve() for p in protect}
    foreign = [folder / f for folder in [out] + [out / d for d in DATASET_FOLDERS]
               for f in _REPORT_FILES
               if (folder / f).is_file() and (folder / f).resolve() not in known]
    clash = [p for p in listed if p.resolve() in protected]
    if foreign or clash:
        names = ", ".join(str(p.relative_to(out)) for p in (foreign or clash))
        raise UserDataError(
            f"--out {str(out)!r} holds {names}, which this tool did not write (or which is the "
            "input table): nothing was removed; choose another --out folder or move them")
    removed = []
    for path in dict.fromkeys(listed + ([manifest] if manifest.is_file() else [])):
        if path.is_file() and path.name != CHECKPOINT_NAME:
            path.unlink()
            removed.append(path)
    for d in DATASET_FOLDERS:
        with_files = out / d
        if with_files.is_dir() and not any(with_files.iterdir()):
            with_files.rmdir()
    return removed


class _Console:
    """Progress bar (tqdm, on a terminal), progress lines (otherwise) and warnings once each."""

    def __init__(self, quiet):
        self.quiet = quiet
        self.bar_on = not quiet and sys.stderr.isatty()
        self.bar = None
        self.printed = set()
        self.warnings = []

    @property
    def lines(self):
        """Whether the one-line-per-task log is wanted (no bar, not quiet)."""
        return not self.quiet and not self.bar_on

    def start(self, total):
        from tqdm.auto import tqdm

        # smoothing=0: the time left from the average rate since the start, steadier
        # than a moving average over tasks of very different lengths
        self.bar = tqdm(total=total, disable=not self.bar_on, unit="task", smoothing=0.0,
                        dynamic_ncols=True, file=sys.stderr, leave=True)
        return self.bar

    def phase(self, text):
        if self.bar is not None and self.bar_on:
            self.bar.set_description(text)
        elif self.lines:
            print(text, file=sys.stderr, flush=True)

    def say(self, text):
        """A line on stderr (unless quiet), without breaking the bar."""
        if self.quiet:
            return
        self.write(text)

    def write(self, text):
        if self.bar is not None and self.bar_on:
            self.bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def showwarning(self, message, category, filename, lineno, file=None, line=None):
        """``warnings.showwarning``: one clean line per distinct message, even when quiet."""
        text = str(message).strip().splitlines()
        text = text[0] if text else category.__name__
        key = re.sub(r"\d+(\.\d+)?", "#", text)  # "90% of ..." and "95% of ...": one warning
        if key in self.printed:
            return
        self.printed.add(key)
        self.warnings.append(text)
        self.write(f"skautomata benchmark: warning: {text}")

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _real_data(name, args):
    """A shared real sequence as :class:`BenchmarkData`, or ``(None, reason)``."""
    import numpy as np

    from skautomata.datasets import get_data_home

    from ._protocols import fixed_size_blocks

    block = REAL_DATA[name]
    try:
        if name == "wall_following":
            from skautomata.datasets import load_wall_following

            b = load_wall_following()
            X, y, files = b.data, np.asarray(b.target).astype(str), None
            what = "UCI wall-following robot (24 ultrasonic ranges, 4 actions)"
        else:
            from skautomata.datasets import load_occupancy

            b = load_occupancy(subset="all")
            X, y, files = b.data, b.target, b.sequence_ids
            what = ("UCI occupancy detection (5 signals, occupied or not; the three files as "
                    "separate recordings)")
    except (ValueError, OSError) as exc:  # absent and not downloadable (offline), unreadable
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        return None, f"{name} skipped: not available in {get_data_home()} ({first[:200]})"
    n = len(y)
    X = np.asarray(X, dtype=float)
    step = 1
    max_rows = _max_rows(args, name)
    if max_rows is not None and n > max_rows:
        step = int(np.ceil(n / max_rows))  # every step-th row: a coarser time step
        keep = np.arange(0, n, step)
        X, y, files = X[keep], y[keep], None if files is None else files[keep]
    block = max(2, block // step)
    blocks = fixed_size_blocks(len(y), block, sequence_ids=files)
    rows = f"{len(y):,} rows" + (f" (every {ordinal(step)} of {n:,})" if step > 1 else "")
    data = BenchmarkData(X=X, y=y, sequence_ids=blocks, input_values=None,
                         feature_names=list(b.feature_names),
                         name=f"{what}: {rows}, contiguous blocks of {block} rows as sequences")
    return data, ""


def _max_rows(args, name):
    """Rows kept of data set ``name`` (``None``: all): --max-rows, quick 500, full all, else
    :data:`DEFAULT_MAX_ROWS` (a user's table: all)."""
    if args.max_rows is not None:
        return args.max_rows
    if args.quick:
        return 500
    if args.full:
        return None
    return DEFAULT_MAX_ROWS.get(name)


def _orchard_or_user_data(args):
    if args.data is None:
        return _default_data(args)
    if args.target is None:
        raise UserDataError("--data needs --target COL (the column of state labels)")
    return read_csv_table(args.data, target=args.target, sequence=args.sequence,
                          input=args.input, columns=args.columns, drop=args.drop)


def default_method_names(folder, args):
    """The built-in methods a data set of the run gets when ``--methods`` is not given.

    All of :data:`DEFAULT_METHODS`, except on the real sequences in the default and quick
    runs, which leave out :data:`REAL_DATA_LEFT_OUT`; ``None`` when ``--methods`` decides.

    Examples
    --------
    >>> from skautomata.benchmark.cli import build_parser, default_method_names
    >>> args = build_parser().parse_args(["benchmark"])
    >>> "svm_sigmoid" in default_method_names("orchard", args)
    True
    >>> "svm_sigmoid" in default_method_names("occupancy", args)
    False
    """
    if args.methods is not None:
        return None
    if folder in REAL_DATA and not args.full:
        return [m for m in DEFAULT_METHODS if m not in REAL_DATA_LEFT_OUT]
    return list(DEFAULT_METHODS)


def _method_names(args, data, still_level, full, names=None):
    """Methods that apply to ``data`` (built-ins needing an absent input column dropped).

    ``names``: the built-ins to build when ``--methods`` is not given (default: all).
    """
    import numpy as np

    from ._methods import make_methods

    kwargs = {"classes": np.unique(data.y), "n_signals": data.X.shape[1],
                  "n_inputs": 0 if data.input_values is None else len(np.unique(data.input_values)),
                  "still_level": still_level, "has_nan": bool(np.isnan(data.X).any()),
                  "quick": args.quick, "random_state": args.seed, "full": full}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        methods = make_methods(args.methods if args.methods is not None else names, **kwargs)
    return methods, kwargs


def _run(args):
    from ._runner import run_benchmark
    from ._scaling import run_scaling

    t_wall = time.perf_counter()
    load_start = _load()
    out = _check_out_dir(args.out)
    if args.repeats < 1:
        raise UserDataError("--repeats must be at least 1")
    if args.full and args.quick:
        raise UserDataError("--full and --quick exclude each other")
    if args.max_rows is not None and args.max_rows < 4:
        raise UserDataError("--max-rows must be at least 4")
    # the data sets: (folder or None for the report's top level, data, protocol, still value)
    jobs, notes = [], []
    main_data = _orchard_or_user_data(args)
    still_value = _still_value(args, main_data)
    cap = _max_rows(args, "orchard" if args.data is None else None)
    if cap is not None:
        main_data = decimate(main_data, cap, still=still_value)
    own = args.data is not None or args.no_real_data
    jobs.append((None if own else "orchard", main_data, args.protocol, still_value))
    if not own:
        for name in REAL_DATA:
            data, why = _real_data(name, args)
            if data is None:
                notes.append(why)
            else:
                jobs.append((name, data, "sequence", None))
    console = _Console(args.quiet)
    mode = "quick" if args.quick else "full" if args.full else "default"
    sizes_d, budget_d, total_d = _SCALING[mode]
    sizes = args.sizes or sizes_d
    budget = args.time_budget or budget_d
    total_budget = args.scaling_budget if args.scaling_budget is not None else total_d
    plans, n_tasks = [], 0
    for folder, data, protocol, still in jobs:
        still_level = _still_level(data, still)
        names = default_method_names(folder, args)
        try:
            methods, mkw = _method_names(args, data, still_level, args.full, names)
        except ValueError as exc:  # unknown method names, not a classifier, ...
            raise UserDataError(str(exc).splitlines()[0]) from None
        n_splits = 2 * args.repeats * (2 if protocol == "both" else 1)
        n_tasks += len(methods) * n_splits
        plans.append((folder, data, protocol, still_level, methods, mkw))
    n_scaling = 0 if args.no_scaling else len(plans[0][4]) * (len(args.features) + len(sizes))
    # only once the data and methods are known to be good; never the input table
    removed = clear_report(out, protect=[args.data] if args.data else [])
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = console.showwarning
        bar = console.start(n_tasks + n_scaling)
        try:
            for why in notes:
                console.write(f"skautomata benchmark: note: {why}")
            if removed:
                console.say(f"removed {len(removed)} files of an earlier report in {out}")
            results = _run_jobs(args, out, plans, console, bar, run_benchmark, run_scaling,
                                sizes, budget, total_budget)
        finally:
            console.close()
    paths = _write_reports(plans, results, out, args)
    written = [p for ps in paths.values() for p in ps.values()]
    index = None
    if plans[0][0] is not None:
        index = out / "summary.md"
        index.write_text(index_summary(plans, results, notes, console.warnings,
                                       time.perf_counter() - t_wall, load_start, _load(),
                                       mode, args) + "\n")
        written.append(index)
    (out / MANIFEST_NAME).write_text(
        "\n".join(sorted(str(p.relative_to(out)) for p in written)) + "\n")
    for folder, *_ in plans:  # everything is in results.json now
        shutil.rmtree((out if folder is None else out / folder) / CHECKPOINT_NAME,
                      ignore_errors=True)
    elapsed = time.perf_counter() - t_wall
    first = index if index is not None else paths[None]["summary.md"]
    print(_final_table(plans, results, elapsed, first))
    return 0


def _write_reports(plans, results, out, args):
    """Every data set's report folder; several at once on as many workers as the run used.

    Returns
    -------
    paths : dict
        Folder (None: the report's top level) -> the paths :func:`write_report` wrote.
    """
    import joblib

    from ._report import write_report

    folders = [folder for folder, *_ in plans]
    where = [out if f is None else out / f for f in folders]
    n_jobs = 1 if args.scheduler is not None else joblib.effective_n_jobs(args.n_jobs)
    n_jobs = max(1, min(len(plans), n_jobs))
    if n_jobs == 1:
        return {f: write_report(r, w) for f, r, w in zip(folders, results, where)}
    # the largest report (the orchard: two protocols and the scaling study) first
    written = joblib.Parallel(n_jobs=n_jobs)(
        joblib.delayed(write_report)(r, w) for r, w in zip(results, where))
    return dict(zip(folders, written))


def _run_jobs(args, out, plans, console, bar, run_benchmark, run_scaling, sizes, budget,
              total_budget):
    """Cross-validation of every data set, then the scaling study on the first."""
    import numpy as np

    results = []
    for k, (folder, data, protocol, still_level, methods, mkw) in enumerate(plans):
        where = out if folder is None else out / folder
        where.mkdir(parents=True, exist_ok=True)
        label = folder or Path(data.name).name
        console.phase(f"{label}: cross-validation")
        specs = args.methods
        if folder not in (None, "orchard"):  # only the methods that apply to this data set
            built = {m.name for m in methods}
            specs = [m for m in (args.methods or DEFAULT_METHODS)
                     if m not in DEFAULT_METHODS or m in built]
        kwargs = {"input_values": data.input_values, "methods": specs,
                      "protocol": protocol, "n_repeats": args.repeats, "quick": args.quick,
                      "random_state": args.seed, "n_jobs": args.n_jobs, "scheduler": args.scheduler,
                      "verbose": console.lines, "still_level": still_level, "data_name": data.name,
                      "memory": where / CHECKPOINT_NAME, "full": args.full, "progress": bar,
                      "orchard": data.orchard}
        try:
            result = run_benchmark(data.X, data.y, data.sequence_ids, **kwargs)
        except ValueError as exc:  # unknown method names, ...
            raise UserDataError(str(exc).splitlines()[0]) from None
        except ImportError as exc:  # --scheduler without the optional extra
            raise UserDataError(str(exc).splitlines()[0]) from None
        except (OSError, TimeoutError) as exc:
            if args.scheduler is None:
                raise
            raise UserDataError(f"cannot use the Dask scheduler {args.scheduler!r}: "
                                f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                                ) from None
        if folder in REAL_DATA and args.methods is None and not args.full:
            result.meta["left_out"] = {
                "methods": list(REAL_DATA_LEFT_OUT),
                "why": "left out of the real sequences in the default run to keep it short "
                       "(the four SVM kernels and the model selector are compared on the "
                       "orchard table); `skautomata benchmark --full` runs them"}
        results.append(result)
        if k == 0 and not args.no_scaling:
            console.phase(f"{label}: scaling study")
            inp = None
            if data.input_values is not None:
                inp = np.unique(data.input_values, return_inverse=True)[1].astype(float)
            ok = result.folds[result.folds["error"] == ""]
            first = ok[ok["protocol"] == ok["protocol"].iloc[0]] if len(ok) else ok
            ref = {m: (int(g["n_train"].mean()), float((g["fit_time"] + g["predict_time"])
                                                         .mean()))
                   for m, g in first.groupby("method")}
            base = None if args.full else min(len(data.y) // 2, 1141)
            result.scaling = run_scaling(methods, data.X, data.y, data.sequence_ids, inp,
                                         feature_counts=args.features, sample_sizes=sizes,
                                         base_size=base, time_budget=budget,
                                         total_budget=total_budget, reference_times=ref,
                                         random_state=args.seed, verbose=console.lines,
                                         progress=bar)
            result.meta["scaling_budget"] = {"per_measurement_s": budget,
                                             "study_s": total_budget}
    return results


def _load():
    try:
        return os.getloadavg()[0]
    except (OSError, AttributeError):  # pragma: no cover - not on every platform
        return float("nan")


def _fmt_acc(summ, protocol, method):
    try:
        row = summ.loc[(protocol, method)]
    except KeyError:
        return "n/a"
    return f"{row['accuracy_mean']:.3f} ± {row['accuracy_std']:.3f}"


def index_summary(plans, results, notes, warning_lines, elapsed, load_start, load_end, mode,
                  args):
    """The top-level ``summary.md`` of a run over several data sets: links and headline tables.

    Parameters
    ----------
    plans : list of tuple
        ``(folder, data, protocol, still_level, methods, make_methods kwargs)`` per data set.
    results : list of BenchmarkResult
        One per data set, same order.
    notes : list of str
        Data sets left out, and why.
    warning_lines : list of str
        Warnings printed during the run.
    elapsed : float
        Wall time of the run in seconds.
    load_start, load_end : float
        One-minute load average of the machine at the start and the end.
    mode : str
        ``"default"``, ``"full"`` or ``"quick"``.
    args : argparse.Namespace
        The command line.

    Returns
    -------
    text : str
        Markdown.
    """
    import joblib

    lines = ["# skautomata benchmark", "",
             (f"Written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
             f"{mode} run, {elapsed / 60:.1f} min wall time on {joblib.cpu_count()} CPUs "
             f"(n_jobs={args.n_jobs}; load average {load_start:.1f} at the start, "
             f"{load_end:.1f} at the end)."), "",
             ("One folder per data set, each with its own `summary.md` (tables, significance "
             "tests, findings), figures and raw results:"), ""]
    for (folder, data, protocol, *_), res in zip(plans, results):
        left = res.meta.get("left_out") or {}
        lines.append(f"* [{folder}]({folder}/summary.md): {data.name}; protocol "
                     f"{'paper and sequence' if protocol == 'both' else protocol}"
                     + (f"; {', '.join(left['methods'])} not run here" if left else ""))
    for note in notes:
        lines.append(f"* {note}")
    if mode == "quick":
        lines += ["", ("Quick run: every table decimated to about 500 rows and small grids; "
                      "the verdicts in the folders rest on these few rows.")]
    elif mode == "default":
        lines += ["", "Default run: every table cut to a fixed number of rows by keeping every "
                      "k-th row (named above; the orchard keeps the paper's 2,281 frames), SVMs "
                      "tuned by successive halving on 2 inner folds, the over-time methods' "
                      "output weight on 2 inner folds with an SVM inside tuned once per "
                      "training fold, " + ", ".join(REAL_DATA_LEFT_OUT) + " on the orchard only, "
                      "a time budget on the scaling study. `skautomata benchmark --full` "
                      "runs every row and every method with exhaustive grids."]
    for (folder, data, protocol, *_), res in zip(plans, results):
        summ = res.summary()
        protos = list(dict.fromkeys(summ.index.get_level_values(0))) if len(summ) else []
        lines += ["", f"## {folder}", "", (f"{data.name}. Accuracy, mean ± std over the folds "
                  f"([details]({folder}/summary.md)):"), ""]
        lines.append("| method | " + " | ".join(f"{p} protocol" for p in protos) + " |")
        lines.append("|---|" + "---|" * len(protos))
        for m, info in res.methods.items():
            name = f"{m} (offline)" if info.offline else m
            lines.append(f"| {name} | " + " | ".join(_fmt_acc(summ, p, m) for p in protos)
                         + " |")
        if res.scaling is not None:
            sk = res.scaling[~res.scaling["status"].isin(["ok"])]
            budget = res.meta.get("scaling_budget", {})
            lines += ["", f"Scaling study ([scaling.csv]({folder}/scaling.csv)): budget "
                          f"{budget.get('per_measurement_s', float('nan')):g} s per "
                          "measurement" + (f", {budget['study_s']:g} s in all"
                                           if budget.get("study_s") else "")
                      + "; a measurement predicted from the smaller ones to exceed it is "
                        "skipped before it starts."]
            if len(sk):
                lines += ["", "| method | study | features | rows | status |",
                          "|---|---|---|---|---|"]
                for _, r in sk.iterrows():
                    lines.append(f"| {r['method']} | {r['study']} | {r['n_features']} | "
                                 f"{r['n_samples']} | {r['status']} |")
            else:
                lines.append("Every measurement ran.")
    if warning_lines:
        lines += ["", "## Warnings", ""] + [f"* {w}" for w in warning_lines]
    lines += ["", f"Command: `skautomata {shlex.join(sys.argv[1:]) if sys.argv[1:] else ''}`"
              .rstrip()]
    return "\n".join(lines)


def _final_table(plans, results, elapsed, first):
    """The stdout table: one line per (data set, protocol, method), columns aligned."""
    rows = []
    for (folder, *_), res in zip(plans, results):
        for (p, m), r in res.summary().iterrows():
            rows.append((folder or "", p, m, f"{r['accuracy_mean']:.3f} ± {r['accuracy_std']:.3f}",
                         f"{r['fit_time_mean']:.3f}s", f"{r['predict_time_mean']:.3f}s"))
    head = ("data", "protocol", "method", "accuracy", "fit", "predict")
    keep = [i for i in range(6) if i != 0 or any(r[0] for r in rows)]
    table = [tuple(r[i] for i in keep) for r in [head] + rows]
    widths = [max(len(r[c]) for r in table) for c in range(len(keep))]
    right = {3, 4, 5}
    out = []
    for r in table:
        cells = [r[c].rjust(widths[c]) if keep[c] in right else r[c].ljust(widths[c])
                 for c in range(len(keep))]
        out.append("  ".join(cells).rstrip())
    for (folder, *_), res in zip(plans, results):
        if res.scaling is None:
            continue
        sk = res.scaling[res.scaling["status"] != "ok"]
        if len(sk):
            out.append(f"scaling study{' (' + folder + ')' if folder else ''}: "
                       f"{len(sk)} of {len(res.scaling)} measurements not within the budget "
                       "(details in summary.md and scaling.csv):")
            for (study, m), g in sk.groupby(["study", "method"], sort=False):
                what = ("features " + ",".join(map(str, g["n_features"])) if study == "features"
                        else "rows " + ",".join(map(str, g["n_samples"])))
                first_reason = str(g["status"].iloc[0])
                out.append(f"  {m}: {what}: {first_reason}")
    out.append(f"report: {first} ({elapsed:.0f}s)")
    return "\n".join(out)


def _add_replay_parser(sub):
    p = sub.add_parser(
        "replay", help="run a saved model over a recorded log (ROS bag or CSV of signals)",
        description=(
            "Run a model file (skautomata.inference.save_model) over a recorded log one frame "
            "at a time, as the robot would: a ROS bag (.bag, a ROS 2 bag folder, .db3, .mcap; "
            "needs skautomata[ros]) through the perception to the signals, or a CSV table of "
            "signals with the model's column names. Writes per frame the time, the belief "
            "p_<state> of each state, the state, its confidence, log_likelihood and the "
            "alarms: impossible (no state could produce the observation: the observer "
            "recovered), uncertain (confidence below --min-confidence) and alarm (either)."))
    p.add_argument("model", metavar="MODEL", help="model file (.npz) from save_model")
    p.add_argument("log", metavar="LOG", help="ROS bag or CSV table of signals")
    p.add_argument("--out", metavar="FILE.csv", help="the per-frame table (default: stdout)")
    p.add_argument("--plot", metavar="FILE.png", help="also draw the belief over time")
    p.add_argument("--scan-topic", metavar="TOPIC",
                   help="sensor_msgs/LaserScan topic (default: the bag's only one)")
    p.add_argument("--cloud-topic", metavar="TOPIC", help="sensor_msgs/PointCloud2 topic")
    p.add_argument("--odom-topic", metavar="TOPIC",
                   help="nav_msgs/Odometry topic (needed for a model taking 'moving')")
    p.add_argument("--tolerance", type=float, default=0.1, metavar="S",
                   help="a frame takes the latest cloud and odometry message at most S "
                        "seconds older than its scan (default: %(default)s)")
    p.add_argument("--drop-unmatched", action="store_true",
                   help="leave out the frames without a cloud or odometry message within "
                        "the tolerance")
    p.add_argument("--max-range", type=float, metavar="M",
                   help="laser readings at or beyond M are no return (default: range_max)")
    p.add_argument("--laser-height", type=float, default=0.5, metavar="M",
                   help="height of the laser above the ground (default: %(default)s)")
    p.add_argument("--min-confidence", type=float, default=0.5, metavar="P",
                   help="a frame whose state has less probability is uncertain "
                        "(default: %(default)s)")
    p.add_argument("--time", metavar="COL", help="CSV: the time column (default: 'time' if "
                                                 "present, else the row number)")
    p.add_argument("--sequence", metavar="COL",
                   help="CSV: column of sequence ids; the observer starts afresh where it "
                        "changes")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary line")


def _writable_file(option, path):
    """``path`` can be created: its folder exists and it is not a folder itself."""
    path = Path(path)
    if path.is_dir():
        raise UserDataError(f"{option} {str(path)!r} is a folder; give a file name")
    if not path.parent.is_dir():
        raise UserDataError(f"{option} {str(path)!r}: no folder {str(path.parent)!r}")
    return path


def _replay(args):
    """The ``replay`` command; returns 0 or raises UserDataError."""
    from skautomata.inference import plot_replay, replay_log

    out = None if args.out is None else _writable_file("--out", args.out)
    plot = None if args.plot is None else _writable_file("--plot", args.plot)
    bag_options = {"tolerance": args.tolerance, "laser_height": args.laser_height,
                   "unmatched": "drop" if args.drop_unmatched else "keep"}
    if args.max_range is not None:
        bag_options["max_range"] = args.max_range
    shown = set()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            table = replay_log(args.model, args.log, scan_topic=args.scan_topic,
                               cloud_topic=args.cloud_topic, odom_topic=args.odom_topic,
                               min_confidence=args.min_confidence, time_column=args.time,
                               sequence=args.sequence, bag_options=bag_options,
                               progress=not args.quiet and sys.stderr.isatty())
        except (ValueError, ImportError) as exc:
            raise UserDataError(str(exc).splitlines()[0]) from None
        finally:
            for w in caught:
                text = (str(w.message).strip().splitlines() or [w.category.__name__])[0]
                if text not in shown:
                    shown.add(text)
                    print(f"skautomata replay: warning: {text}", file=sys.stderr)
    try:
        table.to_csv(sys.stdout if out is None else out, index=False)
        if plot is not None:
            from matplotlib.figure import Figure

            fig = Figure(figsize=(10, 3.5), layout="constrained")
            plot_replay(table, ax=fig.add_subplot())
            fig.savefig(plot)
    except OSError as exc:
        raise UserDataError(f"cannot write the output ({exc.strerror or exc})") from None
    if not args.quiet:
        print(f"skautomata replay: {len(table)} frames, {int(table['impossible'].sum())} "
              f"impossible, {int(table['uncertain'].sum())} uncertain"
              + (f" -> {out}" if out is not None else ""), file=sys.stderr)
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
    if args.command == "replay":
        try:
            return _replay(args)
        except UserDataError as exc:
            print(f"skautomata replay: error: {exc}", file=sys.stderr)
            return 2
    return 2  # pragma: no cover - argparse requires a command


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
