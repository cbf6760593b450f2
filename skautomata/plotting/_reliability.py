"""ReliabilityDisplay: calibration of the top-label confidence, for one or several models."""

from __future__ import annotations

import numpy as np

from ..metrics import pooled_reliability, reliability_bins
from ._base import check_matplotlib


class ReliabilityDisplay:
    """Reliability diagram: accuracy against confidence of the arg-max class.

    Rows are put in ``n_bins`` equal-width bins of their confidence (the
    largest probability; bin ``b`` is ``(edges[b], edges[b + 1]]``, a
    confidence of 0 in the first), and each bin's accuracy (share of rows
    whose arg-max class is the true one) is drawn against its mean
    confidence. A calibrated model lies on the diagonal; below it, it is
    over-confident. The lower panel shows how many rows fall in each bin.
    The legend gives each model's expected calibration error
    (:func:`skautomata.metrics.expected_calibration_error`).

    Build it with :meth:`from_predictions` (one or several models' probabilities)
    or :meth:`from_estimator`.

    Parameters
    ----------
    accuracy, confidence : ndarray of shape (n_models, n_bins)
        Per bin, the accuracy and the mean confidence; NaN in an empty bin.
    counts : ndarray of int, shape (n_models, n_bins)
    bin_edges : ndarray of shape (n_bins + 1,)
    names : list of str
        One per model.
    ece : ndarray of shape (n_models,)
        Expected calibration error of each model.

    Attributes
    ----------
    lines_ : list of matplotlib Line2D
        One curve per model.
    count_lines_ : list of matplotlib StepPatch
        The bin counts per model (empty when no count panel is drawn).
    ax_ : matplotlib Axes
    count_ax_ : matplotlib Axes or None
    figure_ : matplotlib Figure

    See Also
    --------
    sklearn.calibration.CalibrationDisplay : The binary (one class) version.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from skautomata.plotting import ReliabilityDisplay
    >>> proba = np.array([[0.9, 0.1], [0.8, 0.2], [0.3, 0.7], [0.6, 0.4]])
    >>> disp = ReliabilityDisplay.from_predictions([0, 0, 1, 1], proba, [0, 1], n_bins=5,
    ...                                            name="observer")
    >>> disp.counts[0].tolist()
    [0, 0, 1, 2, 1]
    >>> disp.accuracy[0, 2:].tolist()
    [0.0, 1.0, 1.0]
    >>> round(float(disp.ece[0]), 3)
    0.3
    """

    def __init__(self, accuracy, confidence, counts, bin_edges, names, ece):
        self.accuracy = np.atleast_2d(np.asarray(accuracy, dtype=float))
        self.confidence = np.atleast_2d(np.asarray(confidence, dtype=float))
        self.counts = np.atleast_2d(np.asarray(counts, dtype=np.int64))
        self.bin_edges = np.asarray(bin_edges, dtype=float)
        self.names = [str(name) for name in names]
        self.ece = np.atleast_1d(np.asarray(ece, dtype=float))

    @classmethod
    def from_predictions(cls, y_true, proba, labels, *, name=None, n_bins=10, ax=None,
                         count_ax=None):
        """Bin the probabilities of one or several models and plot them.

        Parameters
        ----------
        y_true : array-like of shape (n_samples,)
            True classes.
        proba : array-like of shape (n_samples, n_classes), or dict
            Probabilities, columns in the order of ``labels``; a dict maps
            model names to such arrays (then ``name`` is not used), to
            compare models on the same rows.
        labels : array-like of shape (n_classes,)
            Class of each column (``classes_``).
        name : str, default=None
            Legend name of a single model.
        n_bins : int, default=10
        ax, count_ax : matplotlib Axes, default=None
            Diagram and bin-count panels. New ones when ``ax`` is None; with
            ``ax`` but no ``count_ax`` the counts are not drawn.

        Returns
        -------
        display : ReliabilityDisplay
        """
        if isinstance(proba, dict):
            models = {str(k): np.asarray(v, dtype=float) for k, v in proba.items()}
        else:
            models = {"model" if name is None else str(name): np.asarray(proba, dtype=float)}
        y_true = np.asarray(y_true)
        labels = np.asarray(labels)
        n_bins = int(n_bins)
        if n_bins < 1:
            raise ValueError(f"n_bins must be at least 1, got {n_bins}")
        edges = np.linspace(0.0, 1.0, n_bins + 1)
        shape = (len(models), n_bins)
        accuracy, confidence = np.full(shape, np.nan), np.full(shape, np.nan)
        counts = np.zeros(shape, dtype=np.int64)
        ece = np.zeros(len(models))
        for m, (model, p) in enumerate(models.items()):
            if p.ndim != 2 or p.shape != (len(y_true), len(labels)):
                raise ValueError(f"probabilities of {model!r} must have shape "
                                 f"({len(y_true)}, {len(labels)}), got {p.shape}")
            accuracy[m], confidence[m], counts[m], ece[m] = pooled_reliability(
                reliability_bins(y_true, p, labels, n_bins=n_bins))
        display = cls(accuracy, confidence, counts, edges, list(models), ece)
        return display.plot(ax=ax, count_ax=count_ax)

    @classmethod
    def from_estimator(cls, estimator, X, y, *, sequence_ids=None, name=None, n_bins=10,
                       ax=None, count_ax=None):
        """Plot the reliability of a fitted classifier's ``predict_proba`` on (X, y).

        Parameters
        ----------
        estimator : fitted classifier or Pipeline
            With ``predict_proba`` and ``classes_``.
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,)
        sequence_ids : array-like of shape (n_samples,), default=None
            Passed to ``predict_proba`` when given (sequence models).
        name : str, default=None
            Legend name; the class name of the estimator (its last step) when None.
        n_bins : int, default=10
        ax, count_ax : matplotlib Axes, default=None

        Returns
        -------
        display : ReliabilityDisplay
        """
        final = estimator[-1] if getattr(estimator, "steps", None) else estimator
        kwargs = {} if sequence_ids is None else {"sequence_ids": sequence_ids}
        proba = estimator.predict_proba(X, **kwargs)     # a Pipeline passes it to its last step
        name = type(final).__name__ if name is None else name
        return cls.from_predictions(y, proba, final.classes_, name=name, n_bins=n_bins, ax=ax,
                                    count_ax=count_ax)

    def plot(self, ax=None, *, count_ax=None):
        """Draw the diagram (and the bin counts).

        Parameters
        ----------
        ax : matplotlib Axes, default=None
            The diagram; a new figure with a count panel below when None.
        count_ax : matplotlib Axes, default=None
            Where the bin counts go; not drawn when ``ax`` is given without it.

        Returns
        -------
        display : ReliabilityDisplay
            ``self``, with the artists stored.
        """
        plt = check_matplotlib("ReliabilityDisplay")
        if ax is None:
            _, (ax, count_ax) = plt.subplots(
                2, 1, sharex=True, figsize=(5.5, 6), gridspec_kw={"height_ratios": [3, 1]})
        diagonal = [(line.get_label() == "calibrated") for line in ax.get_lines()]
        if not any(diagonal):
            ax.plot([0, 1], [0, 1], ":", color="0.5", label="calibrated")
        self.lines_, self.count_lines_ = [], []
        for m, name in enumerate(self.names):
            full = self.counts[m] > 0
            (line,) = ax.plot(self.confidence[m, full], self.accuracy[m, full], "o-", ms=4,
                              label=f"{name} (ECE {self.ece[m]:.3f})")
            self.lines_.append(line)
            if count_ax is not None:
                self.count_lines_.append(count_ax.stairs(self.counts[m], self.bin_edges,
                                                         color=line.get_color(), lw=1.2))
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.set_ylabel("accuracy of the arg-max class")
        ax.legend(loc="upper left", fontsize=8)
        if count_ax is not None:
            if self.counts.max() > 0:
                count_ax.set_yscale("log")
            count_ax.set_ylabel("rows per bin")
            count_ax.set_xlabel("confidence (largest probability)")
        else:
            ax.set_xlabel("confidence (largest probability)")
        self.ax_ = ax
        self.count_ax_ = count_ax
        self.figure_ = ax.figure
        return self

