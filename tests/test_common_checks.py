"""scikit-learn's common estimator checks, with the few that cannot hold for a sequence model."""

from sklearn.utils.estimator_checks import parametrize_with_checks

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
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
    # scikit-learn 1.10 and later
    "check_positive_only_tag_during_fit": (
        "feeds centred continuous features; the automaton takes integer-coded symbols "
        "(negative ones too) and rejects non-integer values with a clear error"),
}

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
