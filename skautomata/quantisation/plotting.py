"""Pictures of a fitted quantiser: the paper's Fig. 10 (CDFs and the probability grid) and Fig. 11/12 (PDFs and levels)."""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 3.5))
    return ax


def _plot_range(quantiser, j):
    grids = [d.grid for d in quantiser.densities_[j] if d is not None]
    if not grids:
        return np.linspace(-1.0, 1.0, 2)
    lo = min(g[0] for g in grids)
    hi = max(g[-1] for g in grids)
    return np.linspace(lo, hi, 800)


def plot_quantisation(quantiser, feature=0, *, kind="levels", ax=None):
    """Draw the class-conditional densities of one feature with its quantisation levels.

    Parameters
    ----------
    quantiser : OptimisedQuantiser
        A fitted quantiser.
    feature : int or str, default=0
        Column index, or name when fitted on a DataFrame.
    kind : {"levels", "cdf"}, default="levels"
        ``"levels"``: class PDFs with the final (merged) level edges as
        dotted lines and the dominant class of each level written in it, as
        in Fig. 11-12. ``"cdf"``: class CDFs with the probability grid and
        the initial cut points, as in Fig. 10.
    ax : matplotlib Axes, default=None
        Where to draw; a new figure when None.

    Returns
    -------
    ax : matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from skautomata import OptimisedQuantiser
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.quantisation import plot_quantisation
    >>> X, y = make_quantisation_demo(600, random_state=0)
    >>> ax = plot_quantisation(OptimisedQuantiser().fit(X, y), 0)
    >>> ax.get_xlabel()
    'feature 0'
    """
    check_is_fitted(quantiser)
    if kind not in ("levels", "cdf"):
        raise ValueError(f"kind must be 'levels' or 'cdf', got {kind!r}")
    j = quantiser._feature_index(feature)
    ax = _axes(ax)
    x = _plot_range(quantiser, j)
    styles = ["-", "--", "-.", ":"]
    for z, (label, density) in enumerate(zip(quantiser.classes_, quantiser.densities_[j])):
        if density is None:
            continue
        curve = density.cdf_at(x) if kind == "cdf" else density.pdf_at(x)
        ax.plot(x, curve, styles[z % len(styles)], label=f"{label}")
    if kind == "cdf":
        probabilities = quantiser._probability_grid()
        for p in probabilities:
            ax.axhline(p, color="0.8", lw=0.6, zorder=0)
        for edge in quantiser.initial_bin_edges_[j][1:-1]:
            ax.axvline(edge, color="0.4", lw=0.6, ls=":")
        ax.set_ylabel("class-conditional CDF")
        ax.set_title(f"{len(quantiser.initial_bin_edges_[j]) - 1} initial levels")
    else:
        edges = quantiser.bin_edges_[j]
        for edge in edges[1:-1]:
            ax.axvline(edge, color="k", lw=0.8, ls=":")
        top = ax.get_ylim()[1]
        inner = np.clip(edges, x[0], x[-1])
        for lev in range(quantiser.n_levels_[j]):
            centre = 0.5 * (inner[lev] + inner[lev + 1])
            ax.text(centre, 0.95 * top, str(quantiser.level_classes_[j][lev]),
                    ha="center", va="top", fontsize=8)
        ax.set_ylabel("class-conditional PDF")
        ax.set_title(f"{quantiser.n_levels_[j]} merged levels (dominant class written in each)")
    names = getattr(quantiser, "feature_names_in_", None)
    ax.set_xlabel(str(names[j]) if names is not None else f"feature {j}")
    ax.legend(title="class", fontsize=8)
    return ax
