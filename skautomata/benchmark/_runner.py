"""Run folds x methods x repetitions through joblib (locally or on Dask)."""

from __future__ import annotations

import contextlib
import hashlib
import json
import platform
import re
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import joblib
import numpy as np
import pandas as pd
import sklearn
from sklearn.base import clone
from threadpoolctl import threadpool_limits

from ._methods import Method, make_methods
from ._metrics import (brier_score, confusion_predicted_by_actual, expected_calibration_error,
                       multiclass_log_loss, paired_ttest_5x2cv, reliability_bins)
from ._protocols import paper_splits, sequence_splits

#: Columns of :attr:`BenchmarkResult.folds` that do not depend on the machine.
RESULT_COLUMNS = ["protocol", "repeat", "fold", "method", "n_train", "n_test", "accuracy",
                  "log_loss", "ece", "brier", "error"]
TIME_COLUMNS = ["fit_time", "predict_time"]
#: Per-fold arrays: ``confusion`` (rows predicted, columns actual) and
#: ``reliability`` (:func:`reliability_bins` of the test probabilities, or None).
EXTRA_COLUMNS = ["confusion", "reliability"]


@dataclass
class BenchmarkResult:
    """Outcome of :func:`run_benchmark`.

    Attributes
    ----------
    folds : pandas.DataFrame
        One row per (protocol, repeat, fold, method), every fit and
        prediction timed single-threaded (BLAS/OpenMP pools limited to one
        thread): ``accuracy``,
        ``log_loss``, ``ece`` (top-label expected calibration error),
        ``brier`` (NaN for methods without ``predict_proba``), ``fit_time``
        and ``predict_time`` in seconds, ``error`` (empty unless the fold
        failed) and ``confusion`` (rows predicted, columns actual).
    labels : list
        Class order of the confusion matrices.
    methods : dict
        Method name -> description.
    meta : dict
        Data, protocol and machine description.
    scaling : pandas.DataFrame or None
        Filled by :func:`run_scaling` when requested.

    Examples
    --------
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import run_benchmark
    >>> X, y = make_quantisation_demo(300, random_state=0)
    >>> res = run_benchmark(X, y, methods=["adaboost", "ghmm"], protocol="paper",
    ...                     verbose=False)
    >>> res.summary().index.tolist()
    [('paper', 'adaboost'), ('paper', 'ghmm')]
    >>> res.mean_confusion("paper", "ghmm").shape
    (3, 3)
    >>> res.significance(reference="ghmm")[["method", "n_repeats"]].values.tolist()
    [['adaboost', 5]]
    """

    folds: pd.DataFrame
    labels: list
    methods: dict
    meta: dict = field(default_factory=dict)
    scaling: pd.DataFrame | None = None

    @classmethod
    def from_json(cls, path):
        """Read a result back from the ``results.json`` of a report folder.

        Parameters
        ----------
        path : str or Path
            The ``results.json`` written by :func:`write_report`.

        Returns
        -------
        result : BenchmarkResult
            Same folds, labels, methods, meta and scaling, e.g. to re-render
            a report with :func:`write_report` without re-running.
        """
        import json
        from pathlib import Path

        doc = json.loads(Path(path).read_text())
        folds = pd.DataFrame(doc["folds"], columns=RESULT_COLUMNS + TIME_COLUMNS + EXTRA_COLUMNS)
        for c in ["accuracy", "log_loss", "ece", "brier"] + TIME_COLUMNS:
            folds[c] = folds[c].astype(float)
        folds["error"] = folds["error"].fillna("").astype(str)
        scaling = pd.DataFrame(doc["scaling"]) if doc.get("scaling") is not None else None
        if scaling is not None:
            for c in TIME_COLUMNS:
                scaling[c] = scaling[c].astype(float)
        labels = doc["meta"].get("labels_raw", doc["labels"])
        return cls(folds=folds, labels=labels, methods=doc["methods"], meta=doc["meta"],
                   scaling=scaling)

    def summary(self):
        """Mean and standard deviation of every metric per protocol and method.

        Returns
        -------
        summary : pandas.DataFrame
            Indexed by (protocol, method), in the order methods were given.
        """
        ok = self.folds[self.folds["error"] == ""]
        cols = ["accuracy", "log_loss", "ece", "brier", "fit_time", "predict_time"]
        agg = ok.groupby(["protocol", "method"], sort=False)[cols].agg(["mean", "std"])
        agg.columns = [f"{c}_{s}" for c, s in agg.columns]
        agg["n_folds"] = ok.groupby(["protocol", "method"], sort=False).size()
        return agg

    def mean_confusion(self, protocol, method, normalize=True):
        """Confusion matrix summed over folds, rows predicted, columns actual.

        Parameters
        ----------
        protocol, method : str
            Which cell of the benchmark.
        normalize : bool, default=True
            Divide each column by its total: entry ``[i, j]`` is then the
            fraction of actual class ``j`` predicted as class ``i``.

        Returns
        -------
        cm : ndarray of shape (n_classes, n_classes)
        """
        sel = self.folds[(self.folds["protocol"] == protocol) & (self.folds["method"] == method)
                         & (self.folds["error"] == "")]
        cm = np.sum([np.asarray(c) for c in sel["confusion"]], axis=0).astype(float)
        if normalize:
            cm = cm / np.maximum(cm.sum(axis=0, keepdims=True), 1.0)
        return cm

    def significance(self, reference="automaton", metric="accuracy"):
        """5x2cv paired t-test (and F-test) of ``reference`` against every method.

        Parameters
        ----------
        reference : str, default="automaton"
            Method compared with the others.
        metric : str, default="accuracy"
            Column of :attr:`folds`.

        Returns
        -------
        tests : pandas.DataFrame
            One row per (protocol, method): ``mean_diff`` (reference minus
            method), ``t``, ``p_t``, ``F``, ``p_F``.
        """
        rows = []
        for protocol, df in self.folds.groupby("protocol", sort=False):
            piv = df[df["error"] == ""].pivot_table(index=["repeat", "fold"], columns="method",
                                                    values=metric)
            if reference not in piv:
                continue
            for m in [x for x in self.methods if x in piv.columns]:
                if m == reference:
                    continue
                both = piv[[reference, m]].dropna()
                n_rep = both.index.get_level_values(0).nunique()
                if len(both) != 2 * n_rep or n_rep < 1:
                    continue
                a = both[reference].to_numpy().reshape(n_rep, 2)
                b = both[m].to_numpy().reshape(n_rep, 2)
                rows.append({"protocol": protocol, "reference": reference, "method": m,
                             **paired_ttest_5x2cv(a, b)})
        return pd.DataFrame(rows)


def _expand_proba(proba, est_classes, labels):
    full = np.zeros((proba.shape[0], len(labels)))
    pos = np.searchsorted(labels, est_classes)
    full[:, pos] = proba
    return full


def _final_classes(est):
    for obj in (est, getattr(est, "best_estimator_", None)):
        if obj is not None and hasattr(obj, "classes_"):
            return np.asarray(obj.classes_)
    return np.asarray(est[-1].classes_)


_WARMED: set = set()


def _warm_up(method, Xm, y, seq, tr):
    """Fit and predict once on a few rows so that JIT compilation is not timed.

    Runs once per method and worker process; failures are left to the timed run.
    Skipped for a method whose ``extra["jit"]`` is False (the built-in
    scikit-learn frame classifiers: nothing of theirs is compiled on first use).
    """
    if method.name in _WARMED or method.extra.get("jit", True) is False:
        return
    _WARMED.add(method.name)
    rows = tr[::max(1, len(tr) // 300)]
    params = {"sequence_ids": seq[rows]} if method.sequence else {}
    try:
        with sklearn.config_context(enable_metadata_routing=True), warnings.catch_warnings(), \
                threadpool_limits(limits=1):
            warnings.simplefilter("ignore")
            est = clone(method.estimator).fit(Xm[rows], y[rows], **params)
            if hasattr(est, "predict_proba"):
                est.predict_proba(Xm[rows], **params)
            else:
                est.predict(Xm[rows], **params)
    except Exception:
        pass


def _cost_rank(method):
    """Rough order of a task's length (0: longest): over-time methods, SVMs, boosting, rest."""
    name = method.name
    if name.endswith("_over_time"):
        return 0
    if name.startswith("svm_"):
        return 1
    if name.startswith("hgb"):
        return 2
    return 3


def _run_one(method: Method, X, inp, y, seq, split, labels):
    """Fit on the training rows, predict the test rows, measure (one task)."""
    Xm = np.column_stack([X, inp]) if method.uses_input else X
    tr, te = split.train, split.test
    _warm_up(method, Xm, y, seq, tr)
    fit_params = {"sequence_ids": seq[tr]} if method.sequence else {}
    pred_params = {"sequence_ids": seq[te]} if method.sequence else {}
    row = {"protocol": split.protocol, "repeat": split.repeat, "fold": split.fold,
           "method": method.name, "n_train": len(tr), "n_test": len(te), "accuracy": np.nan,
           "log_loss": np.nan, "ece": np.nan, "brier": np.nan, "error": "",
           "fit_time": np.nan, "predict_time": np.nan,
           "confusion": np.zeros((len(labels), len(labels)), dtype=int).tolist(),
           "reliability": None}
    caught = []
    try:
        with sklearn.config_context(enable_metadata_routing=True), threadpool_limits(limits=1), \
                warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            # Under random sampling, consecutive training rows are not consecutive
            # frames, so labels may "change state while standing still": expected here.
            warnings.filterwarnings("ignore", message="transition_mask forbids",
                                    category=UserWarning)
            est = clone(method.estimator)
            t0 = time.perf_counter()
            est.fit(Xm[tr], y[tr], **fit_params)
            row["fit_time"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            if hasattr(est, "predict_proba"):
                proba = est.predict_proba(Xm[te], **pred_params)
                row["predict_time"] = time.perf_counter() - t0
                proba = _expand_proba(np.asarray(proba, dtype=float), _final_classes(est), labels)
                y_pred = labels[np.argmax(proba, axis=1)]
                row["log_loss"] = multiclass_log_loss(y[te], proba, labels)
                row["ece"] = expected_calibration_error(y[te], proba, labels)
                row["brier"] = brier_score(y[te], proba, labels)
                row["reliability"] = reliability_bins(y[te], proba, labels).tolist()
            else:
                y_pred = np.asarray(est.predict(Xm[te], **pred_params))
                row["predict_time"] = time.perf_counter() - t0
        row["accuracy"] = float(np.mean(y_pred == y[te]))
        row["confusion"] = confusion_predicted_by_actual(y[te], y_pred, labels).tolist()
    except Exception as exc:  # one failing fold must not sink the run
        row["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
    row["warnings"] = _warning_lines(caught)
    return row


def _warning_lines(caught):
    """Distinct warnings of a task as one line each: ``"Category: message"``."""
    out = []
    for w in caught or ():
        text = str(w.message).strip().splitlines()
        line = f"{w.category.__name__}: {text[0] if text else ''}"[:300]
        if line not in out:
            out.append(line)
    return out


class BenchmarkWarning(UserWarning):
    """A warning raised inside a benchmark task (in a worker), passed on once per message.

    Examples
    --------
    >>> from skautomata.benchmark._runner import BenchmarkWarning
    >>> issubclass(BenchmarkWarning, UserWarning)
    True
    """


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
    client = Client(scheduler) if own else scheduler
    try:
        with joblib.parallel_config(backend="dask"):
            yield
    finally:
        if own:
            client.close()


#: First key of a checkpoint file's header line.
_CHECKPOINT_TAG = "skautomata_benchmark_checkpoint"


def _task_key(protocol, repeat, fold, method):
    return f"{protocol}/{int(repeat)}/{int(fold)}/{method}"


def _settings_fingerprint(X, y, seq, inp, method_list, splits):
    """Hash of everything that decides the results (not n_jobs, not the scheduler)."""
    h = hashlib.sha256()
    for a in (X, inp):
        if a is not None:
            h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    for a in (y, seq):
        h.update("\x1f".join(map(str, np.asarray(a).tolist())).encode())
    for m in method_list:
        # no memory addresses: the same settings hash alike in another process
        h.update(re.sub(r" at 0x[0-9a-fA-F]+", "", f"{m.name}|{m.estimator!r}|"
                                                   f"{m.sequence}|{m.uses_input}").encode())
    for sp in splits:
        h.update(f"{sp.protocol}/{sp.repeat}/{sp.fold}".encode())
        h.update(np.asarray(sp.train, dtype=np.int64).tobytes())
    return h.hexdigest()[:16]


class _Checkpoint:
    """Append-only JSON-lines file of finished tasks: a header line, then one row per task.

    A rerun with the same settings reads the rows back and skips those tasks;
    a file of other settings is an error rather than overwritten. A line cut
    short by a kill is ignored.
    """

    def __init__(self, path, fingerprint):
        self.path = Path(path)
        self.fingerprint = fingerprint
        self.done = {}
        if self.path.is_file() and self.path.stat().st_size > 0:
            self._load()
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._append({_CHECKPOINT_TAG: 1, "settings": fingerprint})

    def _load(self):
        lines = self.path.read_text().splitlines()
        try:
            header = json.loads(lines[0])
        except (json.JSONDecodeError, IndexError):
            header = {}
        if header.get(_CHECKPOINT_TAG) != 1:
            raise ValueError(f"{self.path} exists and is not a benchmark checkpoint; "
                             "move it away or choose another --out")
        if header.get("settings") != self.fingerprint:
            raise ValueError(f"{self.path} holds the partial results of a run with other data "
                             "or settings; delete it to start afresh, or choose another --out")
        for line in lines[1:]:
            try:
                row = json.loads(line)
            except json.JSONDecodeError:  # the last line of a killed run
                continue
            self.done[_task_key(row["protocol"], row["repeat"], row["fold"], row["method"])] = row

    def _append(self, doc):
        text = json.dumps(doc, default=_json_default)
        with open(self.path, "a+", encoding="utf-8") as fh:
            fh.seek(0, 2)
            if fh.tell() > 0:
                fh.seek(fh.tell() - 1)
                if fh.read(1) != "\n":  # after a line cut short
                    fh.write("\n")
            fh.write(text + "\n")
            fh.flush()

    def add(self, row):
        self._append(row)
        self.done[_task_key(row["protocol"], row["repeat"], row["fold"], row["method"])] = row


def _json_default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"cannot store {type(o).__name__} in a checkpoint")


def _log(verbose, msg):
    if verbose:
        print(msg, file=sys.stderr, flush=True)


def _pass_on_warnings(row, seen):
    """Warn in the calling process, once per distinct message, about a task's warnings."""
    for line in row.get("warnings") or ():
        if line not in seen:
            seen.add(line)
            warnings.warn(f"{row['method']}: {line}", BenchmarkWarning, stacklevel=3)


def run_benchmark(X, y, sequence_ids=None, *, input_values=None, methods=None,
                  protocol="both", n_repeats=5, quick=False, random_state=0, n_jobs=1,
                  scheduler=None, verbose=True, still_level=0, data_name="data",
                  checkpoint=None, full=False, progress=None):
    """Compare methods under the paper's and the sequence-aware 5x2 protocols.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_signals)
        Continuous signals (may contain NaN).
    y : array-like of shape (n_samples,)
        State labels.
    sequence_ids : array-like of shape (n_samples,), default=None
        Sequence (tour) of every row; rows of a sequence in time order.
        ``None``: one sequence in row order.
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
    full : bool, default=False
        Exhaustive SVM grid searches instead of successive halving (see
        :func:`make_methods`).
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
    checkpoint : str or Path, default=None
        A JSON-lines file to which every finished task is appended as it
        finishes, so that an interrupted run (Ctrl-C, a killed job) keeps
        them. If the file exists and holds tasks of the same data and
        settings, those are not run again (a line says so); a file of other
        settings is a ``ValueError``. ``n_jobs`` and ``scheduler`` are not
        settings: they do not change results.
    progress : object with an ``update(n)`` method, default=None
        Told of every finished task (e.g. a ``tqdm`` bar); tasks read back
        from ``checkpoint`` count at once.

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
    inp, n_inputs, input_levels = None, 0, []
    if input_values is not None:
        input_levels, inp = np.unique(np.asarray(input_values), return_inverse=True)
        inp = inp.astype(float)
        n_inputs = len(input_levels)
    method_list = make_methods(methods, classes=labels, n_signals=X.shape[1], n_inputs=n_inputs,
                               still_level=still_level, has_nan=bool(np.isnan(X).any()),
                               quick=quick, random_state=random_state, full=full)
    splits, seq_kind = [], None
    if protocol in ("paper", "both"):
        splits += paper_splits(y, n_repeats=n_repeats, random_state=random_state)
    if protocol in ("sequence", "both"):
        s, seq_kind = sequence_splits(seq, n, n_repeats=n_repeats, random_state=random_state)
        splits += s
    tasks = [(m, sp) for sp in splits for m in method_list]
    store = None
    if checkpoint is not None:
        store = _Checkpoint(checkpoint, _settings_fingerprint(X, y, seq, inp, method_list, splits))
    key = (lambda m, sp: _task_key(sp.protocol, sp.repeat, sp.fold, m.name))
    todo = [(m, sp) for m, sp in tasks if store is None or key(m, sp) not in store.done]
    # the longest tasks first, so that no worker waits alone for one at the end
    todo.sort(key=lambda t: _cost_rank(t[0]))
    _log(verbose, f"benchmark: {len(method_list)} methods x {len(splits)} splits "
                  f"= {len(tasks)} fits on {n} rows, n_jobs={n_jobs}"
                  + (f", scheduler={scheduler}" if scheduler is not None else ""))
    if len(todo) < len(tasks):
        _log(verbose, f"resuming: {len(tasks) - len(todo)} of {len(tasks)} tasks already "
                      f"finished in {store.path}; running the other {len(todo)}")
    finished = dict(store.done) if store is not None else {}
    if progress is not None and len(todo) < len(tasks):
        progress.update(len(tasks) - len(todo))
    width = max([20] + [len(m.name) for m in method_list])
    seen_warnings = set()
    t_start = time.perf_counter()
    with _backend(scheduler):
        par = joblib.Parallel(n_jobs=n_jobs if scheduler is None else -1, return_as="generator")
        gen = par(joblib.delayed(_run_one)(m, X, inp, y, seq, sp, labels) for m, sp in todo)
        for k, row in enumerate(gen, len(tasks) - len(todo) + 1):
            if store is not None:
                store.add(row)
            finished[_task_key(row["protocol"], row["repeat"], row["fold"], row["method"])] = row
            status = (f"acc={row['accuracy']:.3f} fit={row['fit_time']:.3f}s "
                      f"predict={row['predict_time']:.3f}s") if not row["error"] else row["error"]
            _log(verbose, f"[{k:>4}/{len(tasks)}] {row['protocol']:<8} r{row['repeat']}f"
                          f"{row['fold']} {row['method']:<{width}} {status} "
                          f"({time.perf_counter() - t_start:.0f}s elapsed)")
            _pass_on_warnings(row, seen_warnings)
            if progress is not None:
                progress.update(1)
    rows = [finished[key(m, sp)] for m, sp in tasks]
    folds = pd.DataFrame(rows, columns=RESULT_COLUMNS + TIME_COLUMNS + EXTRA_COLUMNS)
    meta = {"data": data_name, "n_samples": int(n), "n_signals": int(X.shape[1]),
            "n_sequences": int(len(np.unique(seq))), "classes": [str(c) for c in labels],
            "input_levels": [str(v) for v in input_levels], "protocol": protocol,
            "n_repeats": int(n_repeats), "sequence_protocol_groups": seq_kind,
            "labels_raw": [c.item() if hasattr(c, "item") else c for c in labels],
            "random_state": random_state, "quick": bool(quick), "full": bool(full),
            "n_jobs": n_jobs,
            "scheduler": None if scheduler is None else str(scheduler),
            "python": platform.python_version(), "sklearn": sklearn.__version__,
            "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
            "cpu_count": joblib.cpu_count(),
            "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}
    return BenchmarkResult(folds=folds, labels=[c.item() if hasattr(c, "item") else c
                                                for c in labels],
                           methods={m.name: m.description for m in method_list}, meta=meta)
