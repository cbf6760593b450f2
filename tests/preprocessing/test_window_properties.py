"""Random sequences, ids, windows and missing values: WindowFeatures is pandas, per sequence."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from window_reference import pandas_window_features

from skautomata.preprocessing import WindowFeatures

STATISTICS = ("mean", "std", "min", "max", "diff", "ewm")


@st.composite
def cases(draw):
    n = draw(st.integers(1, 80))
    n_sequences = draw(st.integers(1, 5))
    seed = draw(st.integers(0, 2**32 - 1))
    windows = draw(st.lists(st.integers(1, 12), min_size=1, max_size=3, unique=True))
    statistics = draw(st.lists(st.sampled_from(STATISTICS), min_size=1, max_size=6,
                               unique=True))
    min_periods = draw(st.one_of(st.none(), st.integers(1, min(windows))))
    missing = draw(st.sampled_from([0.0, 0.2, 0.6]))
    # small integers repeat, so constant windows and ties of min and max come up often
    integers = draw(st.booleans())
    ddof = draw(st.integers(0, 2))
    return n, n_sequences, seed, windows, statistics, min_periods, missing, integers, ddof


@settings(max_examples=150, deadline=None)
@given(cases())
def test_matches_pandas_per_sequence(case):
    n, n_sequences, seed, windows, statistics, min_periods, missing, integers, ddof = case
    rng = np.random.default_rng(seed)
    X = rng.integers(-3, 4, size=(n, 2)).astype(float) if integers else \
        rng.normal(size=(n, 2)) * 5
    X[rng.random(X.shape) < missing] = np.nan
    ids = rng.integers(0, n_sequences, n)
    kw = dict(windows=windows, statistics=statistics, min_periods=min_periods, ddof=ddof)
    ours = WindowFeatures(**kw).fit_transform(X, sequence_ids=ids)
    reference = pandas_window_features(X, ids, **kw)
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(reference))
    # pandas' running sums can leave 1e-8 in the spread of a window of equal values
    np.testing.assert_allclose(ours, reference, rtol=1e-9, atol=1e-7)
