"""A picture of the belief with the diagnosis flags under it."""

from __future__ import annotations

import numpy as np

from ._validation import check_classes, check_flag, check_proba


def plot_diagnosis(proba, classes, flags, *, y_true=None, time=None, threshold=0.6, ax=None,
                   colors=None):
    """The belief (:class:`~skautomata.plotting.BeliefDisplay`) with flag rows drawn below it.

    Parameters
    ----------
    proba : array-like of shape (n_samples, n_states)
        Beliefs: finite, non-negative, each row summing to 1, one column per
        class.
    classes : array-like of shape (n_states,)
        The states of the columns, without repeats.
    flags : dict of str -> array-like of bool, shape (n_samples,)
        One row of ticks per flag (booleans or 0 and 1, one per row of
        ``proba``), e.g. ``{"unlikely": r.unlikely, "mission alarm":
        m.alarm}``, drawn under the belief from y = -0.2 downwards.
    y_true, time, threshold, ax, colors
        As in :meth:`BeliefDisplay.from_predictions`.

    Returns
    -------
    display : BeliefDisplay
        With ``flag_lines_`` (dict of name -> matplotlib LineCollection or None).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from skautomata.diagnosis import plot_diagnosis
    >>> disp = plot_diagnosis([[0.9, 0.1], [0.2, 0.8]], [0, 1], {"fault": [False, True]})
    >>> sorted(disp.flag_lines_)
    ['fault']
    """
    from ..plotting import BeliefDisplay

    classes = check_classes(classes)
    proba = check_proba(proba, n_classes=classes.size)
    flags = {name: check_flag(f"flags[{name!r}]", flag, len(proba), "proba")
             for name, flag in dict(flags).items()}
    display = BeliefDisplay.from_predictions(proba, classes, y_true=y_true, time=time,
                                             threshold=threshold, ax=ax, colors=colors)
    ax = display.ax_
    n = len(display.proba)
    t = np.arange(n, dtype=float) if time is None else np.asarray(time, dtype=float)
    display.flag_lines_ = {}
    bottom = ax.get_ylim()[0]
    for row, (name, flag) in enumerate(flags.items()):
        y0 = bottom - 0.12 * (row + 1)
        lines = None
        if flag.any():
            lines = ax.vlines(t[flag], y0, y0 + 0.09, color=f"C{(row + 3) % 10}", lw=1.0)
        ax.text(t[0] if n else 0.0, y0 + 0.02, name, fontsize=7, ha="right", va="bottom")
        display.flag_lines_[name] = lines
    ax.set_ylim(bottom - 0.12 * (len(flags) + 0.2), ax.get_ylim()[1])
    return display
