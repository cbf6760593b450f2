"""Outputs independent given the state: one frequency table per output column."""

from __future__ import annotations

import numpy as np

from ..._core import Frame
from .._counts import merge_keyed
from .._symbols import ColumnCodes
from ._base import OnlineEncoder, OutputModel, floored
from ._capabilities import (CountingOutputModel, ExpectedCounter, PerSignalOutputModel,
                            StorableOutputModel)


def check_pseudocount(value) -> float:
    """The pseudo-count as a float; ValueError unless it is a finite number >= 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not 0 <= value < np.inf:
        raise ValueError(f"pseudocount must be a finite number >= 0, got {value!r}")
    return float(value)


class ColumnCounts:
    """Per output column, the values seen and their unweighted counts per state.

    Counts of disjoint parts of the data add up (``a + b``): the statistics of
    :class:`IndependentOutputModel` (and of the joint model's back-off).

    Attributes
    ----------
    values : list of ndarray
        Per column, the sorted values met.
    counts : list of ndarray of shape (len(values[j]), n_states)
        How many steps of each state had each value.
    state : ndarray of shape (n_states,)
        Steps per state.
    """

    def __init__(self, values, counts, state):
        self.values, self.counts, self.state = values, counts, state

    @classmethod
    def of(cls, outputs, Z, n_states) -> "ColumnCounts":
        return cls.of_parts(outputs, Z, n_states, np.zeros(len(Z), dtype=np.int64), 1)[0]

    @classmethod
    def of_parts(cls, outputs, Z, n_states, part, n_parts) -> list:
        """The counts of the rows of each part (``part[k]`` in ``0..n_parts - 1``), in one
        pass: every part lists the values met in any part (a zero count where it has none),
        so that the parts' counts add without a merge."""
        N, P = n_states, n_parts
        values, counts = [], []
        for j in range(outputs.shape[1]):
            column = outputs[:, j]
            low = int(column.min()) if column.size else 0
            span = int(column.max()) - low + 1 if column.size else 0
            if span <= 4 * column.size + 1024:  # levels: a short run of integers, no sort
                c = np.bincount((part * span + (column - low)) * N + Z,
                                minlength=P * span * N).reshape(P, span, N)
                seen = np.flatnonzero(c.sum(axis=(0, 2)))
                v, c = (seen + low).astype(column.dtype), c[:, seen]
            else:
                v, inverse = np.unique(column, return_inverse=True)
                c = np.bincount((part * len(v) + inverse.ravel()) * N + Z,
                                minlength=P * len(v) * N).reshape(P, len(v), N)
            values.append(v)
            counts.append(c.astype(float))
        state = np.bincount(part * N + Z, minlength=P * N).reshape(P, N).astype(float)
        return [cls(values, [c[p] for c in counts], state[p]) for p in range(P)]

    def __add__(self, other: "ColumnCounts") -> "ColumnCounts":
        values, counts = [], []
        for va, ca, vb, cb in zip(self.values, self.counts, other.values, other.counts):
            v, c, _, _ = merge_keyed(va, ca, vb, cb)
            values.append(v)
            counts.append(c)
        return ColumnCounts(values, counts, self.state + other.state)

    def __neg__(self) -> "ColumnCounts":
        return self.scaled(-1.0)

    def scaled(self, factor: float) -> "ColumnCounts":
        """Every count times ``factor``."""
        return ColumnCounts(self.values, [factor * c for c in self.counts], factor * self.state)



def weighted_counts(index: np.ndarray, size: int, gamma: np.ndarray) -> np.ndarray:
    """c[i, z] = sum of gamma[k, z] over the rows k with index[k] == i, shape (size, N)."""
    return np.column_stack([np.bincount(index, weights=gamma[:, z], minlength=size)
                            for z in range(gamma.shape[1])]).reshape(size, gamma.shape[1])


class ColumnCounter(ExpectedCounter):
    """Expected per-column counts of fixed rows: each row adds its posterior to its value."""

    def __init__(self, outputs, V, mask):
        super().__init__(np.asarray(V, dtype=np.int64), np.arange(mask.shape[0], dtype=np.int64))
        self.values, self.inverse = [], []
        for j in range(outputs.shape[1]):
            v, inverse = np.unique(outputs[:, j], return_inverse=True)
            self.values.append(v)
            self.inverse.append(inverse.ravel())

    def count(self, gamma, pairs=None):
        counts = [weighted_counts(i, len(v), gamma) for v, i in zip(self.values, self.inverse)]
        return ColumnCounts(self.values, counts, gamma.sum(axis=0))


class IndependentOutputModel(CountingOutputModel, StorableOutputModel, PerSignalOutputModel,
                             OutputModel):
    """L = T[v, z, z'] prod_j P(w_j | z)^g: a frequency table per output column.

    ``output_model="independent"`` of :class:`StochasticAutomatonClassifier`.

    Parameters
    ----------
    pseudocount : float >= 0, default=1.0
        Added to every value of every column and to one "unseen" value that
        stands for any value not met in training, so an unseen value never
        zeroes the belief. ``0`` gives pure frequencies.

    Attributes
    ----------
    codes : ColumnCodes
        Per column, the values seen in training.
    probabilities : ndarray of shape (n_outputs, n_codes, n_states)
        P(w_j = code | z) at output weight 1; row ``len(values_j)`` of column j
        is the unseen value.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.automaton import IndependentOutputModel
    >>> X = np.array([[0, 1], [0, 1], [1, 0], [1, 0]])
    >>> clf = StochasticAutomatonClassifier(output_model=IndependentOutputModel(),
    ...                                     output_weight=1.0).fit(X, [0, 0, 1, 1])
    >>> clf.predict(X).tolist()
    [0, 0, 1, 1]
    """

    name = "independent"

    def __init__(self, pseudocount: float = 1.0):
        self.pseudocount = pseudocount

    def count(self, outputs, steps):
        return ColumnCounts.of(outputs, steps.Z, steps.n_states)

    def count_parts(self, outputs, steps, part, n_parts):
        return ColumnCounts.of_parts(outputs, steps.Z, steps.n_states,
                                     np.asarray(part, dtype=np.int64), n_parts)

    def expected_counter(self, outputs, V, mask):
        return ColumnCounter(outputs, V, mask)

    def fit_counts(self, counts, weight):
        seen = [c.sum(axis=1) > 0 for c in counts.counts]
        self.codes = ColumnCodes.from_values([v[s] for v, s in zip(counts.values, seen)])
        sizes = self.codes.sizes
        n_states = len(counts.state)
        n_codes = int(sizes.max()) + 1 if sizes.size else 1
        state = counts.state * weight
        pc = check_pseudocount(self.pseudocount)
        tables = np.zeros((len(sizes), n_codes, n_states))
        for j, size in enumerate(sizes):
            # size seen codes plus the unseen code, each with the pseudo-count
            denom = state + pc * (size + 1)
            out = np.zeros((size + 1, n_states))
            out[:size] = counts.counts[j][seen[j]] * weight
            tables[j, :size + 1] = np.divide(out + pc, denom,
                                             out=np.zeros((size + 1, n_states)),
                                             where=denom > 0)
        if tables.shape[0] == 0:
            tables = np.ones((0, 1, n_states))
        self._set_tables(floored(tables))
        return self

    def _set_tables(self, probabilities):
        self.probabilities = probabilities
        self.__dict__.pop("_weighted", None)

    def tables(self, weight: float = 1.0) -> np.ndarray:
        """The tables P(w_j | z)^g at output weight ``weight`` (the last weight's kept)."""
        weight = float(weight)
        if weight == 1.0:
            return self.probabilities
        kept = self.__dict__.get("_weighted")
        if kept is None or kept[0] != weight:
            kept = self._weighted = (weight, self.probabilities ** weight)
        return kept[1]

    def log_probability(self, codes: np.ndarray) -> np.ndarray:
        """log prod_j P(w_j | z) for rows of codes, shape (n, N), weight 1."""
        out = np.zeros((codes.shape[0], self.probabilities.shape[2]))
        with np.errstate(divide="ignore"):
            for j in range(codes.shape[1]):
                out += np.log(self.probabilities[j, codes[:, j]])
        return out

    def log_likelihood(self, outputs, V):
        return self.log_probability(self.codes.encode(outputs))

    def column_log_likelihoods(self, outputs):
        """log P(w_j | z) per row, output column and state, shape (n, n_outputs, N), weight 1."""
        codes = self.codes.encode(outputs)
        logs = self.__dict__.get("_log_tables")
        if logs is None or logs[0] is not self.probabilities:
            with np.errstate(divide="ignore"):
                logs = self._log_tables = (self.probabilities, np.log(self.probabilities))
        out = np.empty((codes.shape[0], codes.shape[1], self.probabilities.shape[2]))
        for j in range(codes.shape[1]):
            out[:, j] = logs[1][j][codes[:, j]]
        return out

    def frame(self, outputs, V, weight=1.0):
        return Frame(W=np.ascontiguousarray(self.codes.encode(outputs)), O=self.tables(weight))

    def online_encoder(self, weight=1.0):
        return _IndependentEncoder(self, weight)

    def fitted_attributes(self):
        return {"output_values_": self.codes.values,
                "emission_probabilities_": [self.probabilities[j, :size + 1]
                                            for j, size in enumerate(self.codes.sizes)]}

    # ------------------------------------------------------------ model file
    def to_arrays(self):
        arrays = {"probabilities": self.probabilities}
        for j, values in enumerate(self.codes.values):
            arrays[f"values_{j}"] = np.asarray(values, dtype=np.int64)
        return {"output_pseudocount": float(self.pseudocount)}, arrays

    @classmethod
    def from_arrays(cls, meta, arrays, *, n_states, n_inputs, n_outputs):
        pc = meta.get("output_pseudocount")
        if isinstance(pc, bool) or not isinstance(pc, (int, float)) or not 0 <= pc < np.inf:
            arrays.fail("the output model's 'output_pseudocount' must be a finite number >= 0")
        probs = arrays.array("probabilities", ndim=3)
        if probs.shape[0] != n_outputs or probs.shape[2] != n_states:
            arrays.fail(f"array 'probabilities' has shape {probs.shape}, expected "
                        f"({n_outputs}, n_codes, {n_states})")
        values = [arrays.array(f"values_{j}", kind="i", ndim=1) for j in range(n_outputs)]
        for j, v in enumerate(values):
            if v.size + 1 > probs.shape[1] or np.any(np.diff(v) <= 0):
                arrays.fail(f"array 'values_{j}' must be increasing, with a probability row "
                            "per value")
            arrays.check_probabilities("probabilities", probs[j, :v.size + 1], axis=0)
        model = cls(float(pc))
        model.codes = ColumnCodes.from_values(values)
        model._set_tables(probs)
        return model


class _IndependentEncoder(OnlineEncoder):
    """A row costs a few dictionary lookups."""

    def __init__(self, output_model, weight=1.0):
        super().__init__(output_model, weight)
        self.W = np.zeros((1, len(output_model.codes.values)), dtype=np.int64)
        self.O = output_model.tables(weight)

    def encode(self, outputs, v):
        self.W[0, :] = self.output_model.codes.encode_row(outputs)
        return self.W, self.O, 0.0
