"""Output models of the automaton: each one class owning everything specific to its outputs.

* :class:`OutputModel` -- the interface (identification, kernel inputs,
  published attributes, online encoding, model file).
* :class:`JointOutputModel` -- the paper's joint symbol with a Witten-Bell back-off.
* :class:`IndependentOutputModel` -- one frequency table per output column.
* :class:`EstimatorOutputModel` -- a scikit-learn classifier or density model
  on the raw outputs.
"""

from __future__ import annotations

from sklearn.base import clone

from .._steps import LabelledSteps
from ._base import ExpectedCounter, OnlineEncoder, OutputModel, output_model_class
from ._estimator import EMISSION_FLOOR_GRID, EstimatorOutputModel
from ._independent import IndependentOutputModel
from ._joint import JOINT_SMOOTHING_GRID, JointOutputModel, best_smoothing_and_weight


def make_output_model(output_model, *, output_pseudocount, joint_smoothing,
                      emission_floor="auto") -> OutputModel:
    """The unfitted output model named by the classifier's ``output_model`` parameter.

    ``"joint"`` and ``"independent"`` take the classifier's pseudo-count and
    back-off strength; an :class:`OutputModel` is cloned; any other
    estimator is wrapped in an :class:`EstimatorOutputModel` with the
    classifier's emission floor.
    """
    if isinstance(output_model, str):
        if output_model == "joint":
            return JointOutputModel(output_pseudocount, joint_smoothing)
        return IndependentOutputModel(output_pseudocount)
    if isinstance(output_model, OutputModel):
        return clone(output_model)
    return EstimatorOutputModel(output_model, emission_floor)


__all__ = ["EMISSION_FLOOR_GRID", "EstimatorOutputModel", "ExpectedCounter",
           "IndependentOutputModel",
           "JOINT_SMOOTHING_GRID", "JointOutputModel", "LabelledSteps",
           "OnlineEncoder", "OutputModel", "best_smoothing_and_weight",
           "make_output_model", "output_model_class"]
