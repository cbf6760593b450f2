"""QuantisationDisplay: class densities of one signal with its levels (Fig. 10-12)."""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted

from ._base import class_colours, get_ax

_STYLES = ["-", "--", "-.", ":"]


class QuantisationDisplay:
    """Class-conditional PDFs or CDFs of one feature with its quantisation levels.

    ``kind="levels"`` draws the paper's Fig. 11-12: the class PDFs, the final
    (merged) level edges as dotted lines, each level shaded in the colour of
    its dominant class, with that class written in it. ``kind="cdf"`` draws
    Fig. 10: the class CDFs, the probability grid, the initial cut points and
    each initial level shaded by its dominant class.

    Build it with :meth:`from_estimator`; the constructor takes values
    already computed, and :meth:`plot` draws them.

    Parameters
    ----------
    x : ndarray of shape (n_points,)
        Where the curves are evaluated.
    pdf, cdf : ndarray of shape (n_classes, n_points)
        Class-conditional density and distribution; a row of NaN for a class
        without finite values in this feature.
    classes : ndarray of shape (n_classes,)
        Class of each row.
    bin_edges : ndarray
        Edges of the merged levels, ``[-inf, ..., inf]``.
    level_classes : ndarray of shape (n_levels,)
        Dominant class of each merged level (the NaN level not included).
    initial_bin_edges : ndarray
        Edges of the initial levels, before merging.
    initial_level_classes : ndarray of shape (n_initial_levels,)
        Dominant class of each initial level.
    probabilities : ndarray
        The probability grid whose CDF crossings gave the initial edges.
    feature_name : str
        x-axis label.

    Attributes
    ----------
    lines_ : list of matplotlib Line2D
        One curve per class drawn (classes without density are skipped).
    edge_lines_ : list of matplotlib Line2D
        The dotted vertical lines at the inner level edges.
    spans_ : list of matplotlib patches
        The shaded levels, left to right.
    texts_ : list of matplotlib Text
        ``kind="levels"``: the dominant class written in each level.
    ax_ : matplotlib Axes
    figure_ : matplotlib Figure
    kind : str
        What the last :meth:`plot` drew.

    See Also
    --------
    skautomata.quantisation.plot_quantisation : The same picture in one call.
    SignalDensityDisplay : All signals at once from a table of raw values.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from skautomata import OptimisedQuantiser
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.plotting import QuantisationDisplay
    >>> X, y = make_quantisation_demo(600, random_state=0)
    >>> q = OptimisedQuantiser().fit(X, y)
    >>> disp = QuantisationDisplay.from_estimator(q, 0, kind="levels")
    >>> len(disp.spans_) == int(q.n_levels_[0])
    True
    >>> disp = disp.plot(kind="cdf")          # Fig. 10 on a new figure
    >>> len(disp.edge_lines_) == len(q.initial_bin_edges_[0]) - 2
    True
    """

    def __init__(self, x, pdf, cdf, classes, bin_edges, level_classes, initial_bin_edges,
                 initial_level_classes, probabilities, feature_name="feature"):
        self.x = np.asarray(x, dtype=float)
        self.pdf = np.asarray(pdf, dtype=float)
        self.cdf = np.asarray(cdf, dtype=float)
        self.classes = np.asarray(classes)
        self.bin_edges = np.asarray(bin_edges, dtype=float)
        self.level_classes = np.asarray(level_classes)
        self.initial_bin_edges = np.asarray(initial_bin_edges, dtype=float)
        self.initial_level_classes = np.asarray(initial_level_classes)
        self.probabilities = np.asarray(probabilities, dtype=float)
        self.feature_name = feature_name

    @classmethod
    def from_estimator(cls, quantiser, feature=0, *, kind="levels", shade=True, n_points=800,
                       ax=None):
        """Evaluate a fitted quantiser's class KDEs for one feature and plot them.

        Parameters
        ----------
        quantiser : OptimisedQuantiser
            Fitted.
        feature : int or str, default=0
            Column index, or name when fitted on a DataFrame.
        kind : {"levels", "cdf"}, default="levels"
            Merged levels over the PDFs (Fig. 11-12), or initial levels over
            the CDFs with the probability grid (Fig. 10).
        shade : bool, default=True
            Shade each level in the colour of its dominant class.
        n_points : int, default=800
            Evaluation points between the smallest and largest KDE grid value.
        ax : matplotlib Axes, default=None
            Where to draw; a new figure when None.

        Returns
        -------
        display : QuantisationDisplay
        """
        check_is_fitted(quantiser)
        _check_kind(kind)
        j = quantiser._feature_index(feature)
        densities = quantiser.densities_[j]
        grids = [d.grid for d in densities if d is not None]
        if grids:
            x = np.linspace(min(g[0] for g in grids), max(g[-1] for g in grids), n_points)
        else:
            x = np.linspace(-1.0, 1.0, 2)
        missing = np.full_like(x, np.nan)
        pdf = np.array([missing if d is None else d.pdf_at(x) for d in densities])
        cdf = np.array([missing if d is None else d.cdf_at(x) for d in densities])
        classes = quantiser.classes_
        n_levels = int(quantiser.n_levels_[j])
        initial = np.asarray(quantiser.initial_level_posteriors_[j])
        names = getattr(quantiser, "feature_names_in_", None)
        display = cls(
            x=x, pdf=pdf, cdf=cdf, classes=classes, bin_edges=quantiser.bin_edges_[j],
            level_classes=np.asarray(quantiser.level_classes_[j])[:n_levels],
            initial_bin_edges=quantiser.initial_bin_edges_[j],
            initial_level_classes=classes[np.argmax(initial, axis=1)],
            probabilities=quantiser._probability_grid(),
            feature_name=str(names[j]) if names is not None else f"feature {j}")
        return display.plot(ax=ax, kind=kind, shade=shade)

    def plot(self, ax=None, *, kind="levels", shade=True, colors=None):
        """Draw the curves and levels.

        Parameters
        ----------
        ax : matplotlib Axes, default=None
            Where to draw; a new figure when None.
        kind : {"levels", "cdf"}, default="levels"
        shade : bool, default=True
            Shade each level in the colour of its dominant class.
        colors : list of colours, default=None
            One per class; matplotlib's default cycle when None.

        Returns
        -------
        display : QuantisationDisplay
            ``self``, with the artists stored.
        """
        _check_kind(kind)
        ax = get_ax(ax, "QuantisationDisplay", (7, 3.5))
        colours = class_colours(len(self.classes), colors)
        colour_of = {c: colours[z] for z, c in enumerate(self.classes.tolist())}
        curves = self.cdf if kind == "cdf" else self.pdf
        self.lines_ = []
        for z, (label, curve) in enumerate(zip(self.classes, curves)):
            if np.isnan(curve).all():
                continue
            (line,) = ax.plot(self.x, curve, _STYLES[z % len(_STYLES)], color=colours[z],
                              label=f"{label}")
            self.lines_.append(line)
        if kind == "cdf":
            for p in self.probabilities:
                ax.axhline(p, color="0.8", lw=0.6, zorder=0)
            edges, dominant = self.initial_bin_edges, self.initial_level_classes
            edge_style = dict(color="0.4", lw=0.6, ls=":")
            ax.set_ylabel("class-conditional CDF")
            ax.set_title(f"{len(edges) - 1} initial levels")
        else:
            edges, dominant = self.bin_edges, self.level_classes
            edge_style = dict(color="k", lw=0.8, ls=":")
            ax.set_ylabel("class-conditional PDF")
            ax.set_title(f"{len(edges) - 1} merged levels (dominant class written in each)")
        self.edge_lines_ = [ax.axvline(edge, **edge_style) for edge in edges[1:-1]]
        inner = np.clip(edges, self.x[0], self.x[-1])
        self.spans_ = []
        if shade:
            for lev, cls_ in enumerate(dominant.tolist()):
                self.spans_.append(ax.axvspan(inner[lev], inner[lev + 1], color=colour_of[cls_],
                                              alpha=0.12, lw=0, zorder=0))
        self.texts_ = []
        if kind == "levels":
            top = ax.get_ylim()[1]
            for lev, cls_ in enumerate(dominant.tolist()):
                centre = 0.5 * (inner[lev] + inner[lev + 1])
                self.texts_.append(ax.text(centre, 0.95 * top, str(cls_), ha="center",
                                           va="top", fontsize=8))
        ax.set_xlim(self.x[0], self.x[-1])
        ax.set_xlabel(self.feature_name)
        ax.legend(title="class", fontsize=8)
        self.kind = kind
        self.ax_ = ax
        self.figure_ = ax.figure
        return self


def _check_kind(kind):
    if kind not in ("levels", "cdf"):
        raise ValueError(f"kind must be 'levels' or 'cdf', got {kind!r}")
