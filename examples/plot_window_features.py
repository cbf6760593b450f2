"""
=====================================================
When do window features help? Frames, windows, time
=====================================================

A frame classifier sees one row at a time. Two ways give it the past: feed it
statistics of the last rows of the sequence
(:class:`~skautomata.preprocessing.WindowFeatures`: the mean, spread and change
over the last 5 and 15 rows, causal, per sequence), or put it under the
automaton (``StochasticAutomatonClassifier(output_model=...)``), whose causal
filter carries the belief from row to row. Or both. This example compares
the four on the simulated orchard and on a real recording, the UCI occupancy
data, each held out by whole sequences:

* ``hgb``: HistGradientBoosting on the raw row;
* ``hgb + windows``: the same on the raw row and its window features;
* ``automaton over hgb``: the automaton's causal filter over the classifier's
  posteriors;
* ``automaton over hgb + windows``: the filter over the windowed classifier.

Window features help where the recent history of a signal tells the state
better than its current value, and where nothing else in the model carries
that history. Under the automaton, whose belief already carries the past, they
can add little. The two data sets below show both; every number is printed by
the run, and the verdicts are computed from those numbers.
"""

# %%
# The models and the protocol
# ---------------------------
# ``WindowFeatures`` needs each row's sequence id: with metadata routing on,
# a pipeline hands ``sequence_ids`` to it in ``fit`` and in ``predict_proba``
# (it requests them by default), so no window reaches across two sequences,
# and the windows of a held-out sequence are computed from that sequence
# alone. Every model is scored on sequences it was not fitted on
# (``GroupKFold`` over whole sequences). The documentation build
# (``SKAUTOMATA_DOCS_QUICK=1``) uses fewer boosting iterations and fewer rows.
import os

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import sklearn
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.model_selection import GroupKFold
from sklearn.pipeline import make_pipeline

from skautomata import StochasticAutomatonClassifier
from skautomata.datasets import load_occupancy, load_orchard_signals
from skautomata.metrics import multiclass_log_loss
from skautomata.preprocessing import WindowFeatures

QUICK = bool(os.environ.get("SKAUTOMATA_DOCS_QUICK"))
sklearn.set_config(enable_metadata_routing=True)


def hgb():
    return HistGradientBoostingClassifier(max_iter=30 if QUICK else 100, random_state=0)


MODELS = {
    "hgb": lambda: hgb(),
    "hgb + windows": lambda: make_pipeline(WindowFeatures(), hgb()),
    "automaton over hgb": lambda: StochasticAutomatonClassifier(output_model=hgb()),
    "automaton over hgb + windows": lambda: make_pipeline(
        WindowFeatures(), StochasticAutomatonClassifier(output_model=hgb())),
}


def compare(X, y, groups, n_splits):
    """Accuracy and log-loss of every model on each held-out fold of whole sequences."""
    X, y, groups = np.asarray(X, dtype=float), np.asarray(y), np.asarray(groups)
    classes = np.unique(y)
    rows = []
    for fold, (train, test) in enumerate(GroupKFold(n_splits=n_splits).split(X, y, groups)):
        for name, make in MODELS.items():
            model = make()
            # a plain HistGradientBoosting classifier takes no sequence ids
            ids = {} if name == "hgb" else {"sequence_ids": groups[train]}
            model.fit(X[train], y[train], **ids)
            ids = {} if name == "hgb" else {"sequence_ids": groups[test]}
            proba = model.predict_proba(X[test], **ids)
            rows.append({"fold": fold, "model": name,
                         "accuracy": np.mean(classes[proba.argmax(axis=1)] == y[test]),
                         "log-loss": multiclass_log_loss(y[test], proba, classes)})
    return pd.DataFrame(rows)


# %%
# The orchard: noisy signals, zones that last
# -------------------------------------------
# The simulated orchard's five perception signals are noisy frame by frame
# (a laser return through foliage, a vegetation point count), and a zone
# lasts hundreds of frames. Six tours; three folds of two held-out tours each.
orchard = load_orchard_signals(as_frame=True)
keep = np.arange(len(orchard.target))
if QUICK:
    keep = keep[np.isin(orchard.sequence_id, [0, 1, 2, 3])]
n_orchard_folds = 2 if QUICK else 3
orchard_scores = compare(orchard.data.iloc[keep], np.asarray(orchard.target)[keep],
                         np.asarray(orchard.sequence_id)[keep], n_orchard_folds)
print(f"orchard: {len(keep)} frames, {n_orchard_folds} folds of whole tours")
print(orchard_scores.groupby("model", sort=False)[["accuracy", "log-loss"]].mean()
      .round(3).to_string())

# %%
# Occupancy: one signal tells the state
# -------------------------------------
# The occupancy data are three real recordings of an office, a row a minute:
# temperature, humidity, light, CO2 and the humidity ratio, and whether the
# room is occupied. The readings drift slowly (CO2 and humidity build up while
# people are in the room), so how a reading has moved over the last minutes
# is information that a single row lacks. Three folds, each holding out one
# recording.
occupancy = load_occupancy(subset="all")
step = 2 if QUICK else 1
occupancy_scores = compare(occupancy.data[::step], occupancy.target[::step],
                           occupancy.sequence_ids[::step], 3)
print(f"occupancy: {len(occupancy.target[::step])} rows, 3 folds of one recording each")
print(occupancy_scores.groupby("model", sort=False)[["accuracy", "log-loss"]].mean()
      .round(3).to_string())

# %%
# What the features add, and what the automaton adds
# --------------------------------------------------
# Per data set: what the window features change for the frame classifier, and
# what the automaton's filter adds on top of the frame classifier and on top
# of the windowed one (held-out mean accuracy and log-loss; a positive
# accuracy change and a negative log-loss change are gains).


def effects(scores):
    mean = scores.groupby("model")[["accuracy", "log-loss"]].mean()
    pairs = {"window features, frame classifier": ("hgb", "hgb + windows"),
             "automaton, over the frame classifier": ("hgb", "automaton over hgb"),
             "automaton, over the windowed classifier": ("hgb + windows",
                                                         "automaton over hgb + windows"),
             "window features, under the automaton": ("automaton over hgb",
                                                      "automaton over hgb + windows")}
    return pd.DataFrame({what: mean.loc[b] - mean.loc[a] for what, (a, b) in pairs.items()}).T


def verdict(table):
    """The table in words: which of the two helps the frame classifier more, and whether the
    window features still help under the automaton (by the held-out log-loss)."""
    windows = table.loc["window features, frame classifier", "log-loss"]
    automaton = table.loc["automaton, over the frame classifier", "log-loss"]
    under = table.loc["window features, under the automaton"]
    first = "the window features" if windows < automaton else "the automaton's filter"
    return (f"more for the frame classifier's log-loss from {first} (its change: "
            f"{windows:+.3f} with the window features, {automaton:+.3f} under the filter); "
            f"under the automaton the features change the accuracy by "
            f"{under['accuracy']:+.3f} and the log-loss by {under['log-loss']:+.3f}")


for name, scores in (("orchard", orchard_scores), ("occupancy", occupancy_scores)):
    table = effects(scores)
    print(f"\n{name}: change in held-out accuracy and log-loss")
    print(table.round(3).to_string())
    print(f"{name}: {verdict(table)}")

# %%
# The figure: mean held-out accuracy and log-loss of the four models on each
# data set (the bars), with the folds as points.
fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
colours = ["tab:grey", "tab:blue", "tab:orange", "tab:green"]
for col, (name, scores) in enumerate((("orchard (simulated)", orchard_scores),
                                      ("occupancy (real)", occupancy_scores))):
    for row, metric in enumerate(("accuracy", "log-loss")):
        ax = axes[row, col]
        means = scores.groupby("model", sort=False)[metric].mean()
        ax.bar(range(len(means)), means.to_numpy(), color=colours)
        for k, model in enumerate(means.index):
            values = scores.loc[scores["model"] == model, metric].to_numpy()
            ax.plot(np.full(len(values), k), values, "k.", ms=4)
        ax.set_ylabel(f"held-out {metric}")
        if row == 0:
            ax.set_title(name)
            low = scores["accuracy"].min()
            ax.set_ylim(max(0.0, low - 0.05), 1.0)
        ax.set_xticks(range(len(means)))
        ax.set_xticklabels([m.replace(" + ", "\n+ ").replace(" over ", "\nover ")
                            for m in means.index], fontsize=8)
fig.suptitle("Window features against the automaton's filter (held out by whole sequences)")
fig.tight_layout()
plt.show()

# %%
# Which to use
# ------------
# Read the verdicts above. The automaton's filter carries the whole past of
# a sequence as its belief: where states last long and the frame
# classifier's errors are noise from row to row, as on the orchard, it takes
# the place of the window features, and adding them under it changes little.
# Where the history of a reading says something the transitions do not (how
# far a slowly drifting reading has moved, as CO2 in an office), the
# features help the frame classifier and the automaton alike. They are cheap
# to try: compare the four models on held-out sequences, as here, or run
# ``skautomata benchmark --window-features`` for every frame method of the
# comparison. The model file of :func:`~skautomata.inference.save_model`
# stores a pipeline with window features first, and the observer steps them
# one raw row at a time on the robot (:doc:`/user_guide/robot`).
sklearn.set_config(enable_metadata_routing=False)
