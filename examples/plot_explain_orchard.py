"""
=========================================
Why does the robot think it is somewhere?
=========================================

The automaton's belief is a sum of exact terms: what the transitions
predicted from the step before, and one term per perception signal. This
example

1. fits the orchard pipeline with the independent output model (one
   frequency table per signal) on five of the six simulated tours of the
   built-in signal table;
2. explains the held-out tour with :func:`~skautomata.inference.explain`:
   the evidence of every zone change, in words and in an
   :class:`~skautomata.plotting.EvidenceDisplay`;
3. sticks one signal at a value with :func:`~skautomata.diagnosis.stick_signal`
   and shows how the evidence names the sensor behind the wrong zone.
"""

# %%
# The model and its explanation
# -----------------------------
# The whole held-out tour is explained (``n_rows = None``; a number explains
# its first frames only).
import warnings

import matplotlib.pyplot as plt
import numpy as np

from skautomata.datasets import ZONE_NAMES, load_orchard_signals
from skautomata.diagnosis import stick_signal
from skautomata.inference import explain
from skautomata.orchard import make_orchard_pipeline
from skautomata.plotting import EvidenceDisplay

n_rows = None
# sphinx_gallery_start_ignore
import os  # noqa: E402

QUICK = bool(os.environ.get("SKAUTOMATA_DOCS_QUICK"))  # the documentation build
if QUICK:
    n_rows = 900
# sphinx_gallery_end_ignore

data = load_orchard_signals(as_frame=True)
X = data.data.assign(moving=data.moving)
tours = np.asarray(data.sequence_id)
zones = np.array([ZONE_NAMES[z] for z in data.target])
train = tours != 0
model = make_orchard_pipeline(adjacency=None, classes=sorted(set(zones)),
                              output_model="independent", output_weight=1.0)
model.fit(X[train], zones[train], stochasticautomatonclassifier__sequence_ids=tours[train])

X_test = X[~train].iloc[:n_rows].reset_index(drop=True)
times = np.asarray(data.frame["time"][~train])[:len(X_test)]
times = times - times[0]
ex = explain(model, X_test, times=times)
print(ex)
held = ex.proba > 1e-250          # subnormal beliefs carry fewer digits
gap = np.abs(ex.log_posterior[held] - np.log(model.predict_proba(X_test)[held])).max()
print(f"largest |sum of the terms - log predict_proba|: {gap:.1e}")

# %%
# The zone changes in words
# -------------------------
# Each change of the leading zone, with the margin over the runner-up and
# each term's share of it in nats: the signals' levels, their probability in
# the two zones, and what the transitions said.
for line in ex.describe_changes()[:6]:
    print(line, end="\n\n")

# %%
# The evidence over the tour
# --------------------------
disp = EvidenceDisplay.from_explanation(ex)
disp.ax_.set_title("belief (top) and each term's evidence for the leading zone (bottom)")
plt.show()

# %%
# A stuck signal
# --------------
# The linear-structure signal ``y_ls`` freezes a third of the way into the
# tour at a value typical of the headland. The belief then stays in the
# headland where the robot is not. Summed over the wrong steps, ``y_ls`` is
# the one signal that argues for the wrong zone (every other signal argues
# against it) and the transitions, which carry the belief from step to step,
# hold it there; the belief with ``y_ls`` left out (``ex.without``) keeps to
# the truth far more often.
onset = len(X_test) // 3
headland = X.loc[train & (zones == "headland"), "y_ls"].median()
faulty = stick_signal(X_test, "y_ls", onset, value=X["y_ls"].dtype.type(headland))
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    stuck = explain(model, faulty, times=times)
truth = zones[~train][:len(X_test)]
j = stuck.signal_names.index("y_ls")
after = np.arange(len(truth)) >= onset
left_out = stuck.classes[stuck.without[:, j].argmax(1)]
print(f"accuracy after the onset: {np.mean(stuck.state[after] == truth[after]):.2f} with the "
      f"stuck signal, {np.mean(left_out[after] == truth[after]):.2f} with y_ls left out")
wrong = np.flatnonzero((stuck.state != truth) & after)
share = np.clip(stuck.contributions[wrong], -20, 20).sum(axis=0)
for name, nats in sorted(zip(stuck.term_names, share), key=lambda item: -item[1]):
    print(f"  {name:12s} {nats:+9.1f} nats for the wrong zone over {wrong.size} wrong steps")
print(stuck.describe(int(wrong[0])) if wrong.size else "no wrong step")
disp = EvidenceDisplay.from_explanation(stuck, alarms=wrong)
disp.ax_.axvline(times[onset], color="k", lw=1.5)
disp.ax_.set_title("y_ls stuck from the black line: the wrong steps in red")
plt.show()
