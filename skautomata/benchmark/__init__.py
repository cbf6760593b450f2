"""Benchmark harness: the paper's comparison (Sec. 4.2) as a reusable tool.

* :class:`GaussianMixtureHMMClassifier` -- the supervised GHMM baseline
* :class:`LinearChainCRFClassifier` -- a linear-chain CRF baseline (offline; the
  optional extra ``pip install skautomata[crf]``)
* :func:`make_methods`, :class:`Method` -- the registry of compared methods, typed
* :class:`PerFrameClassifier`, :class:`SmoothedClassifier`,
  :class:`CalibratedSearchClassifier`, :class:`TunedOnceClassifier` -- a sequence
  model run frame by frame; a sequence model predicting with its offline smoother; an
  SVM tuned then calibrated inside the training fold; an over-time model whose SVM is
  tuned once
* :class:`WindowFeaturesClassifier` -- any method fed causal window features per sequence
  (the ``<method>_windows`` variants, ``make_methods(window_features=True)``)
* :func:`paper_splits`, :func:`sequence_splits` -- the two 5x2 protocols
* :func:`run_benchmark` -- folds x methods x repetitions through ``cross_validate``
  and joblib (or Dask), finished folds kept by ``joblib.Memory``
* :func:`run_scaling` -- the timing study of Fig. 15, planned by :func:`plan_scaling`
* :func:`write_report` -- Markdown, PNG figures, JSON and CSV
* :func:`benchmark_command` -- the main job of ``skautomata benchmark``: every data set
  of the run into one report folder (:func:`clear_report` removes an earlier one)

The metrics (:func:`expected_calibration_error`, :func:`paired_ttest_5x2cv`, ...)
live in :mod:`skautomata.metrics` and are re-exported here.
"""

from ..metrics import (
                       brier_score,
                       confusion_predicted_by_actual,
                       expected_calibration_error,
                       multiclass_log_loss,
                       paired_ttest_5x2cv,
                       pooled_reliability,
                       reliability_bins,
)
from ._crf import LinearChainCRFClassifier
from ._data import BenchmarkData, UserDataError, check_table, read_csv_table
from ._ghmm import GaussianMixtureHMMClassifier
from ._main_data import REAL_DATA, REAL_DATA_LEFT_OUT, default_method_names
from ._main_job import benchmark_command
from ._method import Method, MethodInfo, temporal_pairs
from ._methods import (
                       BUILTIN_METHODS,
                       DEFAULT_METHODS,
                       OFFLINE_METHODS,
                       ORCHARD_ADJACENCY,
                       ORCHARD_ZONES,
                       WINDOWED_METHODS,
                       make_methods,
                       orchard_transition_mask,
)
from ._protocols import (
                       Split,
                       blocked_splits,
                       contiguous_blocks,
                       fixed_size_blocks,
                       paper_splits,
                       sequence_splits,
)
from ._report import markdown_summary, offline_table, scaling_slopes, window_table, write_report
from ._report_folder import CHECKPOINT_NAME, DATASET_FOLDERS, MANIFEST_NAME, clear_report
from ._result import BenchmarkResult
from ._runner import BenchmarkWarning, run_benchmark
from ._scaling import plan_scaling, replicate_features, run_scaling, tile_rows
from ._wrappers import (
                       CalibratedSearchClassifier,
                       PerFrameClassifier,
                       SmoothedClassifier,
                       TunedOnceClassifier,
                       WindowFeaturesClassifier,
)

__all__ = [
    "BUILTIN_METHODS", "CHECKPOINT_NAME", "DATASET_FOLDERS", "DEFAULT_METHODS", "MANIFEST_NAME",
    "OFFLINE_METHODS", "ORCHARD_ADJACENCY", "ORCHARD_ZONES", "REAL_DATA", "REAL_DATA_LEFT_OUT",
    "WINDOWED_METHODS", "WindowFeaturesClassifier",
    "BenchmarkData", "BenchmarkResult", "BenchmarkWarning", "CalibratedSearchClassifier",
    "GaussianMixtureHMMClassifier", "LinearChainCRFClassifier", "Method", "MethodInfo",
    "PerFrameClassifier", "SmoothedClassifier", "Split", "TunedOnceClassifier",
    "UserDataError", "benchmark_command", "blocked_splits", "brier_score", "check_table",
    "clear_report", "confusion_predicted_by_actual", "contiguous_blocks",
    "default_method_names", "expected_calibration_error", "fixed_size_blocks", "make_methods",
    "markdown_summary", "multiclass_log_loss", "offline_table", "orchard_transition_mask",
    "paired_ttest_5x2cv", "paper_splits", "plan_scaling", "pooled_reliability", "read_csv_table",
    "reliability_bins", "replicate_features", "run_benchmark", "run_scaling", "scaling_slopes",
    "sequence_splits", "temporal_pairs", "tile_rows", "window_table", "write_report",
]
