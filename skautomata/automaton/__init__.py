"""The stochastic automaton (Sec. 3.1, 3.2, 3.4): identification and the classifier."""

from .classifier import ImpossibleObservationWarning, StochasticAutomatonClassifier

__all__ = ["ImpossibleObservationWarning", "StochasticAutomatonClassifier"]
