"""Scorers that score a sequence model per test sequence inside scikit-learn's model selection.

scikit-learn's scorers call ``predict_proba(X)`` without metadata, so a
sequence model scored by ``GridSearchCV(scoring="neg_log_loss")`` or
``cross_validate`` would filter each test fold as one sequence in row order.
A :func:`sequence_scorer` requests ``sequence_ids`` through metadata routing
and hands the test fold's ids to every prediction the wrapped scorer makes.
"""

from __future__ import annotations

import numpy as np
import sklearn
from sklearn.metrics import get_scorer, make_scorer
from sklearn.utils.metadata_routing import MetadataRequest

from .._sequences import predict_with_sequences
from .._sklearn_compat import is_scorer

_PREDICTIONS = ("predict", "predict_proba", "predict_log_proba", "decision_function")


class SequenceIdsMissingError(BaseException):
    """A :class:`SequenceScorer` was called without the test fold's ``sequence_ids``.

    It derives from :class:`BaseException` (as :class:`KeyboardInterrupt` does), not from
    :class:`Exception`, on purpose: ``cross_validate``, ``cross_val_score`` and the
    ``*SearchCV`` classes turn an :class:`Exception` raised while scoring into the score
    ``error_score`` (NaN by default) with a warning, and a search whose every score is NaN
    still names and refits a "best" candidate. A scorer that never received ids is a
    mistake of the set-up, the same on every fold, so it stops the search with a message
    that says what to do. Catch it by name (``except SequenceIdsMissingError``).
    """


class _WithSequenceIds:
    """An estimator whose predictions are made with the given sequence ids."""

    def __init__(self, estimator, sequence_ids):
        self._estimator = estimator
        self._sequence_ids = sequence_ids

    def __getattr__(self, name):
        attribute = getattr(self._estimator, name)
        if name in _PREDICTIONS:
            def predict(X, **kwargs):
                if kwargs:
                    return attribute(X, sequence_ids=self._sequence_ids, **kwargs)
                # a frame classifier (no sequence_ids in its predictions) is called without
                return predict_with_sequences(self._estimator, name, X, self._sequence_ids)
            predict.__name__ = name  # scikit-learn's scorers call the method by this name
            return predict
        return attribute

    def __sklearn_tags__(self):
        return self._estimator.__sklearn_tags__()


class SequenceScorer:
    """A scorer that passes each test fold's ``sequence_ids`` to the model's predictions.

    Made by :func:`sequence_scorer`; see there.

    Parameters
    ----------
    scorer : callable
        A scikit-learn scorer, ``scorer(estimator, X, y)``.
    name : str
        For ``repr``.
    """

    def __init__(self, scorer, name):
        self.scorer = scorer
        self.name = name

    def get_metadata_routing(self):
        """The scorer's metadata request: ``sequence_ids`` for ``score``."""
        request = MetadataRequest(owner=type(self).__name__)
        request.score.add_request(param="sequence_ids", alias=True)
        return request

    def __call__(self, estimator, X, y, sequence_ids=None):
        if sequence_ids is None:
            if sklearn.get_config()["enable_metadata_routing"]:
                first = ("metadata routing is on but no sequence_ids were passed: pass them "
                         "as")
            else:
                first = ("metadata routing is off: call it inside "
                         "sklearn.config_context(enable_metadata_routing=True) (or "
                         "sklearn.set_config(enable_metadata_routing=True)) and pass the ids as")
            raise SequenceIdsMissingError(
                f"{self!r} got no sequence_ids; {first} params={{'sequence_ids': ids}} "
                "(cross_validate, cross_val_score) or fit(X, y, sequence_ids=ids) "
                "(GridSearchCV, RandomizedSearchCV). It refuses to score a test fold as one "
                "sequence in row order, and stops the search rather than give NaN scores")
        ids = np.asarray(sequence_ids)
        if len(ids) != len(y):
            raise ValueError(f"sequence_ids has {len(ids)} entries for {len(y)} test rows")
        return self.scorer(_WithSequenceIds(estimator, ids), X, y)

    def __repr__(self):
        return f"sequence_scorer({self.name})"


def sequence_scorer(metric="neg_log_loss", *, response_method="predict",
                    greater_is_better=True, **kwargs) -> SequenceScorer:
    """A scorer for sequence models that scores every test fold per sequence.

    Use it as ``scoring=`` of ``cross_validate``, ``cross_val_score``,
    ``GridSearchCV`` or ``RandomizedSearchCV`` with metadata routing on
    (``sklearn.set_config(enable_metadata_routing=True)``) and the sequence
    ids passed as metadata: the scorer requests ``sequence_ids``, receives the
    test fold's rows of it and passes them to ``predict_proba`` / ``predict``
    (through a Pipeline too), where they take it
    (:class:`~skautomata.StochasticAutomatonClassifier` requests it by
    default). A frame classifier, whose predictions take no
    ``sequence_ids``, is scored without them, so one scorer compares both
    kinds of model in one search.

    A scorer called without ids (metadata routing off, or no
    ``sequence_ids`` passed) raises :class:`SequenceIdsMissingError` instead
    of scoring a fold as one sequence. That error is not turned into
    ``error_score`` (NaN) by ``cross_validate``, ``cross_val_score`` or
    ``GridSearchCV``: it stops them, so a search without ids can never
    report and refit a "best" candidate chosen from NaN scores.

    scikit-learn's own scorers (a name, ``get_scorer``, ``make_scorer``)
    call the prediction with X alone on every supported release, 1.6 to
    1.10 as measured, routing on or off: routed ``sequence_ids`` never
    reach ``predict_proba`` through them, so such a scorer scores each test
    fold as one sequence in row order whatever the estimator requests. The
    estimator's own ``score`` (``scoring=None``) gets the ids (on 1.6 and
    1.7 too, through a Pipeline, once skautomata is imported).

    Parameters
    ----------
    metric : str or callable, default="neg_log_loss"
        A scikit-learn scorer name (``"neg_log_loss"``, ``"accuracy"``,
        ``"balanced_accuracy"``, ``"f1_macro"``, ...), a scorer made by
        ``make_scorer``, or a metric function ``metric(y_true, y_pred)``.
    response_method : str, default="predict"
        Metric function only: which prediction it takes (e.g.
        ``"predict_proba"``).
    greater_is_better : bool, default=True
        Metric function only: whether a higher value is better.
    **kwargs
        Metric function only: further arguments of the metric.

    Returns
    -------
    scorer : SequenceScorer

    Raises
    ------
    SequenceIdsMissingError
        When the scorer is called without ``sequence_ids``.

    Examples
    --------
    >>> import numpy as np
    >>> import sklearn
    >>> from sklearn.model_selection import GroupKFold, cross_validate
    >>> from sklearn.pipeline import make_pipeline
    >>> from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.metrics import sequence_scorer
    >>> X, y = make_quantisation_demo(600, random_state=0)
    >>> ids = np.tile(np.arange(6), 100)                 # six interleaved sequences
    >>> model = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier())
    >>> with sklearn.config_context(enable_metadata_routing=True):
    ...     result = cross_validate(model, X, y, cv=GroupKFold(3),
    ...                             scoring=sequence_scorer("neg_log_loss"),
    ...                             params={"sequence_ids": ids, "groups": ids})
    >>> result["test_score"].shape
    (3,)
    """
    if isinstance(metric, str):
        return SequenceScorer(get_scorer(metric), repr(metric))
    if is_scorer(metric):
        return SequenceScorer(metric, repr(metric))
    if not callable(metric):
        raise TypeError(f"metric must be a scorer name, a scorer or a metric function, got "
                        f"{metric!r}")
    scorer = make_scorer(metric, response_method=response_method,
                         greater_is_better=greater_is_better, **kwargs)
    return SequenceScorer(scorer, getattr(metric, "__name__", repr(metric)))
