"""A marker of unlabelled steps that could mark nothing is refused, not turned into a class.

``unlabelled="-1"`` among integer labels (or ``-1`` among strings, ``True``, ``[-1]``,
NaN) equals no label: without the check the steps it was meant to mark become a
state of their own, silently.
"""

import warnings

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


@pytest.mark.parametrize("classes, marker", [([0, 1, 2], 2), ([0.0, 1.0, -1.0], -1),
                                             (["road", "row", "?"], "?")])
def test_partial_fit_refuses_a_marker_that_is_one_of_the_classes_naming_both(classes, marker):
    """Steps equal to the marker are unlabelled, so that class could never be learnt."""
    X = np.zeros((4, 1), dtype=int)
    y = np.array(classes[:2] * 2, dtype=np.asarray(classes).dtype)
    with pytest.raises(ValueError, match=r"unlabelled=.* is among classes=\[") as raised:
        StochasticAutomatonClassifier(unlabelled=marker).partial_fit(X, y, classes=classes)
    assert repr(marker) in str(raised.value)
    # without the marker the same classes are all learnt
    model = StochasticAutomatonClassifier(output_weight=1.0).partial_fit(X, y, classes=classes)
    assert sorted(model.classes_.tolist()) == sorted(classes)


def test_partial_fit_refuses_a_marker_of_another_kind_than_the_classes():
    X = np.zeros((4, 1), dtype=int)
    with pytest.raises(ValueError, match="is a string but classes holds numbers"):
        StochasticAutomatonClassifier(unlabelled="?").partial_fit(X, [0, 1, 0, 1],
                                                                  classes=[0, 1])


def _one_class_fits(steps):
    X, y = steps
    one = np.zeros_like(y)
    marked = np.where(y == -1, -1, 0)  # labelled steps of one state, unlabelled ones between
    single = np.full_like(y, -1)
    single[0] = 0                      # a single labelled step
    automaton = StochasticAutomatonClassifier(output_weight=1.0)
    return {
        "fit": lambda: automaton.fit(X, one),
        "fit-one-labelled-state": lambda: StochasticAutomatonClassifier(
            unlabelled=-1, output_weight=1.0, unlabelled_weight=1.0).fit(X, marked),
        "fit-one-labelled-step": lambda: StochasticAutomatonClassifier(
            unlabelled=-1, output_weight=1.0, unlabelled_weight=1.0).fit(X, single),
        "partial_fit": lambda: StochasticAutomatonClassifier(output_weight=1.0).partial_fit(
            X, one, classes=[0]),
        "quantiser": lambda: OptimisedQuantiser().fit(X.astype(float), one),
        "quantiser-unlabelled": lambda: OptimisedQuantiser(unlabelled=-1).fit(X.astype(float),
                                                                              marked),
    }


@pytest.mark.parametrize("how", ["fit", "fit-one-labelled-state", "fit-one-labelled-step",
                                 "partial_fit", "quantiser", "quantiser-unlabelled"])
def test_one_class_is_fitted_as_today_but_said_aloud(steps, how):
    """One class gives a model of that class alone (as scikit-learn's trees and naive Bayes
    do), and a warning: with unlabelled steps every one of them silently got that class."""
    X, _ = steps
    with pytest.warns(UserWarning, match="one class only, 0: .*at least two classes"):
        model = _one_class_fits(steps)[how]()
    assert model.classes_.tolist() == [0]
    if hasattr(model, "predict"):
        assert (model.predict(X) == 0).all()


def test_two_classes_give_no_one_class_warning(steps):
    X, y = steps
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        StochasticAutomatonClassifier(unlabelled=-1, output_weight=1.0,
                                      unlabelled_weight=1.0).fit(X, y)
        OptimisedQuantiser(unlabelled=-1).fit(X.astype(float), y)
    assert not [w for w in caught if "one class only" in str(w.message)]
