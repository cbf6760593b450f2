"""Class labels in y, shared by the quantiser and the automaton: their check, and the mark
of an unlabelled sample."""

from __future__ import annotations

from numbers import Number

import numpy as np
from sklearn.utils.multiclass import check_classification_targets

from ._warnings import warn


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


def check_label_types(y, marker=None, name: str = "y") -> None:
    """ValueError when ``y`` mixes string and number labels, as scikit-learn's ``unique_labels``.

    Checked on ``y`` as given, before any conversion: NumPy turns the list
    ``[0, "a"]`` into the strings ``["0", "a"]`` (so the class ``0`` would
    silently become ``"0"``), and an object array of both cannot be sorted.
    Entries equal to ``marker`` (the ``unlabelled`` parameter) are not labels
    and are left out. An array of one dtype other than object holds one type
    and is accepted at no cost.

    Examples
    --------
    >>> check_label_types(["road", "row"])
    >>> check_label_types(["road", -1, "row"], marker=-1)
    >>> check_label_types([0, "a"])
    Traceback (most recent call last):
    ...
    ValueError: Mix of label input types (string and number) in y: ...
    """
    if getattr(getattr(y, "dtype", None), "kind", "O") != "O":
        return
    try:
        values = np.asarray(y, dtype=object).ravel()
    except ValueError:  # ragged: not labels, which the other checks say
        return
    types = set(map(type, values))  # a pass at C speed; the marker only when both are there
    if not any(issubclass(t, (str, bytes)) for t in types) or all(
            issubclass(t, (str, bytes)) for t in types):
        return
    if marker is not None:
        values = values[~unlabelled_labels(values, marker)]
    is_string = np.fromiter((isinstance(v, (str, bytes)) for v in values), bool, len(values))
    if not is_string.any() or is_string.all():
        return
    string, other = values[np.argmax(is_string)], values[np.argmin(is_string)]
    kind = "number" if isinstance(other, Number) else type(other).__name__
    raise ValueError(f"Mix of label input types (string and {kind}) in {name}: {string!r} and "
                     f"{other!r}; give every label as a string or every label as a number")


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


def check_unlabelled_marker(y, marker, name: str = "y") -> None:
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
        raise ValueError(f"unlabelled={marker!r} is a number but {name} holds strings: it would "
                         f"mark no step (give the marker as a string, e.g. {str(marker)!r})")
    if numbers and isinstance(marker, str):
        raise ValueError(f"unlabelled={marker!r} is a string but {name} holds numbers: it would "
                         f"mark no step (give the marker as a number, e.g. -1)")



def check_marker_not_a_class(classes, marker) -> None:
    """ValueError when ``marker`` (the ``unlabelled`` parameter) is among ``classes``.

    A step equal to the marker is unlabelled, so a class equal to it could never be
    learnt nor predicted: refused, naming both. A marker of another kind than the
    classes is refused as by :func:`check_unlabelled_marker`.

    Examples
    --------
    >>> check_marker_not_a_class([0, 1], -1)
    >>> try:
    ...     check_marker_not_a_class([-1, 0, 1], -1)
    ... except ValueError as exc:
    ...     print(str(exc).split(":")[0])
    unlabelled=-1 is among classes=[-1, 0, 1]
    """
    if marker is None:
        return
    check_unlabelled_marker(classes, marker, "classes")
    classes = np.asarray(classes)
    if unlabelled_labels(classes, marker).any():
        raise ValueError(f"unlabelled={marker!r} is among classes={classes.tolist()!r}: a step "
                         f"equal to it is unlabelled, so that class could never be learnt; "
                         f"choose a marker that is not a class or drop it from classes")


def warn_one_class(classes, subject: str, consequence: str) -> None:
    """Warn when ``classes`` holds a single class: the model knows one class only.

    scikit-learn's classifiers either refuse one class or fit a model that
    predicts it; the automaton and the quantiser fit it, and say so, as it is
    rarely what was meant -- with unlabelled steps, every one of them is given
    that class. ``subject`` says where the class came from (``"y holds"``),
    ``consequence`` what the estimator does with it.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     warn_one_class(np.array(["row"]), "y holds", "one state")
    >>> print(caught[0].message)
    y holds one class only, 'row': one state; label steps of at least two classes
    """
    if len(classes) == 1:
        warn(f"{subject} one class only, {classes[0].item()!r}: {consequence}; label "
             f"steps of at least two classes", UserWarning)
