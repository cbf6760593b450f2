"""Supervised Gaussian-mixture hidden Markov model (the paper's GHMM baseline).

hmmlearn trains hidden Markov models without labels only. The paper's
baseline (Sec. 4.2.1) is trained *with* labels: one Gaussian mixture per state
fitted to that state's labelled observations, transitions and start
probabilities by counting. That is a configuration of the stochastic
automaton: :class:`~skautomata.StochasticAutomatonClassifier` with a
``GaussianMixture`` density output model (p(x | z) per state), the initial
distribution from the sequence starts and the output weight 1. This module
only names the configuration; inference is the automaton's compiled core
(tested against hmmlearn's ``GMMHMM`` with the same parameters).
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.metrics import accuracy_score
from sklearn.mixture import GaussianMixture
from sklearn.utils.validation import check_is_fitted

from .._atomic import keeps_previous_fit
from .._sequence_classifier import SequenceClassifierMixin
from .._sklearn_compat import Interval, StrOptions, fit_context
from ..automaton import StochasticAutomatonClassifier


class GaussianMixtureHMMClassifier(SequenceClassifierMixin, ClassifierMixin, BaseEstimator):
    """Hidden Markov model with Gaussian-mixture emissions, trained from labels.

    Each class (hidden state) gets its own
    :class:`~sklearn.mixture.GaussianMixture`, fitted on the rows labelled with
    that class. Start and transition probabilities are counted inside each
    training sequence only (the jump from the end of one sequence to the start
    of the next is never counted), with the paper's bias ``alpha`` on every
    transition never seen in training; start probabilities are the
    Laplace-smoothed first states of the training sequences. Filtering,
    smoothing and Viterbi run in the automaton's compiled core.

    Parameters
    ----------
    n_components : int, default=2
        Mixture components per state (reduced to the number of rows of a
        state when it has fewer).
    covariance_type : {"full", "tied", "diag", "spherical"}, default="full"
        Covariance structure of each mixture, as in
        :class:`~sklearn.mixture.GaussianMixture`.
    reg_covar : float, default=1e-6
        Added to the covariance diagonals; guards against the singular
        covariances the paper blames for the GHMM's variance.
    alpha : float, default=1.0
        Pseudo-count added to every transition never seen in training (seen
        transitions keep their counts): the automaton's ``transition_bias``.
    decoding : {"filter", "smooth"}, default="filter"
        What :meth:`predict_proba` and :meth:`predict` return. ``"filter"`` is
        causal: the posterior at ``t`` uses observations up to ``t`` only, as
        a real-time observer does. ``"smooth"`` is the forward-backward
        posterior and also uses future observations of the same sequence.
        Both are always available as :meth:`predict_proba_filtered` and
        :meth:`predict_proba_smoothed`; :meth:`predict_viterbi` gives the most
        likely path.
    max_iter : int, default=100
        EM iterations of each mixture.
    n_init : int, default=1
        EM restarts of each mixture.
    random_state : int, RandomState instance or None, default=None
        Seed of the mixtures' initialisation.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        Class labels.
    mixtures_ : list of GaussianMixture
        Emission model of each class, in the order of ``classes_``.
    startprob_ : ndarray of shape (n_classes,)
        Start probabilities.
    transmat_ : ndarray of shape (n_classes, n_classes)
        ``transmat_[i, j] = P(z_{t+1} = j | z_t = i)``; rows sum to one.
    n_features_in_ : int
        Number of features seen in :meth:`fit`.
    feature_names_in_ : ndarray of shape (n_features,)
        Names of features seen in :meth:`fit` (only for named columns).
    n_iter_ : ndarray of shape (n_classes,)
        EM iterations run by each class's mixture.

    Notes
    -----
    Sequences are given per row as ``sequence_ids`` (one id per row; the
    rows of an id need not be contiguous); without them all rows
    form one sequence in row order. Inside scikit-learn's model selection use
    metadata routing: ``est.set_fit_request(sequence_ids=True)`` and the
    matching ``set_predict_request`` / ``set_predict_proba_request`` /
    ``set_score_request``. Scorers such as ``scoring="accuracy"`` call
    :meth:`predict` without ids, so the test fold is decoded as one sequence
    in row order.

    Examples
    --------
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import GaussianMixtureHMMClassifier
    >>> X, y = make_quantisation_demo(600, random_state=0)
    >>> ghmm = GaussianMixtureHMMClassifier(random_state=0).fit(X[:300], y[:300])
    >>> proba = ghmm.predict_proba(X[300:])          # causal (filtered)
    >>> proba.shape, bool(abs(proba.sum(axis=1) - 1).max() < 1e-9)
    ((300, 3), True)
    >>> bool(ghmm.score(X[300:], y[300:]) > 0.8)
    True
    """

    _parameter_constraints: dict = {
        "n_components": [Interval(Integral, 1, None, closed="left")],
        "covariance_type": [StrOptions({"full", "tied", "diag", "spherical"})],
        "reg_covar": [Interval(Real, 0.0, None, closed="left")],
        "alpha": [Interval(Real, 0.0, None, closed="neither")],
        "decoding": [StrOptions({"filter", "smooth"})],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "n_init": [Interval(Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(self, n_components=2, *, covariance_type="full", reg_covar=1e-6,
                 alpha=1.0, decoding="filter", max_iter=100, n_init=1,
                 random_state=None):
        self.n_components = n_components
        self.covariance_type = covariance_type
        self.reg_covar = reg_covar
        self.alpha = alpha
        self.decoding = decoding
        self.max_iter = max_iter
        self.n_init = n_init
        self.random_state = random_state

    @keeps_previous_fit
    @fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, sequence_ids=None):
        """Fit the emission mixtures and count starts and transitions.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Continuous observations.
        y : array-like of shape (n_samples,)
            State label of every row.
        sequence_ids : array-like of shape (n_samples,), default=None
            Sequence of every row; rows of one sequence are taken in row
            order. ``None``: one sequence.

        Returns
        -------
        self : GaussianMixtureHMMClassifier
            Fitted estimator.
        """
        seed = self.random_state
        if seed is not None and not isinstance(seed, (Integral, np.integer)):
            seed = int(seed.randint(np.iinfo(np.int32).max))
        mixture = GaussianMixture(n_components=self.n_components,
                                  covariance_type=self.covariance_type, reg_covar=self.reg_covar,
                                  max_iter=self.max_iter, n_init=self.n_init, random_state=seed)
        automaton = StochasticAutomatonClassifier(
            output_model=mixture, transition_bias=self.alpha, initial_state="start",
            output_weight=1.0).fit(X, y, sequence_ids=sequence_ids)
        self.automaton_ = automaton
        self.classes_ = automaton.classes_
        self.n_features_in_ = automaton.n_features_in_
        if hasattr(automaton, "feature_names_in_"):
            self.feature_names_in_ = automaton.feature_names_in_
        self.mixtures_ = automaton.output_estimator_
        self.n_iter_ = np.array([gm.n_iter_ for gm in self.mixtures_])
        self.startprob_ = automaton.initial_distribution_
        self.transmat_ = automaton.transition_matrix_[0]
        return self

    def predict_proba_filtered(self, X, sequence_ids=None):
        """Causal posteriors ``p(z_t | x_1, ..., x_t)`` (forward filter).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Observations.
        sequence_ids : array-like of shape (n_samples,), default=None
            Sequence of every row; ``None``: one sequence in row order.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
            Rows in the caller's order, columns in the order of ``classes_``.

        Examples
        --------
        >>> from skautomata.datasets import make_quantisation_demo
        >>> from skautomata.benchmark import GaussianMixtureHMMClassifier
        >>> X, y = make_quantisation_demo(400, random_state=1)
        >>> ghmm = GaussianMixtureHMMClassifier(random_state=0).fit(X, y)
        >>> ghmm.predict_proba_filtered(X[:5]).shape
        (5, 3)
        """
        check_is_fitted(self)
        return self.automaton_.predict_proba(X, sequence_ids)

    def predict_proba_smoothed(self, X, sequence_ids=None):
        """Forward-backward posteriors ``p(z_t | x_1, ..., x_T)``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Observations.
        sequence_ids : array-like of shape (n_samples,), default=None
            Sequence of every row; ``None``: one sequence in row order.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
            Uses future observations of each sequence (not causal).
        """
        check_is_fitted(self)
        return self.automaton_.predict_proba_smoothed(X, sequence_ids)

    def predict_viterbi(self, X, sequence_ids=None):
        """Most likely state path of each sequence (Viterbi decoding, offline).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Observations.
        sequence_ids : array-like of shape (n_samples,), default=None
            Sequence of every row; ``None``: one sequence in row order.

        Returns
        -------
        labels : ndarray of shape (n_samples,)
            Class labels of the jointly most likely path.
        """
        check_is_fitted(self)
        return self.automaton_.predict_viterbi(X, sequence_ids)

    def predict_proba(self, X, sequence_ids=None):
        """State posteriors, causal or smoothed according to ``decoding``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Observations.
        sequence_ids : array-like of shape (n_samples,), default=None
            Sequence of every row; ``None``: one sequence in row order.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
            :meth:`predict_proba_filtered` when ``decoding="filter"``,
            :meth:`predict_proba_smoothed` when ``decoding="smooth"``.
        """
        if self.decoding == "smooth":
            return self.predict_proba_smoothed(X, sequence_ids)
        return self.predict_proba_filtered(X, sequence_ids)

    # not the mixin's score: this one takes sample_weight before sequence_ids, and a
    # positional caller relies on that order
    def score(self, X, y, sample_weight=None, sequence_ids=None):
        """Accuracy of :meth:`predict` on ``(X, y)``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Observations.
        y : array-like of shape (n_samples,)
            True labels.
        sample_weight : array-like of shape (n_samples,), default=None
            Row weights.
        sequence_ids : array-like of shape (n_samples,), default=None
            Sequence of every row; ``None``: one sequence in row order.

        Returns
        -------
        score : float
            Weighted fraction of correctly classified rows.
        """
        return accuracy_score(y, self.predict(X, sequence_ids),
                              sample_weight=sample_weight)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = False
        return tags
