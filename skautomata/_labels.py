"""Class labels in y, shared by the quantiser and the automaton: their check, and the mark
of an unlabelled sample."""

from __future__ import annotations

import numpy as np
from sklearn.utils.multiclass import check_classification_targets


def check_class_labels(y) -> None:
    """scikit-learn's ``check_classification_targets``, without its cost for plain labels.

    A 1-D array of integers, booleans or strings always holds class labels
    (binary or multiclass); only other targets (floats, which may be
    continuous, objects, several columns) go through scikit-learn's check,
    which costs a fifth of a millisecond at any size.

    Examples
    --------
    >>> check_class_labels([0, 2, 1])
    >>> check_class_labels([0.5, 1.7])
    Traceback (most recent call last):
    ...
    ValueError: Unknown label type: continuous. ...
    """
    labels = np.asarray(y)
    if labels.ndim == 1 and labels.dtype.kind in "iubUS":
        return
    check_classification_targets(y)


def unlabelled_labels(y, marker) -> np.ndarray:
    """Which entries of ``y`` equal ``marker``, the value that marks an unlabelled sample.

    ``marker=None`` marks none: every value of y is a label (so that -1 stays an
    ordinary class unless a user asks for scikit-learn's semi-supervised
    convention with ``marker=-1``). A marker of another kind than the labels (a
    number among strings) marks none either.

    Examples
    --------
    >>> unlabelled_labels([0, -1, 2], -1).tolist(), unlabelled_labels([0, -1, 2], None).tolist()
    ([False, True, False], [False, False, False])
    >>> unlabelled_labels(["row", "?"], "?").tolist()
    [False, True]
    """
    y = np.asarray(y)
    if marker is None:
        return np.zeros(y.shape, dtype=bool)
    if y.dtype.kind == "O":
        return np.array([type(v) is type(marker) and v == marker or
                         (isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
                          and isinstance(marker, (int, float, np.number)) and v == marker)
                         for v in y.ravel()], dtype=bool).reshape(y.shape)
    numeric_marker = isinstance(marker, (int, float, np.number)) and not isinstance(marker, bool)
    if (y.dtype.kind in "iuf") != numeric_marker:
        return np.zeros(y.shape, dtype=bool)
    return np.asarray(y == marker, dtype=bool)


def check_unlabelled_marker(y, marker) -> None:
    """ValueError unless ``marker`` (the ``unlabelled`` parameter) can mark entries of ``y``.

    A marker that could never equal a label -- a number among string labels, a
    string among numbers, a boolean, NaN, a list -- would mark nothing, and the
    steps it was meant to mark would become a class of their own: refused, the
    parameter named. ``None`` (no marker) is always valid.

    Examples
    --------
    >>> check_unlabelled_marker([0, -1, 2], -1)
    >>> try:
    ...     check_unlabelled_marker([0, -1, 2], "-1")
    ... except ValueError as exc:
    ...     print(str(exc).split(":")[0])
    unlabelled='-1' is a string but y holds numbers
    """
    if marker is None:
        return
    if isinstance(marker, (bool, np.bool_)) or not isinstance(marker, (str, int, float,
                                                                          np.number)):
        raise ValueError(f"unlabelled must be a single label value (a number or a string) "
                         f"or None, got {marker!r}")
    if not isinstance(marker, str) and marker != marker:
        raise ValueError("unlabelled must not be NaN: NaN equals no label; mark unlabelled "
                         "steps with a value such as -1")
    labels = np.asarray(y)
    if labels.dtype.kind == "O":
        kinds = {isinstance(v, str) for v in labels.ravel()}
        numbers = kinds == {False}
    else:
        numbers = labels.dtype.kind in "iuf"
        kinds = {not numbers}
    if kinds == {True} and not isinstance(marker, str):
        raise ValueError(f"unlabelled={marker!r} is a number but y holds strings: it would mark "
                         f"no step (give the marker as a string, e.g. {str(marker)!r})")
    if numbers and isinstance(marker, str):
        raise ValueError(f"unlabelled={marker!r} is a string but y holds numbers: it would mark "
                         f"no step (give the marker as a number, e.g. -1)")

