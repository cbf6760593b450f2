"""The scikit-learn internals the estimators use, imported in one place.

Parameter validation (``fit_context``, the constraint classes), safe
indexing and the feature-name and width checks are private in scikit-learn;
every estimator of scikit-learn and of its ecosystem uses them. Importing
them here, once, gives a clear error naming the supported versions if a
future release moves them, instead of an ImportError deep inside a
subpackage; the rest of the package takes them under public names
(``fit_context``, ``safe_indexing``, ``check_feature_names_in``).
:func:`validate_data` is scikit-learn's, with a cheaper path for the common
DataFrame of one numeric dtype.

Before scikit-learn 1.8 the scorer that stands for an estimator's own
``score`` (``scoring=None`` in ``cross_validate``, ``cross_val_score`` and
the ``*SearchCV`` classes) requested only what the estimator itself
requests, so a Pipeline ending in a sequence model was scored without the
routed ``sequence_ids``: every test fold one sequence in row order, a
silently different score. On those releases the scorer is given 1.8's
routing (the scored estimator's, a meta-estimator's included) when this
module is imported.

Tested on the declared floor, 1.6 (nox's ``minimum`` session), and on the
newest release, 1.10; the releases between share these internals.
"""

from __future__ import annotations

import re
import sys

import numpy as np
import sklearn
from sklearn.utils.validation import check_array, check_X_y
from sklearn.utils.validation import validate_data as _validate_data

_SUPPORTED = "scikit-learn 1.6 to 1.10"
SKLEARN_VERSION = tuple(int(part) for part in re.match(r"(\d+)\.(\d+)",
                                                        sklearn.__version__).groups())

try:
    from sklearn.base import _fit_context as fit_context
    from sklearn.metrics._scorer import _BaseScorer, _PassthroughScorer
    from sklearn.utils import _safe_indexing as safe_indexing
    from sklearn.utils._param_validation import (HasMethods, Interval, InvalidParameterError,
                                                 StrOptions)
    from sklearn.utils.validation import _check_feature_names_in as check_feature_names_in
    from sklearn.utils.metadata_routing import get_routing_for_object
    from sklearn.utils.validation import _check_n_features
except ImportError as exc:  # pragma: no cover - only on an unsupported scikit-learn
    raise ImportError(f"skautomata supports {_SUPPORTED}; scikit-learn {sklearn.__version__} "
                      f"moved an internal it relies on ({exc})") from exc


def _passthrough_routing(self):
    """What the estimator's ``score`` takes, routed through it if it is a meta-estimator."""
    return get_routing_for_object(self._estimator)


if SKLEARN_VERSION < (1, 8):
    _PassthroughScorer.get_metadata_routing = _passthrough_routing


def validate_data(estimator, X="no_validation", y="no_validation", **check_params):
    """scikit-learn's ``validate_data``, cheaper for a DataFrame of numeric columns.

    Such a frame converts to the array ``check_array`` would make of it, so
    its feature names and width are checked by scikit-learn on the frame
    (``skip_check_array=True``) and the rest on the array: the same result
    and the same errors, without the per-column checks that made a
    DataFrame cost a few tenths of a millisecond more than its array in
    every fit and transform. Any other input goes to scikit-learn as it is.
    """
    dtype = _numeric_frame_dtype(X)
    if dtype is None or set(check_params) & {"skip_check_array", "validate_separately"}:
        return _validate_data(estimator, X, y, **check_params)
    reset = check_params.pop("reset", True)
    # in scikit-learn's order: the names (and whether y is required), the arrays, the width
    _validate_data(estimator, X, y, reset=reset, skip_check_array=True, ensure_2d=False)
    check_params.setdefault("estimator", estimator)
    if y is None or (isinstance(y, str) and y == "no_validation"):
        out = check_array(X.to_numpy(dtype=dtype), input_name="X", **check_params)
    else:
        out = check_X_y(X.to_numpy(dtype=dtype), y, **check_params)
    if check_params.get("ensure_2d", True):
        _check_n_features(estimator, X, reset=reset)
    return out


def _numeric_frame_dtype(X):
    """The dtype of the array of a pandas DataFrame whose columns all have numpy integer or
    float dtypes (their common type, as numpy and pandas both take it), else None
    (booleans, extension and object columns go through scikit-learn's conversion)."""
    frame_type = getattr(sys.modules.get("pandas"), "DataFrame", None)
    if frame_type is None or type(X) is not frame_type or X.shape[1] == 0:
        return None
    dtypes = set(X.dtypes)
    if not all(isinstance(dtype, np.dtype) and dtype.kind in "iuf" for dtype in dtypes):
        return None
    return np.result_type(*dtypes)


def is_scorer(obj) -> bool:
    """Whether ``obj`` is a scorer made by scikit-learn (``make_scorer``, ``get_scorer``)."""
    return isinstance(obj, _BaseScorer)


__all__ = ["HasMethods", "Interval", "InvalidParameterError", "StrOptions",
           "check_feature_names_in", "fit_context", "is_scorer", "safe_indexing",
           "validate_data"]
