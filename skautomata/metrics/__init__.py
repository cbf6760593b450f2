"""Scores of probabilistic classifiers over folds, and the 5x2cv significance tests.

Everything here depends on numpy, scipy and scikit-learn only, and takes the
class order explicitly (``labels``), so that folds missing a class score alike.

* :func:`expected_calibration_error`, :func:`reliability_bins`,
  :func:`pooled_reliability` -- top-label calibration, poolable over folds
* :func:`brier_score`, :func:`multiclass_log_loss` -- proper scores of probabilities
* :func:`paired_ttest_5x2cv` -- Dietterich's 5x2cv t-test and Alpaydin's F-test
* :func:`confusion_predicted_by_actual` -- confusion counts, rows predicted
* :func:`sequence_scorer` -- scikit-learn scorers that score a sequence model per test
  sequence (``sequence_ids`` through metadata routing); :class:`SequenceIdsMissingError`
  when one is called without them
"""

from ._calibration import (
           expected_calibration_error,
           pooled_reliability,
           reliability_bins,
)
from ._confusion import confusion_predicted_by_actual
from ._scores import brier_score, multiclass_log_loss
from ._sequence_scorer import SequenceIdsMissingError, SequenceScorer, sequence_scorer
from ._significance import paired_ttest_5x2cv

__all__ = ["SequenceIdsMissingError", "SequenceScorer", "brier_score",
           "confusion_predicted_by_actual", "expected_calibration_error", "multiclass_log_loss",
           "paired_ttest_5x2cv", "pooled_reliability", "reliability_bins", "sequence_scorer"]
