"""Meta-estimators of the comparison: a sequence model run frame by frame, a sequence
model's offline smoother, an SVM tuned then calibrated inside the training fold, an
over-time model whose frame classifier is tuned once, and any model fed window features."""

from __future__ import annotations

import inspect

import numpy as np
import sklearn
from sklearn.base import BaseEstimator, ClassifierMixin, MetaEstimatorMixin, clone
from sklearn.calibration import CalibratedClassifierCV
from sklearn.model_selection import StratifiedKFold, check_cv
from sklearn.utils.validation import check_is_fitted

from .._atomic import keeps_previous_fit
from .._sequence_classifier import SequenceClassifierMixin
from .._sequences import predict_with_sequences


def _classes_of(est):
    for obj in (est, getattr(est, "best_estimator_", None)):
        if obj is not None and hasattr(obj, "classes_"):
            return np.asarray(obj.classes_)
    return np.asarray(est[-1].classes_)


class _FittedOnSequences(SequenceClassifierMixin, MetaEstimatorMixin, ClassifierMixin,
                         BaseEstimator):
    """A wrapped sequence model fitted as it is: ``sequence_ids`` go to its ``fit``."""

    def __init__(self, estimator):
        self.estimator = estimator

    @keeps_previous_fit
    def fit(self, X, y, sequence_ids=None):
        """Fit the wrapped model on sequences.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,)
        sequence_ids : array-like of shape (n_samples,), default=None
            Passed to the wrapped model's ``fit``.

        Returns
        -------
        self
        """
        params = {} if sequence_ids is None else {"sequence_ids": np.asarray(sequence_ids)}
        with sklearn.config_context(enable_metadata_routing=True):
            self.estimator_ = clone(self.estimator).fit(X, y, **params)
        self.classes_ = _classes_of(self.estimator_)
        return self


class PerFrameClassifier(_FittedOnSequences):
    """A sequence model fitted on sequences, but predicting every row on its own.

    ``fit`` passes ``sequence_ids`` to the wrapped model unchanged, so the
    fitted model is exactly the one that filters over time; ``predict`` and
    ``predict_proba`` ignore the given ids and pass ``np.arange(n_rows)``:
    every test row is a sequence of length one, so the belief is the
    initial distribution corrected by that row's output alone, with no
    temporal context. The difference between the two is what filtering over
    time contributes.

    Parameters
    ----------
    estimator : estimator
        A classifier (or Pipeline) whose ``fit`` and ``predict_proba`` take
        ``sequence_ids`` through metadata routing (requests set).

    Attributes
    ----------
    estimator_ : estimator
        The fitted clone.
    classes_ : ndarray of shape (n_classes,)

    Examples
    --------
    >>> import numpy as np, sklearn
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.benchmark import PerFrameClassifier
    >>> X = np.array([[0], [0], [1], [1], [0], [1]]); y = np.array([0, 0, 1, 1, 0, 1])
    >>> model = PerFrameClassifier(StochasticAutomatonClassifier(output_weight=1))
    >>> model.fit(X, y, sequence_ids=[0, 0, 0, 1, 1, 1]).predict(X).tolist()
    [0, 0, 1, 1, 0, 1]
    """

    def predict_proba(self, X, sequence_ids=None):
        """Probabilities with every row its own sequence.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        sequence_ids : ignored
            Accepted so that the model fits where a sequence model is
            expected; the rows are always predicted one by one.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
        """
        check_is_fitted(self, "estimator_")
        with sklearn.config_context(enable_metadata_routing=True):
            return self.estimator_.predict_proba(X, sequence_ids=np.arange(len(X)))


class SmoothedClassifier(_FittedOnSequences):
    """A sequence model fitted as it is, predicting with its offline smoother.

    ``fit`` passes ``sequence_ids`` to the wrapped model unchanged, so the
    fitted model is exactly the one that filters causally; ``predict_proba``
    returns its ``predict_proba_smoothed`` (forward-backward, P(z_k | whole
    sequence)) on the test sequences: each row's belief also uses the rows
    after it, as a CRF's marginals do. The wrapped model is a classifier with
    ``predict_proba_smoothed`` or a Pipeline ending in one (the steps before
    it transform X).

    Parameters
    ----------
    estimator : estimator
        A sequence model whose ``fit`` takes ``sequence_ids`` through
        metadata routing (requests set), or a Pipeline ending in one.

    Attributes
    ----------
    estimator_ : estimator
        The fitted clone.
    classes_ : ndarray of shape (n_classes,)

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.benchmark import SmoothedClassifier
    >>> X = np.array([[0], [0], [1], [1], [0], [1]]); y = np.array([0, 0, 1, 1, 0, 1])
    >>> model = SmoothedClassifier(StochasticAutomatonClassifier(output_weight=1))
    >>> ids = [0, 0, 0, 1, 1, 1]
    >>> model.fit(X, y, sequence_ids=ids).predict(X, sequence_ids=ids).tolist()
    [0, 0, 1, 1, 0, 1]
    """

    def predict_proba(self, X, sequence_ids=None):
        """Smoothed probabilities P(z_k | whole sequence) (offline: looks ahead).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        sequence_ids : array-like of shape (n_samples,), default=None
            ``None``: one sequence in row order.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
        """
        check_is_fitted(self, "estimator_")
        ids = None if sequence_ids is None else np.asarray(sequence_ids)
        return predict_with_sequences(self.estimator_, "predict_proba_smoothed", X, ids)


class CalibratedSearchClassifier(MetaEstimatorMixin, ClassifierMixin, BaseEstimator):
    """Tune a classifier by a parameter search, then calibrate the chosen one.

    ``fit`` runs ``search`` on the training data; a fresh clone of the
    searched estimator with the best parameters is then calibrated by
    :class:`~sklearn.calibration.CalibratedClassifierCV` (``ensemble=False``):
    its decision values on ``cv`` inner folds of the same training data are
    mapped to probabilities (sigmoid, Platt), and the final model is that
    clone refitted on all of it. No test row is used; probabilities come
    from held-out decision values, not in-sample ones.

    Parameters
    ----------
    search : GridSearchCV or HalvingGridSearchCV
        Unfitted search (``refit`` is not needed: only ``best_params_`` is
        read).
    method : {"sigmoid", "isotonic"}, default="sigmoid"
        Calibration map.
    cv : int or cross-validation splitter, default=3
        Inner folds of the calibration. When the smallest class has fewer
        rows than folds, as many stratified folds as it has rows; with a
        single row, the chosen model is calibrated on the training rows
        themselves (``calibration_ == "in-sample"``).
    best_params : dict, default=None
        Parameters of the searched estimator chosen beforehand: the search
        is then not run and this configuration is calibrated directly (see
        :class:`TunedOnceClassifier`).

    Attributes
    ----------
    search_ : fitted search, or None when ``best_params`` is given
    best_params_ : dict
    calibrated_ : CalibratedClassifierCV
    calibration_ : {"inner folds", "in-sample"}
    classes_ : ndarray of shape (n_classes,)

    Examples
    --------
    >>> from sklearn.model_selection import GridSearchCV
    >>> from sklearn.svm import SVC
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import CalibratedSearchClassifier
    >>> X, y = make_quantisation_demo(300, random_state=0)
    >>> model = CalibratedSearchClassifier(GridSearchCV(SVC(), {"C": [0.1, 1.0]}, cv=2,
    ...                                                 refit=False)).fit(X, y)
    >>> model.predict_proba(X[:2]).sum(axis=1).round(6).tolist()
    [1.0, 1.0]
    """

    def __init__(self, search, *, method="sigmoid", cv=3, best_params=None):
        self.search = search
        self.method = method
        self.cv = cv
        self.best_params = best_params

    @keeps_previous_fit
    def fit(self, X, y):
        """Search, then calibrate the best configuration on inner folds.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,)

        Returns
        -------
        self : CalibratedSearchClassifier
        """
        if self.best_params is None:
            self.search_ = clone(self.search).fit(X, y)
            self.best_params_ = dict(self.search_.best_params_)
        else:
            self.search_ = None
            self.best_params_ = dict(self.best_params)
        best = clone(self.search.estimator).set_params(**self.best_params_)
        cv = self.cv
        smallest = int(np.min(np.unique(np.asarray(y), return_counts=True)[1]))
        n_splits = cv if isinstance(cv, int) else getattr(cv, "n_splits", None)
        if n_splits is not None and smallest < n_splits:
            cv = (check_cv(cv, y, classifier=True) if not isinstance(cv, int) else None)
            if smallest >= 2:  # fewer inner folds, as many as the smallest class allows
                cv = StratifiedKFold(smallest, shuffle=getattr(cv, "shuffle", False),
                                     random_state=getattr(cv, "random_state", None))
            else:
                cv = None
        if cv is None:
            # a class with a single training row: no held-out decision values for it;
            # calibrate on the training rows themselves (flagged in calibration_)
            from sklearn.frozen import FrozenEstimator

            self.calibrated_ = CalibratedClassifierCV(FrozenEstimator(best.fit(X, y)),
                                                      method=self.method).fit(X, y)
            self.calibration_ = "in-sample"
        else:
            self.calibrated_ = CalibratedClassifierCV(best, method=self.method, cv=cv,
                                                      ensemble=False).fit(X, y)
            self.calibration_ = "inner folds"
        self.classes_ = self.calibrated_.classes_
        return self

    def predict_proba(self, X):
        """Calibrated probabilities.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
        """
        check_is_fitted(self, "calibrated_")
        return self.calibrated_.predict_proba(X)

    def predict(self, X):
        """Arg-max of the calibrated probabilities.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        y_pred : ndarray of shape (n_samples,)
        """
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]

    def __sklearn_tags__(self):
        from sklearn.utils import get_tags

        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = get_tags(self.search.estimator).input_tags.allow_nan
        return tags


class TunedOnceClassifier(SequenceClassifierMixin, MetaEstimatorMixin, ClassifierMixin,
                          BaseEstimator):
    """A sequence model over a searched frame classifier, with the search run once.

    ``StochasticAutomatonClassifier(output_model=CalibratedSearchClassifier(...))``
    fits its output model several times: once per inner fold of
    ``output_weight="auto"`` (cross-fitted posteriors) and once on all of the
    training data, and each of those fits would run the whole parameter
    search again. Here the search runs once, on the training data given to
    :meth:`fit` (the same rows, in the same order, as the frame classifier
    run on its own, so it picks the same parameters); every fit of the output
    model then calibrates that configuration without searching
    (``CalibratedSearchClassifier(best_params=...)``). No test row is used;
    the inner folds that choose the output weight see parameters chosen on
    the whole training data, a small optimism of that inner choice only.

    Parameters
    ----------
    estimator : StochasticAutomatonClassifier
        Its ``output_model`` is a :class:`CalibratedSearchClassifier`
        (anything else: fitted as it is).

    Attributes
    ----------
    estimator_ : StochasticAutomatonClassifier
        The fitted clone, its output model carrying the chosen parameters.
    best_params_ : dict or None
        The parameters the search chose (None: nothing was searched).
    classes_ : ndarray of shape (n_classes,)

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.model_selection import GridSearchCV
    >>> from sklearn.svm import SVC
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.benchmark import CalibratedSearchClassifier, TunedOnceClassifier
    >>> X, y = make_quantisation_demo(300, random_state=0)
    >>> svm = CalibratedSearchClassifier(GridSearchCV(SVC(), {"C": [0.1, 1.0]}, cv=2,
    ...                                               refit=False))
    >>> model = TunedOnceClassifier(StochasticAutomatonClassifier(output_model=svm))
    >>> model.fit(X, y).best_params_ == svm.fit(X, y).best_params_
    True
    """

    def __init__(self, estimator):
        self.estimator = estimator

    @keeps_previous_fit
    def fit(self, X, y, sequence_ids=None):
        """Run the frame classifier's search once, then fit the sequence model.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            What the frame classifier reads (raw signals).
        y : array-like of shape (n_samples,)
        sequence_ids : array-like of shape (n_samples,), default=None
            Passed to the sequence model's ``fit``.

        Returns
        -------
        self : TunedOnceClassifier
        """
        est = clone(self.estimator)
        frame = est.get_params().get("output_model")
        self.best_params_ = None
        if isinstance(frame, CalibratedSearchClassifier) and frame.best_params is None:
            self.best_params_ = dict(clone(frame.search).fit(X, y).best_params_)
            est.set_params(output_model=clone(frame).set_params(best_params=self.best_params_))
        params = {} if sequence_ids is None else {"sequence_ids": np.asarray(sequence_ids)}
        self.estimator_ = est.fit(X, y, **params)
        self.classes_ = _classes_of(self.estimator_)
        return self

    def predict_proba(self, X, sequence_ids=None):
        """The sequence model's causal belief.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        sequence_ids : array-like of shape (n_samples,), default=None

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
        """
        check_is_fitted(self, "estimator_")
        params = {} if sequence_ids is None else {"sequence_ids": np.asarray(sequence_ids)}
        return self.estimator_.predict_proba(X, **params)

    def __sklearn_tags__(self):
        from sklearn.utils import get_tags

        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = get_tags(self.estimator).input_tags.allow_nan
        return tags


def _takes_sequence_ids(estimator) -> bool:
    try:
        return "sequence_ids" in inspect.signature(estimator.fit).parameters
    except (TypeError, ValueError):
        return False


class WindowFeaturesClassifier(SequenceClassifierMixin, MetaEstimatorMixin, ClassifierMixin,
                               BaseEstimator):
    """A classifier fed causal window features of its columns, computed per sequence.

    ``fit`` and ``predict_proba`` compute
    :class:`~skautomata.preprocessing.WindowFeatures` of X with the given
    ``sequence_ids`` (so no window runs across two sequences, nor across a
    training and a test sequence), then fit or ask the wrapped classifier on
    them. A sequence model (its ``fit`` takes ``sequence_ids``, such as the
    automaton over a frame classifier) gets the ids as well; a frame
    classifier does not, and is fitted with metadata routing off, so one
    that does not implement routing (AdaBoost) works here. Unlike a
    ``Pipeline``, it needs no routing request of the wrapped estimator.

    Parameters
    ----------
    estimator : classifier
        The model fed the window features.
    features : WindowFeatures or None, default=None
        The window features (cloned); ``None``: ``WindowFeatures()``, the
        raw columns with the mean, standard deviation and change over the
        last 5 and 15 rows.

    Attributes
    ----------
    features_ : WindowFeatures
        The fitted clone.
    estimator_ : classifier
        The fitted clone of ``estimator``.
    classes_ : ndarray of shape (n_classes,)

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.ensemble import HistGradientBoostingClassifier
    >>> from skautomata.benchmark import WindowFeaturesClassifier
    >>> from skautomata.preprocessing import WindowFeatures
    >>> X = np.array([[0.0], [1.0], [0.0], [1.0], [5.0], [6.0], [5.0], [6.0]])
    >>> y = np.array([0, 0, 0, 0, 1, 1, 1, 1]); ids = [0, 0, 0, 0, 1, 1, 1, 1]
    >>> model = WindowFeaturesClassifier(HistGradientBoostingClassifier(min_samples_leaf=1),
    ...                                  WindowFeatures(windows=2, statistics="mean"))
    >>> model.fit(X, y, sequence_ids=ids).predict(X, sequence_ids=ids).tolist()
    [0, 0, 0, 0, 1, 1, 1, 1]
    >>> model.features_.get_feature_names_out().tolist()
    ['x0', 'x0__mean_2']
    """

    def __init__(self, estimator, features=None):
        self.estimator = estimator
        self.features = features

    def _features(self):
        if self.features is not None:
            return clone(self.features)
        from ..preprocessing import WindowFeatures

        return WindowFeatures()

    def _call(self, estimator, method, Xt, y, ids):
        takes_ids = _takes_sequence_ids(estimator)
        params = {"sequence_ids": ids} if takes_ids and ids is not None else {}
        with sklearn.config_context(enable_metadata_routing=takes_ids):
            if method == "fit":
                return estimator.fit(Xt, y, **params)
            return estimator.predict_proba(Xt, **params)

    @keeps_previous_fit
    def fit(self, X, y, sequence_ids=None):
        """Window features of X per sequence, then the wrapped classifier fitted on them.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,)
        sequence_ids : array-like of shape (n_samples,), default=None
            Per-row sequence id; ``None``: one sequence in row order.

        Returns
        -------
        self : WindowFeaturesClassifier
        """
        ids = None if sequence_ids is None else np.asarray(sequence_ids)
        self.features_ = self._features()
        Xt = self.features_.fit_transform(X, sequence_ids=ids)
        self.estimator_ = self._call(clone(self.estimator), "fit", Xt, y, ids)
        self.classes_ = _classes_of(self.estimator_)
        return self

    def predict_proba(self, X, sequence_ids=None):
        """The wrapped classifier's probabilities on the window features of X.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        sequence_ids : array-like of shape (n_samples,), default=None
            Per-row sequence id; ``None``: one sequence in row order.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
        """
        check_is_fitted(self, "estimator_")
        ids = None if sequence_ids is None else np.asarray(sequence_ids)
        Xt = self.features_.transform(X, sequence_ids=ids)
        return self._call(self.estimator_, "predict_proba", Xt, None, ids)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        return tags
