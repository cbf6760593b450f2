"""Metrics and the 5x2cv tests against hand computations and scikit-learn."""

import numpy as np
import pytest
from scipy import stats
from sklearn.metrics import brier_score_loss, confusion_matrix, log_loss

import skautomata.benchmark
from skautomata import metrics
from skautomata.metrics import (brier_score, confusion_predicted_by_actual,
                                expected_calibration_error, multiclass_log_loss,
                                paired_ttest_5x2cv)


def test_ttest_on_hand_made_numbers():
    # differences p_ij = a - b, chosen by hand
    d = np.array([[0.04, 0.02], [0.01, 0.03], [0.00, 0.02], [0.05, 0.01], [0.02, 0.02]])
    b = np.full((5, 2), 0.7)
    a = b + d
    # s_i^2 = 2 * ((p_i1 - p_i2) / 2)^2 = (p_i1 - p_i2)^2 / 2
    s2 = np.array([0.02 ** 2, 0.02 ** 2, 0.02 ** 2, 0.04 ** 2, 0.0]) / 2
    t = 0.04 / np.sqrt(s2.sum() / 5)
    F = (d ** 2).sum() / (2 * s2.sum())
    r = paired_ttest_5x2cv(a, b)
    assert r["t"] == pytest.approx(t)
    assert r["p_t"] == pytest.approx(2 * (1 - stats.t.cdf(abs(t), 5)))
    assert r["F"] == pytest.approx(F)
    assert r["p_F"] == pytest.approx(1 - stats.f.cdf(F, 10, 5))
    assert r["mean_diff"] == pytest.approx(d.mean())
    # antisymmetric in its arguments
    assert paired_ttest_5x2cv(b, a)["t"] == pytest.approx(-t)


def test_ttest_degenerate_and_bad_shapes():
    same = np.full((5, 2), 0.8)
    assert np.isnan(paired_ttest_5x2cv(same, same)["t"])
    with pytest.raises(ValueError, match="shape"):
        paired_ttest_5x2cv(np.zeros((5, 3)), np.zeros((5, 3)))


def test_confusion_orientation_rows_predicted():
    y_true = ["a", "a", "a", "b"]
    y_pred = ["a", "b", "b", "b"]
    cm = confusion_predicted_by_actual(y_true, y_pred, ["a", "b"])
    # column "a" (actual a): 1 predicted a, 2 predicted b
    assert cm.tolist() == [[1, 0], [2, 1]]
    np.testing.assert_array_equal(cm, confusion_matrix(y_true, y_pred).T)


def test_probability_metrics_against_sklearn():
    rng = np.random.RandomState(0)
    p = rng.dirichlet(np.ones(3), size=50)
    y = rng.randint(3, size=50)
    assert multiclass_log_loss(y, p, [0, 1, 2]) == pytest.approx(log_loss(y, p, labels=[0, 1, 2]))
    # binary: sklearn's Brier is mean (p1 - y)^2; the two-column sum is twice that
    pb = np.column_stack([1 - p[:, 0], p[:, 0]])
    yb = (y == 0).astype(int)
    assert brier_score(yb, pb, [0, 1]) == pytest.approx(2 * brier_score_loss(yb, p[:, 0]))


def test_ece_hand_made():
    p = np.array([[0.95, 0.05], [0.95, 0.05], [0.65, 0.35], [0.35, 0.65]])
    y = [0, 1, 0, 1]
    # bin [0.9, 1.0]: 2 rows, confidence 0.95, accuracy 0.5 ; bin [0.6, 0.7): 2 rows,
    # confidence 0.65, accuracy 1.0
    expected = 0.5 * abs(0.5 - 0.95) + 0.5 * abs(1.0 - 0.65)
    assert expected_calibration_error(y, p, [0, 1]) == pytest.approx(expected)


def test_names_stay_importable_from_the_benchmark():
    for name in ("brier_score", "confusion_predicted_by_actual", "expected_calibration_error",
                 "multiclass_log_loss", "paired_ttest_5x2cv", "pooled_reliability",
                 "reliability_bins"):
        assert getattr(skautomata.benchmark, name) is getattr(metrics, name)


@pytest.mark.parametrize("module", ["_calibration", "_confusion", "_scores", "_significance"])
def test_docstring_examples_run(module):
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(f"skautomata.metrics.{module}"))
    assert result.attempted > 0 and result.failed == 0
