"""Benchmark harness: the paper's comparison (Sec. 4.2) as a reusable tool.

* :class:`GaussianMixtureHMMClassifier` -- the supervised GHMM baseline
* :func:`make_methods` -- the registry of compared methods
* :class:`PerFrameClassifier`, :class:`CalibratedSearchClassifier`,
  :class:`TunedOnceClassifier` -- a sequence model run frame by frame; an SVM tuned
  then calibrated inside the training fold; an over-time model whose SVM is tuned once
* :func:`paper_splits`, :func:`sequence_splits` -- the two 5x2 protocols
* :func:`run_benchmark` -- folds x methods x repetitions through joblib/Dask
* :func:`run_scaling` -- the timing study of Fig. 15
* :func:`paired_ttest_5x2cv` -- Dietterich's 5x2cv paired t-test
* :func:`write_report` -- Markdown, PNG figures, JSON and CSV
"""

from ._data import BenchmarkData, UserDataError, check_table, read_csv_table
from ._ghmm import GaussianMixtureHMMClassifier
from ._methods import (BUILTIN_METHODS, DEFAULT_METHODS, ORCHARD_ADJACENCY, ORCHARD_ZONES, Method,
                       make_methods, orchard_transition_mask, temporal_pairs)
from ._metrics import (brier_score, confusion_predicted_by_actual, expected_calibration_error,
                       multiclass_log_loss, paired_ttest_5x2cv, pooled_reliability,
                       reliability_bins)
from ._protocols import (Split, blocked_splits, contiguous_blocks, fixed_size_blocks, paper_splits,
                         sequence_splits)
from ._report import markdown_summary, scaling_slopes, write_report
from ._runner import BenchmarkResult, run_benchmark
from ._scaling import replicate_features, run_scaling, tile_rows
from ._wrappers import CalibratedSearchClassifier, PerFrameClassifier, TunedOnceClassifier

__all__ = [
    "BenchmarkData", "UserDataError", "check_table", "read_csv_table", "markdown_summary",
    "scaling_slopes", "write_report", "replicate_features", "run_scaling", "tile_rows",
    "BenchmarkResult", "DEFAULT_METHODS", "GaussianMixtureHMMClassifier", "Method",
    "ORCHARD_ADJACENCY", "ORCHARD_ZONES", "Split", "blocked_splits", "brier_score",
    "confusion_predicted_by_actual", "contiguous_blocks", "expected_calibration_error",
    "fixed_size_blocks", "make_methods", "multiclass_log_loss", "orchard_transition_mask",
    "paired_ttest_5x2cv", "paper_splits", "run_benchmark", "sequence_splits",
    "BUILTIN_METHODS", "CalibratedSearchClassifier", "PerFrameClassifier", "temporal_pairs",
    "TunedOnceClassifier",
    "pooled_reliability", "reliability_bins",
]
