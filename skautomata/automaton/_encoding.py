"""Validation and encoding of the automaton's inputs: columns, levels, input codes, mask.

:class:`InputEncoding` is a mixin of the classifier: everything that turns X
and y into the integer arrays identification and the kernels take (the
output columns as levels or raw numbers, the input columns as one input code
per row in row-major order of their ranges), and the checks on the way.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np

from .._labels import check_class_labels, unlabelled_labels
from .._sequences import sequence_layout
from .._sklearn_compat import validate_data

# Beyond this many input values x states^2 the transition tables alone would
# take gigabytes: the input columns are then not discrete commands.
_MAX_TRANSITION_CELLS = 2**25


def _raise_quantise_first(exc: ValueError):
    """Re-raise scikit-learn's NaN error with the advice that fits an automaton."""
    if "NaN" in str(exc) and "Input X" in str(exc):
        raise ValueError("Input X contains NaN: the automaton takes integer-coded symbols, so "
                         "quantise first (OptimisedQuantiser gives NaN its own level), or use "
                         "an estimator output_model that reads NaN") from exc
    raise exc



class InputEncoding:
    """Mixin of the automaton: its rows validated and encoded.

    Needs ``input_features``, ``transition_mask``, ``class_weight`` and
    ``unlabelled`` parameters and an ``_output_spec()`` method; sets
    ``input_columns_``, ``output_columns_``, ``input_radices_`` and
    ``n_inputs_``.
    """

    def _takes_levels(self) -> bool:
        fitted = self.__dict__.get("behaviour_")
        spec = fitted.output_model if fitted is not None else self._output_spec()
        return spec.takes_levels


    @staticmethod
    def _as_levels(X: np.ndarray, what="X must hold integer-coded symbols (e.g. "
                   "OptimisedQuantiser levels)", columns=None) -> np.ndarray:
        if X.dtype.kind == "f":
            bad = ~np.isfinite(X) | (X != np.round(X)) | (np.abs(X) >= 2.0**62)
            if bad.any():
                i, j = np.argwhere(bad)[0]
                col = j if columns is None else columns[j]
                raise ValueError(f"{what}; X[{i}, {col}] = {X[i, j]!r} is not an integer "
                                 "(or lies outside the int64 range)")
        elif X.dtype.kind == "u" and X.size and X.max() >= 2**62:
            i, j = np.argwhere(X >= 2**62)[0]
            raise ValueError(f"{what}; X[{i}, {j}] = {X[i, j]} lies outside the int64 range")
        elif X.dtype.kind not in "biuf":
            raise ValueError(f"{what}; got dtype {X.dtype}")
        return X.astype(np.int64, copy=False)

    def _validate_X(self, X, reset):
        if self._takes_levels():
            try:
                X = validate_data(self, X, reset=reset, dtype="numeric")
            except ValueError as exc:
                _raise_quantise_first(exc)
            return self._as_levels(X)
        # raw signals: the output estimator validates its own columns
        X = validate_data(self, X, reset=reset, dtype="numeric", ensure_all_finite=False)
        X = np.asarray(X, dtype=np.float64)
        if not reset:
            cols = self.input_columns_
            self._as_levels(X[:, cols], "input columns must hold non-negative integers",
                            columns=cols)
        return X

    def _resolve_columns(self):
        n = self.n_features_in_
        if self.input_features is None:
            inputs = np.zeros(0, dtype=np.int64)
        else:
            spec = list(np.atleast_1d(np.asarray(self.input_features, dtype=object)))
            names = list(getattr(self, "feature_names_in_", []))
            inputs = []
            for item in spec:
                if isinstance(item, str):
                    if item not in names:
                        raise ValueError(f"input feature {item!r} is not a column of X "
                                         f"(columns: {names})")
                    inputs.append(names.index(item))
                elif (isinstance(item, (Integral, np.integer))
                      and not isinstance(item, (bool, np.bool_)) and 0 <= int(item) < n):
                    inputs.append(int(item))
                else:
                    raise ValueError(f"input_features entry {item!r} must be a column name "
                                     f"or an integer index in [0, {n})")
            inputs = np.unique(np.asarray(inputs, dtype=np.int64))
        outputs = np.setdiff1d(np.arange(n), inputs)
        return inputs, outputs

    def _input_levels(self, X: np.ndarray, levels=None) -> np.ndarray:
        values = X[:, self.input_columns_]
        if not (self._takes_levels() if levels is None else levels):
            values = self._as_levels(values, "input columns must hold non-negative integers",
                                     columns=self.input_columns_)
        return values

    def _encode_inputs(self, X: np.ndarray, levels=None) -> np.ndarray:
        if self.input_columns_.size == 0:
            # a single input value; calloc'd zeros, and the same array type as with inputs,
            # so the kernels compile once for both
            return np.zeros(X.shape[0], dtype=np.int64)
        values = self._input_levels(X, levels)
        bad = (values < 0) | (values >= self.input_radices_)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            self._raise_input_range(j, values[i, j], f" at row {i}")
        v = np.zeros(X.shape[0], dtype=np.int64)
        for j in range(values.shape[1]):
            v = v * self.input_radices_[j] + values[:, j]
        return v

    def _raise_input_range(self, j, value, where=""):
        raise ValueError(
            f"input column {self.input_columns_[j]} has value {value}{where}, outside the "
            f"input range [0, {self.input_radices_[j]}) known from training and "
            "transition_mask")

    def encode_row(self, row):
        """The output values and the input code of one row, without numpy.

        The online observer's lean per-row path, with the same checks as the
        batch methods: the row's length, and every input an integer within
        its range.

        Parameters
        ----------
        row : sequence of numbers
            One row of ``n_features_in_`` values, as the batch methods take them.

        Returns
        -------
        outputs : list
            The row's values of ``output_columns_``, in that order.
        input_code : int
            The row's input value v: its values of ``input_columns_`` read as the
            digits of a number in the radices ``input_radices_`` (0 without inputs).

        Raises
        ------
        ValueError
            A row of another length, or an input outside its range.

        Examples
        --------
        >>> import numpy as np
        >>> from skautomata import StochasticAutomatonClassifier
        >>> X = np.array([[0, 1], [1, 0], [2, 1], [0, 0], [1, 1], [2, 0]])
        >>> clf = StochasticAutomatonClassifier(input_features=[0]).fit(X, [0, 1, 1, 0, 1, 1])
        >>> clf.encode_row([2, 1])
        ([1], 2)
        """
        if len(row) != self.n_features_in_:
            raise ValueError(f"X has {len(row)} features, but {type(self).__name__} is "
                             f"expecting {self.n_features_in_} features as input")
        v = 0
        for j, (column, radix) in enumerate(zip(self._input_list, self._radix_list)):
            value = row[column]
            if not (0 <= value < radix and value == int(value)):
                self._raise_input_range(j, value)
            v = v * radix + int(value)
        return [row[c] for c in self._output_list], v

    def _outputs(self, X: np.ndarray) -> np.ndarray:
        return X if self.input_columns_.size == 0 else X[:, self.output_columns_]

    def _mask(self, n_inputs: int, n_states: int) -> np.ndarray:
        if self.transition_mask is None:
            return np.ones((n_inputs, n_states, n_states), dtype=bool)
        mask = np.asarray(self.transition_mask)
        if mask.dtype.kind not in "biuf" or not np.isin(mask, [0, 1]).all():
            raise ValueError("transition_mask must hold booleans (or 0/1)")
        mask = mask.astype(bool)
        if mask.shape == (n_states, n_states):
            mask = np.broadcast_to(mask, (n_inputs, n_states, n_states))
        if mask.shape != (n_inputs, n_states, n_states):
            raise ValueError(
                f"transition_mask must have shape ({n_states}, {n_states}) or "
                f"({n_inputs}, {n_states}, {n_states}) for {n_states} states and "
                f"{n_inputs} input values, got {np.shape(self.transition_mask)}")
        dead = ~mask.any(axis=2)
        if dead.any():
            v, z = np.argwhere(dead)[0]
            raise ValueError(f"transition_mask leaves state {self.classes_[z]!r} without any "
                             f"feasible successor under input {v}")
        return np.ascontiguousarray(mask)

    def _sample_weights(self, state_counts: np.ndarray) -> np.ndarray:
        """The weight of each state's steps, from the steps per state."""
        counts = np.asarray(state_counts, dtype=float)
        n_states = len(counts)
        if self.class_weight is None:
            return np.ones(n_states)
        if isinstance(self.class_weight, str):  # "balanced"; a state without steps: 1
            return np.divide(counts.sum(), n_states * counts, out=np.ones(n_states),
                             where=counts > 0)
        weights = np.ones(n_states)
        for label, w in self.class_weight.items():
            hit = np.flatnonzero(self.classes_ == label)
            if hit.size == 0:
                raise ValueError(f"class_weight names {label!r}, which is not a class")
            if not (isinstance(w, Real) and np.isfinite(w) and w > 0):
                raise ValueError(f"class_weight for {label!r} must be a finite positive "
                                 f"number, got {w!r}")
            weights[hit[0]] = w
        return weights

    def _set_input_ranges(self, X: np.ndarray, n_states: int, levels: bool) -> None:
        inputs = self._input_levels(X, levels)
        if inputs.size and inputs.min() < 0:
            raise ValueError("input columns must hold non-negative integers")
        radices = inputs.max(axis=0) + 1 if inputs.size else np.ones(0, dtype=np.int64)
        mask_spec = None if self.transition_mask is None else np.asarray(self.transition_mask)
        if mask_spec is not None and mask_spec.ndim == 3 and len(radices) == 1:
            radices = np.maximum(radices, mask_spec.shape[0])
        n_inputs = float(np.prod(radices.astype(float))) if radices.size else 1.0
        if n_inputs * n_states * n_states > _MAX_TRANSITION_CELLS:
            raise ValueError(
                f"the input columns {self.input_columns_.tolist()} span {n_inputs:.3g} input "
                f"values (maxima {(radices - 1).tolist()}); with {n_states} states the "
                "transition tables would not fit in memory. Inputs are discrete commands "
                "coded 0..M-1: recode them, or treat the column as an output")
        self.input_radices_ = radices.astype(np.int64)
        self.n_inputs_ = int(n_inputs)

    def _training_rows(self, X, y, sequence_ids, spec, *, reset):
        """Validated X (levels or raw numbers) and y in sequence-major order, and the layout."""
        try:
            X, y = validate_data(self, X, y, reset=reset, dtype="numeric",
                                 ensure_all_finite=spec.takes_levels)
        except ValueError as exc:
            _raise_quantise_first(exc)
        X = self._as_levels(X) if spec.takes_levels else np.asarray(X, dtype=np.float64)
        layout = sequence_layout(sequence_ids, X.shape[0])
        return layout.gather(X), layout.gather(y), layout

    @staticmethod
    def _classes_of(classes):
        classes = np.asarray(classes)
        if classes.dtype.kind == "f" and np.isnan(classes).any():
            raise ValueError(f"classes must not hold NaN, got {classes.tolist()!r}")
        try:
            check_class_labels(classes)
            unique = np.unique(classes)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"classes must be labels of one comparable type (all numbers or "
                             f"all strings), got {classes.tolist()!r} ({exc})") from None
        return unique

    def _label_codes(self, y):
        """Codes of labels y in ``classes_``; a label not among them is a ValueError."""
        y = np.asarray(y)
        if unlabelled_labels(y, self.unlabelled).any():
            raise ValueError(f"y marks unlabelled steps ({self.unlabelled!r}): partial_fit and "
                             "fit_partitioned take labelled steps only; fit learns from "
                             "unlabelled ones")
        try:
            code = np.searchsorted(self.classes_, y)
        except TypeError:  # labels of another type than the classes: none of them is one
            raise ValueError(f"y holds labels of type {type(y.ravel()[0]).__name__!r}, but the "
                             f"classes are {self.classes_.tolist()!r}") from None
        bad = (code >= len(self.classes_)) | (self.classes_[np.minimum(
            code, len(self.classes_) - 1)] != y)
        if bad.any():
            label = y[np.argmax(bad)].tolist()
            raise ValueError(f"y holds the label {label!r}, which is not among the classes "
                             f"{self.classes_.tolist()!r}")
        return code.astype(np.int64)
