"""What an output model may do beyond the core: count, be tuned, be written to a file.

Each capability is a mixin of :class:`~skautomata.automaton.OutputModel`; a
consumer asks for the capability (``isinstance(model, CountingOutputModel)``),
never for a concrete model.

* :class:`CountingOutputModel` -- identified from sufficient statistics that
  add up over disjoint parts of the data: cross-validation folds are sums of
  the other folds' counts (no refit), ``partial_fit`` adds new counts to the
  old ones, and EM adds expected counts.
* :class:`TunableOutputModel` -- one of its parameters may be ``"auto"``: the
  classifier then chooses it on held-out sequences with the output weight,
  by the same rule as every other ``"auto"`` choice
  (:mod:`skautomata.automaton._tuning`).
* :class:`StorableOutputModel` -- written to and read back from a model file
  (:func:`skautomata.inference.save_model`) as JSON metadata and arrays.
* :class:`PerSignalOutputModel` -- its likelihood is a product of one factor
  per output column, so the evidence of a step splits by signal
  (:meth:`StochasticAutomatonClassifier.explain`).
* :class:`BackOffOutputModel` -- some output rows are scored by a back-off
  model (tuples never seen in training), and it says which.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import ClassVar, Optional

import numpy as np

from .._steps import LabelledSteps, run_of_steps


class ExpectedCounter:
    """The expected counts of unlabelled rows, for the E-steps of one EM run.

    Made by :meth:`CountingOutputModel.expected_counter` for fixed rows, so
    that what depends on the rows only (their symbols) is computed once; for
    a model that does not count, EM uses this base class, which groups the
    pairs by input (what the transition counts need) and counts no outputs.

    Parameters
    ----------
    group : ndarray of int64, shape (n_steps,)
        The group into which the E-step sums the posterior of the pair
        (k, k + 1).
    group_input : ndarray of int64, shape (n_groups,)
        The input of each group's pairs.

    Examples
    --------
    >>> import numpy as np
    >>> counter = ExpectedCounter(np.array([0, 1, 0]), np.arange(2))
    >>> counter.count(np.ones((3, 2)), np.zeros((2, 2, 2))) is None
    True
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


class CountingOutputModel:
    """Mixin of an output model identified from additive counts.

    :meth:`count` returns unweighted counts that add up over disjoint parts
    of the data (``a + b``, ``-a``, ``a.scaled(f)``); :meth:`fit_counts`
    identifies the model from a sum of them. Counting leaves the model as it
    is: it is called on the unfitted model.

    Examples
    --------
    >>> from skautomata.automaton import CountingOutputModel, IndependentOutputModel
    >>> isinstance(IndependentOutputModel(), CountingOutputModel)
    True
    """

    @abstractmethod
    def count(self, outputs: np.ndarray, steps: LabelledSteps):
        """Sufficient statistics of the labelled steps (unweighted, additive)."""

    @abstractmethod
    def fit_counts(self, counts, weight: np.ndarray):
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

    def fit(self, outputs, steps):
        return self.fit_counts(self.count(outputs, steps), steps.weight)

    def count_parts(self, outputs: np.ndarray, steps: LabelledSteps, part: np.ndarray,
                    n_parts: int) -> list:
        """:meth:`count` of every part of the steps: a list of ``n_parts`` counts.

        ``part[k]`` (in ``0..n_parts - 1``) is the part of step k, the same along
        each sequence of ``steps``: a part is a set of whole sequences (the
        cross-validation folds). The default counts each part's rows apart; a
        model may count them all in one pass.
        """
        sequence = run_of_steps(steps.starts)
        counts = []
        for p in range(n_parts):
            rows = np.flatnonzero(part == p)
            counts.append(self.count(outputs[rows], steps.of_rows(rows, sequence)))
        return counts

    @abstractmethod
    def expected_counter(self, outputs: np.ndarray, V: np.ndarray,
                         mask: np.ndarray) -> ExpectedCounter:
        """What EM counts the unlabelled rows with, made once for the rows of an EM run: an
        :class:`ExpectedCounter` whose ``count`` gives counts of the type of :meth:`count`."""


class TunableOutputModel:
    """Mixin of an output model with a parameter chosen on held-out sequences.

    The constructor parameter named by :attr:`tuned_parameter` may be
    ``"auto"``: with ``output_weight="auto"`` the classifier scores every
    candidate of :meth:`tuning_grid` (times every output weight) on held-out
    sequences and keeps :attr:`tuning_reference` unless another candidate is
    better by more than one standard error of the per-fold differences.
    :meth:`set_tuning` sets a candidate on a fitted model without refitting.

    Attributes
    ----------
    tuned_parameter : str
        Class attribute: the constructor parameter that may be ``"auto"``.
    tuning_name : str
        Class attribute: the prefix of the classifier's published attributes
        of the choice (``<tuning_name>_``, ``<tuning_name>_grid_``,
        ``<tuning_name>_log_loss_``).
    tuning_reference : float
        Class attribute: the candidate kept unless another is clearly better,
        and the value used for ``"auto"`` when nothing is tuned (a fixed
        output weight, or ``partial_fit``).

    Examples
    --------
    >>> from skautomata.automaton import JointOutputModel, TunableOutputModel
    >>> model = JointOutputModel(smoothing="auto")
    >>> isinstance(model, TunableOutputModel), model.tuning_grid()
    (True, (1.0, inf))
    >>> JointOutputModel(smoothing=1.0).tuning_grid() is None
    True
    """

    tuned_parameter: ClassVar[str]
    tuning_name: ClassVar[str]
    tuning_reference: ClassVar[float]
    candidates: ClassVar[tuple]

    def tuning_grid(self) -> Optional[tuple]:
        """The candidates to score, or None when the parameter is not ``"auto"``."""
        return self.candidates if getattr(self, self.tuned_parameter) == "auto" else None

    def tuned_value(self) -> float:
        """The parameter's value before any tuning (the reference for ``"auto"``)."""
        value = getattr(self, self.tuned_parameter)
        return float(self.tuning_reference if isinstance(value, str) else value)

    @abstractmethod
    def set_tuning(self, value) -> None:
        """Set a candidate of :meth:`tuning_grid` on the fitted model."""

    def tuned_frames(self, outputs: np.ndarray, V: np.ndarray, candidates):
        """(candidate, frame at output weight 1) for each candidate on the same rows.

        The default sets each candidate and calls ``frame``; a model whose
        candidates share an expensive part (a classifier's posteriors)
        computes it once.
        """
        for candidate in candidates:
            self.set_tuning(candidate)
            yield candidate, self.frame(outputs, V)


class StorableOutputModel:
    """Mixin of an output model that a model file can hold.

    It needs a class attribute ``name`` (the key of its section in the file)
    and the pair :meth:`to_arrays` / :meth:`from_arrays`; reading validates
    every array, and a file names only output models defined in the running
    process.

    Examples
    --------
    >>> from skautomata.automaton import JointOutputModel, StorableOutputModel
    >>> isinstance(JointOutputModel(), StorableOutputModel)
    True
    """

    @abstractmethod
    def to_arrays(self) -> tuple:
        """The fitted model as (JSON-able metadata, named arrays) for a model file.

        A value that is not an array (an estimator) is written in skops' format
        (trusted types only), read back with ``arrays.estimator(name)`` in
        :meth:`from_arrays`.
        """

    @classmethod
    @abstractmethod
    def from_arrays(cls, meta: dict, arrays, *, n_states: int, n_inputs: int,
                    n_outputs: int):
        """Rebuild a fitted model from :meth:`to_arrays`, validating every array.

        ``arrays`` (a :class:`~skautomata.inference.StoredArrays`) raises
        :class:`~skautomata.inference.ModelFileError` on a missing or malformed
        array; raise it (``arrays.fail``) for anything else that is
        inconsistent.
        """


class PerSignalOutputModel:
    """Mixin of an output model whose likelihood is a product over the output columns.

    The contract: ``log_likelihood(outputs, V)`` is the sum over the columns
    of :meth:`column_log_likelihoods`, and the step matrix is
    ``E(z) T[v, z, z']`` with ``E(z) = prod_j P(w_j | z)^g`` (the likelihood
    does not depend on the next state). The automaton's explanation then
    gives one term ``g log P(w_j | z')`` per signal and the belief with a
    signal left out.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.automaton import PerSignalOutputModel
    >>> X = np.array([[0, 1], [0, 1], [1, 0], [1, 0]])
    >>> clf = StochasticAutomatonClassifier(output_model="independent",
    ...                                     output_weight=1.0).fit(X, [0, 0, 1, 1])
    >>> model = clf.behaviour_.output_model
    >>> isinstance(model, PerSignalOutputModel)
    True
    >>> model.column_log_likelihoods(X[:1]).shape    # (rows, columns, states)
    (1, 2, 2)
    """

    @abstractmethod
    def column_log_likelihoods(self, outputs: np.ndarray) -> np.ndarray:
        """log P(w_j | z) of every row, column and state at output weight 1.

        Returns
        -------
        log_likelihood : ndarray of shape (n_rows, n_outputs, n_states)
            -inf where a state cannot produce the column's value.
        """


class BackOffOutputModel:
    """Mixin of an output model that scores some rows by a back-off model.

    Examples
    --------
    >>> from skautomata.automaton import BackOffOutputModel, JointOutputModel
    >>> isinstance(JointOutputModel(), BackOffOutputModel)
    True
    """

    @abstractmethod
    def backed_off(self, outputs: np.ndarray, V: np.ndarray) -> np.ndarray:
        """Bool per row: whether its likelihood is the back-off's (e.g. a tuple never
        seen in training)."""
