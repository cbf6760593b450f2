"""Any scikit-learn estimator on the raw outputs: a classifier or a density per state."""

from __future__ import annotations

import math

import numpy as np
from sklearn.base import clone, is_classifier
from sklearn.utils.class_weight import compute_class_weight
from sklearn.utils.validation import has_fit_parameter

from ._base import OnlineEncoder, OutputModel, log_likelihood_frame
from ._capabilities import StorableOutputModel, TunableOutputModel
from ._linear import LinearModel
from ._trees import TreeEnsemble

# the evaluators a classifier is written as, in a model file, by name (else skops)
_EVALUATORS = {"trees": TreeEnsemble, "linear": LinearModel}

# An unlabelled row's copy for a state whose posterior is below this is left out of the fit.
_LEAST_ROW_WEIGHT = 1e-3
#: Floors tried by ``floor="auto"`` (with the output weight, on held-out sequences); the first
#: is the floor used unless another is clearly better.
EMISSION_FLOOR_GRID = (1e-6, 0.01, 0.05, 0.2)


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


class EstimatorOutputModel(TunableOutputModel, StorableOutputModel, OutputModel):
    """A scikit-learn estimator on the raw output columns.

    A **classifier** (``predict_proba``) gives scaled likelihoods
    P'(z | x) / P(z) (P(z): its training class frequencies; P' = (1 - f) P +
    f / N, the posteriors mixed with the share ``floor`` of the uniform
    distribution); a **density model**
    (``score_samples``), one clone per state fitted on that state's rows,
    gives p(x | z). What ``output_model=<estimator>`` of
    :class:`StochasticAutomatonClassifier` builds.

    On the robot: a ``HistGradientBoostingClassifier`` (without categorical
    features) and a ``LogisticRegression``, ``LogisticRegressionCV`` or
    ``SGDClassifier(loss="log_loss")`` are evaluated by the online observer
    in a compiled kernel from their arrays (the posteriors of their
    ``predict_proba``, to rounding), and written to a model file as those
    arrays; any other estimator goes through its ``predict_proba`` and into
    a model file in skops' format, if every type it holds is on
    ``skautomata.inference.TRUSTED_TYPES``.

    Parameters
    ----------
    estimator : estimator
        Unfitted; cloned for every fit.
    floor : float in [0, 1) or "auto", default="auto"
        Classifier only: the share f of the uniform distribution mixed into
        its posteriors, P' = (1 - f) P + f / N, so that a few frames where
        the classifier is sure and wrong cannot dominate the belief (an
        exponent alone cannot calibrate them), and a posterior of 0 never
        makes an observation impossible. ``"auto"``: with the classifier's
        ``output_weight="auto"``, chosen with the output weight on held-out
        sequences from ``EMISSION_FLOOR_GRID``, where the least floor (1e-6)
        gives way only to a clearly better one (one standard error of the
        per-fold differences); otherwise 1e-6. The choice is the
        classifier's ``emission_floor_``.

    Attributes
    ----------
    estimator_ : estimator
        Classifier: the fitted clone.
    estimators_ : list of estimator or None
        Density model: one fitted clone per state (``None`` for a state without rows).

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.mixture import GaussianMixture
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.automaton import EstimatorOutputModel
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1], 100)
    >>> X = rng.normal(3.0 * y, 1.0)[:, None]
    >>> outputs = EstimatorOutputModel(GaussianMixture(n_components=1))
    >>> clf = StochasticAutomatonClassifier(output_model=outputs, output_weight=1.0)
    >>> clf.fit(X, y).score(X, y) > 0.9
    True
    """

    name = "estimator"
    takes_levels = False
    tuned_parameter = "floor"
    tuning_name = "emission_floor"
    tuning_reference = EMISSION_FLOOR_GRID[0]
    candidates = EMISSION_FLOOR_GRID

    def __init__(self, estimator, floor="auto"):
        self.estimator = estimator
        self.floor = floor

    @property
    def is_classifier(self) -> bool:
        if isinstance(self.estimator, tuple(_EVALUATORS.values())):
            return True  # read from a model file
        return is_classifier(self.estimator)

    def check(self) -> None:
        """Raise ValueError unless the estimator can serve as an output model."""
        estimator = self.estimator
        if isinstance(estimator, tuple(_EVALUATORS.values())):
            raise ValueError("the classifier of an automaton read from a model file holds only "
                             "its fitted arrays and cannot be refitted: fit a new automaton "
                             "with a scikit-learn classifier")
        if not self.is_classifier and not hasattr(estimator, "score_samples"):
            raise ValueError(
                f"output_model={estimator!r} is neither a classifier with predict_proba nor a "
                "density model with score_samples (such as GaussianMixture)")
        if self.is_classifier and not hasattr(estimator, "predict_proba"):
            raise ValueError(f"output_model={estimator!r} has no predict_proba")

    def allows_nan(self) -> bool:
        if isinstance(self.estimator, tuple(_EVALUATORS.values())):
            return self.estimator.allows_nan
        try:
            return bool(self.estimator.__sklearn_tags__().input_tags.allow_nan)
        except AttributeError:  # pragma: no cover - estimators without tags
            return False

    def fit(self, outputs, steps):
        return self._fit_rows(outputs, steps.Z, steps.n_states)

    def fit_expected(self, outputs, steps, extra_outputs, extra_weight):
        """Unlabelled rows enter as one weighted copy per state (their smoothed state
        as ``sample_weight``) where the estimator's ``fit`` takes sample weights; by
        self-training otherwise (:meth:`OutputModel.fit_expected`)."""
        if not has_fit_parameter(self.estimator, "sample_weight"):
            return super().fit_expected(outputs, steps, extra_outputs, extra_weight)
        rows, states = np.nonzero(extra_weight > _LEAST_ROW_WEIGHT)
        Z = np.concatenate([steps.Z, states])
        weight = np.concatenate([np.ones(len(steps.Z)), extra_weight[rows, states]])
        return self._fit_rows(np.concatenate([outputs, extra_outputs[rows]]), Z, steps.n_states,
                              weight)

    def _fit_rows(self, outputs, Z, N, sample_weight=None):
        self.check()
        counts = np.bincount(Z, weights=sample_weight, minlength=N)
        self.n_states_fit = N
        fit_params = {} if sample_weight is None else {"sample_weight": sample_weight}
        if self.is_classifier:
            self.estimator_ = clone(self.estimator).fit(outputs, Z, **fit_params)
            self._check_classes()
            # the prior the classifier was trained under: the state frequencies, re-weighted
            # by its own class_weight; a state without rows here (a cross-validation fold)
            # gets the prior of one row, so its floored posterior stays a finite, small
            # scaled likelihood
            trained = np.maximum(counts, 1) * _class_weights(self.estimator, Z, N)
            self.prior_ = trained / trained.sum()
            self.floor_ = self.tuned_value()
        else:
            self.estimators_ = [
                self._fit_density(outputs[Z == z], None if sample_weight is None
                                  else sample_weight[Z == z]) if counts[z] else None
                for z in range(N)]
        self.n_states = N
        return self

    def tuning_grid(self):
        return super().tuning_grid() if self.is_classifier else None

    def set_tuning(self, value):
        self.floor_ = float(value)

    def tuned_frames(self, outputs, V, candidates):
        # the classifier's posteriors once, then each floor on them
        posteriors = self._posteriors(outputs)
        for floor in candidates:
            self.floor_ = float(floor)
            yield floor, log_likelihood_frame(self._log_likelihood(outputs, posteriors), 1.0)

    def _check_classes(self):
        classes = np.asarray(getattr(self.estimator_, "classes_", []))
        if classes.dtype.kind not in "iu" or classes.ndim != 1 or classes.size == 0 or \
                np.any((classes < 0) | (classes >= self.n_states_fit)) or \
                np.unique(classes).size != classes.size:
            raise ValueError(f"output_model={self.estimator!r} was fitted on the state codes "
                             f"0..{self.n_states_fit - 1} but reports classes_ {classes!r}")

    def _posteriors(self, outputs):
        """The classifier's P(z | x) on every state; a row it leaves at zero everywhere is
        uninformative (uniform), never a vote for the rare states."""
        classes = np.asarray(self.estimator_.classes_, dtype=np.int64)
        given = np.asarray(self.estimator_.predict_proba(outputs), dtype=float)
        if given.shape != (outputs.shape[0], classes.size):
            raise ValueError(f"output_model's predict_proba gave shape {given.shape} for "
                             f"{outputs.shape[0]} rows and {classes.size} classes")
        if not np.all(np.isfinite(given)) or np.any(given < 0):
            raise ValueError("output_model's predict_proba gave negative or non-finite "
                             "probabilities")
        proba = np.zeros((outputs.shape[0], self.n_states))
        proba[:, classes] = given
        total = proba.sum(axis=1, keepdims=True)
        return np.where(total > 0, proba / np.where(total > 0, total, 1.0), self.prior_)

    def _fit_density(self, rows, sample_weight=None):
        est = clone(self.estimator)
        n_components = est.get_params().get("n_components")
        if isinstance(n_components, (int, np.integer)) and n_components > len(rows):
            est.set_params(n_components=len(rows))
        return est.fit(rows) if sample_weight is None else est.fit(rows,
                                                                     sample_weight=sample_weight)

    def log_likelihood(self, outputs, V=None) -> np.ndarray:
        """log P'(z | x) - log P(z) (classifier) or log p(x | z) (density), weight 1."""
        return self._log_likelihood(outputs)

    def _log_likelihood(self, outputs, posteriors=None) -> np.ndarray:
        n, N = outputs.shape[0], self.n_states
        if n == 0:
            return np.zeros((0, N))
        if self.is_classifier:
            floor = self.floor_
            if posteriors is None:
                posteriors = self._posteriors(outputs)
            proba = (1 - floor) * posteriors + floor / N
            with np.errstate(divide="ignore"):
                out = np.log(proba) - np.log(self.prior_)
        else:
            out = np.full((n, N), -np.inf)
            for z, est in enumerate(self.estimators_):
                if est is not None:
                    out[:, z] = est.score_samples(outputs)
        bad = np.isnan(out) | np.isposinf(out)
        if bad.any():
            i = np.argwhere(bad)[0]
            raise ValueError(f"output_model gave a non-finite log-likelihood {out[i[0], i[1]]} "
                             f"at row {i[0]} (state {i[1]})")
        return out

    def fitted_attributes(self):
        if self.is_classifier:
            return {"output_estimator_": self.estimator_, "emission_floor_": self.floor_}
        return {"output_estimator_": self.estimators_}

    # ------------------------------------------------------------- online path
    def evaluator(self):
        """The fitted classifier as a compiled evaluator (trees or linear), or None.

        A ``HistGradientBoostingClassifier`` without categorical features, or
        a supported linear classifier (see
        :class:`~skautomata.automaton.output_models._linear.LinearModel`),
        gives the same posteriors as its ``predict_proba`` (to rounding);
        any other estimator, or a density model, gives None.
        """
        if not self.is_classifier:
            return None
        estimator = self.estimator_
        if isinstance(estimator, tuple(_EVALUATORS.values())):
            return estimator
        for kind in _EVALUATORS.values():
            if kind.supports(estimator):
                return kind.from_estimator(estimator)
        return None

    def online_encoder(self, weight=1.0):
        evaluator = self.evaluator()
        if evaluator is None:
            return OnlineEncoder(self, weight)
        return _CompiledClassifierEncoder(self, evaluator, weight)

    # ------------------------------------------------------------ model file
    def to_arrays(self):
        """Metadata and arrays of a model file.

        A classifier is written as its plain arrays when it is a
        HistGradientBoostingClassifier (trees) or a supported linear
        classifier; otherwise the estimator itself (``"estimator"``), as is a
        density model's list of per-state estimators, which the model file
        writes in skops' format (refusing, with a ValueError, an estimator
        that needs a type off :data:`~skautomata.inference.TRUSTED_TYPES`).
        """
        if not self.is_classifier:
            return ({"kind": "density", "evaluator": "skops"},
                    {"estimator": list(self.estimators_)})
        meta = {"kind": "classifier", "floor": float(self.floor_)}
        arrays = {"prior": np.asarray(self.prior_, dtype=np.float64)}
        evaluator = self.evaluator()
        if isinstance(evaluator, TreeEnsemble):
            meta["evaluator"] = "trees"
        elif isinstance(evaluator, LinearModel):
            meta.update(evaluator="linear", link=evaluator.link_name)
        else:
            if type(self.estimator_).__name__ == "HistGradientBoostingClassifier":
                TreeEnsemble.from_estimator(self.estimator_)  # its own refusal (categorical)
            meta["evaluator"] = "skops"
            arrays["estimator"] = self.estimator_
            return meta, arrays
        arrays.update(evaluator.to_arrays())
        return meta, arrays

    @classmethod
    def from_arrays(cls, meta, arrays, *, n_states, n_inputs, n_outputs):
        kind, how = meta.get("kind"), meta.get("evaluator")
        if kind not in ("classifier", "density") or \
                how not in (("trees", "linear", "skops") if kind == "classifier" else ("skops",)):
            arrays.fail(f"the estimator output model's 'kind' and 'evaluator' ({kind!r}, "
                        f"{how!r}) are not a known pair")
        if kind == "density":
            estimators = arrays.estimator("estimator")
            if not isinstance(estimators, list) or len(estimators) != n_states or \
                    not all(e is None or hasattr(e, "score_samples") for e in estimators) or \
                    all(e is None for e in estimators):
                arrays.fail(f"the density model must be a list of {n_states} estimators with "
                            "score_samples (None for a state without rows)")
            _check_n_features(arrays, [e for e in estimators if e is not None], n_outputs)
            model = cls(next(e for e in estimators if e is not None))
            model.estimators_ = estimators
        else:
            floor = meta.get("floor")
            if isinstance(floor, bool) or not isinstance(floor, (int, float)) or \
                    not 0 <= floor < 1:
                arrays.fail("the estimator output model's 'floor' must be a number in [0, 1)")
            prior = arrays.probabilities("prior", shape=(n_states,))
            if np.any(prior <= 0):
                arrays.fail("array 'prior' must be positive in every state")
            if how == "trees":
                estimator = TreeEnsemble.from_arrays(arrays, n_states=n_states,
                                                     n_features=n_outputs)
            elif how == "linear":
                estimator = LinearModel.from_arrays(arrays, meta.get("link"), n_states=n_states,
                                                    n_features=n_outputs)
            else:
                estimator = arrays.estimator("estimator")
                if not hasattr(estimator, "predict_proba") or not is_classifier(estimator):
                    arrays.fail(f"the estimator {type(estimator).__name__} is not a classifier "
                                "with predict_proba")
                _check_n_features(arrays, [estimator], n_outputs)
            model = cls(estimator, float(floor))
            model.estimator_ = estimator
            model.n_states_fit = n_states
            try:
                model._check_classes()
            except ValueError as exc:
                arrays.fail(str(exc))
            model.prior_ = prior
            model.floor_ = float(floor)
        model.n_states = n_states
        return model


def _check_n_features(arrays, estimators, n_outputs):
    for est in estimators:
        n = getattr(est, "n_features_in_", n_outputs)
        if n != n_outputs:
            arrays.fail(f"the estimator takes {n} columns, but the automaton has {n_outputs} "
                        "output columns")


class _CompiledClassifierEncoder(OnlineEncoder):
    """One row's classifier emission in one compiled call: posteriors, then the likelihood."""

    def __init__(self, output_model, evaluator, weight=1.0):
        super().__init__(output_model, weight)
        self.evaluator = evaluator
        self.classes = np.ascontiguousarray(evaluator.classes_, dtype=np.int64)
        self.x = np.empty(evaluator.n_features_in_)
        K = evaluator.coef.shape[0] if isinstance(evaluator, LinearModel) else \
            evaluator.baseline.shape[0]
        self.raw = np.empty(K)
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
        return self.W, self.O, log_scale
