"""The automaton's evidence behind a fitted model's decisions, whatever wraps the automaton."""

from __future__ import annotations

import dataclasses
import inspect

from ..automaton import Explanation


def _transformed(step, X, sequence_ids):
    """``step.transform(X)``, with the sequence ids where the transformer takes them."""
    if sequence_ids is not None and \
            "sequence_ids" in inspect.signature(step.transform).parameters:
        return step.transform(X, sequence_ids=sequence_ids)
    return step.transform(X)


def explain(model, X, sequence_ids=None, *, times=None, leave_out=True) -> Explanation:
    """The exact evidence per step (and per signal) of a fitted automaton, Pipeline or selector.

    A Pipeline's transformers run first (with the sequence ids where they
    take them, as a window of features does), then the final automaton's
    :meth:`~skautomata.StochasticAutomatonClassifier.explain`; a model with
    a ``best_estimator_`` (:class:`~skautomata.model_selection.SequenceModelSelector`,
    a grid search) is explained through it. The signal names are those the
    transformers give the automaton, else the transformers' output names.

    Parameters
    ----------
    model : StochasticAutomatonClassifier, Pipeline or SequenceModelSelector
        Fitted; its automaton is the Pipeline's last step.
    X : array-like of shape (n_samples, n_features)
        What ``model.predict_proba`` takes.
    sequence_ids : array-like of shape (n_samples,), default=None
    times : array-like of shape (n_samples,), default=None
        Seconds per row, for the readings and the display.
    leave_out : bool, default=True
        Per-signal models: also the belief with each signal left out.

    Returns
    -------
    explanation : Explanation

    Raises
    ------
    TypeError
        When the model (or its last step) has no ``explain``: a frame
        classifier chosen by a selector, say.

    Examples
    --------
    >>> from sklearn.pipeline import make_pipeline
    >>> from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.inference import explain
    >>> X, y = make_quantisation_demo(1500, random_state=0)
    >>> model = make_pipeline(OptimisedQuantiser(),
    ...                       StochasticAutomatonClassifier(output_model="independent"))
    >>> ex = explain(model.fit(X[:1000], y[:1000]), X[1000:])
    >>> ex.term_names
    ['transitions', 'x0', 'x1']
    >>> bool((ex.state == model.predict(X[1000:])).all())
    True
    """
    while hasattr(model, "best_estimator_"):
        model = model.best_estimator_
    names = None
    if hasattr(model, "steps"):
        for _, step in model.steps[:-1]:
            if step is None or step == "passthrough":
                continue
            X = _transformed(step, X, sequence_ids)
        if len(model.steps) > 1 and hasattr(model[:-1], "get_feature_names_out"):
            try:
                names = [str(name) for name in model[:-1].get_feature_names_out()]
            except (AttributeError, ValueError, TypeError):
                names = None
        model = model.steps[-1][1]
    if not callable(getattr(model, "explain", None)):
        raise TypeError(f"{type(model).__name__} has no explain(): only the stochastic "
                        "automaton (alone, last in a Pipeline, or chosen by a selector) "
                        "explains its decisions")
    explanation = model.explain(X, sequence_ids, times=times, leave_out=leave_out)
    columns = getattr(model, "output_columns_", None)
    if names is not None and columns is not None and \
            not hasattr(model, "feature_names_in_") and len(names) == model.n_features_in_:
        signal_names = [names[j] for j in columns]
        renamed = {old: new for old, new in zip(explanation.signal_names, signal_names)}
        explanation = dataclasses.replace(
            explanation, signal_names=signal_names,
            term_names=[renamed.get(t, t) for t in explanation.term_names])
    return explanation
