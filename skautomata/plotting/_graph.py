"""AutomatonGraphDisplay: states on a circle, transition probabilities as arrows."""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted

from ._base import class_colours, get_axes


class AutomatonGraphDisplay:
    """The identified automaton as a graph: one panel per input value.

    States sit on a circle; each transition z -> z' with P(z' | z, v) at
    least ``threshold`` is an arrow of line width
    ``min_width + (max_width - min_width) * P``, labelled with the
    probability; the probability of staying is a loop outside the state.
    Forbidden transitions (a ``transition_mask``) have probability 0 and no
    arrow.

    Build it with :meth:`from_estimator`.

    Parameters
    ----------
    transition_matrix : ndarray of shape (n_inputs, n_states, n_states)
        ``transition_matrix[v, z, z']`` = P(z' | z, v).
    classes : ndarray of shape (n_states,)
    input_names : list of str, default=None
        Panel titles, one per input value.

    Attributes
    ----------
    arrows_ : dict
        ``(v, i, j)`` -> the matplotlib patch drawn for the transition from
        ``classes[i]`` to ``classes[j]`` under input ``v`` (a
        ``FancyArrowPatch``, or an ``Arc`` when ``i == j``).
    widths_ : ndarray of shape (n_inputs, n_states, n_states)
        Line width of each drawn transition, 0 where none was drawn.
    labels_ : dict
        ``(v, i, j)`` -> the matplotlib Text with the probability.
    nodes_ : list of list of matplotlib Circle
        Per panel, the states.
    axes_ : ndarray of matplotlib Axes
        One per input value drawn.
    ax_ : matplotlib Axes
        The first panel.
    figure_ : matplotlib Figure

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.plotting import AutomatonGraphDisplay
    >>> X = np.array([[0], [0], [1], [1], [1], [0]])
    >>> y = np.array(["a", "a", "b", "b", "b", "a"])
    >>> model = StochasticAutomatonClassifier().fit(X, y)
    >>> disp = AutomatonGraphDisplay.from_estimator(model)
    >>> sorted(disp.arrows_)
    [(0, 0, 0), (0, 0, 1), (0, 1, 0), (0, 1, 1)]
    >>> bool(np.allclose(disp.widths_[0], 0.5 + 5.5 * model.transition_matrix_[0]))
    True
    """

    def __init__(self, transition_matrix, classes, *, input_names=None):
        T = np.asarray(transition_matrix, dtype=float)
        if T.ndim == 2:
            T = T[None]
        classes = np.asarray(classes)
        if T.ndim != 3 or T.shape[1:] != (len(classes), len(classes)):
            raise ValueError(f"transition_matrix must have shape (n_inputs, {len(classes)}, "
                             f"{len(classes)}), got {np.shape(transition_matrix)}")
        self.transition_matrix = T
        self.classes = classes
        if input_names is None:
            input_names = ["all inputs"] if len(T) == 1 else [f"input {v}" for v in range(len(T))]
        if len(input_names) != len(T):
            raise ValueError(f"input_names must have {len(T)} entries, got {len(input_names)}")
        self.input_names = [str(name) for name in input_names]

    @classmethod
    def from_estimator(cls, estimator, *, inputs=None, threshold=1e-3, min_width=0.5,
                       max_width=6.0, axes=None, colors=None):
        """Draw the transition probabilities of a fitted automaton.

        Parameters
        ----------
        estimator : StochasticAutomatonClassifier or Pipeline ending in one
            Fitted; its ``transition_matrix_`` is drawn.
        inputs : list of int, default=None
            Input values (codes ``0 .. n_inputs_ - 1``) to draw; all when None.
        threshold : float, default=1e-3
            Transitions less probable than this are not drawn.
        min_width, max_width : float, default=0.5, 6.0
            Line widths of a transition of probability 0 and 1 (linear between).
        axes : array-like of matplotlib Axes, default=None
            One per input drawn; a new row of panels when None.
        colors : list of colours, default=None
            One per state.

        Returns
        -------
        display : AutomatonGraphDisplay
        """
        final = estimator[-1] if getattr(estimator, "steps", None) else estimator
        check_is_fitted(final, "transition_matrix_")
        T = final.transition_matrix_
        names = _input_names(final, len(T))
        display = cls(T, final.classes_, input_names=names)
        return display.plot(axes=axes, inputs=inputs, threshold=threshold,
                            min_width=min_width, max_width=max_width, colors=colors)

    def plot(self, axes=None, *, inputs=None, threshold=1e-3, min_width=0.5, max_width=6.0,
             colors=None):
        """Draw one graph per input value.

        Parameters
        ----------
        axes : matplotlib Axes or array-like of Axes, default=None
            One per input drawn; new panels when None.
        inputs : list of int, default=None
            Input values to draw; all when None.
        threshold : float, default=1e-3
            Transitions less probable than this are not drawn.
        min_width, max_width : float, default=0.5, 6.0
            Line widths of a transition of probability 0 and 1 (linear between).
        colors : list of colours, default=None

        Returns
        -------
        display : AutomatonGraphDisplay
            ``self``, with the artists stored.
        """
        from matplotlib.patches import Arc, Circle, FancyArrowPatch

        T = self.transition_matrix
        inputs = list(range(len(T))) if inputs is None else [int(v) for v in inputs]
        fig, flat = get_axes(axes, len(inputs), "AutomatonGraphDisplay", ncols=len(inputs),
                             panel_size=(4.2, 4.2))
        n = len(self.classes)
        colours = class_colours(n, colors)
        angle = np.pi / 2 - 2 * np.pi * np.arange(n) / n       # first state on top, clockwise
        centre = np.column_stack([np.cos(angle), np.sin(angle)])
        r = 0.16 if n <= 6 else 0.9 / n
        self.arrows_, self.labels_, self.nodes_ = {}, {}, []
        self.widths_ = np.zeros_like(T)
        for ax, v in zip(flat, inputs):
            nodes = []
            for i in range(n):
                node = Circle(centre[i], r, facecolor=colours[i], edgecolor="k", alpha=0.85,
                              zorder=3)
                ax.add_patch(node)
                ax.text(*centre[i], str(self.classes[i]), ha="center", va="center",
                        fontsize=9, weight="bold", zorder=4)
                nodes.append(node)
            self.nodes_.append(nodes)
            for i in range(n):
                for j in range(n):
                    p = T[v, i, j]
                    if not p >= threshold:
                        continue
                    width = min_width + (max_width - min_width) * p
                    if i == j:
                        out = centre[i] / np.linalg.norm(centre[i])
                        facing = np.degrees(np.arctan2(out[1], out[0]))
                        # a loop outside the state, open towards it
                        patch = Arc(centre[i] + out * 1.75 * r, 1.3 * r, 1.3 * r,
                                    theta1=facing - 140, theta2=facing + 140, lw=width,
                                    color="0.25", zorder=2)
                        text_at = centre[i] + out * 3.0 * r
                    else:
                        patch = FancyArrowPatch(centre[i], centre[j], patchA=nodes[i],
                                                patchB=nodes[j], arrowstyle="-|>",
                                                mutation_scale=10 + 2 * width,
                                                connectionstyle="arc3,rad=0.18", lw=width,
                                                color="0.25", zorder=2)
                        middle = 0.5 * (centre[i] + centre[j])
                        normal = np.array([centre[j, 1] - centre[i, 1],
                                           centre[i, 0] - centre[j, 0]])
                        text_at = middle + 0.12 * normal
                    ax.add_patch(patch)
                    self.arrows_[(v, i, j)] = patch
                    self.widths_[v, i, j] = width
                    self.labels_[(v, i, j)] = ax.text(
                        *text_at, f"{p:.3g}", ha="center", va="center", fontsize=7,
                        bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8),
                        zorder=5)
            ax.set_xlim(-1.6, 1.6)
            ax.set_ylim(-1.6, 1.6)
            ax.set_aspect("equal")
            ax.axis("off")
            ax.set_title(self.input_names[v], fontsize=10)
        self.axes_ = flat
        self.ax_ = flat[0]
        self.figure_ = fig
        return self


def _input_names(automaton, n_inputs):
    columns = np.asarray(getattr(automaton, "input_columns_", []), dtype=int)
    if columns.size == 0:
        return ["all inputs"] if n_inputs == 1 else None
    names = getattr(automaton, "feature_names_in_", None)
    labels = [str(names[c]) if names is not None else f"x{c}" for c in columns]
    radices = np.asarray(automaton.input_radices_, dtype=int)
    result = []
    for v in range(n_inputs):
        values = np.unravel_index(v, radices)
        result.append(", ".join(f"{lab} = {int(val)}" for lab, val in zip(labels, values)))
    return result
