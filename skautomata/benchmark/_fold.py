"""One fold of one method: :func:`~sklearn.model_selection.cross_validate` on one split.

The scorer computes every per-fold number of the result (metrics, the
confusion counts, the reliability bins and the prediction time) from one
``predict_proba`` call on the test rows, which it gets with their
``sequence_ids`` through metadata routing.
"""

from __future__ import annotations

import contextlib
import re
import time
import warnings

import numpy as np
import sklearn
from sklearn.base import clone
from sklearn.model_selection import cross_validate
from sklearn.utils.metadata_routing import MetadataRequest
from threadpoolctl import threadpool_limits

from ..metrics import (
    brier_score,
    confusion_predicted_by_actual,
    expected_calibration_error,
    multiclass_log_loss,
    reliability_bins,
)
from ._method import Method
from ._protocols import Split


def _final_classes(est):
    for obj in (est, getattr(est, "best_estimator_", None)):
        if obj is not None and hasattr(obj, "classes_"):
            return np.asarray(obj.classes_)
    return np.asarray(est[-1].classes_)


class FoldScorer:
    """Scorer for ``cross_validate``: every number of a test fold as a flat dict.

    Parameters
    ----------
    labels : ndarray of shape (n_classes,)
        Sorted classes of the whole data (a fold may miss some).
    sequence : bool
        Pass the test rows' ``sequence_ids`` to the estimator's prediction.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.tree import DecisionTreeClassifier
    >>> from skautomata.benchmark._fold import FoldScorer, unflatten_scores
    >>> X, y = np.arange(8.0)[:, None], np.array([0, 0, 1, 1, 0, 0, 1, 1])
    >>> est = DecisionTreeClassifier().fit(X, y)
    >>> scores = unflatten_scores(FoldScorer(np.array([0, 1]), False)(est, X, y), 2)
    >>> scores["accuracy"], scores["confusion"]
    (1.0, [[4, 0], [0, 4]])
    """

    def __init__(self, labels, sequence):
        self.labels = np.asarray(labels)
        self.sequence = sequence

    def get_metadata_routing(self):
        """The test rows' ``sequence_ids`` are requested (routing of ``cross_validate``)."""
        request = MetadataRequest(owner=type(self).__name__)
        request.score.add_request(param="sequence_ids", alias=True)
        return request

    def __call__(self, estimator, X, y, sequence_ids=None):
        labels = self.labels
        params = {"sequence_ids": sequence_ids} if self.sequence else {}
        scores = {"log_loss": np.nan, "ece": np.nan, "brier": np.nan}
        t0 = time.perf_counter()
        if hasattr(estimator, "predict_proba"):
            proba = np.asarray(estimator.predict_proba(X, **params), dtype=float)
            scores["predict_time"] = time.perf_counter() - t0
            full = np.zeros((proba.shape[0], len(labels)))
            full[:, np.searchsorted(labels, _final_classes(estimator))] = proba
            y_pred = labels[np.argmax(full, axis=1)]
            scores.update(log_loss=multiclass_log_loss(y, full, labels),
                          ece=expected_calibration_error(y, full, labels),
                          brier=brier_score(y, full, labels))
            bins = reliability_bins(y, full, labels)
            scores.update({f"reliability_{r}_{b}": float(v) for (r, b), v in np.ndenumerate(bins)})
        else:
            y_pred = np.asarray(estimator.predict(X, **params))
            scores["predict_time"] = time.perf_counter() - t0
        scores["accuracy"] = float(np.mean(y_pred == y))
        cm = confusion_predicted_by_actual(y, y_pred, labels)
        scores.update({f"confusion_{i}_{j}": int(v) for (i, j), v in np.ndenumerate(cm)})
        return scores


def unflatten_scores(scores, n_classes) -> dict:
    """The flat dict of :class:`FoldScorer` as the columns of a result row.

    Parameters
    ----------
    scores : dict
        Keys of :class:`FoldScorer`, one value each.
    n_classes : int

    Returns
    -------
    row : dict
        ``accuracy``, ``log_loss``, ``ece``, ``brier``, ``predict_time``,
        ``confusion`` (nested list) and ``reliability`` (nested list, or None
        without probabilities).
    """
    row = {k: float(scores[k]) for k in ("accuracy", "log_loss", "ece", "brier", "predict_time")}
    row["confusion"] = [[int(scores[f"confusion_{i}_{j}"]) for j in range(n_classes)]
                        for i in range(n_classes)]
    row["reliability"] = None
    if "reliability_0_0" in scores:
        n_bins = sum(1 for k in scores if k.startswith("reliability_0_"))
        row["reliability"] = [[scores[f"reliability_{r}_{b}"] for b in range(n_bins)]
                              for r in range(3)]
    return row


_WARMED: set = set()


def warm_up(method: Method, Xm, y, seq, rows):
    """Fit and predict once on a few rows so that JIT compilation is not timed.

    Runs once per method and process, and not at all for a method with
    ``jit=False``.
    """
    if method.name in _WARMED or not method.jit:
        return
    _WARMED.add(method.name)
    rows = rows[::max(1, len(rows) // 300)]
    params = {"sequence_ids": seq[rows]} if method.sequence else {}
    # a failure here is left to the timed run, which reports it
    with contextlib.suppress(Exception), warnings.catch_warnings(), \
            sklearn.config_context(enable_metadata_routing=True), threadpool_limits(limits=1):
        warnings.simplefilter("ignore")
        est = clone(method.estimator).fit(Xm[rows], y[rows], **params)
        predict = est.predict_proba if hasattr(est, "predict_proba") else est.predict
        predict(Xm[rows], **params)


#: scikit-learn's advice in a solver's convergence warning, which the benchmark's SVMs
#: already follow (each is a pipeline after a StandardScaler): not repeated to the user.
_SCALING_ADVICE = re.compile(r"\s*Consider pre-processing your data with StandardScaler "
                             r"or MinMaxScaler\.?")


def _warning_lines(caught):
    """Distinct warnings of a task as one line each: ``"Category: message"``."""
    out = []
    for w in caught or ():
        text = str(w.message).strip().splitlines()
        first = _SCALING_ADVICE.sub("", text[0]) if text else ""
        line = f"{w.category.__name__}: {first}"[:300]
        if line not in out:
            out.append(line)
    return out


def fitted_choice(estimator, attribute) -> str:
    """What a fitted method chose: ``attribute`` of it, or of its last step.

    Parameters
    ----------
    estimator : fitted estimator or Pipeline
    attribute : str
        E.g. ``"best_name_"`` of a model selector.

    Returns
    -------
    chosen : str
        The attribute's value as text; empty when neither has it.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from skautomata.benchmark._fold import fitted_choice
    >>> fitted_choice(SimpleNamespace(best_name_="paper_joint"), "best_name_")
    'paper_joint'
    """
    for obj in (estimator, estimator[-1] if hasattr(estimator, "steps") else None):
        if obj is not None and hasattr(obj, attribute):
            return str(getattr(obj, attribute))
    return ""


def run_fold(method: Method, X, inp, y, seq, split: Split, labels) -> dict:
    """Fit on the training rows, score the test rows: one row of the result.

    A failing fit or prediction does not raise: the row's ``error`` says
    what failed (``"Type: message"``) and its scores are NaN. Warnings
    raised inside are returned in ``warnings``, one line each.

    Parameters
    ----------
    method : Method
    X : ndarray of shape (n_samples, n_signals)
    inp : ndarray of shape (n_samples,) or None
        Input levels, appended as the last column for a method that uses them.
    y, seq : ndarray of shape (n_samples,)
        Labels and sequence ids.
    split : Split
    labels : ndarray of shape (n_classes,)

    Returns
    -------
    row : dict
        The columns of :attr:`BenchmarkResult.folds`, plus ``warnings``;
        ``chosen`` is :func:`fitted_choice` of the fitted estimator for a
        method with a ``choice_attribute`` (empty otherwise).
    """
    Xm = np.column_stack([X, inp]) if method.uses_input else X
    warm_up(method, Xm, y, seq, split.train)
    n = len(labels)
    row = {"protocol": split.protocol, "repeat": split.repeat, "fold": split.fold,
           "method": method.name, "n_train": len(split.train), "n_test": len(split.test),
           "accuracy": np.nan, "log_loss": np.nan, "ece": np.nan, "brier": np.nan, "error": "",
           "chosen": "",
           "fit_time": np.nan, "predict_time": np.nan,
           "confusion": np.zeros((n, n), dtype=int).tolist(), "reliability": None}
    # routing only for sequence models: estimators that do not implement it
    # (AdaBoost) cannot be cross-validated with it enabled
    with sklearn.config_context(enable_metadata_routing=method.sequence), \
            threadpool_limits(limits=1), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # Under random sampling, consecutive training rows are not consecutive
        # frames, so labels may "change state while standing still": expected here.
        warnings.filterwarnings("ignore", message="transition_mask forbids", category=UserWarning)
        try:
            # error_score="raise": the fold's own exception names the failure, where
            # error_score=np.nan would leave only a warning summed over folds
            cv = cross_validate(method.estimator, Xm, y, cv=[(split.train, split.test)],
                                params={"sequence_ids": seq} if method.sequence else None,
                                scoring=FoldScorer(labels, method.sequence), error_score="raise",
                                return_estimator=method.choice_attribute is not None)
            scores = {k[len("test_"):]: v[0] for k, v in cv.items() if k.startswith("test_")}
            row.update(unflatten_scores(scores, n), fit_time=float(cv["fit_time"][0]))
            if method.choice_attribute is not None:
                row["chosen"] = fitted_choice(cv["estimator"][0], method.choice_attribute)
        except Exception as exc:  # noqa: BLE001 - one failing fold must not sink the run
            row["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
    row["warnings"] = _warning_lines(caught)
    return row
