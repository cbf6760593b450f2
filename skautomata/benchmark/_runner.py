"""Folds x methods through joblib (locally or on Dask), each finished fold kept by joblib.Memory."""

from __future__ import annotations

import concurrent.futures
import contextlib
import platform
import sys
import time
from pathlib import Path

import joblib
import numpy as np
import pandas as pd
import sklearn

import skautomata

from .._warnings import warn
from ._fold import run_fold
from ._methods import make_methods
from ._protocols import contiguous_blocks, paper_splits, sequence_splits
from ._result import FOLD_COLUMNS, BenchmarkResult

#: What runs one task (a module attribute, so that a task can be stood in for).
_run_one = run_fold


class BenchmarkWarning(UserWarning):
    """A warning raised inside a benchmark task (in a worker), passed on once per message.

    Examples
    --------
    >>> from skautomata.benchmark import BenchmarkWarning
    >>> issubclass(BenchmarkWarning, UserWarning)
    True
    """


#: Seconds to wait for a Dask scheduler to answer before giving up.
SCHEDULER_TIMEOUT = 30


def _probe_scheduler(address, timeout):
    """Raise ConnectionError unless a Dask scheduler completes the handshake within
    ``timeout`` seconds (a port that accepts and never answers would hang the client)."""
    import asyncio

    from distributed.comm import connect

    async def probe():
        comm = await asyncio.wait_for(connect(address, timeout=timeout), timeout)
        await comm.close()

    # in a thread of its own: the caller may be inside an event loop (a notebook)
    with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool:
        try:
            pool.submit(asyncio.run, probe()).result(timeout + 5)
        except (OSError, asyncio.TimeoutError, TimeoutError) as exc:
            raise ConnectionError(f"no Dask scheduler answered at {address!r} within "
                                  f"{timeout} s ({type(exc).__name__})") from exc


@contextlib.contextmanager
def _backend(scheduler):
    if scheduler is None:
        yield
        return
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover - optional extra
        raise ImportError("a Dask scheduler needs the optional extra: "
                          "pip install 'skautomata[distributed]'") from exc
    own = isinstance(scheduler, str)
    if own:
        _probe_scheduler(scheduler, SCHEDULER_TIMEOUT)
        client = Client(scheduler, timeout=SCHEDULER_TIMEOUT)
    else:
        client = scheduler
    try:
        with joblib.parallel_config(backend="dask"):
            yield
    finally:
        if own:
            client.close()


def _stored_fold(method, X, inp, y, seq, split, labels, versions, computed=None):
    """The row of one fold, through :class:`joblib.Memory`.

    Cached under every argument but ``computed``: called with the row a
    worker ``computed``, it stores that row; called again with the same
    arguments, it returns the stored row without running anything. The
    folds themselves run in the workers, so the cache is written by this
    process only, wherever the workers are.
    """
    if computed is None:
        computed = _run_one(method, X, inp, y, seq, split, labels)
    return computed


def _memory(memory):
    if memory is None or isinstance(memory, joblib.Memory):
        return memory
    return joblib.Memory(Path(memory), verbose=0)


def _log(verbose, msg):
    if verbose:
        print(msg, file=sys.stderr, flush=True)


def _pass_on_warnings(row, seen):
    """Warn in the calling process, once per distinct message, about a task's warnings."""
    for line in row.get("warnings") or ():
        if line not in seen:
            seen.add(line)
            warn(f"{row['method']}: {line}", BenchmarkWarning)


def _status(row):
    if row["error"]:
        return row["error"]
    return (f"acc={row['accuracy']:.3f} fit={row['fit_time']:.3f}s "
            f"predict={row['predict_time']:.3f}s")


def _plain(values):
    return [v.item() if hasattr(v, "item") else v for v in values]


def run_benchmark(X, y, sequence_ids=None, *, input_values=None, methods=None,
                  protocol="both", n_repeats=5, quick=False, random_state=0, n_jobs=1,
                  scheduler=None, verbose=True, still_level=0, data_name="data",
                  memory=None, full=False, progress=None, orchard=False,
                  window_features=False):
    """Compare methods under the paper's and the sequence-aware 5x2 protocols.

    Every fold is a :func:`~sklearn.model_selection.cross_validate` of one
    method on one split of :func:`paper_splits` or :func:`sequence_splits`;
    the folds run through :class:`joblib.Parallel`, the longest first.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_signals)
        Continuous signals (may contain NaN).
    y : array-like of shape (n_samples,)
        State labels.
    sequence_ids : array-like of shape (n_samples,), default=None
        Sequence (tour) of every row; rows of a sequence in time order.
        ``None``: one sequence in row order. With fewer than six sequences
        the sequence protocol cuts them into contiguous blocks
        (:func:`contiguous_blocks`), and each block is then its own sequence
        for the methods of that protocol: no transition is learnt across a
        cut and no test block is filtered across one.
    input_values : array-like of shape (n_samples,), default=None
        Discrete input (e.g. motion), read only by methods that use it;
        coded to levels ``0..n_inputs-1`` in sorted order.
    methods : sequence of (str or estimator), default=None
        See :func:`make_methods`; ``None``: all built-in methods.
    protocol : {"paper", "sequence", "both"}, default="both"
        Which protocol(s) to run.
    n_repeats : int, default=5
        Repetitions of the 2-fold split.
    quick : bool, default=False
        Smaller grids (see :func:`make_methods`).
    random_state : int, default=0
        Seed of the splits and of every randomised estimator: results other
        than times are identical for equal seeds.
    n_jobs : int, default=1
        joblib workers over (protocol, repeat, fold, method) tasks.
    scheduler : str or distributed.Client, default=None
        Dask scheduler address (``tcp://host:8786``) or client: run the tasks
        on that cluster through joblib's Dask backend.
    verbose : bool, default=True
        One progress line per finished task on stderr.
    still_level : int, default=0
        Input level that means "standing still".
    data_name : str, default="data"
        Name of the data in the report.
    memory : str, Path or joblib.Memory, default=None
        Where every finished fold is stored as it finishes
        (:class:`joblib.Memory`), so that an interrupted run (Ctrl-C, a
        killed job) keeps it: a rerun with the same data, methods and
        settings reads those folds back instead of running them (a line
        says how many). Other data or settings never match a stored fold.
        ``n_jobs`` and ``scheduler`` do not change results and are not part
        of the key.
    full : bool, default=False
        Exhaustive SVM grid searches instead of successive halving (see
        :func:`make_methods`).
    progress : object with an ``update(n)`` method, default=None
        Told of every finished task (e.g. a ``tqdm`` bar); tasks read back
        from ``memory`` count at once.
    orchard : bool, default=False
        The data is the paper's orchard: the report then checks the paper's
        findings (:mod:`skautomata.orchard`).
    window_features : bool, default=False
        Also run every frame classifier and over-time method of ``methods``
        fed window features (``<m>_windows``, see :func:`make_methods`),
        under the same protocols and folds.

    Warns
    -----
    BenchmarkWarning
        Once per distinct warning raised inside the tasks (e.g. a
        convergence warning), prefixed by the method's name.

    Returns
    -------
    result : BenchmarkResult

    Examples
    --------
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import run_benchmark
    >>> X, y = make_quantisation_demo(300, random_state=0)
    >>> res = run_benchmark(X, y, methods=["adaboost", "ghmm"], n_repeats=2,
    ...                     protocol="paper", verbose=False)
    >>> res.folds.shape[0], sorted(res.folds["method"].unique())
    (8, ['adaboost', 'ghmm'])
    """
    if protocol not in ("paper", "sequence", "both"):
        raise ValueError(f"protocol must be 'paper', 'sequence' or 'both', got {protocol!r}")
    X = np.asarray(X, dtype=float)
    y = np.asarray(y)
    n = X.shape[0]
    seq = np.zeros(n, dtype=np.int64) if sequence_ids is None else np.asarray(sequence_ids)
    labels = np.unique(y)
    inp, input_levels = None, []
    if input_values is not None:
        input_levels, inp = np.unique(np.asarray(input_values), return_inverse=True)
        inp = inp.astype(float)
    has_nan = bool(np.isnan(X).any())
    method_list = make_methods(methods, classes=labels, n_signals=X.shape[1],
                               n_inputs=len(input_levels), still_level=still_level,
                               has_nan=has_nan, quick=quick, random_state=random_state, full=full,
                               window_features=window_features)
    splits, seq_kind = [], None
    if protocol in ("paper", "both"):
        splits += paper_splits(y, n_repeats=n_repeats, random_state=random_state)
    if protocol in ("sequence", "both"):
        s, seq_kind = sequence_splits(seq, n, n_repeats=n_repeats, random_state=random_state)
        splits += s
    # Where the sequence protocol cut the sequences into blocks, each block is its own sequence
    # there: no transition is counted across a cut, and no test block is filtered across one.
    seq_of = {"paper": seq, "sequence": seq}
    if seq_kind == "blocks":
        seq_of["sequence"] = contiguous_blocks(seq, n)[0]
    tasks = [(m, sp) for sp in splits for m in method_list]
    versions = (skautomata.__version__, sklearn.__version__)
    store = _memory(memory)
    stored = None if store is None else store.cache(_stored_fold, ignore=["computed"])
    args = [(m, X, inp, y, seq_of[sp.protocol], sp, labels, versions) for m, sp in tasks]
    finished = {}
    if stored is not None:
        finished = {k: stored(*a) for k, a in enumerate(args) if stored.check_call_in_cache(*a)}
    # the longest tasks first, so that no worker waits alone for one at the end
    todo = sorted((k for k in range(len(tasks)) if k not in finished),
                  key=lambda k: tasks[k][0].cost_rank)
    n_done = len(finished)
    _log(verbose, f"benchmark: {len(method_list)} methods x {len(splits)} splits "
                  f"= {len(tasks)} fits on {n} rows, n_jobs={n_jobs}"
                  + (f", scheduler={scheduler}" if scheduler is not None else ""))
    if n_done:
        _log(verbose, f"resuming: {n_done} of {len(tasks)} tasks already finished in "
                      f"{store.location}; running the other {len(todo)}")
        if progress is not None:
            progress.update(n_done)
    width = max([20] + [len(m.name) for m in method_list])
    seen_warnings = set()
    t_start = time.perf_counter()
    with _backend(scheduler):
        par = joblib.Parallel(n_jobs=n_jobs if scheduler is None else -1, return_as="generator")
        rows = par(joblib.delayed(_run_one)(*args[k][:-1]) for k in todo)
        for count, (k, row) in enumerate(zip(todo, rows), n_done + 1):
            finished[k] = row if stored is None else stored(*args[k], computed=row)
            _log(verbose, f"[{count:>4}/{len(tasks)}] {row['protocol']:<8} r{row['repeat']}f"
                          f"{row['fold']} {row['method']:<{width}} {_status(row)} "
                          f"({time.perf_counter() - t_start:.0f}s elapsed)")
            _pass_on_warnings(row, seen_warnings)
            if progress is not None:
                progress.update(1)
    folds = pd.DataFrame([finished[k] for k in range(len(tasks))], columns=FOLD_COLUMNS)
    folds["chosen"] = folds["chosen"].astype(object).fillna("").astype(str)  # stored without it
    meta = {"data": data_name, "n_samples": int(n), "n_signals": int(X.shape[1]),
            "n_sequences": len(np.unique(seq)), "classes": [str(c) for c in labels],
            "input_levels": [str(v) for v in input_levels], "protocol": protocol,
            "n_repeats": int(n_repeats), "sequence_protocol_groups": seq_kind,
            "labels_raw": _plain(labels), "has_nan": has_nan, "orchard": bool(orchard),
            "random_state": random_state, "quick": bool(quick), "full": bool(full),
            "window_features": bool(window_features), "n_jobs": n_jobs,
            "scheduler": None if scheduler is None else str(scheduler),
            "python": platform.python_version(), "sklearn": sklearn.__version__,
            "machine": _machine(), "skautomata": skautomata.__version__,
            "cpu_count": joblib.cpu_count(),
            "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}
    return BenchmarkResult(folds=folds, labels=_plain(labels),
                           methods={m.name: m.info() for m in method_list}, meta=meta)


def _machine() -> str:
    """The architecture and the CPU model (from /proc/cpuinfo on Linux, where
    ``platform.processor()`` is empty)."""
    model = platform.processor() or ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{platform.machine()} {model}".strip()
