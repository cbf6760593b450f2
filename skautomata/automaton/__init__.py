"""The stochastic automaton (Sec. 3.1, 3.2, 3.4): identification, output models, the classifier."""

from .._core import Frame, RecoveryMode
from ._partitions import fit_partitioned
from ._restore import restore_automaton
from ._tuning import (OUTPUT_WEIGHT_GRID, TEMPORAL_STRENGTH_GRID, UNLABELLED_WEIGHT_GRID,
                      keep_reference_unless_clearly_better)
from ._explanation import Explanation
from ._inference import ImpossibleObservationWarning, UnseenSymbolWarning
from .classifier import StochasticAutomatonClassifier
from .output_models import (EMISSION_FLOOR_GRID, JOINT_SMOOTHING_GRID, BackOffOutputModel,
                            ClassifierOutputModel, CompiledClassifierOutputModel,
                            CountingOutputModel, DensityOutputModel, EstimatorOutputModel,
                            ExpectedCounter, IndependentOutputModel, JointOutputModel,
                            LabelledSteps, OnlineEncoder, OutputModel, PerSignalOutputModel,
                            StorableOutputModel, TunableOutputModel)

__all__ = ["BackOffOutputModel", "ClassifierOutputModel", "CompiledClassifierOutputModel",
           "CountingOutputModel", "DensityOutputModel", "EMISSION_FLOOR_GRID",
           "EstimatorOutputModel", "ExpectedCounter", "Explanation", "Frame",
           "ImpossibleObservationWarning", "IndependentOutputModel", "JOINT_SMOOTHING_GRID",
           "JointOutputModel", "LabelledSteps", "OUTPUT_WEIGHT_GRID", "OnlineEncoder",
           "OutputModel", "PerSignalOutputModel", "RecoveryMode",
           "StochasticAutomatonClassifier", "StorableOutputModel", "TEMPORAL_STRENGTH_GRID",
           "TunableOutputModel", "UNLABELLED_WEIGHT_GRID", "UnseenSymbolWarning",
           "fit_partitioned", "keep_reference_unless_clearly_better", "restore_automaton"]
