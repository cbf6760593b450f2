"""The outcome of a benchmark run: one row per fold, and what is read off them."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..metrics import paired_ttest_5x2cv
from ._method import MethodInfo

#: Columns of :attr:`BenchmarkResult.folds` that do not depend on the machine.
RESULT_COLUMNS = ["protocol", "repeat", "fold", "method", "n_train", "n_test", "accuracy",
                  "log_loss", "ece", "brier", "error", "chosen"]
TIME_COLUMNS = ["fit_time", "predict_time"]
#: Per-fold arrays: ``confusion`` (rows predicted, columns actual) and
#: ``reliability`` (:func:`~skautomata.metrics.reliability_bins` of the test
#: probabilities, or None).
EXTRA_COLUMNS = ["confusion", "reliability"]
FOLD_COLUMNS = RESULT_COLUMNS + TIME_COLUMNS + EXTRA_COLUMNS


@dataclass
class BenchmarkResult:
    """Outcome of :func:`run_benchmark`.

    Attributes
    ----------
    folds : pandas.DataFrame
        One row per (protocol, repeat, fold, method), every fit and
        prediction timed single-threaded (BLAS/OpenMP pools limited to one
        thread): ``accuracy``, ``log_loss``, ``ece`` (top-label expected
        calibration error), ``brier`` (NaN for methods without
        ``predict_proba``), ``fit_time`` and ``predict_time`` in seconds,
        ``error`` (empty unless the fold failed), ``chosen`` (what a method
        with a ``choice_attribute`` chose on the fold's training rows, e.g.
        the model selector's candidate; empty otherwise), ``confusion`` (rows
        predicted, columns actual) and ``reliability``.
    labels : list
        Class order of the confusion matrices.
    methods : dict of str to MethodInfo
        What every method is, in the order they were given.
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

    def __post_init__(self):
        # a fold succeeded where "error" is empty: a table read back from CSV has NaN there
        # (and in "chosen"), which would otherwise read as every fold failed
        text = {c: self.folds[c].astype(object).fillna("").astype(str)
                for c in ("error", "chosen") if c in self.folds.columns}
        if text:
            self.folds = self.folds.assign(**text)

    def to_dict(self) -> dict:
        """The result as plain JSON-able types (NaN kept as float).

        Returns
        -------
        doc : dict
            ``meta``, ``labels``, ``methods`` (the fields of each
            :class:`MethodInfo`), ``folds`` and ``scaling`` as records.
        """
        return {"meta": self.meta, "labels": [str(c) for c in self.labels],
                "methods": {m: dataclasses.asdict(i) for m, i in self.methods.items()},
                "folds": self.folds.to_dict(orient="records"),
                "scaling": None if self.scaling is None else self.scaling.to_dict(orient="records")}

    @classmethod
    def from_json(cls, path) -> BenchmarkResult:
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
        doc = json.loads(Path(path).read_text())
        folds = pd.DataFrame(doc["folds"], columns=FOLD_COLUMNS)
        for c in ["accuracy", "log_loss", "ece", "brier"] + TIME_COLUMNS:
            folds[c] = folds[c].astype(float)
        scaling = pd.DataFrame(doc["scaling"]) if doc.get("scaling") is not None else None
        if scaling is not None:
            for c in TIME_COLUMNS:
                scaling[c] = scaling[c].astype(float)
        labels = doc["meta"].get("labels_raw", doc["labels"])
        methods = {m: dataclasses.replace(MethodInfo.from_dict(d), name=m)
                   for m, d in doc["methods"].items()}
        return cls(folds=folds, labels=labels, methods=methods, meta=doc["meta"],
                   scaling=scaling)

    def summary(self) -> pd.DataFrame:
        """Mean and standard deviation of every metric per protocol and method.

        Returns
        -------
        summary : pandas.DataFrame
            Indexed by (protocol, method), in the order methods were given;
            failed folds left out.
        """
        ok = self.folds[self.folds["error"] == ""]
        cols = ["accuracy", "log_loss", "ece", "brier", "fit_time", "predict_time"]
        agg = ok.groupby(["protocol", "method"], sort=False)[cols].agg(["mean", "std"])
        agg.columns = [f"{c}_{s}" for c, s in agg.columns]
        agg["n_folds"] = ok.groupby(["protocol", "method"], sort=False).size()
        return agg

    def mean_confusion(self, protocol, method, normalize=True) -> np.ndarray:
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

    def choices(self) -> pd.DataFrame:
        """How many folds chose each candidate, per protocol and method.

        Only methods with a ``choice_attribute`` (e.g. the model selector)
        record a choice; failed folds are left out.

        Returns
        -------
        counts : pandas.DataFrame
            Columns ``protocol``, ``method``, ``chosen``, ``n_folds``; in
            the order methods were given, the most chosen first.
        """
        columns = ["protocol", "method", "chosen", "n_folds"]
        folds = self.folds
        if "chosen" not in folds:
            return pd.DataFrame(columns=columns)
        # a column built without any choice (read_csv of empty cells, rows without the key)
        # is float NaN: filling it with a string would change its dtype
        chosen = folds["chosen"].astype(object).fillna("").astype(str)
        ok = folds.assign(chosen=chosen)[(folds["error"] == "") & (chosen != "")]
        if not len(ok):
            return pd.DataFrame(columns=columns)
        counts = ok.groupby(["protocol", "method", "chosen"], sort=False).size()
        out = counts.rename("n_folds").reset_index()
        order = {m: k for k, m in enumerate(self.methods)}
        out["_m"] = out["method"].map(order)
        out["_p"] = out["protocol"].map({p: k for k, p in enumerate(folds["protocol"].unique())})
        out = out.sort_values(["_p", "_m", "n_folds", "chosen"],
                              ascending=[True, True, False, True], kind="stable")
        return out[columns].reset_index(drop=True)

    def reference(self) -> str | None:
        """The method marked as the reference of the significance tests, if any ran.

        Returns
        -------
        name : str or None
        """
        return next((m for m, info in self.methods.items() if info.reference), None)

    def significance(self, reference=None, metric="accuracy") -> pd.DataFrame:
        """5x2cv paired t-test (and F-test) of ``reference`` against every method.

        Parameters
        ----------
        reference : str, default=None
            Method compared with the others; ``None``: :meth:`reference`
            (no rows without one).
        metric : str, default="accuracy"
            Column of :attr:`folds`.

        Returns
        -------
        tests : pandas.DataFrame
            One row per (protocol, method): ``mean_diff`` (reference minus
            method), ``t``, ``p_t``, ``F``, ``p_F``, ``n_repeats``.
        """
        reference = self.reference() if reference is None else reference
        rows = []
        for protocol, df in self.folds.groupby("protocol", sort=False):
            piv = df[df["error"] == ""].pivot_table(index=["repeat", "fold"], columns="method",
                                                    values=metric)
            if reference not in piv:
                continue
            for m in [x for x in self.methods if x in piv.columns and x != reference]:
                both = piv[[reference, m]].dropna()
                n_rep = both.index.get_level_values(0).nunique()
                if len(both) != 2 * n_rep or n_rep < 1:
                    continue
                a = both[reference].to_numpy().reshape(n_rep, 2)
                b = both[m].to_numpy().reshape(n_rep, 2)
                rows.append({"protocol": protocol, "reference": reference, "method": m,
                             **paired_ttest_5x2cv(a, b)})
        return pd.DataFrame(rows)
