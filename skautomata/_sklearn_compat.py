"""The scikit-learn internals the estimators use, imported in one place.

Parameter validation (``_fit_context``, the constraint classes), safe
indexing and the feature-name check are private in scikit-learn; every
estimator of scikit-learn and of its ecosystem uses them. Importing them
here, once, gives a clear error naming the supported versions if a future
release moves them, instead of an ImportError deep inside a subpackage.
"""

from __future__ import annotations

import sklearn

_SUPPORTED = "scikit-learn 1.6 to 1.9"

try:
    from sklearn.base import _fit_context
    from sklearn.metrics._scorer import _BaseScorer
    from sklearn.utils import _safe_indexing
    from sklearn.utils._param_validation import (HasMethods, Interval, InvalidParameterError,
                                                 StrOptions)
    from sklearn.utils.validation import _check_feature_names_in
except ImportError as exc:  # pragma: no cover - only on an unsupported scikit-learn
    raise ImportError(f"skautomata supports {_SUPPORTED}; scikit-learn {sklearn.__version__} "
                      f"moved an internal it relies on ({exc})") from exc


def is_scorer(obj) -> bool:
    """Whether ``obj`` is a scorer made by scikit-learn (``make_scorer``, ``get_scorer``)."""
    return isinstance(obj, _BaseScorer)


__all__ = ["HasMethods", "Interval", "InvalidParameterError", "StrOptions",
           "_check_feature_names_in", "_fit_context", "_safe_indexing", "is_scorer"]
