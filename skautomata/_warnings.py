"""Warnings attributed to the caller's line: the first frame outside the library.

A warning raised deep inside a fit (a fold, an output model, a wrapper that keeps the
previous fit) names the line of the user's code that called into the library, through
scikit-learn's Pipelines and meta-estimators too, however many frames lie between: no
warning points into the library's own source, and none needs a hand-counted ``stacklevel``.
Work spread over joblib processes (:func:`run_in_processes`) raises its workers' warnings
again in the calling process, so the caller's filters and ``catch_warnings`` see them as in
a run on one core.
"""

from __future__ import annotations

import pickle
import sys
import warnings
from dataclasses import dataclass
from typing import Optional

from joblib import Parallel, delayed, effective_n_jobs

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


def run_in_processes(function, arguments, n_jobs=None) -> list:
    """``[function(*a) for a in arguments]`` on ``n_jobs`` joblib processes, in order.

    A worker process has warnings filters of its own and prints what it raises to its
    own standard error, out of the caller's reach. Here each call records its warnings,
    and the calling process raises them again, in order: the caller's filters,
    ``catch_warnings`` and ``pytest.warns`` see the same warnings at the same lines as
    when the work runs on one core. A warning named at a line of the work (scikit-learn's
    own, say) keeps that line; one that :func:`warn` named at the worker's entry point, the
    first frame outside the library there, is named at the caller's line, as :func:`warn`
    names it here. On one core (``n_jobs`` None or 1) the calls simply run here. A filter
    that turns a warning into an error raises it once every call has finished.

    Examples
    --------
    >>> import warnings
    >>> from skautomata._warnings import run_in_processes
    >>> def half(x):
    ...     if x % 2:
    ...         warnings.warn(f"{x} is odd")
    ...     return x / 2
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     run_in_processes(half, [(1,), (2,)], n_jobs=1)
    [0.5, 1.0]
    >>> str(caught[0].message)
    '1 is odd'
    """
    if effective_n_jobs(n_jobs) <= 1:
        return [function(*a) for a in arguments]
    recorded = Parallel(n_jobs=n_jobs)(delayed(_Recording(function))(*a) for a in arguments)
    for _, caught in recorded:
        for warning in caught:
            warning.raise_here()
    return [result for result, _ in recorded]


@dataclass(frozen=True)
class _Caught:
    """A warning raised in a worker process, as it travels back to the caller."""

    category: type
    message: str
    #: None: named at a frame of the worker's own, not of the work (the caller's line then)
    filename: Optional[str]
    lineno: int
    module: Optional[str]

    def raise_here(self):
        if self.filename is None:
            warn(self.message, self.category)
            return
        module = sys.modules.get(self.module) if self.module else None
        # the registry warnings.warn would use, so that "default" shows it once per line
        registry = None if module is None else vars(module).setdefault("__warningregistry__", {})
        warnings.warn_explicit(self.message, self.category, self.filename, self.lineno,
                               module=self.module, registry=registry)


class _Recording:
    """``function``, returning with its result a :class:`_Caught` for each warning it
    raised: a category that cannot travel back to the caller is sent as UserWarning."""

    def __init__(self, function):
        self.function = function

    def __call__(self, *args):
        # the frames of the worker's own (where the work was called from), at their lines
        worker, frame = set(), sys._getframe(1)
        while frame is not None:
            worker.add((frame.f_code.co_filename, frame.f_lineno))
            frame = frame.f_back
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = self.function(*args)
        modules = {getattr(m, "__file__", None): name
                   for name, m in list(sys.modules.items())} if caught else {}
        sent = []
        for w in caught:
            # named at the worker's frames, or at this file's line that runs the work
            outside_the_work = (w.filename, w.lineno) in worker or w.filename == __file__
            sent.append(_Caught(_portable(w.category), str(w.message),
                                None if outside_the_work else w.filename, w.lineno,
                                modules.get(w.filename)))
        return result, sent


def _portable(category):
    try:
        pickle.dumps(category)
    except Exception:  # a class defined inside a function, say
        return UserWarning
    return category
