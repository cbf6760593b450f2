"""The candidate models a :class:`SequenceModelSelector` chooses among by default."""

from __future__ import annotations

from sklearn.base import clone
from sklearn.compose import ColumnTransformer
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.impute import SimpleImputer
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler

from ..automaton import StochasticAutomatonClassifier
from ..quantisation import OptimisedQuantiser


def _quantised(output_model, inputs, outputs, automaton_params):
    """Quantiser + automaton; input columns pass through unquantised, in front."""
    if not inputs:
        return make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier(
            output_model=output_model, **automaton_params))
    columns = ColumnTransformer([("inputs", "passthrough", inputs),
                                 ("levels", OptimisedQuantiser(), outputs)])
    automaton = StochasticAutomatonClassifier(output_model=output_model,
                                              input_features=list(range(len(inputs))),
                                              **automaton_params)
    return Pipeline([("columns", columns), ("stochasticautomatonclassifier", automaton)])


def default_candidates(inputs=(), outputs=None, *, window_features=None,
                       **automaton_params) -> dict:
    """The default candidates: the paper's quantised automata and two over a classifier.

    Parameters
    ----------
    inputs : list of int or str, default=()
        Discrete input columns of X (never quantised).
    outputs : list of int or str, default=None
        The other columns (needed with inputs, to quantise them alone).
    window_features : WindowFeatures or None, default=None
        Given, one more candidate, ``"over_gradient_boosting_windows"``: the
        automaton over ``HistGradientBoostingClassifier`` fed these window
        features of every column (cloned; the raw columns stay, the inputs
        among them as the automaton's inputs). With temporal strength 0 it is
        that classifier on the window features alone, which its ``"auto"``
        choice reaches.
    **automaton_params
        Parameters of every :class:`~skautomata.StochasticAutomatonClassifier`
        (e.g. ``transition_mask``).

    Returns
    -------
    candidates : dict of str to estimator
        ``"paper_joint"``, ``"paper_independent"`` (optimised quantiser +
        automaton), ``"over_gradient_boosting"`` (the automaton over
        ``HistGradientBoostingClassifier``) and ``"over_logistic"`` (over a
        standardised, NaN-imputed logistic regression, a linear model whose
        posteriors are close to calibrated); every automaton with its
        ``"auto"`` choices.

    Examples
    --------
    >>> from skautomata.model_selection import default_candidates
    >>> sorted(default_candidates())
    ['over_gradient_boosting', 'over_logistic', 'paper_independent', 'paper_joint']
    """
    inputs = list(inputs)
    over = {"input_features": inputs or None, **automaton_params}
    linear = make_pipeline(SimpleImputer(add_indicator=True, keep_empty_features=True),
                           StandardScaler(), LogisticRegression(max_iter=1000))
    candidates = {
        "paper_joint": _quantised("joint", inputs, outputs, automaton_params),
        "paper_independent": _quantised("independent", inputs, outputs, automaton_params),
        "over_gradient_boosting": StochasticAutomatonClassifier(
            output_model=HistGradientBoostingClassifier(), **over),
        "over_logistic": StochasticAutomatonClassifier(output_model=linear, **over),
    }
    if window_features is not None:
        # pandas output keeps the raw columns' names, so named inputs are still found
        features = clone(window_features).set_output(transform="pandas")
        candidates["over_gradient_boosting_windows"] = Pipeline([
            ("windowfeatures", features),
            ("stochasticautomatonclassifier", StochasticAutomatonClassifier(
                output_model=HistGradientBoostingClassifier(), **over))])
    return candidates
