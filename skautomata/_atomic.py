"""A fit that fails leaves the estimator as it was: fitted into new state, kept on success.

A fit assigns new attributes (arrays, behaviours, counts) and never changes
the previous fit's objects in place, so a shallow copy of the instance
dictionary taken before is the previous model whole, and putting it back
undoes everything the failed fit did.
"""

from __future__ import annotations

import functools
from contextlib import contextmanager


@contextmanager
def restored_on_failure(*estimators):
    """Put each estimator's attributes back as they were if the block raises.

    Examples
    --------
    >>> from skautomata._atomic import restored_on_failure
    >>> class Model:
    ...     pass
    >>> m = Model(); m.coef_ = 1
    >>> try:
    ...     with restored_on_failure(m):
    ...         m.coef_ = 2
    ...         raise ValueError("bad batch")
    ... except ValueError:
    ...     pass
    >>> m.coef_
    1
    """
    saved = [(e, dict(e.__dict__)) for e in estimators]
    try:
        yield
    except BaseException:
        for estimator, attributes in saved:
            estimator.__dict__.clear()
            estimator.__dict__.update(attributes)
        raise


def keeps_previous_fit(method):
    """Decorate a fitting method so that it changes nothing when it raises."""
    @functools.wraps(method)
    def fitting(self, *args, **kwargs):
        with restored_on_failure(self):
            return method(self, *args, **kwargs)
    fitting.keeps_previous_fit = True  # for the test that every fitting method is wrapped
    return fitting
