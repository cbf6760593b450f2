"""scikit-learn's common estimator checks, with the few that cannot hold for a sequence model."""

from sklearn.datasets import load_iris
from sklearn.utils.estimator_checks import _enforce_estimator_tags_X, parametrize_with_checks

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata._sklearn_compat import SKLEARN_VERSION
from skautomata.preprocessing import WindowFeatures

_SEQUENCE_MODEL = {
    "check_methods_subset_invariance": (
        "a sequence model: the causal belief at a row depends on the rows before it, "
        "so predicting on a subset of rows changes the answer"),
    "check_methods_sample_order_invariance": (
        "a sequence model: reordering rows reorders time, which changes every belief"),
    "check_class_weight_classifiers": (
        "feeds continuous features; the automaton takes integer-coded symbols "
        "(quantise first) and rejects non-integer values with a clear error"),
}


def _positive_only_check_failure():
    """Why scikit-learn's positive-only check fails for the automaton, or None if it passes.

    The check centres iris on the estimator's input: integers for a categorical estimator
    (1.7 to 1.9, which the automaton takes), fractions where the input stays float (1.10),
    and on 1.6 it subtracts the float mean from its integers in place, which numpy refuses.
    """
    X = _enforce_estimator_tags_X(StochasticAutomatonClassifier(), load_iris().data)
    if X.dtype.kind == "f":
        return ("feeds centred continuous features; the automaton takes integer-coded symbols "
                "(negative ones too) and rejects non-integer values with a clear error")
    if SKLEARN_VERSION < (1, 7):
        return ("scikit-learn 1.6's check subtracts a float mean in place from the integer "
                "symbols it made for a categorical estimator: numpy's casting error, before fit")
    return None


if _positive_only_check_failure() is not None:
    _SEQUENCE_MODEL["check_positive_only_tag_during_fit"] = _positive_only_check_failure()


_WINDOW_FEATURES = {
    "check_methods_subset_invariance": (
        "causal windows: a row's features use the rows before it, so transforming a "
        "subset of rows changes them"),
    "check_methods_sample_order_invariance": (
        "causal windows: reordering rows reorders time, which changes every window"),
}

EXPECTED_FAILED = {StochasticAutomatonClassifier: _SEQUENCE_MODEL,
                   WindowFeatures: _WINDOW_FEATURES}


@parametrize_with_checks(
    [OptimisedQuantiser(), OptimisedQuantiser(encode="posterior"),
     StochasticAutomatonClassifier(),
     StochasticAutomatonClassifier(output_model="independent"),
     WindowFeatures(), WindowFeatures(windows=3, statistics=("min", "max", "ewm"))],
    expected_failed_checks=lambda est: EXPECTED_FAILED.get(type(est), {}))
def test_sklearn_compatible(estimator, check):
    check(estimator)
