"""Missing sequence ids are errors naming the row, never a silent merge of sequences."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skautomata import StochasticAutomatonClassifier
from skautomata._sequences import sequence_layout


@pytest.mark.parametrize("ids, first_bad", [
    ([None, 1, 1, 2, 2, None], 0),
    ([1, 1, np.nan, 2, 2, 2], 2),
    (["a", "a", None, "b", "b", "b"], 2),
    ([1, 1, 2, 2, pd.NA, 2], 4),
])
def test_missing_ids_in_object_arrays_are_errors(ids, first_bad):
    ids = np.array(ids, dtype=object)
    with pytest.raises(ValueError, match=f"missing value.*row {first_bad}"):
        sequence_layout(ids, len(ids))


def test_missing_ids_in_a_pandas_column_and_infinite_float_ids():
    with pytest.raises(ValueError, match="row 0"):
        sequence_layout(pd.Series([None, 1, 1, 2, 2, None]), 6)  # object dtype
    with pytest.raises(ValueError, match="row 3"):
        sequence_layout(np.array([1.0, 1.0, 2.0, np.inf, 2.0]), 5)


def test_fit_refuses_none_ids_instead_of_joining_rows_0_and_5():
    X = np.array([[0], [1], [0], [1], [0], [1]])
    y = np.array([0, 1, 0, 1, 0, 1])
    with pytest.raises(ValueError, match="sequence_ids contains .*missing"):
        StochasticAutomatonClassifier().fit(X, y, sequence_ids=np.array([None, 1, 1, 2, 2, None],
                                                                       dtype=object))


def test_valid_object_ids_still_work():
    lay = sequence_layout(np.array([3, 1, 1, 3], dtype=object), 4)
    assert lay.order.tolist() == [0, 3, 1, 2]
    lay = sequence_layout(np.array(["b", "a", "b"], dtype=object), 3)
    assert lay.labels.tolist() == ["b", "a"]


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(0, 4), min_size=1, max_size=40))
def test_layout_of_any_ids_is_first_appearance_order_in_row_order(ids):
    """Contiguous runs (no sort) and interleaved ids (sorted) give the same kind of layout:
    sequences numbered by first appearance, each sequence's rows in row order."""
    ids = np.array(ids)
    layout = sequence_layout(ids, len(ids))
    labels = list(dict.fromkeys(ids.tolist()))  # first appearance
    assert layout.labels.tolist() == labels
    for s, label in enumerate(labels):
        rows = layout.order[layout.starts[s]:layout.starts[s + 1]]
        np.testing.assert_array_equal(rows, np.flatnonzero(ids == label))
    assert layout.is_identity == bool(np.all(np.diff(layout.order) > 0))
