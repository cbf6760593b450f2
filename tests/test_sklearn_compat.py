"""The cheaper validate_data gives what scikit-learn's gives: arrays, names, errors, warnings."""

import warnings

import numpy as np
import pandas as pd
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import validate_data as sklearn_validate_data

from skautomata._sklearn_compat import validate_data

DTYPES = ["int64", "float64", "int32", "int8", "uint8", "uint64", "float32", "bool"]


class _Estimator(ClassifierMixin, BaseEstimator):
    pass


def _outcome(validate, fit, later, fit_params, later_params):
    """What validating ``fit`` (reset) and then ``later`` (not reset) gives: the results,
    the names and width learnt, the error and the warnings."""
    estimator = _Estimator()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            results = [validate(estimator, *fit, **fit_params),
                       validate(estimator, *later, reset=False, **later_params)]
            error = None
        except (ValueError, TypeError) as exc:
            results, error = None, (type(exc), str(exc))
    learnt = (getattr(estimator, "n_features_in_", None),
              getattr(estimator, "feature_names_in_", None))
    return results, learnt, error, [(w.category, str(w.message)) for w in caught]


def _frame(draw, n_rows, n_columns):
    dtypes = draw(st.lists(st.sampled_from(DTYPES), min_size=n_columns, max_size=n_columns))
    if draw(st.booleans()):
        dtypes = [d if d != "bool" else "int64" for d in dtypes]  # the cheaper path
    names = draw(st.sampled_from(["str", "int", "mixed"]))
    columns = {}
    for j, dtype in enumerate(dtypes):
        values = draw(st.lists(st.integers(-3, 3), min_size=n_rows, max_size=n_rows))
        column = np.array(values)
        if dtype == "bool":
            column = column > 0
        elif dtype.startswith("uint"):
            column = np.abs(column).astype(dtype)
        else:
            column = column.astype(dtype)
        if dtype.startswith("float") and n_rows and draw(st.booleans()):
            column[0] = draw(st.sampled_from([np.nan, np.inf]))
        name = f"c{j}" if names == "str" or (names == "mixed" and j) else j
        columns[name] = column
    return pd.DataFrame(columns, index=np.arange(n_rows))


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_validate_data_equals_scikit_learns(data):
    draw = data.draw
    n_rows, n_columns = draw(st.integers(0, 6)), draw(st.integers(1, 4))
    fit = _frame(draw, n_rows, n_columns)
    later = draw(st.sampled_from(["same", "reordered", "renamed", "array", "narrower"]))
    other = _frame(draw, 3, n_columns) if later != "narrower" else _frame(draw, 3, 1)
    if later == "same":
        other.columns = fit.columns
    elif later == "reordered" and n_columns > 1:
        other.columns = fit.columns
        other = other[list(fit.columns[::-1])]
    elif later == "array":
        other = other.to_numpy()
    with_y = draw(st.booleans())
    y = np.arange(n_rows) % 2
    params = draw(st.sampled_from([{"dtype": "numeric"}, {"dtype": np.float64},
                                   {"dtype": np.float64, "ensure_all_finite": False}]))
    fit_args = (fit, y) if with_y else (fit,)
    ours = _outcome(validate_data, fit_args, (other,), params, params)
    theirs = _outcome(sklearn_validate_data, fit_args, (other,), params, params)
    assert ours[2] == theirs[2]        # the same error, or none
    assert ours[3] == theirs[3]        # the same warnings
    assert ours[1][0] == theirs[1][0]
    np.testing.assert_array_equal(ours[1][1], theirs[1][1])
    if theirs[0] is not None:
        for a, b in zip(ours[0], theirs[0]):
            for x, x_ref in zip(a if isinstance(a, tuple) else (a,),
                                b if isinstance(b, tuple) else (b,)):
                assert type(x) is type(x_ref) and x.dtype == x_ref.dtype
                np.testing.assert_array_equal(x, x_ref)


def test_a_frame_of_one_numeric_dtype_takes_the_cheaper_path(monkeypatch):
    """Guards the test above: the frames it draws do reach the cheaper path."""
    import skautomata._sklearn_compat as compat

    calls = []
    monkeypatch.setattr(compat, "check_array", lambda *a, **k: calls.append(a) or a[0])
    frame = pd.DataFrame({"a": [1.0, 2.0], "b": [3.0, 4.0]})
    compat.validate_data(_Estimator(), frame)
    assert len(calls) == 1 and isinstance(calls[0][0], np.ndarray)
    calls.clear()
    compat.validate_data(_Estimator(), frame.astype({"a": "int64"}))  # integers and floats
    assert len(calls) == 1 and calls[0][0].dtype == np.float64
    calls.clear()
    compat.validate_data(_Estimator(), frame.astype({"a": "bool"}))  # booleans: scikit-learn's
    assert calls == []
