"""Output models of the automaton: each one class owning everything specific to its outputs.

* :class:`OutputModel` -- the core interface (:meth:`~OutputModel.fit` and
  :meth:`~OutputModel.log_likelihood` or :meth:`~OutputModel.frame`), with the
  capabilities :class:`CountingOutputModel`, :class:`TunableOutputModel`,
  :class:`StorableOutputModel`, :class:`PerSignalOutputModel` and
  :class:`BackOffOutputModel` as mixins.
* :class:`JointOutputModel` -- the paper's joint symbol with a Witten-Bell back-off.
* :class:`IndependentOutputModel` -- one frequency table per output column.
* :class:`ClassifierOutputModel` -- a scikit-learn classifier on the raw outputs
  (:class:`CompiledClassifierOutputModel` when read from a model file as its arrays);
  :class:`DensityOutputModel` -- a density model per state; both are
  :class:`EstimatorOutputModel`.

Each model's settings are its own parameters; the classifier's string
aliases (``"joint"``, ``"independent"``) are the models' registered names.
"""

from __future__ import annotations

from sklearn.base import clone, is_classifier

from .._steps import LabelledSteps
from ._base import OnlineEncoder, OutputModel, output_model_class, registered_names
from ._capabilities import (BackOffOutputModel, CountingOutputModel, ExpectedCounter,
                            PerSignalOutputModel, StorableOutputModel, TunableOutputModel)
from ._classifier import EMISSION_FLOOR_GRID, ClassifierOutputModel, CompiledClassifierOutputModel
from ._density import DensityOutputModel
from ._estimator import EstimatorOutputModel
from ._independent import IndependentOutputModel
from ._joint import JOINT_SMOOTHING_GRID, JointOutputModel


def make_output_model(output_model) -> OutputModel:
    """The unfitted output model named by the classifier's ``output_model`` parameter.

    A string is the registered name of an output model (``"joint"``,
    ``"independent"``, or the ``name`` of your own), made with its default
    settings; an :class:`OutputModel` is cloned; a scikit-learn classifier is
    wrapped in a :class:`ClassifierOutputModel`, any other estimator (a
    density model, with ``score_samples``) in a :class:`DensityOutputModel`.

    Examples
    --------
    >>> make_output_model("joint")
    JointOutputModel()
    >>> try:
    ...     make_output_model("joints")
    ... except ValueError as exc:
    ...     print(str(exc).split(" (")[0])
    the 'output_model' parameter 'joints' is not the name of an output model
    """
    if isinstance(output_model, str):
        cls = output_model_class(output_model)
        wrappers = (ClassifierOutputModel.name, DensityOutputModel.name)
        if cls is None or output_model in wrappers:
            known = [n for n in registered_names() if n not in wrappers]
            raise ValueError(f"the 'output_model' parameter {output_model!r} is not the name "
                             f"of an output model (known: {known}); pass an OutputModel or a "
                             "scikit-learn estimator otherwise")
        return cls()
    if isinstance(output_model, OutputModel):
        return clone(output_model)
    if is_classifier(output_model):
        return ClassifierOutputModel(output_model)
    return DensityOutputModel(output_model)


def tuning_grid(output_model: OutputModel):
    """The candidates of the model's parameter to choose on held-out sequences, or None.

    Parameters
    ----------
    output_model : OutputModel
        An output model.

    Returns
    -------
    grid : sequence or None
        Its :meth:`TunableOutputModel.tuning_grid` for a
        :class:`TunableOutputModel`; None for a model with nothing to choose.

    Examples
    --------
    >>> from skautomata.automaton.output_models import (IndependentOutputModel,
    ...                                                 JointOutputModel, tuning_grid)
    >>> tuning_grid(IndependentOutputModel()) is None
    True
    >>> tuning_grid(JointOutputModel()) is not None
    True
    """
    return output_model.tuning_grid() if isinstance(output_model, TunableOutputModel) else None


def is_counting(output_model: OutputModel) -> bool:
    """Whether the model is identified from additive counts (:class:`CountingOutputModel`).

    A counting model's counts add up across batches and partitions, and take
    EM's expected counts; an estimator output model is fitted on the rows.

    Parameters
    ----------
    output_model : OutputModel
        An output model.

    Returns
    -------
    counting : bool

    Examples
    --------
    >>> from sklearn.linear_model import LogisticRegression
    >>> from skautomata.automaton.output_models import (ClassifierOutputModel,
    ...                                                 JointOutputModel, is_counting)
    >>> is_counting(JointOutputModel()), is_counting(ClassifierOutputModel(LogisticRegression()))
    (True, False)
    """
    return isinstance(output_model, CountingOutputModel)


__all__ = ["BackOffOutputModel", "ClassifierOutputModel", "CompiledClassifierOutputModel",
           "CountingOutputModel", "DensityOutputModel", "EMISSION_FLOOR_GRID",
           "EstimatorOutputModel", "ExpectedCounter", "IndependentOutputModel",
           "JOINT_SMOOTHING_GRID", "JointOutputModel", "LabelledSteps", "OnlineEncoder",
           "OutputModel", "PerSignalOutputModel", "StorableOutputModel", "TunableOutputModel",
           "is_counting", "make_output_model", "output_model_class", "registered_names",
           "tuning_grid"]
