"""Helpers shared by the displays: lazy matplotlib, axes, class colours, runs."""

from __future__ import annotations

import numpy as np


def check_matplotlib(caller: str):
    """Import matplotlib.pyplot, with a clear message naming the caller if it is missing."""
    try:
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - matplotlib is a dependency
        raise ImportError(f"{caller} requires matplotlib: pip install matplotlib") from exc
    return plt


def get_ax(ax, caller: str, figsize):
    """The given axes, or the axes of a new figure."""
    plt = check_matplotlib(caller)
    if ax is None:
        _, ax = plt.subplots(figsize=figsize)
    return ax


def get_axes(axes, n: int, caller: str, *, ncols: int, panel_size):
    """``n`` axes: the given ones (any array-like of Axes) or a new grid of panels.

    Returns the figure, the ``n`` axes as a flat object array, and the whole
    grid (unused panels switched off) when a new figure was made.
    """
    plt = check_matplotlib(caller)
    if axes is None:
        ncols = max(1, min(ncols, n))
        nrows = int(np.ceil(n / ncols))
        fig, grid = plt.subplots(nrows, ncols, squeeze=False,
                                 figsize=(panel_size[0] * ncols, panel_size[1] * nrows))
        flat = grid.ravel()
        for extra in flat[n:]:
            extra.axis("off")
        return fig, np.asarray(flat[:n], dtype=object)
    flat = np.asarray(axes, dtype=object).ravel()
    if flat.size != n:
        raise ValueError(f"{caller} needs {n} axes, got {flat.size}")
    return flat[0].figure, flat


def class_colours(n: int, colors=None):
    """One colour per class: the given list, or matplotlib's default cycle C0, C1, ..."""
    if colors is None:
        return [f"C{i % 10}" for i in range(n)]
    colors = list(colors)
    if len(colors) != n:
        raise ValueError(f"colors must give one colour per class ({n}), got {len(colors)}")
    return colors


def runs(values):
    """Start index, stop index (exclusive) and value of each run of equal values."""
    values = np.asarray(values)
    if values.size == 0:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int), values
    change = np.flatnonzero(values[1:] != values[:-1]) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change, [values.size]])
    return starts, stops, values[starts]


def time_spans(t, starts, stops):
    """(x, width) pairs covering samples ``starts[i]:stops[i]`` on a step-post time axis."""
    t = np.asarray(t, dtype=float)
    step = np.diff(t)
    width = np.median(step) if step.size else 1.0
    if not width > 0:  # mostly equal times: the typical step between distinct times, or 1
        positive = step[step > 0]
        width = np.median(positive) if positive.size else 1.0
    last = t[-1] + width
    right = np.append(t[1:], last)
    return [(t[a], right[b - 1] - t[a]) for a, b in zip(starts, stops)]
