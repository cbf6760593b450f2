"""Diagnosis and alarms on top of a fitted automaton (issue 11).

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
* :mod:`~skautomata.diagnosis.faults` -- :func:`freeze_laser`,
  :func:`blind_camera` (raw recording), :func:`stick_signal` (signal table).
* :func:`held_out_filter` -- out-of-fold beliefs and log-likelihoods over
  whole sequences, to fit the thresholds on data the model has not seen.
* :func:`plot_diagnosis` -- the belief with the flags under it.
"""

from ._model import held_out_filter
from ._plot import plot_diagnosis
from .consistency import ConsistencyMonitor, detection_delay, windowed_log_likelihood
from .decisions import ConfidentDecision, decide, decision_curve, decision_report
from .faults import blind_camera, freeze_laser, stick_signal
from .mission import MissionMonitor, zone_plan
from .stuck import StuckSignalMonitor, repeat_runs

__all__ = ["ConfidentDecision", "ConsistencyMonitor", "MissionMonitor", "blind_camera",
           "decide", "decision_curve", "decision_report", "detection_delay", "freeze_laser",
           "held_out_filter", "plot_diagnosis", "repeat_runs", "stick_signal",
           "StuckSignalMonitor", "windowed_log_likelihood",
           "zone_plan"]
