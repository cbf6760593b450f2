"""A density model per state on the raw outputs: p(x | z)."""

from __future__ import annotations

import numpy as np
from sklearn.base import clone

from ._estimator import EstimatorOutputModel, _check_n_features


class DensityOutputModel(EstimatorOutputModel):
    """One density model per state on the raw output columns: p(x | z).

    A clone of ``estimator`` (with ``score_samples``, e.g.
    ``GaussianMixture``) is fitted on the rows of each state; a state
    without rows gives p = 0. What ``output_model=<density model>`` of
    :class:`StochasticAutomatonClassifier` builds.

    Parameters
    ----------
    estimator : density estimator
        Unfitted, with ``score_samples``; a ``n_components`` above a state's
        rows is lowered to them.

    Attributes
    ----------
    estimators_ : list of estimator or None
        One fitted clone per state (``None`` for a state without rows).

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.mixture import GaussianMixture
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.automaton import DensityOutputModel
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1], 100)
    >>> X = rng.normal(3.0 * y, 1.0)[:, None]
    >>> outputs = DensityOutputModel(GaussianMixture(n_components=1))
    >>> clf = StochasticAutomatonClassifier(output_model=outputs, output_weight=1.0)
    >>> clf.fit(X, y).score(X, y) > 0.9
    True
    """

    name = "density"

    def _fit_rows(self, outputs, Z, N, sample_weight=None):
        if not hasattr(self.estimator, "score_samples"):
            raise ValueError(
                f"output_model={self.estimator!r} is neither a classifier with predict_proba nor a "
                "density model with score_samples (such as GaussianMixture)")
        counts = np.bincount(Z, weights=sample_weight, minlength=N)
        self.estimators_ = [
            self._fit_density(outputs[Z == z], None if sample_weight is None
                              else sample_weight[Z == z]) if counts[z] else None
            for z in range(N)]
        self.n_states = N
        return self

    def _fit_density(self, rows, sample_weight=None):
        est = clone(self.estimator)
        n_components = est.get_params().get("n_components")
        if isinstance(n_components, (int, np.integer)) and n_components > len(rows):
            est.set_params(n_components=len(rows))
        return est.fit(rows) if sample_weight is None else est.fit(rows,
                                                                     sample_weight=sample_weight)

    def _log_likelihood(self, outputs):
        out = np.full((outputs.shape[0], self.n_states), -np.inf)
        for z, est in enumerate(self.estimators_):
            if est is not None:
                out[:, z] = est.score_samples(outputs)
        return out

    def fitted_attributes(self):
        return {"output_estimator_": self.estimators_}

    # ------------------------------------------------------------ model file
    def to_arrays(self):
        """The per-state estimators (``"estimator"``), which the model file writes in skops'
        format (trusted types only)."""
        return {"kind": "density", "evaluator": "skops"}, {"estimator": list(self.estimators_)}

    @classmethod
    def from_arrays(cls, meta, arrays, *, n_states, n_inputs, n_outputs):
        if meta.get("kind") != "density" or meta.get("evaluator") != "skops":
            arrays.fail(f"the density output model's 'kind' and 'evaluator' "
                        f"({meta.get('kind')!r}, {meta.get('evaluator')!r}) are not a known pair")
        estimators = arrays.estimator("estimator")
        if not isinstance(estimators, list) or len(estimators) != n_states or \
                not all(e is None or hasattr(e, "score_samples") for e in estimators) or \
                all(e is None for e in estimators):
            arrays.fail(f"the density model must be a list of {n_states} estimators with "
                        "score_samples (None for a state without rows)")
        _check_n_features(arrays, [e for e in estimators if e is not None], n_outputs)
        model = cls(next(e for e in estimators if e is not None))
        model.estimators_ = estimators
        model.n_states = n_states
        return model
