"""Plain JSON values from numpy ones: one sanitiser for reports, checkpoints and model files."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

_NON_FINITE = ("null", "keep", "raise")


def to_jsonable(value, *, non_finite="null", default=None):
    """``value`` as plain Python values that :func:`json.dumps` writes.

    Parameters
    ----------
    value : object
        Any nesting of dicts (any mapping), lists, tuples, sets, numpy arrays,
        numpy scalars and plain ``None``, ``bool``, ``int``, ``float``,
        ``str``.
    non_finite : {"null", "keep", "raise"}, default="null"
        What becomes of a NaN or infinite float (numpy or not, alone or in
        an array): ``"null"``: ``None`` (standard JSON, which has no NaN);
        ``"keep"``: the float itself (``json.dumps`` then writes the
        non-standard ``NaN``, ``Infinity``, which Python's ``json`` reads
        back); ``"raise"``: a ``ValueError``.
    default : callable, default=None
        Called on any other object (e.g. ``str`` for paths); its result is
        converted in turn. ``None``: such an object is a ``TypeError``.

    Returns
    -------
    object
        ``None``, ``bool``, ``int``, ``float``, ``str``, ``list`` or ``dict``
        with ``str`` keys, nested. numpy integers become ``int``, numpy
        floats ``float``, numpy bools ``bool``, numpy strings ``str``;
        arrays, tuples and lists become (nested) lists; sets become sorted
        lists (in iteration order when their items do not sort); mapping
        keys become ``str``: ``str(key)``, after a numpy scalar key is made
        a Python one (``np.int64(3)`` gives ``"3"``, ``(1, 2)`` gives
        ``"(1, 2)"``, ``True`` gives ``"True"``).

    Raises
    ------
    TypeError
        An object none of the above and no ``default``; a complex number.
    ValueError
        A non-finite float with ``non_finite="raise"``.

    Examples
    --------
    >>> import json
    >>> import numpy as np
    >>> from skautomata._json import to_jsonable
    >>> to_jsonable({"n": np.int64(3), "p": np.array([0.5, np.nan]), (1, 2): (np.True_, None)})
    {'n': 3, 'p': [0.5, None], '(1, 2)': [True, None]}
    >>> json.dumps(to_jsonable([np.float32(0.25), float("inf")], non_finite="keep"))
    '[0.25, Infinity]'
    >>> to_jsonable({"pairs": frozenset({(2, 3), (1, 2)}), "where": np.dtype("f8")}, default=str)
    {'pairs': [[1, 2], [2, 3]], 'where': 'float64'}
    """
    if non_finite not in _NON_FINITE:
        raise ValueError(f"non_finite must be one of {_NON_FINITE}, got {non_finite!r}")
    return _convert(value, non_finite, default)


def _float(x, non_finite):
    x = float(x)
    if math.isfinite(x) or non_finite == "keep":
        return x
    if non_finite == "raise":
        raise ValueError(f"{x} is not a finite number and JSON has no such value")
    return None


def _convert(value, non_finite, default):
    if isinstance(value, (np.bool_, np.integer, np.str_)):   # np.str_ is a str too
        return value.item()
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _float(value, non_finite)
    if isinstance(value, Mapping):
        return {_key(k): _convert(v, non_finite, default)
                for k, v in value.items()}
    if isinstance(value, np.ndarray) and value.dtype.kind not in "cOV":
        return _convert(value.tolist(), non_finite, default)
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_convert(v, non_finite, default) for v in value]
    if isinstance(value, (set, frozenset)):
        items = [_convert(v, non_finite, default) for v in value]
        try:
            return sorted(items)
        except TypeError:
            return items
    if default is None or isinstance(value, (complex, np.complexfloating)):
        raise TypeError(f"{type(value).__name__} is not JSON-serialisable: {value!r}")
    return _convert(default(value), non_finite, default)


def _key(key):
    """A mapping key as JSON's only key type, a string."""
    if isinstance(key, np.generic):
        key = key.item()
    return key if isinstance(key, str) else str(key)
