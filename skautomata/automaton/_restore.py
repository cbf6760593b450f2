"""A fitted automaton rebuilt from its parts, without fitting (what a model file holds)."""

from __future__ import annotations

import numpy as np

from .._sklearn_compat import InvalidParameterError
from ._identification import BehaviouralModel
from .classifier import StochasticAutomatonClassifier


def restore_automaton(params: dict, *, classes, input_columns, output_columns, input_radices,
                      transition, initial, output_model, output_weight, temporal_strength=1.0,
                      mask=None) -> StochasticAutomatonClassifier:
    """The fitted automaton of these parts, with these parameters, without fitting.

    Builds ``StochasticAutomatonClassifier(**params)``, checks its
    parameters, and makes it the fitted automaton of the given parts: its
    batch methods and :class:`~skautomata.inference.RecursiveObserver` then
    work as after a fit. The parts are taken as they are (a model file
    checks them before): they must be consistent with one another.

    Parameters
    ----------
    params : dict
        Parameters of :class:`StochasticAutomatonClassifier` (those of the
        fit the parts come from; refitting the result uses them).
    classes : array-like of shape (n_states,)
        The state labels.
    input_columns, output_columns : sequence of int
        The automaton's input and output columns (together, every column once).
    input_radices : sequence of int
        The number of values of each input column.
    transition : ndarray of shape (n_inputs, n_states, n_states)
        The identified transitions T[v, z, z'], each row summing to one.
    initial : ndarray of shape (n_states,)
        The initial distribution.
    output_model : OutputModel
        A fitted output model; it becomes the automaton's (not copied).
    output_weight : float
        The output weight g.
    temporal_strength : float in [0, 1], default=1.0
        The strength s: the automaton steps with s T + (1 - s) P0 within the mask.
    mask : ndarray of bool of shape (n_inputs, n_states, n_states), default=None
        The feasible transitions (all, if None).

    Returns
    -------
    automaton : StochasticAutomatonClassifier
        Fitted.

    Raises
    ------
    ValueError
        A name in ``params`` that is not a parameter, or an invalid value.

    Examples
    --------
    >>> import copy
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.automaton import restore_automaton
    >>> X = np.array([[0], [0], [1], [1], [0], [1]])
    >>> y = np.array([0, 0, 1, 1, 0, 1])
    >>> clf = StochasticAutomatonClassifier().fit(X, y)
    >>> again = restore_automaton(
    ...     {}, classes=clf.classes_, input_columns=clf.input_columns_,
    ...     output_columns=clf.output_columns_, input_radices=clf.input_radices_,
    ...     transition=clf.transition_matrix_, initial=clf.initial_distribution_,
    ...     output_model=copy.deepcopy(clf.behaviour_.output_model),
    ...     output_weight=clf.output_weight_, temporal_strength=clf.temporal_strength_)
    >>> bool(np.allclose(again.predict_proba(X), clf.predict_proba(X)))
    True
    """
    unknown = sorted(set(params) - set(StochasticAutomatonClassifier().get_params(deep=False)))
    if unknown:
        raise ValueError(f"{unknown} are not parameters of StochasticAutomatonClassifier")
    automaton = StochasticAutomatonClassifier(**params)
    try:
        automaton._validate_params()
        automaton._output_spec()  # a string must name an output model
    except (InvalidParameterError, ValueError) as exc:
        raise ValueError(f"invalid parameters of StochasticAutomatonClassifier: {exc}") from exc
    automaton.classes_ = np.asarray(classes)
    automaton.input_columns_ = np.asarray(input_columns, dtype=np.int64)
    automaton.output_columns_ = np.asarray(output_columns, dtype=np.int64)
    automaton.n_features_in_ = len(automaton.input_columns_) + len(automaton.output_columns_)
    automaton.input_radices_ = np.asarray(input_radices, dtype=np.int64)
    automaton.n_inputs_ = int(np.prod(automaton.input_radices_)) \
        if automaton.input_radices_.size else 1
    automaton.behaviour_ = BehaviouralModel(transition, initial, output_model, mask=mask)
    automaton.behaviour_.set_temporal_strength(temporal_strength, output_weight=output_weight)
    automaton.output_weight_ = float(output_weight)
    automaton.temporal_strength_ = float(temporal_strength)
    automaton._publish_model()
    return automaton
