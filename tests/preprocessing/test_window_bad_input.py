"""Bad parameters and bad input are clear errors, never NaN, a hang or a crash."""

import numpy as np
import pandas as pd
import pytest

from skautomata.preprocessing import WindowFeatures

X = np.arange(20.0).reshape(10, 2)


@pytest.mark.parametrize("kw, message", [
    (dict(windows=0), "windows"),
    (dict(windows=(5, 0)), "at least 1 row"),
    (dict(windows=(5, 2.5)), "integer"),
    (dict(windows=(5, 5)), "repeats a window"),
    (dict(windows=()), "empty"),
    (dict(statistics="median"), "statistics"),
    (dict(statistics=("mean", "median")), "unknown statistic 'median'"),
    (dict(statistics=("mean", "mean")), "repeats a statistic"),
    (dict(statistics=()), "empty"),
    (dict(min_periods=0), "min_periods"),
    (dict(min_periods=6), "exceeds the smallest window"),
    (dict(ddof=-1), "ddof"),
])
def test_bad_parameters(kw, message):
    with pytest.raises(ValueError, match=message):
        WindowFeatures(**kw).fit(X)


def test_sequence_ids_of_the_wrong_length():
    wf = WindowFeatures().fit(X)
    with pytest.raises(ValueError, match="sequence_ids has 9 entries but X has 10 rows"):
        wf.transform(X, sequence_ids=np.zeros(9))
    with pytest.raises(ValueError, match="sequence_ids has 11 entries"):
        WindowFeatures().fit_transform(X, sequence_ids=np.zeros(11))
    with pytest.raises(ValueError, match="missing value"):
        wf.transform(X, sequence_ids=[0, None] * 5)


def test_non_numeric_input():
    frame = pd.DataFrame({"speed": np.arange(4.0), "zone": ["a", "b", "c", "d"]})
    with pytest.raises(ValueError, match=r"numeric signals only \(non-numeric columns: "
                                         r"\['zone'\]\)"):
        WindowFeatures().fit(frame)
    with pytest.raises(ValueError, match="numeric signals only"):
        WindowFeatures().fit(np.array([["a", "b"]], dtype=object))


def test_infinite_values_and_wrong_widths():
    bad = X.copy()
    bad[3, 1] = np.inf
    with pytest.raises(ValueError, match="infinity"):
        WindowFeatures().fit_transform(bad)
    wf = WindowFeatures().fit(X)
    with pytest.raises(ValueError, match="features"):
        wf.transform(X[:, :1])
    with pytest.raises(Exception, match="not fitted"):
        WindowFeatures().transform(X)
