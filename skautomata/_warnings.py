"""Warnings attributed to the caller's line: the first frame outside the library.

A warning raised deep inside a fit (a fold, an output model, a wrapper that keeps the
previous fit) names the line of the user's code that called into the library, through
scikit-learn's Pipelines and meta-estimators too, however many frames lie between: no
warning points into the library's own source, and none needs a hand-counted ``stacklevel``.
"""

from __future__ import annotations

import sys
import warnings

#: Top-level packages whose frames a warning passes over to reach the caller.
INTERNAL_PACKAGES = ("skautomata", "sklearn", "joblib")


def warn(message, category=UserWarning) -> None:
    """``warnings.warn`` attributed to the first frame outside :data:`INTERNAL_PACKAGES`.

    Examples
    --------
    >>> import warnings
    >>> from skautomata._warnings import warn
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     warn("a note for the caller")
    >>> caught[0].message.args[0]
    'a note for the caller'
    """
    frame, level = sys._getframe(1), 1
    while frame is not None and \
            frame.f_globals.get("__name__", "").partition(".")[0] in INTERNAL_PACKAGES:
        frame, level = frame.f_back, level + 1
    warnings.warn(message, category, stacklevel=level + 1)
