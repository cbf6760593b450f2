"""The ``predict`` and ``score`` of a classifier over sequences, from its ``predict_proba``."""

from __future__ import annotations

import numpy as np
from sklearn.metrics import accuracy_score


class SequenceClassifierMixin:
    """``predict`` and ``score`` of a classifier whose rows belong to sequences.

    A sequence classifier's ``predict_proba(X, sequence_ids=None)`` gives the
    probability of each class in every row, given the rows of its sequence;
    :meth:`predict` is the most probable class of each row under it and
    :meth:`score` the accuracy of that prediction, ``sequence_ids`` passed on
    to ``predict_proba`` in both. The class must define ``predict_proba``
    (checking that it is fitted there) and ``classes_``, its columns' labels.
    Put the mixin before :class:`~sklearn.base.ClassifierMixin` among the
    bases, so that its ``score`` is the one that takes ``sequence_ids``.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.base import BaseEstimator, ClassifierMixin
    >>> from skautomata._sequence_classifier import SequenceClassifierMixin
    >>> class LastRowOfSequence(SequenceClassifierMixin, ClassifierMixin, BaseEstimator):
    ...     '''Each row takes the class of the last row of its sequence (X holds one-hots).'''
    ...     def fit(self, X, y, sequence_ids=None):
    ...         self.classes_ = np.unique(y)
    ...         return self
    ...     def predict_proba(self, X, sequence_ids=None):
    ...         ids = np.zeros(len(X)) if sequence_ids is None else np.asarray(sequence_ids)
    ...         last = {i: row for i, row in zip(ids, np.asarray(X, dtype=float))}
    ...         return np.array([last[i] for i in ids])
    >>> X = np.array([[1, 0], [0, 1], [1, 0], [1, 0]])
    >>> model = LastRowOfSequence().fit(X, ["a", "b", "a", "a"])
    >>> model.predict(X, sequence_ids=[0, 0, 1, 1]).tolist()
    ['b', 'b', 'a', 'a']
    >>> model.score(X, ["a", "b", "a", "a"], sequence_ids=[0, 0, 1, 1])
    0.75
    """

    def predict(self, X, sequence_ids=None):
        """The most probable class of each row under ``predict_proba``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        sequence_ids : array-like of shape (n_samples,), default=None
            The sequence of every row; ``None``: one sequence in row order.

        Returns
        -------
        y_pred : ndarray of shape (n_samples,)
            Labels from ``classes_``.
        """
        proba = self.predict_proba(X, sequence_ids)
        return self.classes_[np.argmax(proba, axis=1)]

    def score(self, X, y, sequence_ids=None, sample_weight=None):
        """Accuracy of :meth:`predict` on the sequences of X.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,)
            True labels.
        sequence_ids : array-like of shape (n_samples,), default=None
            The sequence of every row; ``None``: one sequence in row order.
        sample_weight : array-like of shape (n_samples,), default=None
            Row weights.

        Returns
        -------
        score : float
            Weighted fraction of correctly classified rows.
        """
        return accuracy_score(y, self.predict(X, sequence_ids), sample_weight=sample_weight)
