"""Pictures of a fitted quantiser: Fig. 10 (CDFs, probability grid), Fig. 11/12 (PDFs, levels).

A thin wrapper over :class:`skautomata.plotting.QuantisationDisplay`.
"""

from __future__ import annotations

from ..plotting import QuantisationDisplay


def plot_quantisation(quantiser, feature=0, *, kind="levels", ax=None):
    """Draw the class-conditional densities of one feature with its quantisation levels.

    Same as ``QuantisationDisplay.from_estimator(quantiser, feature, kind=kind, ax=ax).ax_``;
    use the display to keep the drawn objects.

    Parameters
    ----------
    quantiser : OptimisedQuantiser
        A fitted quantiser.
    feature : int or str, default=0
        Column index, or name when fitted on a DataFrame.
    kind : {"levels", "cdf"}, default="levels"
        ``"levels"``: class PDFs with the final (merged) level edges as
        dotted lines, each level shaded by its dominant class and that class
        written in it, as in Fig. 11-12. ``"cdf"``: class CDFs with the
        probability grid and the initial cut points, as in Fig. 10.
    ax : matplotlib Axes, default=None
        Where to draw; a new figure when None.

    Returns
    -------
    ax : matplotlib Axes

    See Also
    --------
    skautomata.plotting.QuantisationDisplay : The display this draws.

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
    return QuantisationDisplay.from_estimator(quantiser, feature, kind=kind, ax=ax).ax_
