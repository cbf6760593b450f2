"""A scikit-learn classifier on the raw outputs: scaled likelihoods P'(z | x) / P'(z)."""

from __future__ import annotations

import math

import numpy as np
from sklearn.base import clone, is_classifier
from sklearn.utils.class_weight import compute_class_weight

from ._base import OnlineEncoder, log_likelihood_frame
from ._capabilities import TunableOutputModel
from ._estimator import EstimatorOutputModel, _check_n_features, checked_log_likelihood
from ._linear import LinearModel
from ._trees import TreeEnsemble

#: Floors tried by ``floor="auto"`` (with the output weight, on held-out sequences); the first
#: is the floor used unless another is clearly better.
EMISSION_FLOOR_GRID = (1e-6, 0.01, 0.05, 0.2)
# the compiled evaluators a classifier may be written as in a model file (else skops)
_EVALUATORS = (TreeEnsemble, LinearModel)


def _class_weights(estimator, Z, n_states):
    """Per state, the weight the classifier's own ``class_weight`` gives its rows (1 without).

    Looks for a ``class_weight`` parameter on the estimator or, in a Pipeline, on its steps
    (the last one that sets it).
    """
    params = estimator.get_params(deep=True)
    keys = [k for k in params if (k == "class_weight" or k.endswith("__class_weight"))
            and params[k] is not None]
    weights = np.ones(n_states)
    if not keys:
        return weights
    spec = params[keys[-1]]
    present = np.unique(Z)
    if isinstance(spec, str) and spec == "balanced":
        weights[present] = compute_class_weight("balanced", classes=present, y=Z)
    elif isinstance(spec, dict):
        for z, w in spec.items():
            if isinstance(z, (int, np.integer)) and 0 <= z < n_states:
                weights[z] = float(w)
    return weights


def check_classifier_posteriors(given) -> None:
    """ValueError unless a classifier's posteriors are finite and non-negative.

    The one check of the batch path (:meth:`ClassifierOutputModel.predict_proba`
    through its ``_posteriors``) and of the observer's compiled step, so a row
    is refused by both or by neither: finite inputs whose decision scores
    overflow (a logistic model given values near the largest double) have no
    posterior, and treating it as uninformative would give a prior-like belief
    with log-likelihood 0 and no alarm.
    """
    given = np.asarray(given)
    if given.size <= 32:  # one row of the observer: a plain loop is ten times numpy's speed
        valid = all(0.0 <= value < math.inf for value in given.ravel().tolist())
    else:
        valid = bool(np.isfinite(given).all() and not (given < 0).any())
    if not valid:
        raise ValueError("output_model's predict_proba gave negative or non-finite "
                         "probabilities (the row's decision scores overflow, or the "
                         "classifier is broken)")


class ClassifierOutputModel(TunableOutputModel, EstimatorOutputModel):
    """A scikit-learn classifier on the raw output columns: scaled likelihoods.

    The classifier, fitted on the state codes, gives P'(z | x) / P'(z): P(z)
    the prior it was trained under (its training class frequencies,
    re-weighted by its own ``class_weight``), P(z | x) its posteriors, and
    P' = (1 - f) P + f / N each of them mixed with the share ``floor`` of the
    uniform distribution. Flooring the prior as well keeps the ratio a
    likelihood ratio: its expectation over the classifier's own training
    distribution is 1 in every state, so an uninformative classifier leaves
    the belief where the transitions put it. What
    ``output_model=<classifier>`` of
    :class:`StochasticAutomatonClassifier` builds.

    On the robot: a ``HistGradientBoostingClassifier`` (without categorical
    features) and a ``LogisticRegression``, ``LogisticRegressionCV`` or
    ``SGDClassifier(loss="log_loss")`` are evaluated by the online observer
    in a compiled kernel from their arrays (the posteriors of their
    ``predict_proba``, to rounding), and written to a model file as those
    arrays; any other classifier goes through its ``predict_proba`` and into
    a model file in skops' format, if every type it holds is on
    :data:`skautomata.inference.TRUSTED_TYPES`.

    Parameters
    ----------
    estimator : classifier
        Unfitted, with ``predict_proba``; cloned for every fit.
    floor : float in [0, 1) or "auto", default="auto"
        The share f of the uniform distribution mixed into its posteriors,
        so that a few frames where the classifier is sure and wrong cannot
        dominate the belief (an exponent alone cannot calibrate them), and
        a posterior of 0 never makes an observation impossible. ``"auto"``:
        with the automaton's ``output_weight="auto"``, chosen with the
        output weight on held-out sequences from ``EMISSION_FLOOR_GRID``,
        where the least floor (1e-6) gives way only to a clearly better one
        (one standard error of the per-fold differences); otherwise 1e-6.
        The choice is the automaton's ``emission_floor_``.

    Attributes
    ----------
    estimator_ : classifier
        The fitted clone.
    prior_ : ndarray of shape (n_states,)
        The prior the classifier was trained under.
    floor_ : float
        The floor in use.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.linear_model import LogisticRegression
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.automaton import ClassifierOutputModel
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1, 0, 1], 50)
    >>> X = rng.normal(2.0 * y, 1.0)[:, None]
    >>> outputs = ClassifierOutputModel(LogisticRegression(), floor=0.01)
    >>> clf = StochasticAutomatonClassifier(output_model=outputs, output_weight=1.0)
    >>> clf.fit(X, y).emission_floor_
    0.01
    """

    name = "classifier"
    tuned_parameter = "floor"
    tuning_name = "emission_floor"
    tuning_reference = EMISSION_FLOOR_GRID[0]
    candidates = EMISSION_FLOOR_GRID

    def __init__(self, estimator, floor="auto"):
        self.estimator = estimator
        self.floor = floor

    def _fit_rows(self, outputs, Z, N, sample_weight=None):
        if not hasattr(self.estimator, "predict_proba"):
            raise ValueError(f"output_model={self.estimator!r} has no predict_proba")
        counts = np.bincount(Z, weights=sample_weight, minlength=N)
        fit_params = {} if sample_weight is None else {"sample_weight": sample_weight}
        self.estimator_ = clone(self.estimator).fit(outputs, Z, **fit_params)
        self._check_classes(N)
        # the prior the classifier was trained under: the state frequencies, re-weighted by
        # its own class_weight; a state without rows here (a cross-validation fold) gets the
        # prior of one row, so its floored posterior stays a finite, small scaled likelihood
        trained = np.maximum(counts, 1) * _class_weights(self.estimator, Z, N)
        self.prior_ = trained / trained.sum()
        self.floor_ = self.tuned_value()
        self.n_states = N
        return self

    def set_tuning(self, value):
        self.floor_ = float(value)

    def tuned_frames(self, outputs, V, candidates):
        # the classifier's posteriors once, then each floor on them
        posteriors = self._posteriors(outputs) if len(outputs) else None
        for floor in candidates:
            self.floor_ = float(floor)
            out = self._log_likelihood(outputs, posteriors) if len(outputs) else \
                np.zeros((0, self.n_states))
            yield floor, log_likelihood_frame(checked_log_likelihood(out), 1.0)

    def _check_classes(self, n_states):
        classes = np.asarray(getattr(self.estimator_, "classes_", []))
        if classes.dtype.kind not in "iu" or classes.ndim != 1 or classes.size == 0 or \
                np.any((classes < 0) | (classes >= n_states)) or \
                np.unique(classes).size != classes.size:
            raise ValueError(f"output_model={self.estimator!r} was fitted on the state codes "
                             f"0..{n_states - 1} but reports classes_ {classes!r}")

    def _posteriors(self, outputs):
        """The classifier's P(z | x) on every state; a row it leaves at zero everywhere is
        uninformative (uniform), never a vote for the rare states."""
        classes = np.asarray(self.estimator_.classes_, dtype=np.int64)
        given = np.asarray(self.estimator_.predict_proba(outputs), dtype=float)
        if given.shape != (outputs.shape[0], classes.size):
            raise ValueError(f"output_model's predict_proba gave shape {given.shape} for "
                             f"{outputs.shape[0]} rows and {classes.size} classes")
        check_classifier_posteriors(given)
        proba = np.zeros((outputs.shape[0], self.n_states))
        proba[:, classes] = given
        total = proba.sum(axis=1, keepdims=True)
        return np.where(total > 0, proba / np.where(total > 0, total, 1.0), self.prior_)

    def _log_likelihood(self, outputs, posteriors=None) -> np.ndarray:
        """log P'(z | x) - log P'(z) at the floor in use, both floored alike."""
        floor, N = self.floor_, self.n_states
        if posteriors is None:
            posteriors = self._posteriors(outputs)
        proba = (1 - floor) * posteriors + floor / N
        prior = (1 - floor) * self.prior_ + floor / N
        with np.errstate(divide="ignore"):
            return np.log(proba) - np.log(prior)

    def fitted_attributes(self):
        return {"output_estimator_": self.estimator_, "emission_floor_": self.floor_}

    # ------------------------------------------------------------- online path
    def evaluator(self):
        """The fitted classifier as a compiled evaluator (trees or linear), or None.

        A ``HistGradientBoostingClassifier`` without categorical features, or
        a supported linear classifier, gives the same posteriors as its
        ``predict_proba`` (to rounding); any other classifier gives None.
        """
        for kind in _EVALUATORS:
            if kind.supports(self.estimator_):
                return kind.from_estimator(self.estimator_)
        return None

    def online_encoder(self, weight=1.0):
        evaluator = self.evaluator()
        if evaluator is None:
            return OnlineEncoder(self, weight)
        return _CompiledClassifierEncoder(self, evaluator, weight)

    # ------------------------------------------------------------ model file
    def to_arrays(self):
        """Metadata and arrays of a model file.

        Written as its plain arrays when it is a HistGradientBoostingClassifier
        (trees) or a supported linear classifier; otherwise the estimator itself
        (``"estimator"``), which the model file writes in skops' format
        (refusing, with a ValueError, an estimator that needs a type off
        :data:`~skautomata.inference.TRUSTED_TYPES`).
        """
        meta = {"kind": "classifier", "floor": float(self.floor_)}
        arrays = {"prior": np.asarray(self.prior_, dtype=np.float64)}
        evaluator = self.evaluator()
        if evaluator is None:
            if type(self.estimator_).__name__ == "HistGradientBoostingClassifier":
                TreeEnsemble.from_estimator(self.estimator_)  # its own refusal (categorical)
            meta["evaluator"] = "skops"
            arrays["estimator"] = self.estimator_
            return meta, arrays
        meta.update(evaluator.file_meta())
        arrays.update(evaluator.to_arrays())
        return meta, arrays

    @classmethod
    def from_arrays(cls, meta, arrays, *, n_states, n_inputs, n_outputs):
        how = meta.get("evaluator")
        if meta.get("kind") != "classifier" or how not in ("trees", "linear", "skops"):
            arrays.fail(f"the classifier output model's 'kind' and 'evaluator' "
                        f"({meta.get('kind')!r}, {how!r}) are not a known pair")
        floor = meta.get("floor")
        if isinstance(floor, bool) or not isinstance(floor, (int, float)) or \
                not 0 <= floor < 1:
            arrays.fail("the classifier output model's 'floor' must be a number in [0, 1)")
        prior = arrays.probabilities("prior", shape=(n_states,))
        if np.any(prior <= 0):
            arrays.fail("array 'prior' must be positive in every state")
        if how == "trees":
            estimator = TreeEnsemble.from_arrays(arrays, n_states=n_states, n_features=n_outputs)
            model = CompiledClassifierOutputModel(estimator, float(floor))
        elif how == "linear":
            estimator = LinearModel.from_arrays(arrays, meta.get("link"), n_states=n_states,
                                                n_features=n_outputs)
            model = CompiledClassifierOutputModel(estimator, float(floor))
        else:
            estimator = arrays.estimator("estimator")
            if not hasattr(estimator, "predict_proba") or not is_classifier(estimator):
                arrays.fail(f"the estimator {type(estimator).__name__} is not a classifier "
                            "with predict_proba")
            _check_n_features(arrays, [estimator], n_outputs)
            model = cls(estimator, float(floor))
        model.estimator_ = estimator
        try:
            model._check_classes(n_states)
        except ValueError as exc:
            arrays.fail(str(exc))
        model.prior_ = prior
        model.floor_ = float(floor)
        model.n_states = n_states
        return model


class CompiledClassifierOutputModel(ClassifierOutputModel):
    """A classifier read from a model file as its compiled evaluator (trees or linear).

    It gives the same scaled likelihoods as the classifier it was written
    from and is written back the same way, but holds only the fitted arrays:
    it cannot be refitted.

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> from pathlib import Path
    >>> from sklearn.linear_model import LogisticRegression
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.inference import load_model, save_model
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1, 0, 1], 50)
    >>> X = rng.normal(2.0 * y, 1.0)[:, None]
    >>> clf = StochasticAutomatonClassifier(output_model=LogisticRegression()).fit(X, y)
    >>> observer = load_model(save_model(clf, Path(tempfile.mkdtemp()) / "m.npz"))
    >>> type(observer.automaton.behaviour_.output_model).__name__
    'CompiledClassifierOutputModel'
    """

    def _fit_rows(self, outputs, Z, N, sample_weight=None):
        raise ValueError("the classifier of an automaton read from a model file holds only "
                         "its fitted arrays and cannot be refitted: fit a new automaton with "
                         "a scikit-learn classifier")

    def allows_nan(self) -> bool:
        return self.estimator.allows_nan

    def evaluator(self):
        return self.estimator_


class _CompiledClassifierEncoder(OnlineEncoder):
    """One row's classifier emission in one compiled call: posteriors, then the likelihood."""

    def __init__(self, output_model, evaluator, weight=1.0):
        super().__init__(output_model, weight)
        self.evaluator = evaluator
        self.classes = np.ascontiguousarray(evaluator.classes_, dtype=np.int64)
        self.x = np.empty(evaluator.n_features_in_)
        self.raw = np.empty(evaluator.n_scores)
        self.given = np.empty(self.classes.size)
        self.W = np.zeros((1, 1), dtype=np.int64)
        self.O = np.empty((1, 1, output_model.n_states))
        self.finite_only = not evaluator.allows_nan

    def encode(self, outputs, v):
        x = self.x
        x[:] = outputs
        if self.finite_only:
            for j, value in enumerate(outputs):
                if not math.isfinite(value):
                    raise ValueError(f"output column {j} is "
                                     f"{'NaN' if value != value else 'infinite'}: the linear "
                                     "output model takes finite values only")
        model = self.output_model
        log_scale = self.evaluator.emission_row(x, self.classes, model.prior_, model.floor_,
                                                self.weight, self.raw, self.given, self.O[0, 0])
        check_classifier_posteriors(self.given)  # the batch path's check, on the same numbers
        return self.W, self.O, log_scale
