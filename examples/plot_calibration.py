"""
===========================================================
Can the confidence be trusted? Calibration of the observer
===========================================================

The observer gives not only a zone but a probability for it. For supervision
that probability must mean what it says: of the frames where the robot is 90 %
sure, about 90 % should be right. A reliability diagram checks this, and the
expected calibration error (ECE) sums up the gap.

The automaton multiplies the likelihoods of several quantised signals at every
step, which makes the paper's observer over-confident. The output weight ``g``
(``output_weight``, an exponent on the output likelihood; 1 is the paper's
automaton) tempers that evidence. The default ``output_weight="auto"`` picks
``g`` by the held-out log-loss of the causal observer, on folds of whole
training sequences. This example compares the two on the orchard: each tour is
held out in turn, the models are fitted on the other five.
"""

# %%
# Leave one tour out
# ------------------
# The pipeline is the paper's (:func:`~skautomata.orchard.make_orchard_pipeline`)
# with every zone change allowed while moving (``adjacency=None``). Each of the
# six tours is held out in turn.
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from skautomata.automaton import OUTPUT_WEIGHT_GRID
from skautomata.datasets import load_orchard_signals
from skautomata.metrics import expected_calibration_error, multiclass_log_loss
from skautomata.orchard import make_orchard_pipeline
from skautomata.plotting import ReliabilityDisplay

held_out_tours = [0, 1, 2, 3, 4, 5]
# sphinx_gallery_start_ignore
import os  # noqa: E402

QUICK = bool(os.environ.get("SKAUTOMATA_DOCS_QUICK"))  # the documentation build
if QUICK:
    held_out_tours = [0, 4]
# sphinx_gallery_end_ignore

data = load_orchard_signals(as_frame=True)
X = data.data.assign(moving=data.moving)
tours = np.asarray(data.sequence_id)
zones = np.asarray(data.target)
classes = np.unique(zones)

weights = {'"auto"': "auto", "1 (the paper's)": 1}
beliefs = {name: [] for name in weights}
truth, rows, auto_models = [], [], []
for tour in held_out_tours:
    train = tours != tour
    truth.append(zones[~train])
    for name, weight in weights.items():
        model = make_orchard_pipeline(adjacency=None, output_weight=weight)
        model.fit(X[train], zones[train], stochasticautomatonclassifier__sequence_ids=tours[train])
        proba = model.predict_proba(X[~train])
        beliefs[name].append(proba)
        rows.append({"held-out tour": tour, "season": data.frame["season"][~train].iloc[0],
                     "output weight": name, "g": model[-1].output_weight_,
                     "accuracy": np.mean(classes[proba.argmax(1)] == zones[~train]),
                     "mean confidence": proba.max(1).mean(),
                     "ECE": expected_calibration_error(zones[~train], proba, classes),
                     "log-loss": multiclass_log_loss(zones[~train], proba, classes)})
        if weight == "auto":
            auto_models.append(model)
per_tour = pd.DataFrame(rows)
print(per_tour.round(3).to_string(index=False))

# %%
# Over all held-out frames together: a calibrated model has a mean confidence
# close to its accuracy and a small ECE.
truth = np.concatenate(truth)
pooled = {name: np.vstack(parts) for name, parts in beliefs.items()}
for name, proba in pooled.items():
    print(f"output weight {name:16s}: accuracy {np.mean(classes[proba.argmax(1)] == truth):.3f}, "
          f"mean confidence {proba.max(1).mean():.3f}, "
          f"ECE {expected_calibration_error(truth, proba, classes):.3f}, "
          f"log-loss {multiclass_log_loss(truth, proba, classes):.3f}")

# %%
# The reliability diagram
# -----------------------
# Frames are binned by the confidence of the estimated zone; each bin's
# accuracy is drawn against its mean confidence. Below the diagonal the model
# is over-confident. The lower panel counts the frames in each bin, and the
# legend gives each model's ECE.
display = ReliabilityDisplay.from_predictions(
    truth, {f"output weight {name}": proba for name, proba in pooled.items()}, classes)
display.ax_.set_title("held-out tours, pooled")
display.figure_.tight_layout()

# %%
# How "auto" chooses
# ------------------
# For every candidate ``g`` of :data:`~skautomata.automaton.OUTPUT_WEIGHT_GRID`,
# the fitted automaton keeps the mean held-out log-loss of its causal observer
# over folds of its own training tours (``output_weight_log_loss_``); the
# smallest one is ``output_weight_``. One curve per held-out tour's model:
fig, ax = plt.subplots(figsize=(7, 3.5))
for tour, model in zip(held_out_tours, auto_models):
    automaton = model[-1]
    line, = ax.plot(OUTPUT_WEIGHT_GRID, automaton.output_weight_log_loss_, marker=".",
                    label=f"without tour {tour}: g = {automaton.output_weight_:g}")
    best = list(OUTPUT_WEIGHT_GRID).index(automaton.output_weight_)
    ax.plot(automaton.output_weight_, automaton.output_weight_log_loss_[best], "o",
            mfc="none", ms=10, color=line.get_color())
ax.axvline(1, color="k", ls=":", lw=0.8)
ax.set(xscale="log", xlabel="output weight g", ylabel="held-out log-loss (training folds)",
       title="the choice of output_weight='auto' (circled); dotted: the paper's g = 1")
ax.legend(fontsize=7)
fig.tight_layout()
plt.show()
