"""
=====================================================
One labelled tour: learning from the unlabelled ones
=====================================================

An operator labels one tour of the orchard; the robot recorded five. Marking
the frames nobody labelled with ``-1`` (``unlabelled=-1``) lets the automaton
learn from them by EM: the expected counts of the unlabelled frames are added
to the counts of the labelled ones. ``unlabelled_weight="auto"`` chooses the
weight of that evidence on labelled tours held out whole, and keeps the
labelled-only automaton unless the unlabelled tours clearly help there; with
one labelled tour there is none to hold out, so it keeps the labelled-only
automaton. This example gives the weight (0.25) to show what the unlabelled
tours do.

Each rotation holds one tour out for testing, labels the next one and gives
the other four unlabelled; it compares the automaton of the labelled tour
alone, the partially labelled fit and, as the ceiling, a fit with every
training tour labelled.
"""

# %%
# Three fits per rotation
# -----------------------
# The paper's pipeline (:func:`~skautomata.orchard.make_orchard_pipeline`)
# with ``unlabelled=-1``, which the quantiser (levels placed on the labelled
# rows) and the automaton both take, and ``unlabelled_weight=0.25``. Each of
# the six tours takes its turn.
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from skautomata.datasets import load_orchard_signals
from skautomata.orchard import make_orchard_pipeline

rotations = [0, 1, 2, 3, 4, 5]
# sphinx_gallery_start_ignore
import os  # noqa: E402

QUICK = bool(os.environ.get("SKAUTOMATA_DOCS_QUICK"))  # the documentation build
if QUICK:
    rotations = [0, 4]
# sphinx_gallery_end_ignore

data = load_orchard_signals(as_frame=True)
X = data.data.assign(moving=data.moving)
tours = np.asarray(data.sequence_id)
zones = np.asarray(data.target)

rows, histories = [], {}
for r in rotations:
    test, labelled = r, (r + 1) % 6
    train = tours != test
    partial_y = np.where(tours[train] == labelled, zones[train], -1)
    only = tours[train] == labelled
    fits = {
        "labelled tour only": (X[train][only], zones[train][only], tours[train][only]),
        "+ 4 unlabelled tours": (X[train], partial_y, tours[train]),
        "all 5 tours labelled": (X[train], zones[train], tours[train]),
    }
    for name, (X_fit, y_fit, ids) in fits.items():
        model = make_orchard_pipeline(unlabelled=-1, unlabelled_weight=0.25)
        model.fit(X_fit, y_fit, stochasticautomatonclassifier__sequence_ids=ids)
        automaton = model[-1]
        rows.append({"test tour": test, "fit": name,
                     "accuracy": model.score(X[~train], zones[~train]),
                     "unlabelled weight": automaton.unlabelled_weight_})
        if name.startswith("+"):
            histories[r] = automaton.em_log_likelihood_

table = pd.DataFrame(rows)
print(table.pivot(index="test tour", columns="fit", values="accuracy").round(3))

# %%
# Accuracy on the test tour
# -------------------------
# Where the labelled tour carries over badly to the test tour, the
# unlabelled tours close much of the gap between one labelled tour and five.
# Where the test tour resembles the labelled tour more than the others, even
# full labels do worse than the one tour, and so does EM: nothing in the
# training tours tells the two cases apart, which is why ``"auto"`` keeps
# the labelled-only automaton with a single labelled tour.
pivot = table.pivot(index="test tour", columns="fit", values="accuracy")
ax = pivot[list(fits)].plot.bar(figsize=(7, 3.5), rot=0, width=0.8)
ax.set_ylim(0.5, 1.0)
ax.set_ylabel("accuracy on the test tour")
ax.legend(loc="lower right", fontsize=8)
plt.tight_layout()

# %%
# EM's climb
# ----------
# ``em_log_likelihood_`` holds log P(outputs, labelled states) before each
# M-step of the final fit (empty at weight 0: no EM runs).
fig, ax = plt.subplots(figsize=(6, 3))
for r, history in histories.items():
    if history.size:
        ax.plot(np.arange(1, history.size + 1), history, marker=".", label=f"test tour {r}")
ax.set_xlabel("EM iteration")
ax.set_ylabel("log-likelihood")
ax.legend(fontsize=8)
plt.tight_layout()
plt.show()
