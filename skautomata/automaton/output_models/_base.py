"""The output-model interface: everything specific to one way of modelling the outputs w.

One inference core, many output models (the split of hmmlearn's ``base.py``
and ``_emissions.py``, the single ``predict_proba`` of scikit-learn's
``_BaseNB``). The transitions T are counted elsewhere and are the same for
every model; an output model owns the rest of L(z', w | z, v):

* identification from labelled steps (:meth:`OutputModel.fit`), for counting
  models from additive counts (:meth:`OutputModel.count`,
  :meth:`OutputModel.fit_counts`);
* the kernel inputs of a batch call (:meth:`OutputModel.frame`) and the fixed
  kernel model (:meth:`OutputModel.kernel_model`);
* the fitted attributes the classifier publishes
  (:meth:`OutputModel.fitted_attributes`);
* the lean per-row encoding of the online observer
  (:meth:`OutputModel.online_encoder`);
* how it is written to and read back from a model file
  (:meth:`OutputModel.to_arrays`, :meth:`OutputModel.from_arrays`).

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


class OnlineEncoder:
    """Turns one row's output values into the kernel inputs of one step.

    The default goes through the output model's :meth:`OutputModel.frame` on
    a one-row array; output models with a cheaper per-row path override
    :meth:`OutputModel.online_encoder`.

    Parameters
    ----------
    output_model : OutputModel
        Fitted.
    """

    def __init__(self, output_model: "OutputModel"):
        self.output_model = output_model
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
            As in :class:`~skautomata._core.Frame`.
        log_scale : float
            log of the factor taken out of the step's likelihood.
        """
        self._V[0] = v
        frame = self.output_model.frame(np.asarray(outputs, dtype=np.float64)[None], self._V)
        log_scale = 0.0 if frame.log_scale is None else float(frame.log_scale[0])
        return frame.W, frame.O, log_scale


class ExpectedCounter:
    """The expected counts of unlabelled rows, for the E-steps of one EM run.

    Made by :meth:`OutputModel.expected_counter` for fixed rows, so that what
    depends on the rows only (their symbols) is computed once.

    Parameters
    ----------
    group : ndarray of int64, shape (n_steps,)
        The group into which the E-step sums the posterior of the pair
        (k, k + 1).
    group_input : ndarray of int64, shape (n_groups,)
        The input of each group's pairs.
    """

    def __init__(self, group: np.ndarray, group_input: np.ndarray):
        self.group, self.group_input = group, group_input

    def count(self, gamma: np.ndarray, pairs: np.ndarray):
        """The output model's expected counts, or None for a model that does not count.

        Parameters
        ----------
        gamma : ndarray of shape (n_steps, n_states)
            The weight of each row in each state (its smoothed state; 0 for
            labelled rows, which are counted as labelled).
        pairs : ndarray of shape (n_groups, n_states, n_states)
            The summed posteriors P(z_k, z_{k+1}) of each group's pairs (pairs
            labelled at both ends left out).
        """
        return None


class _OutputModelMeta(ABCMeta):
    """Registers every concrete output model that has a ``name``, for the model file."""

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

    A subclass is one class that owns everything specific to its outputs.
    It must implement :meth:`fit` and :meth:`frame`; the defaults of the
    other methods give a dense kernel model, no published attributes, an
    online encoder through :meth:`frame`, and no model-file support. Give it
    a ``name`` and implement :meth:`to_arrays` / :meth:`from_arrays` to make
    it writable by :func:`skautomata.inference.save_model`; reading a file
    looks the name up among the output-model classes defined in the running
    process, so a file never names code to import.

    Pass an instance as ``StochasticAutomatonClassifier(output_model=...)``;
    the classifier clones it (``__init__`` stores parameters only, as for
    any scikit-learn estimator) and fits the clone.

    Attributes
    ----------
    name : str or None
        Class attribute: the key of this model in model files.
    takes_levels : bool
        Class attribute: whether the outputs are integer-coded levels (a
        quantiser's) or raw numbers.
    weight : float
        The output weight g in use: the per-step likelihood is raised to it.

    Examples
    --------
    A Poisson output model for count signals, in a dozen lines:

    >>> import numpy as np
    >>> from scipy.special import gammaln
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.automaton import Frame, OutputModel
    >>> class PoissonOutputs(OutputModel):
    ...     takes_levels = False
    ...     def fit(self, outputs, steps):
    ...         totals = np.zeros((steps.n_states, outputs.shape[1]))
    ...         np.add.at(totals, steps.Z, outputs)
    ...         counts = np.bincount(steps.Z, minlength=steps.n_states)[:, None]
    ...         self.rates_ = (totals + 0.5) / (counts + 1.0)
    ...         return self
    ...     def frame(self, outputs, V):
    ...         logp = (outputs @ np.log(self.rates_).T - self.rates_.sum(axis=1)
    ...                 - gammaln(outputs + 1).sum(axis=1, keepdims=True))
    ...         logp = self.weight * logp
    ...         peak = logp.max(axis=1)
    ...         return Frame(W=np.arange(len(logp))[:, None],
    ...                      O=np.exp(logp - peak[:, None])[None], log_scale=peak)
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1, 0, 1], 50)
    >>> X = rng.poisson(np.where(y == 0, 2.0, 6.0))[:, None].astype(float)
    >>> model = StochasticAutomatonClassifier(output_model=PoissonOutputs(), output_weight=1.0)
    >>> model.fit(X, y).score(X, y) > 0.9
    True
    """

    name: ClassVar[Optional[str]] = None
    takes_levels: ClassVar[bool] = True
    #: the parameter chosen by held-out log-loss together with the output weight
    #: (see :meth:`tuning_grid`); it names the fitted attributes ``<name>_grid_``,
    #: ``<name>_log_loss_``
    tuning_name: ClassVar[Optional[str]] = None
    weight = 1.0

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

    def count(self, outputs: np.ndarray, steps: LabelledSteps):
        """Sufficient statistics of the labelled steps, or None (the default).

        A counting model returns unweighted counts that add up over disjoint
        parts of the data (``a + b``) and is identified from them by
        :meth:`fit_counts`. Then cross-validation folds are sums of the other
        folds' counts (no refit), and ``partial_fit`` adds new counts to the
        old ones. A model that returns None is refitted on each fold's rows
        and cannot learn in pieces. Counting leaves the model as it is: it is
        called on the unfitted model.
        """
        return None

    def count_parts(self, outputs: np.ndarray, steps: LabelledSteps, part: np.ndarray,
                    n_parts: int):
        """:meth:`count` of every part of the steps: a list of ``n_parts`` counts, or None.

        ``part[k]`` (in ``0..n_parts - 1``) is the part of step k, the same along
        each sequence of ``steps``: a part is a set of whole sequences (the
        cross-validation folds). The default counts each part's rows apart; a
        counting model may count them all in one pass.
        """
        counts = []
        sequence = np.repeat(np.arange(len(steps.starts) - 1), np.diff(steps.starts))
        for p in range(n_parts):
            rows = np.flatnonzero(part == p)
            counted = self.count(outputs[rows], steps.of_rows(rows, sequence))
            if counted is None:
                return None
            counts.append(counted)
        return counts

    def fit_counts(self, counts, weight: np.ndarray) -> "OutputModel":
        """Identify the model from :meth:`count`'s statistics (summed over parts).

        Parameters
        ----------
        counts : object
            What :meth:`count` returned, or a sum of such.
        weight : ndarray of shape (n_states,)
            The weight of each state's steps (``class_weight``).

        Returns
        -------
        self
        """
        raise ValueError(f"{type(self).__name__} is not identified from counts (its count() "
                         "returns None)")

    # ------------------------------------------------- unlabelled steps (EM)
    def expected_counter(self, outputs: np.ndarray, V: np.ndarray,
                         mask: np.ndarray) -> "ExpectedCounter":
        """What EM counts the unlabelled rows with, made once for the rows of an EM run.

        Returns an :class:`ExpectedCounter`: how the E-step sums the pair
        posteriors, and the expected counts of each E-step. The default groups
        the pairs by input (what the transition counts need) and counts no
        outputs, so EM refits the model with :meth:`fit_expected`; a counting
        model returns a counter whose ``count`` gives counts of the type of
        :meth:`count`.
        """
        return ExpectedCounter(np.asarray(V, dtype=np.int64),
                               np.arange(mask.shape[0], dtype=np.int64))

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

    def set_weight(self, weight: float) -> None:
        """Raise the output likelihood to the power ``weight`` from now on."""
        self.weight = float(weight)

    def tuning_grid(self) -> Optional[tuple]:
        """Candidates of a parameter chosen with ``output_weight="auto"``, or None.

        A model with one returns them (and :meth:`set_tuning` sets one on a
        fitted model without refitting); the classifier then scores every
        (candidate, weight) on held-out sequences and keeps the best.
        """
        return None

    def set_tuning(self, value) -> None:
        """Set the parameter of :meth:`tuning_grid` on the fitted model."""
        raise ValueError(f"{type(self).__name__} has no parameter chosen with the output "
                         "weight (its tuning_grid() is None)")

    def tuned_frames(self, outputs: np.ndarray, V: np.ndarray, candidates):
        """(candidate, frame) for each candidate of :meth:`tuning_grid` on the same rows.

        The default sets each candidate and calls :meth:`frame`; a model
        whose candidates share an expensive part (a classifier's posteriors)
        computes it once.
        """
        for candidate in candidates:
            self.set_tuning(candidate)
            yield candidate, self.frame(outputs, V)

    def select_tuning(self, scores: np.ndarray, fold_scores: np.ndarray, grid: tuple,
                      weights: tuple) -> tuple:
        """(candidate, weight) from held-out log-loss of shape (len(grid), len(weights)).

        The default takes the least mean log-loss (the first candidate at weight 1
        when nothing could be scored).
        """
        if not np.isfinite(scores).any():
            return grid[0], 1.0
        r, i = np.unravel_index(np.nanargmin(scores), scores.shape)
        return grid[r], float(weights[i])

    # ------------------------------------------------------------- inference
    def kernel_model(self, T: np.ndarray, P0: np.ndarray) -> KernelModel:
        """The fixed kernel model for transitions T and initial distribution P0."""
        return KernelModel.dense(T, P0)

    def stacked_kernels(self, transitions, P0: np.ndarray, weights, W: np.ndarray):
        """The kernels of every (transitions, weight) for one frame's indices ``W``, for the
        held-out scoring of ``output_weight="auto"``, transitions major.

        Returns ``(T, W, Td, blocks)`` as
        :func:`~skautomata._core.scoring.held_out_losses` takes them, ``T`` one
        transition matrix per entry of ``transitions``, ``Td`` one per
        (transitions, weight). The default
        stacks :meth:`kernel_model` at each weight (dense models); a model with
        step blocks returns them factored (``blocks``) and ``W`` renumbered.
        Leaves the output weight at the last of ``weights``.
        """
        kernels = []
        for g in weights:
            self.set_weight(float(g))
            kernels.append([self.kernel_model(t, P0) for t in transitions])
        if any(k.has_sparse for row in kernels for k in row):
            raise TypeError(f"{type(self).__name__} makes step blocks: it must override "
                            "stacked_kernels to give them factored for held-out scoring")
        return (np.stack([k.T for k in kernels[0]]), W,
                np.stack([kernels[i][t].Td for t in range(len(transitions))
                          for i in range(len(weights))]), None)

    @abstractmethod
    def frame(self, outputs: np.ndarray, V: np.ndarray) -> Frame:
        """The kernel inputs (W, O, log scale) for output rows and their input codes V.

        The per-step likelihood must include the output weight
        (:attr:`weight`).
        """

    def allows_nan(self) -> bool:
        """Whether raw outputs may hold NaN (only for models that take raw numbers)."""
        return False

    def online_encoder(self) -> OnlineEncoder:
        """The per-row encoder of the online observer (default: through :meth:`frame`)."""
        return OnlineEncoder(self)

    # ----------------------------------------------------------- publication
    def fitted_attributes(self) -> dict:
        """Fitted attributes the classifier publishes (name -> value), e.g. tables."""
        return {}

    # ------------------------------------------------------------ model file
    def to_arrays(self) -> tuple[dict, dict]:
        """The fitted model as (JSON-able metadata, named numeric arrays) for a model file.

        A value that is not an array (an estimator) is written in skops' format,
        read back with ``arrays.estimator(name)`` in :meth:`from_arrays`.
        """
        raise ValueError(f"the output model {type(self).__name__} cannot be written to a "
                         "model file")

    @classmethod
    def from_arrays(cls, meta: dict, arrays, *, n_states: int,
                    n_inputs: int, n_outputs: int) -> "OutputModel":
        """Rebuild a fitted model from :meth:`to_arrays`, validating every array.

        ``arrays`` (a :class:`~skautomata.inference.StoredArrays`) raises
        :class:`~skautomata.inference.ModelFileError` on a missing or
        malformed array; raise it (``arrays.fail``) for anything else that is
        inconsistent.
        """
        raise ValueError(f"the output model {cls.__name__} cannot be read from a model file")


def output_model_class(name: str):
    """The registered output-model class of that ``name``, or None."""
    return _REGISTRY.get(name)
