"""The candidate models a :class:`SequenceModelSelector` chooses among by default."""

from __future__ import annotations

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


def default_candidates(inputs=(), outputs=None, **automaton_params) -> dict:
    """The default candidates: the paper's quantised automata and two over a classifier.

    Parameters
    ----------
    inputs : list of int or str, default=()
        Discrete input columns of X (never quantised).
    outputs : list of int or str, default=None
        The other columns (needed with inputs, to quantise them alone).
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
    return {
        "paper_joint": _quantised("joint", inputs, outputs, automaton_params),
        "paper_independent": _quantised("independent", inputs, outputs, automaton_params),
        "over_gradient_boosting": StochasticAutomatonClassifier(
            output_model=HistGradientBoostingClassifier(), **over),
        "over_logistic": StochasticAutomatonClassifier(output_model=linear, **over),
    }
