"""Diagnosis and alarms on top of a fitted automaton.

Everything here uses only the public API of a fitted
:class:`~skautomata.StochasticAutomatonClassifier` or of a Pipeline ending in
one (``filter()``: belief, per-step log-likelihood, recovered rows).

* :class:`ConfidentDecision` -- report a state only when its probability
  clears a threshold chosen for a target false-alarm rate, else "uncertain";
  :func:`decision_report` (false alarms, missed detections, decision delay),
  :func:`decision_curve` (rates against the threshold).
* :class:`ConsistencyMonitor` -- quantised-system consistency (Lunze,
  Schroeder): flag steps whose input/output sequence is unlikely (windowed
  log-likelihood below its healthy range) or impossible (the observer
  recovered); :func:`detection_delay`.
* :class:`StuckSignalMonitor` -- a raw signal repeating one value for longer
  than healthy data ever do (a frozen sensor the automaton finds plausible).
* :class:`MissionMonitor` -- follow a planned zone sequence with the belief
  and alarm when the robot is confidently elsewhere; :func:`zone_plan`.
* fault injection -- :func:`freeze_laser`,
  :func:`blind_camera` (raw recording), :func:`stick_signal` (signal table).
* :func:`held_out_filter` -- out-of-fold beliefs and log-likelihoods over
  whole sequences, to fit the thresholds on data the model has not seen;
  :func:`split_by_sequence` (its folds), :func:`fit_on_sequences` and
  :func:`run_filter` (fit, and filter raw rows with, an automaton or a
  Pipeline ending in one).
* :func:`plot_diagnosis` -- the belief with the flags under it.

A sequence is the set of rows sharing one ``sequence_ids`` value, in row
order; its rows need not be contiguous.
"""

from ._model import fit_on_sequences, held_out_filter, run_filter, split_by_sequence
from ._plot import plot_diagnosis
from .consistency import ConsistencyMonitor, detection_delay, windowed_log_likelihood
from .decisions import ConfidentDecision, decide, decision_curve, decision_report
from .faults import blind_camera, freeze_laser, stick_signal
from .mission import MissionMonitor, zone_plan
from .stuck import StuckSignalMonitor, repeat_runs

__all__ = [
    "ConfidentDecision", "ConsistencyMonitor", "MissionMonitor", "StuckSignalMonitor",
    "blind_camera", "decide", "decision_curve", "decision_report", "detection_delay",
    "fit_on_sequences", "freeze_laser", "held_out_filter", "plot_diagnosis", "repeat_runs",
    "run_filter", "split_by_sequence", "stick_signal", "windowed_log_likelihood", "zone_plan",
]
