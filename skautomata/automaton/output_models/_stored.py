"""Validated reading of the arrays of a model file: nothing is trusted, everything checked."""

from __future__ import annotations

import numpy as np

_TOL = 1e-9


class ModelFileError(ValueError):
    """A model file that is malformed, of another version, or inconsistent."""


class StoredArrays:
    """The named arrays of one section of a model file, read with checks.

    Every accessor raises :class:`ModelFileError` naming the file and the
    array on anything unexpected: a missing array, another dtype or shape,
    NaN or infinity, probabilities outside [0, 1] or not summing to one.

    Parameters
    ----------
    arrays : dict of str to ndarray
    source : str
        The file, for messages.
    prefix : str, default=""
        Prefix of this section's array names in the file.

    Examples
    --------
    >>> import numpy as np
    >>> stored = StoredArrays({"p": np.array([0.25, 0.75])}, "model.npz")
    >>> stored.probabilities("p", shape=(2,)).tolist()
    [0.25, 0.75]
    >>> try:
    ...     stored.array("q")
    ... except ModelFileError as exc:
    ...     print(exc)
    model.npz: array 'q' is missing
    """

    def __init__(self, arrays: dict, source: str, prefix: str = ""):
        self._arrays = arrays
        self.source = str(source)
        self.prefix = prefix

    def fail(self, message: str):
        """Raise :class:`ModelFileError` for this file."""
        raise ModelFileError(f"{self.source}: {message}")

    def __contains__(self, name: str) -> bool:
        return self.prefix + name in self._arrays

    def array(self, name: str, shape=None, kind: str = "f", ndim=None) -> np.ndarray:
        """The array ``name``: float64 and finite (``kind="f"``) or integers (``kind="i"``)."""
        key = self.prefix + name
        if key not in self._arrays:
            self.fail(f"array {name!r} is missing")
        a = self._arrays[key]
        if a.dtype.kind not in ("iu" if kind == "i" else "fiu"):
            self.fail(f"array {name!r} has dtype {a.dtype}, expected "
                      f"{'integers' if kind == 'i' else 'numbers'}")
        if shape is not None and a.shape != tuple(shape):
            self.fail(f"array {name!r} has shape {a.shape}, expected {tuple(shape)}")
        if ndim is not None and a.ndim != ndim:
            self.fail(f"array {name!r} has {a.ndim} dimensions, expected {ndim}")
        if kind == "f":
            a = a.astype(np.float64)
            if not np.all(np.isfinite(a)):
                self.fail(f"array {name!r} holds NaN or infinite values")
        else:
            if a.dtype.kind == "u" and a.size and a.max() > np.iinfo(np.int64).max:
                self.fail(f"array {name!r} holds integers beyond the int64 range")
            a = a.astype(np.int64)
        return a

    def probabilities(self, name: str, shape=None, axis=0, ndim=None) -> np.ndarray:
        """A float array of probabilities in [0, 1] summing to one along ``axis``."""
        a = self.array(name, shape, ndim=ndim)
        self.check_probabilities(name, a, axis)
        return a

    def check_probabilities(self, name: str, a: np.ndarray, axis=0) -> None:
        """Fail unless ``a`` lies in [0, 1] and sums to one along ``axis``."""
        if np.any(a < 0) or np.any(a > 1 + _TOL):
            self.fail(f"array {name!r} holds values outside [0, 1]")
        sums = a.sum(axis=axis)
        if np.any(np.abs(sums - 1) > 1e-6):
            self.fail(f"array {name!r} does not sum to one (sums from {np.min(sums):.6g} to "
                      f"{np.max(sums):.6g})")

    def in_range(self, name: str, a: np.ndarray, low, high) -> None:
        """Fail unless every entry of ``a`` lies in [low, high)."""
        if a.size and (a.min() < low or a.max() >= high):
            self.fail(f"array {name!r} holds values outside [{low}, {high})")
