"""restore_automaton: the fitted automaton of given parts, and a clear error on bad parameters."""

import copy

import numpy as np
import pytest

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import restore_automaton


@pytest.fixture(scope="module")
def fitted():
    rng = np.random.default_rng(0)
    y = np.repeat([0, 1, 2, 1, 0], 40)
    X = np.column_stack([rng.integers(0, 2, len(y)),
                         np.where(rng.random(len(y)) < 0.8, y, rng.integers(0, 3, len(y)))])
    clf = StochasticAutomatonClassifier(input_features=[0], output_weight=0.7,
                                        temporal_strength=0.5).fit(X, y)
    return clf, X


def _parts(clf):
    return dict(classes=clf.classes_, input_columns=clf.input_columns_,
                output_columns=clf.output_columns_, input_radices=clf.input_radices_,
                transition=clf.transition_matrix_, initial=clf.initial_distribution_,
                output_model=copy.deepcopy(clf.behaviour_.output_model),
                output_weight=clf.output_weight_, temporal_strength=clf.temporal_strength_)


def test_the_restored_automaton_is_the_fitted_one(fitted):
    clf, X = fitted
    again = restore_automaton({"input_features": [0]}, **_parts(clf))
    np.testing.assert_allclose(again.predict_proba(X), clf.predict_proba(X), rtol=0, atol=1e-12)
    assert again.encode_row(X[3].tolist()) == clf.encode_row(X[3].tolist())
    assert again.get_params()["input_features"] == [0]


@pytest.mark.parametrize("params, match", [
    ({"not_a_parameter": 1}, "not_a_parameter"),
    ({"cv": 1}, "invalid parameters.*'cv'"),
    ({"output_model": "pickle"}, "invalid parameters.*'output_model'"),
])
def test_a_bad_parameter_is_a_value_error(fitted, params, match):
    clf, _ = fitted
    with pytest.raises(ValueError, match=match):
        restore_automaton(params, **_parts(clf))


def test_encode_row_checks_the_row_as_the_batch_methods_do(fitted):
    clf, X = fitted
    assert clf.encode_row([1, 2]) == ([2], 1)
    with pytest.raises(ValueError, match="features"):
        clf.encode_row([1, 2, 3])
    with pytest.raises(ValueError, match="input column 0"):
        clf.encode_row([2, 0])
    with pytest.raises(ValueError, match="input column 0"):
        clf.predict_proba(np.array([[2, 0]]))
