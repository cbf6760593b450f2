"""Picture of the observer at work: state probabilities over time against the truth.

A thin wrapper over :class:`skautomata.plotting.BeliefDisplay`.
"""

from __future__ import annotations

from ..plotting import BeliefDisplay


def plot_belief(proba, classes, *, y_true=None, time=None, ax=None):
    """Stacked state probabilities P(z_k | k) over time, with the true state if known.

    Same as ``BeliefDisplay.from_predictions(proba, classes, y_true=y_true,
    time=time, ax=ax).ax_``; the display also marks recovery rows and draws
    the path on the map.

    Parameters
    ----------
    proba : array-like of shape (n_samples, n_states)
        Output of ``predict_proba`` (or the smoothed version).
    classes : array-like of shape (n_states,)
        State names, in the column order of ``proba`` (``classes_``).
    y_true : array-like of shape (n_samples,), default=None
        True states, drawn as a band in the states' colours above the belief.
    time : array-like of shape (n_samples,), default=None
        x axis; the sample index when None.
    ax : matplotlib Axes, default=None

    Returns
    -------
    ax : matplotlib Axes

    See Also
    --------
    skautomata.plotting.BeliefDisplay : The display this draws.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from skautomata.inference import plot_belief
    >>> ax = plot_belief(np.array([[0.9, 0.1], [0.4, 0.6]]), ["road", "trees"],
    ...                  y_true=["road", "trees"])
    >>> ax.get_ylabel()
    'P(state | past)'
    """
    return BeliefDisplay.from_predictions(proba, classes, y_true=y_true, time=time, ax=ax).ax_
