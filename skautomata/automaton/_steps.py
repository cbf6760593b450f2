"""The labelled training steps, as identification and every output model see them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class LabelledSteps:
    """Labelled training steps in sequence-major order, as every output model sees them.

    Attributes
    ----------
    Z : ndarray of int64, shape (n_steps,)
        State codes (indices into ``classes_``).
    V : ndarray of int64, shape (n_steps,)
        Input codes.
    starts : ndarray of int64, shape (n_sequences + 1,)
        Sequence boundaries: sequence s is ``Z[starts[s]:starts[s + 1]]``.
    weight : ndarray of shape (n_states,)
        Weight of each state's samples (``class_weight``).
    mask : ndarray of bool, shape (n_inputs, n_states, n_states)
        Feasible transitions.
    """

    Z: np.ndarray
    V: np.ndarray
    starts: np.ndarray
    weight: np.ndarray
    mask: np.ndarray

    @property
    def n_states(self) -> int:
        return self.mask.shape[1]

    @property
    def n_inputs(self) -> int:
        return self.mask.shape[0]

    def of_rows(self, rows: np.ndarray, sequence: np.ndarray) -> "LabelledSteps":
        """The steps at ``rows`` (increasing), a sequence wherever ``sequence[rows]`` (the
        sequence or piece of every step) stays the same."""
        return LabelledSteps(Z=self.Z[rows], V=self.V[rows], starts=run_starts(sequence[rows]),
                             weight=self.weight, mask=self.mask)

    def inside(self) -> np.ndarray:
        """Steps k with a successor k + 1 in the same sequence."""
        inside = np.ones(len(self.Z), dtype=bool)
        ends = self.starts[1:]
        inside[ends[ends > 0] - 1] = False  # an empty sequence (or no steps) ends nothing
        return np.flatnonzero(inside)


def run_of_steps(starts: np.ndarray) -> np.ndarray:
    """The run (sequence) of every step, from the runs' boundaries: the inverse of
    :func:`run_starts`.

    Examples
    --------
    >>> run_of_steps(np.array([0, 2, 5, 6])).tolist()
    [0, 0, 1, 1, 1, 2]
    """
    starts = np.asarray(starts)
    return np.repeat(np.arange(len(starts) - 1), np.diff(starts))


def run_starts(labels: np.ndarray) -> np.ndarray:
    """Boundaries of the runs of equal consecutive values of ``labels``, as ``starts``.

    Examples
    --------
    >>> run_starts(np.array([4, 4, 7, 7, 7, 4])).tolist()
    [0, 2, 5, 6]
    """
    change = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    return np.concatenate([[0], change, [len(labels)]]).astype(np.int64)
