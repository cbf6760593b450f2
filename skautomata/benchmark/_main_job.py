"""The main job, ``skautomata benchmark``: every data set of the run compared and reported.

Every data set of the run (the orchard table or the user's, then the real
sequences) is cross-validated with its methods, the first also timed by the
scaling study; each gets its report folder, the run a top-level summary.
"""

from __future__ import annotations

import os
import shutil
import sys
import time
import warnings
from pathlib import Path

from .._files import write_text
from .._warnings import run_in_processes
from ._console import Console
from ._data import UserDataError, decimate
from ._main_data import (
    REAL_DATA,
    REAL_DATA_LEFT_OUT,
    _max_rows,
    _orchard_or_user_data,
    _real_data,
    _still_level,
    _still_value,
    default_method_names,
)
from ._main_summary import _final_table, index_summary
from ._methods import DEFAULT_METHODS
from ._report_folder import CHECKPOINT_NAME, MANIFEST_NAME, check_out_dir, clear_report

#: Defaults of the scaling study: (sizes, seconds per measurement, seconds for the study).
_SCALING = {"quick": ([200, 400, 800], 5.0, 30.0),
            "default": ([300, 1000, 3000, 10000, 30000], 10.0, 45.0),
            "full": ([1000, 3000, 10000, 30000, 100000], 60.0, None)}

#: The default run's scaling study: the methods of the paper's Fig. 15 (the automaton, an
#: SVM, AdaBoost), the HMM and the strongest frame classifier, planned to fit its budget.
DEFAULT_SCALING_METHODS = ("automaton", "svm_rbf", "adaboost", "ghmm", "hgb")


def _load():
    try:
        return os.getloadavg()[0]
    except (OSError, AttributeError):  # pragma: no cover - not on every platform
        return float("nan")


def _method_names(args, data, still_level, full, names=None):
    """Methods that apply to ``data`` (built-ins needing an absent input column dropped).

    ``names``: the built-ins to build when ``--methods`` is not given (default: all).
    """
    import numpy as np

    from ._methods import make_methods

    kwargs = {"classes": np.unique(data.y), "n_signals": data.X.shape[1],
                  "n_inputs": 0 if data.input_values is None else len(np.unique(data.input_values)),
                  "still_level": still_level, "has_nan": bool(np.isnan(data.X).any()),
                  "quick": args.quick, "random_state": args.seed, "full": full,
                  "window_features": args.window_features}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        methods = make_methods(args.methods if args.methods is not None else names, **kwargs)
    return methods, kwargs


def benchmark_command(args):
    """The ``skautomata benchmark`` command: the main job, a problem told in one line.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line of ``skautomata benchmark`` (see
        :func:`skautomata.cli.build_parser`).

    Returns
    -------
    status : int
        0 once the report is written, 2 on a problem with the data, the options
        or the report folder (one line on stderr).
    """
    try:
        return _run(args)
    except UserDataError as exc:
        print(f"skautomata benchmark: error: {exc}", file=sys.stderr)
        return 2


def _run(args):
    from ._runner import run_benchmark
    from ._scaling import run_scaling

    t_wall = time.perf_counter()
    load_start = _load()
    out = check_out_dir(args.out)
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
    console = Console(args.quiet)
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
        # joblib on the benchmark's own checkpoint of finished folds: nothing a user can act on
        warnings.filterwarnings("ignore", message="Persisting input arguments",
                                category=UserWarning)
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
        write_text(index, index_summary(plans, results, notes, console.warnings,
                                        time.perf_counter() - t_wall, load_start, _load(),
                                        mode, args) + "\n")
        written.append(index)
    write_text(
        out / MANIFEST_NAME, "\n".join(sorted(str(p.relative_to(out)) for p in written)) + "\n")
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
    written = run_in_processes(write_report, list(zip(results, where)), n_jobs=n_jobs)
    return dict(zip(folders, written))


def _run_jobs(args, out, plans, console, bar, run_benchmark, run_scaling, sizes, budget,
              total_budget):
    """Cross-validation of every data set, then the scaling study on the first."""
    import numpy as np

    from ._scaling import plan_scaling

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
                      "orchard": data.orchard, "window_features": args.window_features}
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
            plan = None
            if not args.full and not args.quick:
                # planned from the folds' times: it measures what it shows, skips nothing
                names = [m.name for m in methods if m.name in DEFAULT_SCALING_METHODS
                         or args.methods is not None]
                plan = plan_scaling({m: ref[m] for m in names if m in ref}, data.X.shape[1],
                                    feature_counts=args.features, sample_sizes=sizes,
                                    base_size=base, time_budget=budget,
                                    total_budget=total_budget)
                if bar is not None:  # the bar counted every method at every size
                    planned = (len(plan["features"]) * len(args.features)
                               + sum(len(v) for v in plan["samples"].values()))
                    bar.total -= len(methods) * (len(args.features) + len(sizes)) - planned
                    bar.refresh()
            result.scaling = run_scaling(methods, data.X, data.y, data.sequence_ids, inp,
                                         feature_counts=args.features, sample_sizes=sizes,
                                         base_size=base, time_budget=budget,
                                         total_budget=None if plan else total_budget,
                                         reference_times=ref, random_state=args.seed,
                                         verbose=console.lines, progress=bar, plan=plan)
            result.meta["scaling_budget"] = {"per_measurement_s": budget,
                                             "study_s": total_budget}
            if plan is not None:
                result.meta["scaling_plan"] = plan["left_out"]
    return results
