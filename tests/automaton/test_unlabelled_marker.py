"""A marker of unlabelled steps that could mark nothing is refused, not turned into a class.

``unlabelled="-1"`` among integer labels (or ``-1`` among strings, ``True``, ``[-1]``,
NaN) equals no label: without the check the steps it was meant to mark become a
state of their own, silently.
"""

import numpy as np
import pytest

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata._sklearn_compat import InvalidParameterError


@pytest.fixture(scope="module")
def steps():
    rng = np.random.default_rng(0)
    y = np.repeat(rng.integers(0, 2, 20), 10)
    X = np.where(rng.random((len(y), 1)) < 0.8, y[:, None], 1 - y[:, None])
    y_marked = y.copy()
    y_marked[50:80] = -1
    return X, y_marked


@pytest.mark.parametrize("marker, match", [
    ("-1", "is a string but y holds numbers"),
    (True, "single label value"),
    ([-1], "single label value"),
    (np.nan, "must not be NaN"),
])
@pytest.mark.parametrize("estimator", [StochasticAutomatonClassifier, OptimisedQuantiser])
def test_a_marker_that_marks_nothing_is_refused(steps, marker, match, estimator):
    X, y = steps
    with pytest.raises(ValueError, match=match):
        estimator(unlabelled=marker).fit(X.astype(float), y)


def test_a_number_among_string_labels_is_refused_and_the_right_marker_works(steps):
    X, y = steps
    names = np.where(y == -1, "?", np.where(y == 0, "road", "row"))
    with pytest.raises(ValueError, match="is a number but y holds strings"):
        StochasticAutomatonClassifier(unlabelled=-1).fit(X, names)
    clf = StochasticAutomatonClassifier(unlabelled="?", output_weight=1.0).fit(X, names)
    assert clf.classes_.tolist() == ["road", "row"]  # the marker is never a class
    marked = StochasticAutomatonClassifier(unlabelled=-1, output_weight=1.0).fit(X, y)
    assert marked.classes_.tolist() == [0, 1]


def test_n_jobs_zero_is_refused_naming_it(steps):
    X, y = steps
    with pytest.raises(InvalidParameterError, match="n_jobs"):
        StochasticAutomatonClassifier(n_jobs=0).fit(X, np.abs(y))
    StochasticAutomatonClassifier(n_jobs=-2, output_weight=1.0).fit(X, np.abs(y))


def test_partial_fit_names_labels_of_another_type_and_nan_classes(steps):
    X, y = steps
    y = np.abs(y)
    model = StochasticAutomatonClassifier(output_weight=1.0).partial_fit(X[:50], y[:50],
                                                                         classes=[0, 1])
    with pytest.raises(ValueError, match="y holds labels of type 'str'"):
        model.partial_fit(X[50:60], np.array(["a"] * 10, dtype=object))
    with pytest.raises(ValueError, match="classes must not hold NaN"):
        StochasticAutomatonClassifier().partial_fit(X[:50], y[:50], classes=[0.0, 1.0, np.nan])
