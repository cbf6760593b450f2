"""Picture of the observer at work: state probabilities over time against the truth."""

from __future__ import annotations

import numpy as np


def plot_belief(proba, classes, *, y_true=None, time=None, ax=None):
    """Stacked state probabilities P(z_k | k) over time, with the true state if known.

    Parameters
    ----------
    proba : array-like of shape (n_samples, n_states)
        Output of ``predict_proba`` (or the smoothed version).
    classes : array-like of shape (n_states,)
        State names, in the column order of ``proba`` (``classes_``).
    y_true : array-like of shape (n_samples,), default=None
        True states, drawn as a black step line on the state axis.
    time : array-like of shape (n_samples,), default=None
        x axis; the sample index when None.
    ax : matplotlib Axes, default=None

    Returns
    -------
    ax : matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from skautomata.inference import plot_belief
    >>> ax = plot_belief(np.array([[0.9, 0.1], [0.4, 0.6]]), ["road", "trees"], y_true=["road", "trees"])
    >>> ax.get_ylabel()
    'P(state | past)'
    """
    import matplotlib.pyplot as plt

    proba = np.asarray(proba, dtype=float)
    classes = np.asarray(classes)
    if proba.ndim != 2 or proba.shape[1] != len(classes):
        raise ValueError(f"proba must have shape (n_samples, {len(classes)}), got {proba.shape}")
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 3))
    t = np.arange(len(proba)) if time is None else np.asarray(time)
    ax.stackplot(t, proba.T, labels=[str(c) for c in classes], alpha=0.8, step="post")
    ax.set_ylim(0, 1)
    ax.set_ylabel("P(state | past)")
    ax.set_xlabel("time" if time is not None else "sample")
    if y_true is not None:
        position = {c: i for i, c in enumerate(classes.tolist())}
        level = np.array([position[c] for c in np.asarray(y_true).tolist()], dtype=float)
        # true state as a step line: state i at height (i + 0.5) / n_states
        twin = ax.twinx()
        twin.step(t, level, where="post", color="k", lw=1.0, label="true state")
        twin.set_ylim(-0.5, len(classes) - 0.5)
        twin.set_yticks(range(len(classes)), [str(c) for c in classes])
    ax.legend(loc="upper left", fontsize=8, ncol=len(classes))
    return ax
