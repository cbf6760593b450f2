"""EvidenceDisplay: the belief over time above the evidence per signal that moved it."""

from __future__ import annotations

import numpy as np

from ._base import check_matplotlib, class_colours

_CHANGE_STYLE = dict(color="0.2", lw=0.7, ls=":")
_ALARM_STYLE = dict(color="red", lw=0.9)


class EvidenceDisplay:
    """The belief over time, and each term's share of the decision at every step.

    The upper panel stacks the belief P(z_k | past) per state; the lower one
    draws, per term of the explanation (the transitions, then each signal or
    the outputs), its contribution in nats to the margin of the leading state
    over the runner-up, with the margin itself in black: a signal whose
    curve dives below zero argues against the state the observer chose.
    Dotted lines mark the changes of the leading state, red lines the alarms
    (the observer's recoveries unless ``alarms`` are given). Infinite
    contributions (a runner-up the observation rules out) are drawn at
    ``±clip``.

    Build it with :meth:`from_explanation` or :meth:`from_estimator`.

    Parameters
    ----------
    proba : ndarray of shape (n_samples, n_states)
    classes : ndarray of shape (n_states,)
    contributions : ndarray of shape (n_samples, n_terms)
    term_names : list of str
    margin : ndarray of shape (n_samples,)
    time : ndarray of shape (n_samples,), default=None
        x axis; the row index when None.
    changes : array-like of int, default=None
        Rows where the leading state changed.
    alarms : array-like of bool of shape (n_samples,) or of int rows, default=None
    clip : float, default=20.0

    Attributes
    ----------
    stack_ : list of matplotlib PolyCollection
        The stacked belief, one per state.
    lines_ : dict of str to matplotlib Line2D
        The contribution of each term.
    margin_line_ : matplotlib Line2D
    change_lines_ : list of matplotlib LineCollection
        The changes of the leading state, on both panels.
    alarm_lines_ : list of matplotlib LineCollection
        The alarms, on both panels (empty without alarms).
    ax_ : matplotlib Axes
        The belief panel.
    evidence_ax_ : matplotlib Axes
        The evidence panel.
    figure_ : matplotlib Figure

    See Also
    --------
    BeliefDisplay : The belief against the truth, on the map.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.plotting import EvidenceDisplay
    >>> X = np.array([[0, 1], [0, 1], [0, 1], [1, 0], [1, 0], [1, 0]])
    >>> clf = StochasticAutomatonClassifier(output_model="independent", output_weight=1.0)
    >>> clf.fit(X, ["road"] * 3 + ["tree"] * 3)
    StochasticAutomatonClassifier(output_model='independent', output_weight=1.0)
    >>> disp = EvidenceDisplay.from_estimator(clf, X)
    >>> sorted(disp.lines_)
    ['transitions', 'x0', 'x1']
    >>> disp.evidence_ax_.get_ylabel()
    'evidence for the leader (nats)'
    """

    def __init__(self, proba, classes, contributions, term_names, margin, *, time=None,
                 changes=None, alarms=None, clip=20.0):
        proba = np.asarray(proba, dtype=float)
        classes = np.asarray(classes)
        if proba.ndim != 2 or proba.shape[1] != len(classes):
            raise ValueError(f"proba must have shape (n_samples, {len(classes)}), "
                             f"got {proba.shape}")
        n = proba.shape[0]
        contributions = np.asarray(contributions, dtype=float)
        term_names = [str(t) for t in term_names]
        if contributions.shape != (n, len(term_names)):
            raise ValueError(f"contributions must have shape ({n}, {len(term_names)}), one "
                             f"column per term, got {contributions.shape}")
        margin = np.asarray(margin, dtype=float)
        if margin.shape != (n,):
            raise ValueError(f"margin must have shape ({n},), got {margin.shape}")
        if not (np.isfinite(clip) and clip > 0):
            raise ValueError(f"clip must be a positive number, got {clip!r}")
        self.proba, self.classes = proba, classes
        self.contributions, self.term_names, self.margin = contributions, term_names, margin
        self.time = None if time is None else np.asarray(time, dtype=float)
        if self.time is not None and self.time.shape != (n,):
            raise ValueError(f"time must have shape ({n},), got {self.time.shape}")
        self.changes = _rows_of(changes, n, "changes")
        self.alarms = _rows_of(alarms, n, "alarms")
        self.clip = float(clip)

    @classmethod
    def from_explanation(cls, explanation, *, alarms=None, clip=20.0, ax=None, colors=None):
        """Plot an :class:`~skautomata.automaton.Explanation`.

        Parameters
        ----------
        explanation : Explanation
            What ``explain`` returned (rows of one sequence, in time order).
        alarms : array-like of bool or of int rows, default=None
            Rows to mark as alarms (a monitor's, say); the recovery rows of
            the explanation when None.
        clip : float, default=20.0
        ax : pair of matplotlib Axes, default=None
            The belief and the evidence panels; a new figure when None.
        colors : list of colours, default=None
            One per state.

        Returns
        -------
        display : EvidenceDisplay
        """
        if alarms is None:
            alarms = explanation.mode > 0
        display = cls(explanation.proba, explanation.classes, explanation.contributions,
                      explanation.term_names, explanation.margin, time=explanation.times,
                      changes=explanation.changes(), alarms=alarms, clip=clip)
        return display.plot(ax=ax, colors=colors)

    @classmethod
    def from_estimator(cls, estimator, X, *, sequence_ids=None, times=None, alarms=None,
                       clip=20.0, ax=None, colors=None):
        """Explain X with a fitted automaton (a Pipeline ending in one, a selector) and plot it.

        Parameters
        ----------
        estimator : StochasticAutomatonClassifier, Pipeline or SequenceModelSelector
            Fitted; the automaton (or the Pipeline's last step) has ``explain``.
        X : array-like of shape (n_samples, n_features)
        sequence_ids : array-like of shape (n_samples,), default=None
        times : array-like of shape (n_samples,), default=None
            Seconds per row: the x axis.
        alarms, clip, ax, colors
            As in :meth:`from_explanation`.

        Returns
        -------
        display : EvidenceDisplay
        """
        while hasattr(estimator, "best_estimator_"):
            estimator = estimator.best_estimator_
        if getattr(estimator, "steps", None):
            X = estimator[:-1].transform(X) if len(estimator) > 1 else X
            estimator = estimator[-1]
        if not callable(getattr(estimator, "explain", None)):
            raise TypeError(f"{type(estimator).__name__} has no explain(): EvidenceDisplay "
                            "needs the stochastic automaton")
        explanation = estimator.explain(X, sequence_ids, times=times, leave_out=False)
        return cls.from_explanation(explanation, alarms=alarms, clip=clip, ax=ax,
                                    colors=colors)

    def plot(self, ax=None, *, colors=None):
        """Draw the belief and the evidence panels.

        Parameters
        ----------
        ax : pair of matplotlib Axes, default=None
            The belief and the evidence panels; a new figure when None.
        colors : list of colours, default=None
            One per state.

        Returns
        -------
        display : EvidenceDisplay
            ``self``, with the artists stored.
        """
        plt = check_matplotlib("EvidenceDisplay")
        if ax is None:
            _, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(10, 5.5),
                                            gridspec_kw={"height_ratios": [1, 1.3]})
        else:
            axes = np.asarray(ax, dtype=object).ravel()
            if axes.size != 2:
                raise ValueError(f"ax must be two Axes (belief, evidence), got {axes.size}")
            top, bottom = axes
        n = len(self.proba)
        t = np.arange(n, dtype=float) if self.time is None else self.time
        colours = class_colours(len(self.classes), colors)
        self.stack_ = top.stackplot(t, self.proba.T, labels=[str(c) for c in self.classes],
                                    colors=colours, alpha=0.8, step="post")
        top.set_ylim(0, 1)
        top.set_ylabel("P(state | past)")
        clipped = np.clip(np.nan_to_num(self.contributions, nan=0.0, posinf=self.clip,
                                        neginf=-self.clip), -self.clip, self.clip)
        self.lines_ = {}
        for i, name in enumerate(self.term_names):
            style = dict(color="0.55", ls="--") if i == 0 else {}
            self.lines_[name], = bottom.step(t, clipped[:, i], where="post", lw=1.0,
                                             label=name, **style)
        margin = np.clip(np.nan_to_num(self.margin, posinf=self.clip), -self.clip, self.clip)
        self.margin_line_, = bottom.step(t, margin, where="post", color="k", lw=1.4,
                                         label="margin (leader - runner-up)")
        bottom.axhline(0.0, color="0.3", lw=0.6)
        bottom.set_ylabel("evidence for the leader (nats)")
        bottom.set_xlabel("time (s)" if self.time is not None else "sample")
        self.change_lines_, self.alarm_lines_ = [], []
        for panel in (top, bottom):
            low, high = panel.get_ylim()
            if self.changes.size:
                self.change_lines_.append(panel.vlines(t[self.changes], low, high,
                                                       label="leading state changes",
                                                       **_CHANGE_STYLE))
            if self.alarms.size:
                self.alarm_lines_.append(panel.vlines(t[self.alarms], low, high,
                                                      label="alarm", **_ALARM_STYLE))
            panel.set_ylim(low, high)
        top.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
        bottom.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
        self.ax_, self.evidence_ax_, self.figure_ = top, bottom, top.figure
        return self


def _rows_of(rows, n, name):
    """Row indices from None, a bool mask of n rows or integer rows."""
    if rows is None:
        return np.zeros(0, dtype=np.int64)
    rows = np.asarray(rows)
    if rows.dtype == bool:
        if rows.shape != (n,):
            raise ValueError(f"{name} as a mask must have shape ({n},), got {rows.shape}")
        return np.flatnonzero(rows)
    rows = rows.astype(np.int64).ravel()
    if rows.size and (rows.min() < 0 or rows.max() >= n):
        raise ValueError(f"{name} must be rows in [0, {n})")
    return rows
