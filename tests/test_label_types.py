"""Labels mixing strings and numbers are refused as scikit-learn's ``unique_labels`` refuses
them ("Mix of label input types"), naming y, by every estimator that takes labels.

Without the check NumPy turns the list ``[0, "a"]`` into the strings ``["0", "a"]`` (the
class 0 silently becomes "0"), and an object array of both fails in a sort.
"""

import numpy as np
import pandas as pd
import pytest
from sklearn.utils.multiclass import unique_labels

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.model_selection import SequenceModelSelector

N = 60
X = np.tile([[0], [1], [2]], (N // 3, 1))
IDS = np.repeat(np.arange(6), N // 6)


def _mixed(kind):
    labels = [0, "road"] * (N // 2)
    if kind == "list":
        return labels
    if kind == "object":
        return np.array(labels, dtype=object)
    return pd.Series(labels, dtype=object)


FITS = {
    "automaton": lambda y: StochasticAutomatonClassifier(output_weight=1.0).fit(X, y),
    "automaton-marked": lambda y: StochasticAutomatonClassifier(
        output_weight=1.0, unlabelled="?").fit(X, y),
    "partial_fit": lambda y: StochasticAutomatonClassifier(output_weight=1.0).partial_fit(
        X, y, classes=[0, 1]),
    "quantiser": lambda y: OptimisedQuantiser().fit(X.astype(float), y),
    "selector": lambda y: SequenceModelSelector(
        {"automaton": StochasticAutomatonClassifier(output_weight=1.0)}).fit(
        X, y, sequence_ids=IDS),
}


def test_the_reference_scikit_learn_message():
    with pytest.raises(ValueError, match="Mix of label input types"):
        unique_labels([0, "road"])


@pytest.mark.parametrize("kind", ["list", "object", "series"])
@pytest.mark.parametrize("how", list(FITS))
def test_mixed_label_types_are_refused_naming_y(how, kind):
    with pytest.raises(ValueError, match=r"Mix of label input types \(string and number\) in "
                                         r"y: 'road' and 0"):
        FITS[how](_mixed(kind))


def test_partial_fit_names_mixed_classes():
    # np.asarray([0, "road"]) would be the strings ['0', 'road']: the class 0 lost
    with pytest.raises(ValueError, match="Mix of label input types .* in classes"):
        StochasticAutomatonClassifier().partial_fit(X, np.zeros(N, int), classes=[0, "road"])


def test_a_numeric_marker_among_string_labels_is_not_a_mix():
    """An object y of strings whose unlabelled steps are marked -1 holds one label type."""
    y = np.array(["road", "row"] * (N // 2), dtype=object)
    y[10:20] = -1
    model = StochasticAutomatonClassifier(unlabelled=-1, output_weight=1.0,
                                          unlabelled_weight=1.0).fit(X, y)
    assert model.classes_.tolist() == ["road", "row"]
    assert set(model.predict(X)) <= {"road", "row"}


@pytest.mark.parametrize("how", ["automaton", "quantiser", "selector"])
def test_one_label_type_in_an_object_array_is_accepted(how):
    y = np.array(["road", "row", "row"] * (N // 3), dtype=object)
    assert FITS[how](y).classes_.tolist() == ["road", "row"]
