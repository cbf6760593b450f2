"""
=====================================================
On the robot: streaming, a model file, a fault alarm
=====================================================

On the tractor the observer runs one frame at a time, from a model file, and
must say when its sensors stop making sense. This example

1. fits the paper's orchard pipeline on five tours of the built-in signal
   table and streams the sixth through a
   :class:`~skautomata.inference.RecursiveObserver`, one raw row at a time;
2. writes the model with :func:`~skautomata.inference.save_model` and reads it
   back with :func:`~skautomata.inference.load_model` (plain arrays and a
   checksum, nothing unpickled);
3. injects sensor faults with :func:`~skautomata.diagnosis.stick_signal` and
   raises alarms with the monitors of :mod:`skautomata.diagnosis`: the
   consistency monitor (is the observed sequence still likely under the
   model?), the stuck-signal monitor (does a signal repeat one value for
   longer than healthy data ever did?) and the mission monitor (is the robot
   confidently somewhere the plan does not say?).
"""

# %%
# The model
# ---------
# Tour 0 is held out. The input ``moving`` (1 moving, 0 standing still) passes
# through the quantiser and drives the automaton's transitions; with
# ``adjacency=None`` every zone change is allowed while moving. The whole tour
# is streamed (``n_rows = None``), with the faults from frame ``onset``.
import tempfile
import time
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from skautomata.automaton import RecoveryMode
from skautomata.datasets import load_orchard_signals
from skautomata.diagnosis import (ConsistencyMonitor, MissionMonitor, StuckSignalMonitor,
                                  detection_delay, plot_diagnosis, stick_signal,
                                  windowed_log_likelihood, zone_plan)
from skautomata.inference import RecursiveObserver, load_model, save_model
from skautomata.orchard import make_orchard_pipeline

n_rows, onset = None, 1000
# sphinx_gallery_start_ignore
import os  # noqa: E402

QUICK = bool(os.environ.get("SKAUTOMATA_DOCS_QUICK"))  # the documentation build
if QUICK:
    n_rows, onset = 800, 400
# sphinx_gallery_end_ignore

data = load_orchard_signals(as_frame=True)
signals = list(data.feature_names)
X = data.data.assign(moving=data.moving)
tours = np.asarray(data.sequence_id)
zones = np.asarray(data.target)
train = tours != 0
frame_period = float(np.median(np.diff(data.frame["time"][~train])))

model = make_orchard_pipeline(adjacency=None)          # output_weight="auto"
model.fit(X[train], zones[train], stochasticautomatonclassifier__sequence_ids=tours[train])
X_test, y_test = X[~train].iloc[:n_rows], zones[~train][:n_rows]
classes = model[-1].classes_
print(f"trained on {int(train.sum())} frames of tours 1-5; streaming {len(X_test)} frames "
      f"of tour 0 ({frame_period:.3f} s per frame)")

# %%
# Streaming, one frame at a time
# ------------------------------
# :class:`~skautomata.inference.RecursiveObserver` takes the whole fitted
# pipeline: each update gets one raw row (the five signals and the motion
# input), quantises it and runs one step of the causal observer.
observer = RecursiveObserver(model)
streamed = np.empty((len(X_test), len(classes)))
step_time = np.empty(len(X_test))
for k, row in enumerate(X_test.to_numpy()):
    start = time.perf_counter()
    streamed[k] = observer.update(row)
    step_time[k] = time.perf_counter() - start
batch = model.predict_proba(X_test)
print(f"streamed vs batch predict_proba: largest difference {np.abs(streamed - batch).max():.1e}")
print(f"last frame: zone {observer.state}, confidence {observer.confidence:.3f}; "
      f"accuracy over the stream {np.mean(classes[streamed.argmax(1)] == y_test):.3f}")
print(f"one update: median {1e6 * np.median(step_time):.0f} µs "
      f"(a 70 Hz laser gives {1e3 / 70:.1f} ms per frame)")

# %%
# A safe model file
# -----------------
# ``save_model`` writes the quantiser and the automaton as arrays with a JSON
# header and a SHA-256 checksum in one ``.npz``; ``load_model`` checks it and
# returns a ready observer.
with tempfile.TemporaryDirectory() as folder:
    path = save_model(model, Path(folder) / "orchard.npz")
    print(f"model file: {path.stat().st_size / 1024:.1f} kB")
    robot = load_model(path)
reloaded = np.array([robot.update(row).copy() for row in X_test.to_numpy()])
print(f"reloaded observer vs batch: largest difference {np.abs(reloaded - batch).max():.1e}")

# %%
# The monitors, set on healthy data
# ---------------------------------
# Every threshold comes from the five healthy training tours:
#
# * :class:`~skautomata.diagnosis.ConsistencyMonitor` flags a step as
#   *unlikely* when the mean of log P(w_k | past) over the last 10 steps falls
#   below a threshold set for 0.1 % of healthy steps (out of fold,
#   ``cv="sequence"``), and as *impossible* when the observer had to recover.
#   It watches the paper's automaton (``output_weight=1``): the tempered
#   default flattens the likelihood that this test reads.
# * :class:`~skautomata.diagnosis.StuckSignalMonitor` learns the longest run of
#   one repeated value of each signal.
warnings.simplefilter("ignore")            # recoveries from impossible steps are expected
paper = make_orchard_pipeline(adjacency=None, output_weight=1)
paper.fit(X[train], zones[train], stochasticautomatonclassifier__sequence_ids=tours[train])
consistency = ConsistencyMonitor(paper, window=10, false_alarm_rate=0.001, cv="sequence")
consistency.fit(X[train], zones[train], sequence_ids=tours[train])
stuck = StuckSignalMonitor().fit(data.data[train], sequence_ids=tours[train])
print(f"consistency threshold {consistency.threshold_:.3f}")
print("longest healthy run of one value:", dict(zip(stuck.columns_, stuck.max_run_.tolist())))

# %%
# Two faults
# ----------
# From frame ``onset`` on, the ground-plane signal ``y_gp`` either stays at
# its last reading (a camera pipeline that stopped updating) or is lost (NaN:
# no ground plane found any more).
frozen = stick_signal(X_test, "y_gp", onset)
lost = stick_signal(X_test, "y_gp", onset, value=np.nan)
healthy = {"consistency": consistency.monitor(X_test).flag,
           "stuck signal": stuck.monitor(X_test[signals]).flag}
for monitor, flag in healthy.items():
    print(f"healthy stream, {monitor} monitor: {int(flag.sum())} frames flagged "
          f"{np.flatnonzero(flag).tolist()[:10]}")

# %%
# The delay from the onset to the first flag that the healthy stream does not
# raise at the same frame (so that a flag the tour would have raised anyway
# does not count as a detection):
runs = {}
for fault, rows in [("y_gp frozen", frozen), ("y_gp lost (NaN)", lost)]:
    runs[fault] = {"consistency": consistency.monitor(rows).flag,
                   "stuck signal": stuck.monitor(rows[signals]).flag}
    for monitor, flag in runs[fault].items():
        delay = detection_delay(flag & ~healthy[monitor], onset, frame_period=frame_period)
        said = ("never flags it" if delay.steps is None else
                f"flags it after {delay.steps} frames ({delay.seconds:.1f} s)")
        print(f"{fault:16s} {monitor:13s} monitor {said}; {delay.flags_before} flags before "
              f"the onset, {delay.share_after:.1%} of the frames after")

# %%
# The consistency alarm on the robot
# ----------------------------------
# The same test, streamed: an observer of the paper's automaton, updated
# frame by frame on the stream with the lost ground plane; each frame's
# log-likelihood goes into a trailing window
# (:func:`~skautomata.diagnosis.windowed_log_likelihood` on the last 10
# values), and the alarm is on when the window's mean is below the
# monitor's threshold or the observer had to recover.
watcher = RecursiveObserver(paper)
history, alarm = [], np.zeros(len(lost), dtype=bool)
for k, row in enumerate(lost.to_numpy()):
    watcher.update(row)
    history.append(watcher.log_likelihood)
    score = windowed_log_likelihood(np.array(history[-10:]), 10)[-1]
    alarm[k] = score < consistency.threshold_ or watcher.last_mode != RecoveryMode.NORMAL
batch_flag = runs["y_gp lost (NaN)"]["consistency"]
print(f"streamed alarm equals the monitor's flags on {np.mean(alarm == batch_flag):.1%} "
      f"of the frames; first alarm after the onset at frame "
      f"{next((k for k in np.flatnonzero(alarm) if k >= onset), None)}")

# %%
# The mission
# -----------
# :class:`~skautomata.diagnosis.MissionMonitor` follows a planned sequence of
# zones with the belief and raises an alarm when the robot is confidently (0.9
# for 5 frames) in a zone that is neither the current nor the next planned
# one. With the true plan of the tour (:func:`~skautomata.diagnosis.zone_plan`,
# ``max_skip=1`` lets a short zone pass unconfirmed) and with a wrong one,
# dense and sparse trees swapped:
plan = [int(z) for z in zone_plan(y_test)]
wrong_plan = [{3: 4, 4: 3}.get(z, z) for z in plan]
mission = {}
for name, this_plan in [("true plan", plan), ("wrong plan", wrong_plan)]:
    mission[name] = MissionMonitor(this_plan, max_skip=1).run(batch, classes)
    onsets = mission[name].onsets
    first = f"first at {onsets[0] * frame_period:.1f} s" if len(onsets) else "none"
    print(f"{name} {this_plan}: {len(onsets)} alarms ({first}); "
          f"plan completed: {bool(mission[name].completed[0])}")

# %%
# The picture
# -----------
# The tempered belief on the stream with the lost ground plane, the true zone
# in the band on top, and one row of ticks per flag under it (the mission
# monitor with the wrong plan, on this belief); the dashed line is the fault's
# onset.
belief = model.predict_proba(lost)
t = np.arange(len(lost)) * frame_period
lost_run = consistency.monitor(lost)
display = plot_diagnosis(
    belief, classes,
    {"unlikely": lost_run.unlikely, "impossible": lost_run.impossible,
     "stuck signal": runs["y_gp lost (NaN)"]["stuck signal"],
     "mission, wrong plan": MissionMonitor(wrong_plan, max_skip=1).run(belief, classes).alarm},
    y_true=y_test, time=t)
display.ax_.axvline(onset * frame_period, color="k", ls="--", lw=1)
display.ax_.set(xlabel="time (s)", title=f"tour 0, y_gp lost from {onset * frame_period:.0f} s")
display.figure_.set_size_inches(10, 4.5)
display.figure_.tight_layout()

# %%
# The consistency score (trailing mean of the log-likelihood) on the healthy
# stream and on the two faulty ones, against the threshold:
fig, ax = plt.subplots(figsize=(10, 3))
for label, rows, colour in [("healthy", X_test, "C0"), ("y_gp frozen", frozen, "C1"),
                            ("y_gp lost (NaN)", lost, "C3")]:
    ax.plot(t, consistency.monitor(rows).score, color=colour, lw=0.8, label=label)
ax.axhline(consistency.threshold_, color="k", lw=0.8, label="threshold")
ax.axvline(onset * frame_period, color="k", ls="--", lw=1)
ax.set(xlabel="time (s)", ylabel="mean log P(w | past), 10 frames", title="consistency score")
ax.legend(fontsize=7, loc="lower left")
fig.tight_layout()
plt.show()
