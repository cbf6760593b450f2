"""The input checks of the diagnosis tools, in one place.

Every public function and monitor of :mod:`skautomata.diagnosis` checks its
inputs here before using them, and a refused input is a ``ValueError`` or a
``TypeError`` whose message names the argument and says what was expected and
what was given. The rules:

* **lengths**: an array "of shape (n_samples,)" has one entry per row of the
  argument it goes with (``X``, ``proba`` or ``y_true``, named in the message);
* **sequence ids**: 1-D, one per row, none missing
  (:func:`skautomata._sequences.sequence_layout` checks the values);
* **beliefs** (``proba``): a finite 2-D array, non-negative, each row summing
  to 1 within ``sqrt(eps)`` of its float type (1.5e-8 for float64, 3.5e-4 for
  float32, as :func:`sklearn.metrics.log_loss` does), one column per class;
* **labels**: every label is one of the classes;
* **counts, windows, onsets, persistences**: integers (``int`` or a NumPy
  integer). A float is refused, even an integral one such as ``5.0``, and so
  is a bool, as scikit-learn's parameter validation does; so ``inf`` and NaN
  are refused too;
* **real parameters** (thresholds, periods): finite numbers (not bool) in
  their range;
* a fitted monitor sees as many columns as it was fitted on.

Scalars go through :func:`sklearn.utils.check_scalar` and arrays through
:func:`sklearn.utils.check_array` where their messages name the argument.
:func:`sklearn.utils.check_consistent_length` is not used: its message
does not say which argument is too short.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.utils import check_array, check_scalar

from skautomata._sequences import sequence_layout


def n_samples(X, name="X"):
    """Number of rows of an array-like or DataFrame.

    Examples
    --------
    >>> n_samples([[1, 2], [3, 4], [5, 6]])
    3
    """
    shape = getattr(X, "shape", None)
    if shape is not None and len(shape) > 0:
        return int(shape[0])
    if shape is not None or not hasattr(X, "__len__") or isinstance(X, (str, bytes)):
        raise TypeError(f"{name} must be an array-like or DataFrame of shape (n_samples, ...), "
                        f"got {type(X).__name__}")
    return len(X)


def check_1d(name, values, n=None, against=None, *, dtype=None, min_samples=0):
    """``values`` as a 1-D ndarray, with ``n`` entries (one per row of ``against``) if given.

    Examples
    --------
    >>> check_1d("y_true", [1, 2, 3], 3, "proba").tolist()
    [1, 2, 3]
    >>> check_1d("y_true", [[1, 2]])
    Traceback (most recent call last):
    ...
    ValueError: y_true must be 1-D, got shape (1, 2)
    """
    array = np.asarray(values, dtype=dtype)
    if array.ndim != 1:
        expected = "" if n is None else f" of shape ({n},)"
        raise ValueError(f"{name} must be 1-D{expected}, got shape {array.shape}")
    if n is not None and array.shape[0] != n:
        raise ValueError(f"{name} must have one entry per row of {against}: expected shape "
                         f"({n},), got shape {array.shape}")
    if array.shape[0] < min_samples:
        raise ValueError(f"{name} must have at least {min_samples} row(s), got "
                         f"{array.shape[0]}")
    return array


def check_sequence_ids(sequence_ids, n, against="X"):
    """``None``, or the ids as a 1-D ndarray with one valid id per row of ``against``.

    Examples
    --------
    >>> check_sequence_ids([0, 0, 1], 3).tolist()
    [0, 0, 1]
    >>> check_sequence_ids([0, 0], 3, against="y")
    Traceback (most recent call last):
    ...
    ValueError: sequence_ids must have one entry per row of y: expected shape (3,), got shape (2,)
    """
    if sequence_ids is None:
        return None
    ids = check_1d("sequence_ids", sequence_ids, n, against)
    sequence_layout(ids, n)   # missing or infinite ids, mixed types
    return ids


def check_flag(name, flag, n=None, against=None):
    """A bool array from booleans or 0/1 values (anything else is refused).

    Examples
    --------
    >>> check_flag("flag", [0, 1, True]).tolist()
    [False, True, True]
    """
    array = check_1d(name, flag, n, against)
    if array.dtype != bool:
        try:
            numeric = array.astype(float)
        except (TypeError, ValueError):
            numeric = None
        if numeric is None or not np.all((numeric == 0) | (numeric == 1)):
            raise ValueError(f"{name} must hold booleans (or 0 and 1), got values such as "
                             f"{array[:5].tolist()}")
    return array.astype(bool)


def belief_tolerance(dtype):
    """How far from 1 a belief row of this float type may sum (``sqrt`` of its epsilon)."""
    return float(np.sqrt(np.finfo(dtype).eps))


def check_proba(proba, *, n_classes=None, classes_name="classes", name="proba", n=None,
                against=None, min_samples=0):
    """A belief matrix: finite, non-negative, rows summing to 1, ``n_classes`` columns.

    Returns the float array (float32 stays float32).

    Examples
    --------
    >>> check_proba([[0.25, 0.75], [1.0, 0.0]], n_classes=2).shape
    (2, 2)
    >>> check_proba([[0.5, 0.6]])
    Traceback (most recent call last):
    ...
    ValueError: each row of proba must sum to 1 (within 1.5e-08); row 0 sums to 1.1
    >>> check_proba([[0.5, 0.5]], n_classes=3)
    Traceback (most recent call last):
    ...
    ValueError: proba must have 3 columns (one per class of classes), got 2 columns
    """
    shape = np.shape(proba)
    if len(shape) != 2 or shape[1] < 1:
        raise ValueError(f"{name} must be 2-D of shape (n_samples, n_classes), got shape "
                         f"{shape}")
    if n_classes is not None and shape[1] != n_classes:
        raise ValueError(f"{name} must have {n_classes} columns (one per class of "
                         f"{classes_name}), got {shape[1]} columns")
    if n is not None and shape[0] != n:
        raise ValueError(f"{name} must have one row per row of {against}: expected {n}, "
                         f"got {shape[0]}")
    if shape[0] < min_samples:
        raise ValueError(f"{name} must have at least {min_samples} rows, got {shape[0]}")
    proba = check_array(proba, dtype=(np.float64, np.float32), ensure_all_finite=True,
                        ensure_min_samples=0, input_name=name)
    negative = np.argwhere(proba < 0)
    if negative.size:
        i, j = negative[0]
        raise ValueError(f"{name} must be non-negative (probabilities); row {i}, column {j} is "
                         f"{float(proba[i, j]):.6g}")
    tolerance = belief_tolerance(proba.dtype)
    sums = proba.sum(axis=1, dtype=np.float64)
    off = np.flatnonzero(np.abs(sums - 1.0) > tolerance)
    if off.size:
        raise ValueError(f"each row of {name} must sum to 1 (within {tolerance:.2g}); row "
                         f"{off[0]} sums to {sums[off[0]]:.6g}")
    return proba


def check_classes(classes, name="classes"):
    """The states of the belief columns: a non-empty 1-D array without repeats.

    Examples
    --------
    >>> check_classes(["road", "road"])
    Traceback (most recent call last):
    ...
    ValueError: classes must not repeat a class, got ['road', 'road']
    """
    classes = check_1d(name, classes, min_samples=1)
    if len(set(classes.tolist())) != classes.size:
        raise ValueError(f"{name} must not repeat a class, got {classes.tolist()}")
    return classes


def check_labels(name, labels, classes, classes_name="classes"):
    """Refuse labels that are not among ``classes``.

    Examples
    --------
    >>> check_labels("y", [1, 7, 2], [1, 2])
    Traceback (most recent call last):
    ...
    ValueError: y has labels not in classes [1, 2]: [7]
    """
    labels, classes = np.asarray(labels), np.asarray(classes)
    known = set(classes.tolist())
    unknown = sorted({v for v in labels.tolist() if v not in known}, key=repr)
    if unknown:
        raise ValueError(f"{name} has labels not in {classes_name} {classes.tolist()}: "
                         f"{unknown[:5]}")


def check_int(name, value, *, min_val=None, max_val=None, allow_none=False):
    """``value`` as an int within ``[min_val, max_val]``; a float or a bool is a TypeError.

    Examples
    --------
    >>> check_int("window", 3, min_val=1)
    3
    >>> check_int("window", 2.0, min_val=1)
    Traceback (most recent call last):
    ...
    TypeError: window must be an instance of int, not float.
    """
    if value is None and allow_none:
        return None
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be an integer, got the bool {value}")
    return int(check_scalar(value, name, target_type=Integral, min_val=min_val,
                            max_val=max_val))


def check_real(name, value, *, min_val=None, max_val=None, include_boundaries="both",
               allow_none=False):
    """``value`` as a finite float within its bounds (``include_boundaries`` as check_scalar).

    Examples
    --------
    >>> check_real("frame_period", 0.5, min_val=0, include_boundaries="neither")
    0.5
    >>> check_real("threshold", float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: threshold must be a finite number, got nan
    """
    if value is None and allow_none:
        return None
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a number, got the bool {value}")
    check_scalar(value, name, target_type=Real)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value}")
    check_scalar(value, name, target_type=Real, min_val=min_val, max_val=max_val,
                 include_boundaries=include_boundaries)
    return float(value)


def check_n_columns(values, expected, owner, name="X"):
    """Refuse ``values`` whose number of columns is not what ``owner`` was fitted on.

    Examples
    --------
    >>> check_n_columns(np.zeros((4, 1)), 2, "StuckSignalMonitor")
    Traceback (most recent call last):
    ...
    ValueError: X has 1 watched column(s) but StuckSignalMonitor was fitted on 2
    """
    got = values.shape[1] if np.ndim(values) == 2 else 1
    if got != expected:
        raise ValueError(f"{name} has {got} watched column(s) but {owner} was fitted on "
                         f"{expected}")
