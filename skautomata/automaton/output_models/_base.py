"""The output-model interface: everything specific to one way of modelling the outputs w.

One inference core, many output models (the split of hmmlearn's ``base.py``
and ``_emissions.py``, the single ``predict_proba`` of scikit-learn's
``_BaseNB``). The transitions T are counted elsewhere and are the same for
every model; an output model owns the rest of L(z', w | z, v).

The core a model implements is small: :meth:`OutputModel.fit` (identification
from labelled steps) and :meth:`OutputModel.log_likelihood` (log P(w | z) of
output rows), or :meth:`OutputModel.frame` for a model that gives the kernels
tables directly. Optional capabilities are mixins
(:mod:`~skautomata.automaton.output_models._capabilities`): counting
(sufficient statistics that add up, for folds without refits, ``partial_fit``
and EM), a parameter tuned on held-out sequences, and model-file support.

The output weight g (the exponent on the output likelihood) is an argument of
the methods that make kernel inputs, never state of the output model: a
fitted model serves every weight, and the automaton holds the one in use.

The classifier, the observer and the model file talk to this interface and
never ask which output model they hold.
"""

from __future__ import annotations

from abc import ABCMeta, abstractmethod
from typing import ClassVar, Optional

import numpy as np
from sklearn.base import BaseEstimator

from ..._core import Frame, KernelModel
from .._steps import LabelledSteps

# Table entries are kept at or above this floor where the model gives a
# positive probability, so a product over many columns cannot underflow to an
# "impossible" observation (the kernels rescale only between tables).
TABLE_FLOOR = 1e-150
#: Self-training (:meth:`OutputModel.fit_expected`): an unlabelled row joins its most likely
#: state when that state holds at least this share of its posterior.
SELF_TRAINING_CONFIDENCE = 0.9

_REGISTRY: dict = {}
_PARAM_NAMES: dict = {}


def floored(table: np.ndarray) -> np.ndarray:
    """Positive entries raised to :data:`TABLE_FLOOR`; zeros stay zero."""
    return np.where(table > 0, np.maximum(table, TABLE_FLOOR), 0.0)


def log_likelihood_frame(log_likelihood: np.ndarray, weight: float) -> Frame:
    """The frame of per-state log-likelihoods (n_steps, n_states) at output weight ``weight``:
    one table row per step, each rescaled to a peak of 1 (the factor in ``log_scale``)."""
    logp = weight * log_likelihood
    peak = logp.max(axis=1, keepdims=True) if len(logp) else np.zeros((0, 1))
    peak[~np.isfinite(peak)] = 0.0
    return Frame(W=np.arange(len(logp), dtype=np.int64)[:, None], O=np.exp(logp - peak)[None],
                 log_scale=peak[:, 0])


class OnlineEncoder:
    """Turns one row's output values into the kernel inputs of one step.

    The default goes through the output model's :meth:`OutputModel.frame` on
    a one-row array; output models with a cheaper per-row path override
    :meth:`OutputModel.online_encoder`.

    Parameters
    ----------
    output_model : OutputModel
        Fitted.
    weight : float, default=1.0
        The output weight in use.
    """

    def __init__(self, output_model: "OutputModel", weight: float = 1.0):
        self.output_model = output_model
        self.weight = float(weight)
        self._V = np.zeros(1, dtype=np.int64)

    def encode(self, outputs, v: int):
        """Kernel inputs for one step.

        Parameters
        ----------
        outputs : sequence of float
            The row's output values (in the order of ``output_columns_``).
        v : int
            The row's input code.

        Returns
        -------
        W, O : ndarray
            As in :class:`~skautomata.automaton.Frame`.
        log_scale : float
            log of the factor taken out of the step's likelihood.
        """
        self._V[0] = v
        frame = self.output_model.frame(np.asarray(outputs, dtype=np.float64)[None], self._V,
                                        self.weight)
        log_scale = 0.0 if frame.log_scale is None else float(frame.log_scale[0])
        return frame.W, frame.O, log_scale


class _OutputModelMeta(ABCMeta):
    """Registers every concrete output model that has a ``name``: the key of its string
    alias (``output_model="joint"``) and of its section in a model file."""

    def __init__(cls, name, bases, namespace, **kwargs):
        super().__init__(name, bases, namespace, **kwargs)
        key = namespace.get("name")
        if isinstance(key, str):
            if key in _REGISTRY and _REGISTRY[key].__qualname__ != cls.__qualname__:
                raise ValueError(f"an output model named {key!r} exists already "
                                 f"({_REGISTRY[key].__module__}.{_REGISTRY[key].__qualname__})")
            _REGISTRY[key] = cls


class OutputModel(BaseEstimator, metaclass=_OutputModelMeta):
    """Base class of the automaton's output models: the output side of L(z', w | z, v).

    A subclass implements :meth:`fit` and :meth:`log_likelihood` (or
    :meth:`frame`, for a model that gives the kernels its own tables); the
    defaults of the other methods give a dense kernel model, no published
    attributes and an online encoder through :meth:`frame`. Its settings are
    its own constructor parameters, as for any scikit-learn estimator
    (``StochasticAutomatonClassifier(output_model=JointOutputModel(smoothing=1.0))``,
    reachable as ``output_model__smoothing`` in a grid search).

    Capabilities beyond the core are mixins: :class:`CountingOutputModel`
    (identified from additive counts: folds without refits, ``partial_fit``,
    EM on counts), :class:`TunableOutputModel` (a parameter chosen on
    held-out sequences with ``output_weight="auto"``) and
    :class:`StorableOutputModel` (written by
    :func:`skautomata.inference.save_model`).

    Pass an instance as ``StochasticAutomatonClassifier(output_model=...)``;
    the classifier clones it (``__init__`` stores parameters only) and fits
    the clone.

    Attributes
    ----------
    name : str or None
        Class attribute: the model's string alias and its key in model
        files; a model file names only output models defined in the running
        process, never code to import.
    takes_levels : bool
        Class attribute: whether the outputs are integer-coded levels (a
        quantiser's) or raw numbers.

    Examples
    --------
    A Poisson output model for count signals, in a few lines:

    >>> import numpy as np
    >>> from scipy.special import gammaln
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.automaton import OutputModel
    >>> class PoissonOutputs(OutputModel):
    ...     takes_levels = False
    ...     def fit(self, outputs, steps):
    ...         totals = np.zeros((steps.n_states, outputs.shape[1]))
    ...         np.add.at(totals, steps.Z, outputs)
    ...         counts = np.bincount(steps.Z, minlength=steps.n_states)[:, None]
    ...         self.rates_ = (totals + 0.5) / (counts + 1.0)
    ...         return self
    ...     def log_likelihood(self, outputs, V):
    ...         return (outputs @ np.log(self.rates_).T - self.rates_.sum(axis=1)
    ...                 - gammaln(outputs + 1).sum(axis=1, keepdims=True))
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1, 0, 1], 50)
    >>> X = rng.poisson(np.where(y == 0, 2.0, 6.0))[:, None].astype(float)
    >>> model = StochasticAutomatonClassifier(output_model=PoissonOutputs(), output_weight=1.0)
    >>> model.fit(X, y).score(X, y) > 0.9
    True
    """

    name: ClassVar[Optional[str]] = None
    takes_levels: ClassVar[bool] = True

    @classmethod
    def _get_param_names(cls):
        # scikit-learn reads the signature of __init__ on every get_params, twice per
        # clone; the held-out folds clone the model several times per fit
        names = _PARAM_NAMES.get(cls)
        if names is None:
            names = _PARAM_NAMES[cls] = tuple(super()._get_param_names())
        return list(names)

    # ---------------------------------------------------------- identification
    @abstractmethod
    def fit(self, outputs: np.ndarray, steps: LabelledSteps) -> "OutputModel":
        """Identify the model from the output rows of labelled steps.

        Parameters
        ----------
        outputs : ndarray of shape (n_steps, n_outputs)
            int64 levels if :attr:`takes_levels`, else float64.
        steps : LabelledSteps
            States, inputs and sequence boundaries of the same rows.

        Returns
        -------
        self
        """

    def fit_expected(self, outputs: np.ndarray, steps: LabelledSteps,
                     extra_outputs: np.ndarray, extra_weight: np.ndarray) -> "OutputModel":
        """Fit on labelled steps plus unlabelled rows weighted by their state posteriors.

        The M-step of EM for a model that does not count. ``extra_weight``
        (n_extra, n_states) is the weight of each extra row in each state
        (its smoothed state times the weight of the unlabelled evidence). The
        default is self-training: an extra row whose heaviest state holds at
        least :data:`SELF_TRAINING_CONFIDENCE` of its weight joins that state
        as a labelled row, and :meth:`fit` is called on all of them.
        """
        total = extra_weight.sum(axis=1)
        best = extra_weight.argmax(axis=1)
        share = np.divide(extra_weight.max(axis=1, initial=0.0), total,
                          out=np.zeros(len(total)), where=total > 0)
        sure = share >= SELF_TRAINING_CONFIDENCE
        if not sure.any():
            return self.fit(outputs, steps)
        n_extra = int(sure.sum())
        starts = np.concatenate([steps.starts, steps.starts[-1] + 1 + np.arange(n_extra)])
        joined = LabelledSteps(Z=np.concatenate([steps.Z, best[sure]]),
                               V=np.concatenate([steps.V, np.zeros(n_extra, np.int64)]),
                               starts=starts.astype(np.int64), weight=steps.weight,
                               mask=steps.mask)
        return self.fit(np.concatenate([outputs, extra_outputs[sure]]), joined)

    # ------------------------------------------------------------- inference
    def log_likelihood(self, outputs: np.ndarray, V: np.ndarray) -> np.ndarray:
        """log P(w_k | z) of each output row in each state, shape (n_steps, n_states).

        Up to a per-row constant (a classifier's scaled likelihood); ``-inf``
        where a state cannot produce the row. The default :meth:`frame`
        builds the kernel inputs from it.
        """
        raise NotImplementedError(f"{type(self).__name__} must implement log_likelihood "
                                  "(or frame)")

    def frame(self, outputs: np.ndarray, V: np.ndarray, weight: float = 1.0) -> Frame:
        """The kernel inputs (W, O, log scale) for output rows and their input codes V, the
        per-step likelihood raised to the output weight ``weight``."""
        return log_likelihood_frame(self.log_likelihood(outputs, V), weight)

    def kernel_model(self, T: np.ndarray, P0: np.ndarray, weight: float = 1.0) -> KernelModel:
        """The fixed kernel model for transitions T and initial distribution P0 at the output
        weight ``weight`` (a dense model's tables carry the weight in :meth:`frame`)."""
        return KernelModel.dense(T, P0)

    def scoring_kernels(self, transitions, P0: np.ndarray, weights, W: np.ndarray):
        """The kernels of every (transitions, weight) for one frame's indices ``W``, for the
        held-out scoring of ``output_weight="auto"``, transitions major.

        Returns ``(T, W, Td, blocks)`` as the compiled held-out scoring
        takes them, ``T`` one
        transition matrix per entry of ``transitions``, ``Td`` one per
        (transitions, weight). The default stacks :meth:`kernel_model` at each
        weight (dense models); a model with step blocks overrides it to give
        them factored (``blocks``), ``W`` renumbered.
        """
        kernels = [[self.kernel_model(t, P0, float(g)) for t in transitions] for g in weights]
        if any(k.has_sparse for row in kernels for k in row):
            raise TypeError(f"{type(self).__name__} makes step blocks: it must override "
                            "scoring_kernels to give them factored for held-out scoring")
        return (np.stack([k.T for k in kernels[0]]), W,
                np.stack([kernels[i][t].Td for t in range(len(transitions))
                          for i in range(len(weights))]), None)

    def allows_nan(self) -> bool:
        """Whether raw outputs may hold NaN (only for models that take raw numbers)."""
        return False

    def online_encoder(self, weight: float = 1.0) -> OnlineEncoder:
        """The per-row encoder of the online observer at output weight ``weight`` (default:
        through :meth:`frame`)."""
        return OnlineEncoder(self, weight)

    # ----------------------------------------------------------- publication
    def fitted_attributes(self) -> dict:
        """Fitted attributes the classifier publishes (name -> value), e.g. tables."""
        return {}


def output_model_class(name: str):
    """The registered output-model class of that ``name``, or None.

    Every :class:`OutputModel` subclass with a class attribute ``name`` is
    registered when it is defined; the automaton's string ``output_model``
    and a model file name output models this way.

    Parameters
    ----------
    name : str
        A registered name, such as ``"joint"``.

    Returns
    -------
    cls : type or None
        The output-model class, or None when no output model has that name.

    Examples
    --------
    >>> from skautomata.automaton.output_models import output_model_class
    >>> output_model_class("joint").__name__
    'JointOutputModel'
    >>> output_model_class("no such model") is None
    True
    """
    return _REGISTRY.get(name)


def registered_names() -> list:
    """The names of every registered output model, sorted.

    Returns
    -------
    names : list of str
        The built-in ones and those of output models of your own defined so far.

    Examples
    --------
    >>> from skautomata.automaton.output_models import registered_names
    >>> {"joint", "independent"} <= set(registered_names())
    True
    """
    return sorted(_REGISTRY)
