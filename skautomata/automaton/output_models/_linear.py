"""A fitted linear classifier with a logistic link as plain arrays, and their evaluator.

:class:`LinearModel` holds ``coef_``, ``intercept_`` and ``classes_`` of a
linear classifier whose ``predict_proba`` is a link of its decision
function, and evaluates it without scikit-learn (compiled for one row).
Supported, exactly: ``LogisticRegression`` and ``LogisticRegressionCV``
(sigmoid for two classes; softmax for more, or normalised one-vs-rest
sigmoids where the installed scikit-learn gives those, e.g. liblinear in
older versions) and ``SGDClassifier(loss="log_loss")`` (sigmoid; normalised
one-vs-rest sigmoids for more classes). The link is checked against the
estimator's own ``predict_proba`` when exported.
"""

from __future__ import annotations

import numpy as np

from ..._core.trees import (LINKS, SIGMOID, link_row, link_rows, linear_emission_row,
                            linear_raw_row)

# an exported model must give the estimator's predict_proba to this on probe rows
_EXPORT_TOLERANCE = 1e-12


def _supported_type(estimator) -> bool:
    from sklearn.linear_model import LogisticRegression, LogisticRegressionCV, SGDClassifier

    if type(estimator) in (LogisticRegression, LogisticRegressionCV):
        return True
    return type(estimator) is SGDClassifier and estimator.loss == "log_loss"


class LinearModel:
    """A linear classifier's posteriors from its coefficients, without scikit-learn.

    Parameters
    ----------
    coef : ndarray of shape (n_scores, n_features)
        One row for two classes (the second class's score), else one per class.
    intercept : ndarray of shape (n_scores,)
    classes : ndarray of int64
    link : {"sigmoid", "softmax", "ovr"}
        "sigmoid" with one score; "softmax" or "ovr" (one-vs-rest sigmoids
        normalised to sum to one) with one score per class.

    Attributes
    ----------
    classes_ : ndarray
    n_features_in_ : int
    allows_nan : bool
        False: NaN and infinite values are refused, as scikit-learn does.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.linear_model import LogisticRegression
    >>> from skautomata.automaton.output_models._linear import LinearModel
    >>> rng = np.random.default_rng(0)
    >>> X = rng.normal(size=(200, 2))
    >>> y = (X[:, 0] > 0).astype(int) + (X[:, 1] > 1)
    >>> lr = LogisticRegression().fit(X, y)
    >>> linear = LinearModel.from_estimator(lr)
    >>> linear.link_name, bool(np.allclose(linear.predict_proba(X), lr.predict_proba(X)))
    ('softmax', True)
    """

    allows_nan = False

    def __init__(self, coef, intercept, classes, link):
        self.coef = np.ascontiguousarray(coef, dtype=np.float64)
        self.intercept = np.ascontiguousarray(intercept, dtype=np.float64)
        self.classes_ = np.asarray(classes, dtype=np.int64)
        self.n_features_in_ = int(self.coef.shape[1])
        self.link_name = link
        self.link = LINKS[link]

    @property
    def n_scores(self) -> int:
        """Raw scores per row (one for a sigmoid link, one per class for softmax)."""
        return self.coef.shape[0]

    def file_meta(self) -> dict:
        """How a model file names this evaluator."""
        return {"evaluator": "linear", "link": self.link_name}

    # ------------------------------------------------------------- export
    @staticmethod
    def supports(estimator) -> bool:
        """Whether ``estimator`` is a fitted linear classifier this can hold exactly."""
        return _supported_type(estimator) and hasattr(estimator, "coef_") and \
            _link_of(estimator) is not None

    @classmethod
    def from_estimator(cls, estimator) -> "LinearModel":
        """The arrays of a fitted supported linear classifier.

        Raises
        ------
        ValueError
            If the estimator is of another type, or its ``predict_proba`` is
            none of the supported links of its decision function.
        """
        if not (_supported_type(estimator) and hasattr(estimator, "coef_")):
            raise ValueError(f"{estimator!r} is not a fitted LogisticRegression, "
                             "LogisticRegressionCV or SGDClassifier(loss='log_loss')")
        link = _link_of(estimator)
        if link is None:
            raise ValueError(f"the predict_proba of {estimator!r} is not a logistic or softmax "
                             "link of its decision function")
        return cls(*_parts(estimator), link)

    # ---------------------------------------------------------- inference
    def raw_row(self, x, raw):
        """The decision scores of one row into ``raw``."""
        linear_raw_row(x, self.coef, self.intercept, raw)

    def proba_row(self, x, raw, proba):
        """P(class | x) of one row into ``proba``, through the buffer ``raw``."""
        linear_raw_row(x, self.coef, self.intercept, raw)
        link_row(raw, self.link, proba)

    def emission_row(self, x, classes, prior, floor, weight, raw, given, out):
        """One row's scaled likelihood into ``out`` (see
        :func:`~skautomata._core.trees.scaled_likelihood_row`); returns its log scale."""
        return linear_emission_row(x, self.coef, self.intercept, self.link, classes, prior,
                                   floor, weight, raw, given, out)

    def predict_proba(self, X) -> np.ndarray:
        """Class posteriors of every row, as the classifier's ``predict_proba``."""
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            raise ValueError(f"X has shape {X.shape}, expected (n, {self.n_features_in_})")
        check_finite_columns(X, "the linear output model")
        return link_rows(X @ self.coef.T + self.intercept, self.link)

    # --------------------------------------------------------- model file
    def to_arrays(self) -> dict:
        return {"coef": self.coef, "intercept": self.intercept, "classes": self.classes_}

    @classmethod
    def from_arrays(cls, arrays, link, *, n_states: int, n_features: int) -> "LinearModel":
        """Rebuild from :meth:`to_arrays` (``arrays``: StoredArrays) and the link's name."""
        from ._trees import _classes

        classes = _classes(arrays, n_states)
        if link not in LINKS:
            arrays.fail(f"the linear model's link must be one of {sorted(LINKS)}, got {link!r}")
        rows = 1 if LINKS[link] == SIGMOID else classes.size
        if LINKS[link] == SIGMOID and classes.size != 2:
            arrays.fail("a sigmoid link needs exactly two classes")
        coef = arrays.array("coef", shape=(rows, n_features))
        intercept = arrays.array("intercept", shape=(rows,))
        return cls(coef, intercept, classes, link)


def check_finite_columns(X, name):
    """Raise ValueError naming the first NaN or infinite column (for models that take none)."""
    bad = ~np.isfinite(X)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        what = "NaN" if np.isnan(X[i, j]) else "infinite"
        raise ValueError(f"output column {j} is {what} at row {i}: {name} takes finite "
                         "values only")


def _parts(estimator):
    coef = np.asarray(estimator.coef_, dtype=np.float64)
    intercept = np.broadcast_to(np.asarray(estimator.intercept_, dtype=np.float64),
                                (coef.shape[0],))
    return coef, intercept, np.asarray(estimator.classes_)


def _link_of(estimator):
    """The link whose outputs equal the estimator's predict_proba on probe rows, or None."""
    coef, intercept, classes = _parts(estimator)
    if classes.dtype.kind not in "iu":
        return None
    if coef.shape[0] == 1:
        candidates = ("sigmoid",) if classes.size == 2 else ()
    elif coef.shape[0] != classes.size:
        candidates = ()
    else:  # what the estimator documents first; the other where scikit-learn differs
        sgd = type(estimator).__name__ == "SGDClassifier"
        candidates = ("ovr", "softmax") if sgd else ("softmax", "ovr")
    # probe rows whose decision scores are of order one, where the links differ
    rng = np.random.default_rng(0)
    scale = 1.0 / np.maximum(np.abs(coef).sum(axis=0) * coef.shape[1], 1e-300)
    probe = rng.normal(size=(16, coef.shape[1])) * scale
    expected = estimator.predict_proba(probe)
    for link in candidates:
        got = LinearModel(coef, intercept, classes, link).predict_proba(probe)
        if got.shape == expected.shape and np.max(np.abs(got - expected)) <= _EXPORT_TOLERANCE:
            return link
    return None
