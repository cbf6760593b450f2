"""BeliefDisplay: the observer's belief over time, the truth, doubt and recoveries."""

from __future__ import annotations

import warnings

import numpy as np

from ._base import check_matplotlib, class_colours, runs, time_spans

# vertical layout of the belief axes: the stacked belief fills [0, 1]
_TRUTH_BAND = (1.03, 0.07)
_DOUBT_BAND = (-0.10, 0.07)


class BeliefDisplay:
    """State probabilities over time against the truth, with the tour on the map.

    The stacked belief P(z_k | past) per state fills [0, 1]; above it a band
    in the same colours gives the true state, below it a grey band marks the
    stretches where the confidence (the largest probability) is below
    ``threshold``, and red vertical lines mark the rows where the observer
    recovered from an impossible observation (``filter().recovered``). With
    positions ``xy`` a second panel draws the path coloured by the estimated
    state, over the orchard map when ``world`` is given (the paper's Fig. 2).

    Build it with :meth:`from_estimator` or :meth:`from_predictions`.

    Parameters
    ----------
    proba : ndarray of shape (n_samples, n_states)
        Belief per row, columns in the order of ``classes``.
    classes : ndarray of shape (n_states,)
    y_true : ndarray of shape (n_samples,), default=None
    time : ndarray of shape (n_samples,), default=None
        x axis; the sample index when None.
    recovered : ndarray of bool, shape (n_samples,), default=None
    threshold : float, default=0.6
        Confidence below which a row counts as low-confidence.
    xy : ndarray of shape (n_samples, 2), default=None
        Position of each row, for the map panel.
    world : OrchardWorld, default=None
        Map drawn under the path (see
        :func:`skautomata.datasets.plot_orchard_tour`).

    Attributes
    ----------
    confidence : ndarray of shape (n_samples,)
        Largest probability per row.
    state : ndarray of shape (n_samples,)
        Arg-max class per row.
    low_confidence : ndarray of bool, shape (n_samples,)
        ``confidence < threshold``.
    stack_ : list of matplotlib PolyCollection
        The stacked belief, one per state.
    truth_band_ : list of matplotlib BrokenBarHCollection
        The true-state band, one per state (empty without ``y_true``).
    doubt_band_ : matplotlib BrokenBarHCollection
        The low-confidence stretches.
    recovered_lines_ : matplotlib LineCollection or None
        The recovery rows.
    path_ : list of matplotlib PathCollection
        Map panel: the positions, one collection per estimated state.
    ax_ : matplotlib Axes
        The belief panel.
    map_ax_ : matplotlib Axes or None
    figure_ : matplotlib Figure

    See Also
    --------
    skautomata.inference.plot_belief : The belief panel in one call.
    ReliabilityDisplay : Whether the confidence can be trusted.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from skautomata.plotting import BeliefDisplay
    >>> proba = np.array([[0.9, 0.1], [0.55, 0.45], [0.2, 0.8], [0.1, 0.9]])
    >>> disp = BeliefDisplay.from_predictions(proba, ["road", "trees"],
    ...                                       y_true=["road", "road", "trees", "trees"],
    ...                                       recovered=[False, False, True, False])
    >>> disp.low_confidence.tolist()
    [False, True, False, False]
    >>> disp.ax_.get_ylabel()
    'P(state | past)'
    """

    def __init__(self, proba, classes, *, y_true=None, time=None, recovered=None,
                 threshold=0.6, xy=None, world=None):
        proba = np.asarray(proba, dtype=float)
        classes = np.asarray(classes)
        if proba.ndim != 2 or proba.shape[1] != len(classes):
            raise ValueError(f"proba must have shape (n_samples, {len(classes)}), "
                             f"got {proba.shape}")
        n = proba.shape[0]
        self.proba = proba
        self.classes = classes
        self.y_true = None if y_true is None else _rows(y_true, n, "y_true")
        self.time = None if time is None else _rows(time, n, "time").astype(float)
        self.recovered = None if recovered is None else _rows(recovered, n, "recovered") \
            .astype(bool)
        self.threshold = float(threshold)
        self.xy = None if xy is None else np.asarray(xy, dtype=float)[:, :2]
        if self.xy is not None and len(self.xy) != n:
            raise ValueError(f"xy must have {n} rows, got {len(self.xy)}")
        self.world = world
        self.confidence = proba.max(axis=1) if n else np.zeros(0)
        self.state = classes[np.argmax(proba, axis=1)] if n else classes[:0]
        self.low_confidence = self.confidence < self.threshold

    @classmethod
    def from_predictions(cls, proba, classes, *, y_true=None, time=None, recovered=None,
                         threshold=0.6, xy=None, world=None, ax=None, map_ax=None,
                         colors=None):
        """Plot a belief already computed (``predict_proba`` or ``filter().proba``).

        Parameters
        ----------
        proba : array-like of shape (n_samples, n_states)
        classes : array-like of shape (n_states,)
            State names in the column order of ``proba`` (``classes_``).
        y_true : array-like of shape (n_samples,), default=None
            True states, drawn as a band above the belief.
        time : array-like of shape (n_samples,), default=None
        recovered : array-like of bool, shape (n_samples,), default=None
            Rows where the observer recovered (``filter().recovered``).
        threshold : float, default=0.6
            Rows with confidence below it are marked.
        xy : array-like of shape (n_samples, 2), default=None
            Positions: adds the map panel.
        world : OrchardWorld, default=None
            Map under the path.
        ax, map_ax : matplotlib Axes, default=None
            Belief and map panels; new ones when None (the map panel only
            when ``xy`` is given and either ``ax`` is None or ``map_ax`` is
            given).
        colors : list of colours, default=None
            One per state.

        Returns
        -------
        display : BeliefDisplay
        """
        display = cls(proba, classes, y_true=y_true, time=time, recovered=recovered,
                      threshold=threshold, xy=xy, world=world)
        return display.plot(ax=ax, map_ax=map_ax, colors=colors)

    @classmethod
    def from_estimator(cls, estimator, X, y=None, *, sequence_ids=None, time=None,
                       threshold=0.6, xy=None, world=None, ax=None, map_ax=None,
                       colors=None):
        """Run a fitted automaton (or a Pipeline ending in one) on X and plot its belief.

        The recovery rows come from ``filter()`` when the estimator (or the
        last step of a Pipeline) has it; otherwise ``predict_proba`` is used
        and no recovery is marked.

        Parameters
        ----------
        estimator : StochasticAutomatonClassifier or Pipeline
            Fitted.
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,), default=None
            True states.
        sequence_ids : array-like of shape (n_samples,), default=None
            Passed to the observer.
        time, threshold, xy, world, ax, map_ax, colors
            As in :meth:`from_predictions`.

        Returns
        -------
        display : BeliefDisplay
        """
        steps = getattr(estimator, "steps", None)
        final = estimator[-1] if steps else estimator
        Xt = estimator[:-1].transform(X) if steps else X
        kwargs = {} if sequence_ids is None else {"sequence_ids": sequence_ids}
        if hasattr(final, "filter"):
            result = final.filter(Xt, **kwargs)
            proba, recovered = result.proba, result.recovered
        else:
            proba, recovered = final.predict_proba(Xt, **kwargs), None
        return cls.from_predictions(proba, final.classes_, y_true=y, time=time,
                                    recovered=recovered, threshold=threshold, xy=xy,
                                    world=world, ax=ax, map_ax=map_ax, colors=colors)

    def plot(self, ax=None, *, map_ax=None, colors=None):
        """Draw the belief panel (and the map panel when there are positions).

        Parameters
        ----------
        ax : matplotlib Axes, default=None
            Belief panel; a new figure when None.
        map_ax : matplotlib Axes, default=None
            Map panel. When None, one is made beside a new belief panel if
            ``xy`` is known and ``ax`` is None.
        colors : list of colours, default=None
            One per state; matplotlib's default cycle when None.

        Returns
        -------
        display : BeliefDisplay
            ``self``, with the artists stored.
        """
        plt = check_matplotlib("BeliefDisplay")
        from matplotlib.patches import Patch

        if ax is None:
            if self.xy is not None and map_ax is None:
                fig, (ax, map_ax) = plt.subplots(
                    1, 2, figsize=(14, 4), gridspec_kw={"width_ratios": [2.2, 1]})
            else:
                _, ax = plt.subplots(figsize=(9, 3))
        colours = class_colours(len(self.classes), colors)
        n = len(self.proba)
        t = np.arange(n, dtype=float) if self.time is None else self.time
        self.stack_ = ax.stackplot(t, self.proba.T, labels=[str(c) for c in self.classes],
                                   colors=colours, alpha=0.8, step="post")
        handles = list(self.stack_)
        self.truth_band_ = []
        if self.y_true is not None and n:
            starts, stops, values = runs(self.y_true)
            spans = time_spans(t, starts, stops)
            for z, c in enumerate(self.classes.tolist()):
                mine = [s for s, v in zip(spans, values.tolist()) if v == c]
                self.truth_band_.append(ax.broken_barh(mine, _TRUTH_BAND, color=colours[z]))
            handles.append(Patch(facecolor="white", edgecolor="k", label="true state (top band)"))
        if n:
            starts, stops, values = runs(self.low_confidence)
            spans = [s for s, v in zip(time_spans(t, starts, stops), values) if v]
        else:
            spans = []
        self.doubt_band_ = ax.broken_barh(spans, _DOUBT_BAND, color="0.45",
                                          label=f"confidence < {self.threshold:g} (bottom band)")
        handles.append(self.doubt_band_)
        self.recovered_lines_ = None
        if self.recovered is not None and self.recovered.any():
            self.recovered_lines_ = ax.vlines(t[self.recovered], 0.0, 1.0, color="red", lw=0.8,
                                              label="observer recovered")
            handles.append(self.recovered_lines_)
        ax.set_ylim(_DOUBT_BAND[0] - 0.02, sum(_TRUTH_BAND) + 0.02)
        ax.set_yticks([0.0, 0.25, 0.5, 0.75, 1.0])
        if n:
            last, width = time_spans(t, [n - 1], [n])[0]
            ax.set_xlim(t[0], last + width)
        ax.set_ylabel("P(state | past)")
        ax.set_xlabel("time" if self.time is not None else "sample")
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
        self.ax_ = ax
        self.figure_ = ax.figure
        self.map_ax_ = map_ax
        self.path_ = []
        if map_ax is not None and self.xy is not None:
            self._plot_map(map_ax, colours)
        return self

    def _plot_map(self, map_ax, colours):
        if self.world is not None:
            from ..datasets import plot_orchard_tour

            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # a map without labelled artists
                plot_orchard_tour(world=self.world, ax=map_ax, show_zones=False)
        for z, c in enumerate(self.classes.tolist()):
            mine = self.state == c
            if mine.any():
                self.path_.append(map_ax.scatter(self.xy[mine, 0], self.xy[mine, 1], s=5,
                                                 color=colours[z], label=f"estimated {c}",
                                                 zorder=3))
        map_ax.set_aspect("equal")
        map_ax.set_xlabel("x (m)")
        map_ax.set_ylabel("y (m)")
        map_ax.legend(loc="upper left", fontsize=8, markerscale=3)
        map_ax.set_title("path coloured by the estimated state")


def _rows(values, n, name):
    values = np.asarray(values)
    if values.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {values.shape}")
    return values
