"""A linear-chain CRF (``sklearn-crfsuite``) as a scikit-learn classifier over sequences."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from .._atomic import keeps_previous_fit
from .._sequence_classifier import SequenceClassifierMixin
from .._sequences import sequence_layout

#: How to get the optional dependency.
CRF_EXTRA = "pip install skautomata[crf]"


def import_crfsuite():
    """The ``sklearn_crfsuite`` module, or an ImportError naming the optional extra.

    Returns
    -------
    module : module

    Raises
    ------
    ImportError
        ``sklearn-crfsuite`` (and ``python-crfsuite``) is not installed.
    """
    try:
        import sklearn_crfsuite
    except ImportError as exc:
        raise ImportError(f"the linear-chain CRF needs sklearn-crfsuite, the optional extra: "
                          f"{CRF_EXTRA}") from exc
    return sklearn_crfsuite


class LinearChainCRFClassifier(SequenceClassifierMixin, ClassifierMixin, BaseEstimator):
    """A linear-chain conditional random field over the rows of each sequence.

    A sequence is the set of rows sharing one ``sequence_ids`` value, in row
    order (its rows need not be contiguous). Every row becomes a crfsuite
    feature dict: each signal standardised on the training rows as a float
    feature, and a NaN signal as a missing-indicator feature instead
    (``x<j>=nan`` with value 1), plus a constant bias. The CRF
    (:class:`sklearn_crfsuite.CRF`, trained by L-BFGS with every possible
    transition) learns state-feature weights and label-pair weights jointly.

    :meth:`predict_proba` gives the CRF's marginals P(z_k | whole sequence)
    (``predict_marginals``): an *offline* posterior, which looks ahead to
    the end of each sequence, comparable with an automaton's
    ``predict_proba_smoothed`` and not with a causal filter.

    Needs the optional extra ``pip install skautomata[crf]``
    (``sklearn-crfsuite``, imported when fitting).

    Parameters
    ----------
    c1 : float >= 0, default=0.0
        L1 penalty of L-BFGS (0: none, crfsuite's default).
    c2 : float >= 0, default=1.0
        L2 penalty of L-BFGS (crfsuite's default).
    max_iterations : int, default=200
        L-BFGS iterations at most (crfsuite's default is unbounded).

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    crf_ : sklearn_crfsuite.CRF
        The fitted CRF (its labels are the indices into ``classes_`` as text).
    mean_, scale_ : ndarray of shape (n_features,)
        Standardisation of the signals (NaN ignored).
    n_features_in_ : int

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.benchmark import LinearChainCRFClassifier
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1, 0, 1, 0, 1, 0, 1], 25)
    >>> X = y[:, None] + rng.normal(scale=0.8, size=(200, 1))
    >>> ids = np.repeat([0, 1], 100)
    >>> crf = LinearChainCRFClassifier().fit(X, y, sequence_ids=ids)
    >>> crf.predict_proba(X, sequence_ids=ids).shape
    (200, 2)
    >>> bool(crf.score(X, y, sequence_ids=ids) > 0.8)
    True
    """

    __metadata_request__fit = {"sequence_ids": True}
    __metadata_request__predict = {"sequence_ids": True}
    __metadata_request__predict_proba = {"sequence_ids": True}
    __metadata_request__score = {"sequence_ids": True}

    def __init__(self, *, c1=0.0, c2=1.0, max_iterations=200):
        self.c1 = c1
        self.c2 = c2
        self.max_iterations = max_iterations

    def _features(self, X):
        """One crfsuite feature dict per row."""
        Z = (X - self.mean_) / self.scale_
        missing = np.isnan(Z)
        rows = []
        for z, m in zip(Z, missing):
            feats = {"bias": 1.0}
            for j in range(len(z)):
                if m[j]:
                    feats[f"x{j}=nan"] = 1.0
                else:
                    feats[f"x{j}"] = float(z[j])
            rows.append(feats)
        return rows

    def _sequences(self, X, sequence_ids):
        """Feature-dict sequences and the layout that put the rows in that order."""
        layout = sequence_layout(sequence_ids, X.shape[0])
        feats = self._features(layout.gather(X))
        cuts = layout.starts
        return [feats[cuts[s]:cuts[s + 1]] for s in range(layout.n_sequences)], layout

    @keeps_previous_fit
    def fit(self, X, y, sequence_ids=None):
        """Fit the CRF on the training sequences.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Continuous signals (NaN allowed).
        y : array-like of shape (n_samples,)
            State labels.
        sequence_ids : array-like of shape (n_samples,), default=None
            Sequence of every row; ``None``: one sequence in row order.

        Returns
        -------
        self : LinearChainCRFClassifier
        """
        crfsuite = import_crfsuite()
        X, y = validate_data(self, X, y, ensure_all_finite="allow-nan", dtype=float)
        self.classes_, codes = np.unique(y, return_inverse=True)
        with np.errstate(all="ignore"):
            mean = np.nanmean(X, axis=0) if X.size else np.zeros(X.shape[1])
            scale = np.nanstd(X, axis=0) if X.size else np.ones(X.shape[1])
        self.mean_ = np.where(np.isfinite(mean), mean, 0.0)
        self.scale_ = np.where(np.isfinite(scale) & (scale > 0), scale, 1.0)
        seqs, layout = self._sequences(X, sequence_ids)
        labels = layout.gather(codes.astype(str))
        cuts = layout.starts
        label_seqs = [list(labels[cuts[s]:cuts[s + 1]]) for s in range(layout.n_sequences)]
        self.crf_ = crfsuite.CRF(algorithm="lbfgs", c1=self.c1, c2=self.c2,
                                 max_iterations=self.max_iterations,
                                 all_possible_transitions=True)
        self.crf_.fit(seqs, label_seqs)
        return self

    def predict_proba(self, X, sequence_ids=None):
        """Marginals P(z_k | whole sequence) of every row (offline: looks ahead).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        sequence_ids : array-like of shape (n_samples,), default=None
            ``None``: one sequence in row order.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
            Columns in the order of ``classes_``.
        """
        check_is_fitted(self, "crf_")
        X = validate_data(self, X, reset=False, ensure_all_finite="allow-nan", dtype=float)
        seqs, layout = self._sequences(X, sequence_ids)
        marginals = self.crf_.predict_marginals(seqs)
        keys = [str(k) for k in range(len(self.classes_))]
        proba = np.array([[m.get(k, 0.0) for k in keys] for seq in marginals for m in seq],
                         dtype=float).reshape(X.shape[0], len(keys))
        total = proba.sum(axis=1, keepdims=True)
        proba = np.where(total > 0, proba / np.where(total > 0, total, 1.0), 1.0 / len(keys))
        return layout.scatter(proba)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        return tags
