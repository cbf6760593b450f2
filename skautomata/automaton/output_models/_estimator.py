"""Any scikit-learn estimator on the raw outputs: what the classifier and density models share.

:class:`EstimatorOutputModel` is the base of
:class:`~skautomata.automaton.ClassifierOutputModel` (a classifier's scaled
likelihoods P'(z | x) / P'(z)) and
:class:`~skautomata.automaton.DensityOutputModel` (one density p(x | z) per
state): fitted on the raw output columns, refitted on every fold's rows
(they do not count), and fitted with the unlabelled rows' posteriors as
sample weights in EM.
"""

from __future__ import annotations

from abc import abstractmethod

import numpy as np
from sklearn.utils.validation import has_fit_parameter

from ._base import OutputModel
from ._capabilities import StorableOutputModel

# An unlabelled row's copy for a state whose posterior is below this is left out of the fit.
_LEAST_ROW_WEIGHT = 1e-3


class EstimatorOutputModel(StorableOutputModel, OutputModel):
    """Base of the output models that wrap a scikit-learn estimator on the raw outputs.

    ``output_model=<estimator>`` of :class:`StochasticAutomatonClassifier`
    makes a :class:`ClassifierOutputModel` of a classifier and a
    :class:`DensityOutputModel` of a density model; make one yourself to set
    its options. A subclass says how its estimator is fitted on rows of known
    states, each with a sample weight, and how the log-likelihoods of the
    states are read off the fitted estimator.

    Parameters
    ----------
    estimator : estimator
        Unfitted; cloned for every fit.

    Examples
    --------
    >>> from sklearn.mixture import GaussianMixture
    >>> from skautomata.automaton import DensityOutputModel, EstimatorOutputModel
    >>> isinstance(DensityOutputModel(GaussianMixture()), EstimatorOutputModel)
    True
    """

    takes_levels = False

    def __init__(self, estimator):
        self.estimator = estimator

    def allows_nan(self) -> bool:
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

    @abstractmethod
    def _fit_rows(self, outputs, Z, N, sample_weight=None):
        """Fit on rows of states Z (codes in 0..N-1), each weighted by ``sample_weight``."""

    def log_likelihood(self, outputs, V=None) -> np.ndarray:
        """log P(w | z) of each row in each state at output weight 1 (up to a per-row
        constant); a NaN or +inf from the estimator is a ValueError naming the row."""
        if outputs.shape[0] == 0:
            return np.zeros((0, self.n_states))
        return checked_log_likelihood(self._log_likelihood(outputs))

    @abstractmethod
    def _log_likelihood(self, outputs) -> np.ndarray:
        """log P(w | z) of at least one row, before the checks."""


def checked_log_likelihood(out: np.ndarray) -> np.ndarray:
    """``out``, unless it holds NaN or +inf (a ValueError naming the row and state)."""
    bad = np.isnan(out) | np.isposinf(out)
    if bad.any():
        i = np.argwhere(bad)[0]
        raise ValueError(f"output_model gave a non-finite log-likelihood {out[i[0], i[1]]} "
                         f"at row {i[0]} (state {i[1]})")
    return out


def _check_n_features(arrays, estimators, n_outputs):
    for est in estimators:
        n = getattr(est, "n_features_in_", n_outputs)
        if n != n_outputs:
            arrays.fail(f"the estimator takes {n} columns, but the automaton has {n_outputs} "
                        "output columns")


