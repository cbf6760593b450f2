"""SignalDensityDisplay: per-class densities of every signal, one panel each (Fig. 12)."""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted

from ._base import class_colours, get_axes


class SignalDensityDisplay:
    """Density of each signal per class (zone), one panel per signal, NaN share shown.

    The paper's Fig. 12 style: for every signal (column of a signal table)
    the kernel density estimate of its finite values in each class, with
    the share of NaN readings of each class in the legend (a NaN is a
    reading too: no laser return in open field, for instance). From a
    fitted quantiser the merged level edges are drawn over the densities.

    Build it with :meth:`from_data` (a table and its labels) or
    :meth:`from_estimator` (the same, with a quantiser's levels).

    Parameters
    ----------
    x : dict
        Signal name -> evaluation points, ndarray of shape (n_points,).
    densities : dict
        Signal name -> ndarray of shape (n_classes, n_points); a row of NaN
        for a class without finite values.
    nan_share : ndarray of shape (n_signals, n_classes)
        Share of NaN values of each signal within each class.
    classes : ndarray of shape (n_classes,)
    signals : list of str
    class_names : dict, default=None
        Class -> descriptive name for the legend.
    bin_edges : dict, default=None
        Signal name -> level edges to draw as dotted lines.
    nan_overall : ndarray of shape (n_signals,), default=None
        Share of NaN of each signal over all rows; the mean of ``nan_share``
        over the classes when None.

    Attributes
    ----------
    lines_ : dict
        Signal name -> list of matplotlib Line2D, one per class drawn.
    edge_lines_ : dict
        Signal name -> list of the dotted Line2D at the inner level edges.
    axes_ : ndarray of matplotlib Axes
        One per signal.
    figure_ : matplotlib Figure

    See Also
    --------
    QuantisationDisplay : One signal's KDEs as the quantiser sees them.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> import pandas as pd
    >>> from skautomata.plotting import SignalDensityDisplay
    >>> rng = np.random.default_rng(0)
    >>> X = pd.DataFrame({"a": rng.normal(size=200), "b": rng.normal(size=200)})
    >>> y = np.repeat([1, 2], 100)
    >>> X.loc[:49, "b"] = np.nan
    >>> disp = SignalDensityDisplay.from_data(X, y, class_names={1: "road", 2: "trees"})
    >>> disp.nan_share.tolist()
    [[0.0, 0.0], [0.5, 0.0]]
    >>> [ax.get_title() for ax in disp.axes_]
    ['a', 'b (25 % NaN)']
    """

    def __init__(self, x, densities, nan_share, classes, signals, *, class_names=None,
                 bin_edges=None, nan_overall=None):
        self.x = dict(x)
        self.densities = dict(densities)
        self.nan_share = np.asarray(nan_share, dtype=float)
        self.classes = np.asarray(classes)
        self.signals = [str(s) for s in signals]
        self.class_names = None if class_names is None else dict(class_names)
        self.bin_edges = None if bin_edges is None else dict(bin_edges)
        self.nan_overall = (self.nan_share.mean(axis=1) if nan_overall is None
                            else np.asarray(nan_overall, dtype=float))

    @classmethod
    def from_data(cls, X, y, *, signals=None, class_names=None, n_points=300, axes=None,
                  colors=None, ncols=3):
        """Estimate and plot each signal's density per class from a table.

        Parameters
        ----------
        X : DataFrame or array-like of shape (n_samples, n_signals)
            The signal table, e.g. ``load_orchard_signals(as_frame=True).data``.
        y : array-like of shape (n_samples,)
            Class (zone) of each row.
        signals : list of str or int, default=None
            Columns to draw; all when None.
        class_names : dict or sequence, default=None
            Class -> name for the legend; a sequence is aligned with the
            sorted classes (e.g. ``data.target_names``).
        n_points : int, default=300
            Evaluation points per signal.
        axes : array-like of matplotlib Axes, default=None
            One per signal; a new grid of panels when None.
        colors : list of colours, default=None
            One per class.
        ncols : int, default=3
            Panels per row of a new figure.

        Returns
        -------
        display : SignalDensityDisplay
        """
        display = cls._estimate(X, y, signals, class_names, n_points)
        return display.plot(axes=axes, colors=colors, ncols=ncols)

    @classmethod
    def _estimate(cls, X, y, signals, class_names, n_points):
        table, signals = _table(X, signals)
        y = np.asarray(y)
        if len(y) != len(table):
            raise ValueError(f"y must have {len(table)} rows, got {len(y)}")
        classes = np.unique(y)
        x, densities = {}, {}
        nan_share = np.zeros((len(signals), len(classes)))
        for s, name in enumerate(signals):
            values = table[:, s]
            finite = np.isfinite(values)
            if finite.any():
                lo, hi = values[finite].min(), values[finite].max()
            else:
                lo, hi = 0.0, 1.0
            pad = 0.05 * (hi - lo) if hi > lo else 1.0
            grid = np.linspace(lo - pad, hi + pad, n_points)
            rows = []
            for z, c in enumerate(classes):
                mine = values[y == c]
                nan_share[s, z] = np.isnan(mine).mean() if mine.size else 0.0
                rows.append(_density(mine[np.isfinite(mine)], grid, hi - lo))
            x[name], densities[name] = grid, np.array(rows)
        return cls(x, densities, nan_share, classes, signals,
                   class_names=_names(class_names, classes),
                   nan_overall=np.isnan(table).mean(axis=0) if len(table) else None)

    @classmethod
    def from_estimator(cls, quantiser, X, y, *, class_names=None, n_points=300, axes=None,
                       colors=None, ncols=3):
        """The densities of :meth:`from_data` with a fitted quantiser's merged levels.

        Parameters
        ----------
        quantiser : OptimisedQuantiser
            Fitted on columns of ``X``; one panel per quantised column.
        X : DataFrame or array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,)
        class_names, n_points, axes, colors, ncols
            As in :meth:`from_data`.

        Returns
        -------
        display : SignalDensityDisplay
        """
        check_is_fitted(quantiser)
        names = getattr(quantiser, "feature_names_in_", None)
        if names is not None and hasattr(X, "columns"):
            signals = [str(n) for n in names]
        else:
            signals = list(range(quantiser.n_features_in_))
        display = cls._estimate(X, y, signals, class_names, n_points)
        display.bin_edges = {name: np.asarray(quantiser.bin_edges_[j], dtype=float)
                             for j, name in enumerate(display.signals)}
        return display.plot(axes=axes, colors=colors, ncols=ncols)

    def plot(self, axes=None, *, colors=None, ncols=3):
        """Draw one panel per signal.

        Parameters
        ----------
        axes : array-like of matplotlib Axes, default=None
            One per signal; a new grid of panels when None.
        colors : list of colours, default=None
            One per class; matplotlib's default cycle when None.
        ncols : int, default=3
            Panels per row of a new figure.

        Returns
        -------
        display : SignalDensityDisplay
            ``self``, with the artists stored.
        """
        fig, flat = get_axes(axes, len(self.signals), "SignalDensityDisplay", ncols=ncols,
                             panel_size=(4.6, 3.0))
        colours = class_colours(len(self.classes), colors)
        self.lines_, self.edge_lines_ = {}, {}
        for s, (ax, name) in enumerate(zip(flat, self.signals)):
            self.lines_[name] = []
            for z, c in enumerate(self.classes.tolist()):
                label = f"{c}" if self.class_names is None else f"{c} {self.class_names[c]}"
                if self.nan_share[s].any():
                    label += f" ({100 * self.nan_share[s, z]:.0f} % NaN)"
                curve = self.densities[name][z]
                if np.isnan(curve).all():
                    (line,) = ax.plot([], [], color=colours[z], label=label + ": no values")
                else:
                    (line,) = ax.plot(self.x[name], curve, color=colours[z], label=label)
                self.lines_[name].append(line)
            self.edge_lines_[name] = []
            if self.bin_edges is not None and name in self.bin_edges:
                for edge in self.bin_edges[name][1:-1]:
                    self.edge_lines_[name].append(ax.axvline(edge, color="k", lw=0.7, ls=":"))
            title = name
            if self.nan_share[s].any():
                title = f"{name} ({100 * self.nan_overall[s]:.0f} % NaN)"
            ax.set_title(title)
            ax.set_xlabel(name)
            ax.set_ylabel("density")
            ax.set_xlim(self.x[name][0], self.x[name][-1])
            ax.set_ylim(bottom=0)
            ax.legend(fontsize=7)
        self.axes_ = flat
        self.figure_ = fig
        return self


def _table(X, signals):
    if hasattr(X, "columns"):
        columns = [str(c) for c in X.columns]
        if signals is None:
            signals = columns
        keep = [c if isinstance(c, str) else columns[int(c)] for c in signals]
        return X[keep].to_numpy(dtype=float), keep
    table = np.asarray(X, dtype=float)
    if table.ndim != 2:
        raise ValueError(f"X must be 2-D, got shape {table.shape}")
    index = list(range(table.shape[1])) if signals is None else [int(c) for c in signals]
    return table[:, index], [f"x{c}" for c in index]


def _names(class_names, classes):
    if class_names is None:
        return None
    if isinstance(class_names, dict):
        missing = [c for c in classes.tolist() if c not in class_names]
        if missing:
            raise ValueError(f"class_names has no entry for {missing}")
        return {c: str(class_names[c]) for c in classes.tolist()}
    class_names = list(class_names)
    if len(class_names) != len(classes):
        raise ValueError(f"class_names must have {len(classes)} entries, got {len(class_names)}")
    return {c: str(n) for c, n in zip(classes.tolist(), class_names)}


def _density(values, grid, spread):
    """Gaussian KDE (scipy, Scott's rule); a narrow bump when the values cannot support one."""
    if values.size == 0:
        return np.full(grid.shape, np.nan)
    if values.size > 1 and np.ptp(values) > 0:
        from scipy.stats import gaussian_kde

        try:
            return gaussian_kde(values)(grid)
        except np.linalg.LinAlgError:  # pragma: no cover - a degenerate sample
            pass
    width = 0.01 * spread if spread > 0 else 0.05
    bumps = np.exp(-0.5 * ((grid[:, None] - values[None, :]) / width) ** 2)
    return bumps.mean(axis=1) / (width * np.sqrt(2 * np.pi))
