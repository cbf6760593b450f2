"""The stochastic automaton (Sec. 3.1, 3.2, 3.4): identification, emission models, the classifier."""

from ._output_weight import OUTPUT_WEIGHT_GRID
from .classifier import (ImpossibleObservationWarning, StochasticAutomatonClassifier,
                         UnseenSymbolWarning)

__all__ = ["ImpossibleObservationWarning", "OUTPUT_WEIGHT_GRID", "StochasticAutomatonClassifier",
           "UnseenSymbolWarning"]
