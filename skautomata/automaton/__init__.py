"""The stochastic automaton (Sec. 3.1, 3.2, 3.4): identification, output models, the classifier."""

from .._core import Frame, RecoveryMode
from ._output_weight import OUTPUT_WEIGHT_GRID, TEMPORAL_STRENGTH_GRID
from ._partial_labels import UNLABELLED_WEIGHT_GRID
from ._partitions import fit_partitioned
from ._restore import restore_automaton
from .classifier import (ImpossibleObservationWarning, StochasticAutomatonClassifier,
                         UnseenSymbolWarning)
from .output_models import (EstimatorOutputModel, ExpectedCounter, IndependentOutputModel,
                            JointOutputModel, LabelledSteps, OnlineEncoder, OutputModel)

__all__ = ["EstimatorOutputModel", "ExpectedCounter", "Frame", "ImpossibleObservationWarning",
           "IndependentOutputModel", "JointOutputModel", "LabelledSteps", "OUTPUT_WEIGHT_GRID",
           "OnlineEncoder", "OutputModel", "RecoveryMode", "StochasticAutomatonClassifier",
           "TEMPORAL_STRENGTH_GRID", "UNLABELLED_WEIGHT_GRID", "UnseenSymbolWarning",
           "fit_partitioned", "restore_automaton"]
