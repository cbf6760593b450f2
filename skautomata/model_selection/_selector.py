"""One call for a user's own table: the simplest candidate unless another is clearly better on
held-out sequences."""

from __future__ import annotations

import time
from numbers import Integral

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.metrics import accuracy_score
from sklearn.utils.validation import check_is_fitted

from .._warnings import run_in_processes, warn
from .._atomic import keeps_previous_fit
from .._labels import check_class_labels, check_label_types
from .._sequence_classifier import SequenceClassifierMixin
from .._sequences import (fit_steps_before_last, fit_with_sequences, held_out_folds,
                          predict_with_sequences)
from .._sklearn_compat import Interval, StrOptions
from ..automaton import StochasticAutomatonClassifier, keep_reference_unless_clearly_better
from ..preprocessing import WindowFeatures
from ._candidates import default_candidates

# log-loss floor for a probability of exactly zero (scikit-learn's log_loss clips alike)
_EPS = 1e-15
#: Rows from which ``SequenceModelSelector(n_jobs="auto")`` fits on every core.
PARALLEL_FROM_ROWS = 50_000


def _columns(X, spec):
    """(inputs, outputs) as column names (DataFrame with names) or indices."""
    names = list(getattr(X, "columns", []))
    n = X.shape[1]
    spec = [] if spec is None else np.atleast_1d(spec).tolist()
    if names and all(isinstance(c, str) for c in spec):
        unknown = [c for c in spec if c not in names]
        if unknown:
            raise ValueError(f"input_features {unknown} are not columns of X ({names})")
        return spec, [c for c in names if c not in spec]
    index = []
    for c in spec:
        if isinstance(c, str) or not 0 <= int(c) < n:
            raise ValueError(f"input_features entry {c!r} must be a column name of a "
                             f"DataFrame or an integer index in [0, {n})")
        index.append(int(c))
    return index, [j for j in range(n) if j not in index]


class UncertainSelectionWarning(UserWarning):
    """The held-out folds of :class:`SequenceModelSelector` could not tell the candidates apart.

    Issued when the chosen candidate's lead over its closest rival is within
    one standard error of their per-fold differences, or when the candidate
    of least held-out log-loss is not the same on every fold. The choice is
    then the reference (the simplest candidate) or a close call: more
    training sequences, or folds (``cv``), would be needed to tell.
    """


def choose_candidate(losses, reference=0, names=None):
    """The candidate to use from a table of held-out log-loss, and why the folds cannot tell.

    Parameters
    ----------
    losses : ndarray of shape (n_candidates, n_folds)
        Mean held-out log-loss of every candidate on every fold; a candidate
        with a NaN anywhere is left out.
    reference : int or None, default=0
        The candidate kept unless another is clearly better
        (:func:`~skautomata.automaton.keep_reference_unless_clearly_better`);
        ``None``: the least mean log-loss.
    names : list of str, default=None
        For the message; the indices by default.

    Returns
    -------
    chosen : int
    doubt : str or None
        Why the folds cannot tell (the chosen candidate's lead over its
        closest rival, the one of least mean log-loss among the others, is
        within one standard error of their per-fold differences, or the
        candidate of least log-loss changes from fold to fold); None when
        they can, or fewer than two candidates were scored.

    Examples
    --------
    >>> import numpy as np
    >>> losses = np.array([[0.50, 0.60, 0.55], [0.40, 0.50, 0.45]])
    >>> choose_candidate(losses)
    (1, None)
    >>> choose_candidate(np.array([[0.50, 0.60, 0.55], [0.30, 0.70, 0.60]]))[0]
    0
    """
    losses = np.asarray(losses, dtype=float)
    names = [str(c) for c in range(len(losses))] if names is None else list(names)
    usable = ~np.isnan(losses).any(axis=1)
    means = np.where(usable, np.where(usable[:, None], losses, 0.0).mean(axis=1), np.inf)
    if reference is None:
        chosen = int(np.argmin(means))
    else:
        chosen = keep_reference_unless_clearly_better(means, losses.T, reference)
    scored = np.flatnonzero(usable)
    if scored.size < 2 or not usable[chosen]:
        return chosen, None
    reasons = []
    rival = int(next(c for c in np.argsort(means, kind="stable") if c != chosen))
    # the rival as the reference: does the chosen candidate clearly beat it?
    pair = [rival, chosen]
    if keep_reference_unless_clearly_better(means[pair], losses[pair].T, 0) == 0:
        reasons.append(f"the lead of {names[chosen]!r} over {names[rival]!r} "
                       f"({means[rival] - means[chosen]:+.4g} mean log-loss) is within one "
                       "standard error of their per-fold differences")
    winners = scored[np.argmin(losses[scored], axis=0)]
    if np.unique(winners).size > 1:
        reasons.append("the best candidate changes from fold to fold (" + ", ".join(
            f"fold {f}: {names[c]!r}" for f, c in enumerate(winners)) + ")")
    return chosen, ("; ".join(reasons) if reasons else None)


def _score_fold(candidate, X, y, pieces, train, test, offline):
    """(mean log-likelihood, accuracy, error or None, seconds) of a candidate on one fold."""
    take = (lambda rows: X.iloc[rows]) if hasattr(X, "iloc") else (lambda rows: X[rows])
    start = time.perf_counter()
    model = clone(candidate)
    try:
        fit_with_sequences(model, take(train), y[train], pieces[train])
        last = model[-1] if hasattr(model, "steps") else model
        smoothed = offline and hasattr(last, "predict_proba_smoothed")
        proba = predict_with_sequences(model, "predict_proba_smoothed" if smoothed
                                       else "predict_proba", take(test), pieces[test])
    except ValueError as exc:  # a candidate that cannot fit this fold
        return np.nan, np.nan, f"{type(exc).__name__}: {exc}", time.perf_counter() - start
    classes = np.asarray(model.classes_)
    # a held-out state the fold's model never saw has probability 0
    column = np.clip(np.searchsorted(classes, y[test]), 0, len(classes) - 1)
    seen = classes[column] == y[test]
    p = np.where(seen, proba[np.arange(len(test)), column], 0.0)
    score = float(np.mean(np.log(np.maximum(p, _EPS))))
    accuracy = accuracy_score(y[test], classes[np.argmax(proba, axis=1)])
    return score, accuracy, None, time.perf_counter() - start


def _own_cross_fit(candidate, cv: int, offline: bool):
    """Whether a candidate's own ``"auto"`` cross-fit scores it on the selector's folds.

    True for an automaton (alone, or behind steps that learn nothing from the rows)
    whose choices are made on ``cv`` folds: its fit on all rows then publishes the
    held-out log-loss and accuracy of every fold (``cv_log_loss_``), each fold's model
    identified on the other folds, over the selector's partition of the sequences.
    Offline selection scores smoothed probabilities, which that cross-fit does not make.
    """
    steps = getattr(candidate, "steps", None)
    automaton = steps[-1][1] if steps else candidate
    if offline or not isinstance(automaton, StochasticAutomatonClassifier):
        return False
    if steps and not all(step in (None, "passthrough") or isinstance(step, WindowFeatures)
                         for _, step in steps[:-1]):
        return False
    params = automaton.get_params(deep=False)
    return params["output_weight"] == "auto" and params["cv"] == cv and \
        params["unlabelled"] is None


def _fit_scored(candidate, X, y, sequence_ids, n_folds):
    """(function returning the model fitted on all rows, per-fold log-likelihood, per-fold
    accuracy, seconds) of a candidate scored by its own cross-fit (:func:`_own_cross_fit`);
    None scores where a fold could not be scored, for the selector to score it fold by
    fold instead. The automaton makes its final model (its output model refitted on all
    rows) only when the function is called: the selector calls it for the chosen candidate
    only. The steps before it learn nothing (:func:`_own_cross_fit`): each is fitted and
    transforms the rows, with the sequence ids, as the Pipeline's fit would."""
    start = time.perf_counter()
    model = clone(candidate)
    features, last = fit_steps_before_last(model, X, sequence_ids)
    complete = last.set_params(cv_scores=True)._fit_until_final_model(features, y,
                                                                      sequence_ids)

    def final():
        complete()
        return model
    loss, accuracy = last.cv_log_loss_, last.cv_accuracy_
    if loss.shape != (n_folds,) or not np.isfinite(loss).all():
        return final, None, None, time.perf_counter() - start
    return final, -loss, accuracy, time.perf_counter() - start


class SequenceModelSelector(SequenceClassifierMixin, ClassifierMixin, BaseEstimator):
    """The simplest candidate model, unless another is clearly better on held-out sequences.

    One call for a table of your own: every candidate (by default the
    paper's quantised automata and the automaton over a gradient-boosting
    and over a logistic classifier, see :func:`default_candidates`) is fitted
    on ``cv`` folds of whole training sequences (contiguous pieces when there
    are fewer sequences than folds) and scored by the log-loss of its
    probabilities on the held-out sequences, each predicted with its own
    sequence ids. The reference candidate (the first, by default: the
    paper's joint automaton among the default candidates) is kept unless
    the candidate of least mean held-out log-loss is lower by more than one
    standard error of the per-fold differences, the rule of every ``"auto"``
    choice (:func:`~skautomata.automaton.keep_reference_unless_clearly_better`).
    The chosen candidate is refitted on all rows (``best_estimator_``) and
    answers every prediction.

    One cross-fit serves every choice of an automaton whose ``"auto"``
    choices are made on the same ``cv`` folds (the default candidates, and
    any such automaton alone or behind :class:`~skautomata.preprocessing.WindowFeatures`):
    it is fitted once on all rows, which fits its model of each fold on the
    other folds (a classifier output model: one classifier fit per fold)
    and chooses its settings on their held-out sequences. Its score on each
    fold is a nested cross-validation's (``cv_log_loss_``): that fold's
    model at the settings the automaton fitted on the other folds would
    choose, on those folds' held-out losses with the fold left out of every
    training part too (one more classifier fit per pair of folds, on the
    rows of the remaining folds). No row of a fold's held-out sequences,
    and not its loss, reaches the model or the settings it is scored at.
    The same fit, completed, is the candidate's refit if it is chosen: the
    automaton refits its classifier on all rows only then. With
    ``cv=2`` no inner fold is left once two are out, and every candidate is
    fitted fold by fold. Any other candidate
    (a frame classifier, a Pipeline that learns a step such as a
    quantiser, ``offline=True``) is fitted on every fold's training rows,
    its own ``"auto"`` choices made inside each fit on those rows only.

    An :class:`UncertainSelectionWarning` says when the folds cannot tell:
    the chosen candidate's lead over its closest rival is within one
    standard error of their per-fold differences, or the candidate of least
    log-loss is not the same on every fold.

    Parameters
    ----------
    candidates : dict of str to estimator, default=None
        Unfitted estimators by name (cloned for every fit), the simplest
        first: sequence models taking ``sequence_ids`` (an automaton or a
        Pipeline ending in one) or frame classifiers. ``None``:
        :func:`default_candidates` for the columns of X.
    input_features : list of int or str, default=None
        Discrete input columns of X (e.g. motion), for the default candidates:
        passed through unquantised and given to each automaton as inputs.
    transition_mask : array-like of bool, default=None
        The default candidates' automata's topology (see
        :class:`~skautomata.StochasticAutomatonClassifier`).
    cv : int >= 2, default=3
        Folds over whole sequences.
    offline : bool, default=False
        Choose by the log-loss of the smoothed probabilities (the whole
        sequence seen, ``predict_proba_smoothed``) where a candidate has
        them, for labelling recordings after the fact; frame classifiers are
        scored by ``predict_proba`` either way.
    reference : str or None, default="first"
        The candidate kept unless another is clearly better: ``"first"``,
        the first of ``candidates``; a candidate's name; ``None``, no
        reference (the least mean held-out log-loss, however small the
        lead). A reference that fails on a fold gives way to the best
        candidate scored.
    n_jobs : int, "auto" or None, default="auto"
        joblib workers, as in scikit-learn (``-1``: every core, ``None``: 1),
        over the folds of the candidates fitted fold by fold, and given to
        the default candidates' automata, whose own fold models and final
        model are then refitted in parallel (see
        :class:`~skautomata.StochasticAutomatonClassifier`'s ``n_jobs``);
        a candidate of your own keeps its ``n_jobs``. ``"auto"``: every core
        for a table of at least :data:`PARALLEL_FROM_ROWS` rows, one process
        below, where starting the worker processes (once per Python session,
        a few seconds on a small machine) costs more than they save; ``-1``
        pays that once and then speeds up every fit. The choice and the
        scores do not depend on it, and the warnings raised in the worker
        processes are raised again in the calling process.
    window_features : WindowFeatures or None, default=None
        Given (e.g. ``WindowFeatures()``), the default candidates include the
        automaton over gradient boosting fed these causal window features of
        every column (:func:`default_candidates`), chosen on the held-out
        sequences like the rest. It costs its classifier's cross-fit (with
        ``cv=3``, 6 fits, and one more if it is chosen) on several times the
        columns, so it is not a default; it helps where a signal's recent
        history tells the state
        (:doc:`/user_guide/window_features`).

    Attributes
    ----------
    best_name_ : str
        The chosen candidate.
    reference_name_ : str or None
        The reference candidate of the rule.
    best_estimator_ : estimator
        The chosen candidate fitted on all rows.
    cv_results_ : dict of ndarray
        As ``GridSearchCV``'s: ``candidate``, ``mean_test_score`` and
        ``std_test_score`` (negative log-loss), ``split<k>_test_score``,
        ``mean_test_accuracy``, ``rank_test_score`` (by the mean score:
        the chosen candidate need not be ranked 1), ``mean_fit_time`` (the
        mean seconds of a fold's fit; for a candidate scored from its own
        cross-fit, that cross-fit on all rows, without the refit of its
        classifier on all rows that only the chosen one makes); one entry
        per candidate, in the order of ``candidates_``. The chosen
        candidate's ``mean_test_score`` is not nested (the same folds chose
        it), so it is optimistic as an estimate of its performance: score the
        selector itself in an outer cross-validation for that.
    candidates_ : dict of str to estimator
        The candidates compared (unfitted).
    errors_ : dict of str to str
        Candidates left out because they failed on a fold (a warning says so
        too), with the first error.
    classes_ : ndarray

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.model_selection import SequenceModelSelector
    >>> X, y = make_quantisation_demo(1200, random_state=0)
    >>> ids = np.repeat(np.arange(6), 200)
    >>> selector = SequenceModelSelector().fit(X, y, sequence_ids=ids)
    >>> selector.best_name_ in selector.candidates_
    True
    >>> selector.predict_proba(X[:3], sequence_ids=ids[:3]).shape
    (3, 3)
    """

    __metadata_request__fit = {"sequence_ids": True}
    __metadata_request__predict = {"sequence_ids": True}
    __metadata_request__predict_proba = {"sequence_ids": True}
    __metadata_request__score = {"sequence_ids": True}

    _parameter_constraints: dict = {
        "candidates": [dict, None],
        "input_features": ["array-like", None],
        "transition_mask": ["array-like", None],
        "cv": [Interval(Integral, 2, None, closed="left")],
        "offline": ["boolean"],
        "reference": [str, None],
        "n_jobs": [Integral, StrOptions({"auto"}), None],
        "window_features": [WindowFeatures, None],
    }

    def __init__(self, candidates=None, *, input_features=None, transition_mask=None, cv=3,
                 offline=False, reference="first", n_jobs="auto", window_features=None):
        self.candidates = candidates
        self.input_features = input_features
        self.transition_mask = transition_mask
        self.cv = cv
        self.offline = offline
        self.reference = reference
        self.n_jobs = n_jobs
        self.window_features = window_features

    def _candidates(self, X, present=None):
        """The candidates; for a fold whose training rows lack some states (``present``:
        the states it has, as a boolean mask over ``classes_``), the default candidates'
        transition mask restricted to those states, as their automata then know no others."""
        if self.candidates is not None:
            if not self.candidates:
                raise ValueError("candidates is empty: give at least one estimator")
            return dict(self.candidates)
        inputs, outputs = _columns(X, self.input_features)
        params = {}
        if self.transition_mask is not None:
            mask = np.asarray(self.transition_mask)
            if present is not None and mask.shape[-1] == len(present) and not present.all():
                mask = mask[..., present, :][..., present]
            params["transition_mask"] = mask
        return default_candidates(inputs, outputs, window_features=self.window_features,
                                  n_jobs=self._workers(X.shape[0]), **params)

    def _workers(self, n_rows: int):
        """``n_jobs`` for joblib: ``"auto"`` is every core from :data:`PARALLEL_FROM_ROWS`
        rows, one process below (starting the workers costs more than they save there)."""
        if self.n_jobs == "auto":
            return -1 if n_rows >= PARALLEL_FROM_ROWS else None
        return self.n_jobs

    @keeps_previous_fit
    def fit(self, X, y, sequence_ids=None):
        """Score every candidate on held-out sequences, then refit the best on all rows.

        A fit that raises (bad input, no candidate that fits, the chosen one failing on
        all rows) leaves the selector as it was.

        Parameters
        ----------
        X : array-like or DataFrame of shape (n_samples, n_features)
        y : array-like of shape (n_samples,)
        sequence_ids : array-like of shape (n_samples,), default=None
            ``None``: one sequence in row order (cut into ``cv`` contiguous pieces).

        Returns
        -------
        self
        """
        self._validate_params()
        check_label_types(y)
        y = np.asarray(y)
        check_class_labels(y)
        n = len(y)
        if getattr(X, "shape", (n,))[0] != n:
            raise ValueError(f"X has {X.shape[0]} rows but y has {n}")
        self.classes_ = np.unique(y)
        self.candidates_ = self._candidates(X)
        names = list(self.candidates_)
        if self.reference is None:
            reference = None
        elif self.reference == "first":
            reference = 0
        elif self.reference in names:
            reference = names.index(self.reference)
        else:
            raise ValueError(f"reference={self.reference!r} is not 'first', None or a "
                             f"candidate's name ({names})")
        folds, pieces = held_out_folds(sequence_ids, n, self.cv)
        if not folds:
            raise ValueError("no fold with both training and held-out rows: give more "
                             "sequences or rows")
        ids = None if sequence_ids is None else np.asarray(sequence_ids)
        scores = np.full((len(names), len(folds)), np.nan)
        accuracy = np.full((len(names), len(folds)), np.nan)
        fit_time = np.zeros(len(names))
        errors, fitted = {}, {}
        # one cross-fit on all rows scores an automaton on every fold (each fold's model
        # fitted once, on the other folds) and, completed, is the refit if chosen
        shared = [c for c, name in enumerate(names) if len(folds) == self.cv and
                  _own_cross_fit(self.candidates_[name], self.cv, self.offline)]
        for c in shared:
            try:
                final, score, acc, elapsed = _fit_scored(self.candidates_[names[c]], X, y, ids,
                                                         len(folds))
            except ValueError:  # scored fold by fold below, where the error is recorded
                continue
            if score is not None:
                fitted[names[c]], scores[c], accuracy[c], fit_time[c] = final, score, acc, \
                    elapsed
        tasks = [(c, f) for c in range(len(names)) if names[c] not in fitted
                 for f in range(len(folds))]
        per_fold = []
        for train, _ in folds:
            present = np.isin(self.classes_, y[train])
            per_fold.append(self.candidates_ if present.all() else self._candidates(X, present))
        outcomes = run_in_processes(
            _score_fold, [(per_fold[f][names[c]], X, y, pieces, *folds[f], self.offline)
                          for c, f in tasks], n_jobs=self._workers(n))
        for (c, f), (score, acc, error, elapsed) in zip(tasks, outcomes):
            fit_time[c] += elapsed / len(folds)
            if error is not None:
                errors.setdefault(names[c], error)
            elif names[c] not in errors:
                scores[c, f], accuracy[c, f] = score, acc
        for name in errors:  # a candidate that failed on a fold is left out whole
            scores[names.index(name)] = np.nan
        if np.isnan(scores).all(axis=1).all():
            raise ValueError(f"no candidate could be fitted: {errors}")
        for name, error in errors.items():
            warn(f"candidate {name!r} was left out: it failed on a fold ({error})",
                 UserWarning)
        usable = ~np.isnan(scores).any(axis=1)
        mean = np.where(usable, scores.mean(axis=1), -np.inf)
        order = np.argsort(-mean, kind="stable")
        rank = np.empty(len(names), dtype=np.int64)
        rank[order] = np.arange(1, len(names) + 1)
        self.cv_results_ = {
            "candidate": np.array(names, dtype=object),
            "mean_test_score": np.where(usable, mean, np.nan),
            "std_test_score": np.where(usable, scores.std(axis=1), np.nan),
            "mean_test_accuracy": np.where(usable, accuracy.mean(axis=1), np.nan),
            "rank_test_score": rank,
            "mean_fit_time": fit_time,
            **{f"split{f}_test_score": scores[:, f] for f in range(len(folds))},
        }
        self.errors_ = errors
        chosen, doubt = choose_candidate(-scores, reference, names)
        self.reference_name_ = None if reference is None else names[reference]
        self.best_name_ = names[chosen]
        if doubt is not None:
            warn(f"the held-out folds cannot tell the candidates apart: {doubt}; "
                 f"{self.best_name_!r} is chosen"
                 + (" (the reference)" if chosen == reference else ""),
                 UncertainSelectionWarning)
        final = fitted.get(self.best_name_)
        self.best_estimator_ = None if final is None else final()
        if self.best_estimator_ is None:
            best = clone(self.candidates_[self.best_name_])
            self.best_estimator_ = fit_with_sequences(best, X, y, ids)
        return self

    # ------------------------------------------------------------ predictions
    def _predict(self, method, X, sequence_ids):
        check_is_fitted(self)
        return predict_with_sequences(self.best_estimator_, method, X, sequence_ids)

    def predict_proba(self, X, sequence_ids=None):
        """The chosen model's probabilities (causal for an automaton), columns as ``classes_``."""
        return self._predict("predict_proba", X, sequence_ids)

    def predict(self, X, sequence_ids=None):
        """The chosen model's predicted states (from its own ``predict``)."""
        return self._predict("predict", X, sequence_ids)

    def filter(self, X, sequence_ids=None):
        """The chosen automaton's ``filter()`` result (a frame classifier has none)."""
        check_is_fitted(self)
        last = self.best_estimator_[-1] if hasattr(self.best_estimator_, "steps") \
            else self.best_estimator_
        if not hasattr(last, "filter"):
            raise AttributeError(f"the chosen candidate {self.best_name_!r} is a frame "
                                 "classifier: it has no filter()")
        return self._predict("filter", X, sequence_ids)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        tags.target_tags.required = True
        return tags
