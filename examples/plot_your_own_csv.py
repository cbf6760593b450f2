"""
=========================================
A model for your own table (a CSV file)
=========================================

Your data: a CSV file with one row per time step, some continuous signals and
a column of labelled states. This example goes from such a file to a chosen,
cross-validated sequence model:

1. read the table with pandas;
2. cut it into sequences (contiguous blocks of time), since the automaton
   learns transitions only inside a sequence and cross-validation must keep
   each sequence on one side of a split;
3. let :class:`~skautomata.model_selection.SequenceModelSelector` choose
   between the paper's quantised automata and the automaton over a frame
   classifier, by held-out log-loss over whole training sequences;
4. cross-validate with scikit-learn, with
   :func:`~skautomata.metrics.sequence_scorer` and the ``sequence_ids`` passed
   by metadata routing.

The table is the UCI Occupancy Detection data (one row a minute of
temperature, humidity, light, CO2 and humidity ratio, and whether the room is
occupied), written to a CSV file first so that the example starts where you
would.
"""

# %%
# Writing and reading the CSV file
# --------------------------------
# :func:`~skautomata.datasets.load_occupancy` reads the data set from the copy
# that ships inside the package: no network and no data folder are needed.
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import sklearn
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold, cross_validate
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.benchmark import fixed_size_blocks
from skautomata.datasets import load_occupancy
from skautomata.metrics import sequence_scorer
from skautomata.model_selection import SequenceModelSelector, default_candidates
from skautomata.plotting import BeliefDisplay

occupancy = load_occupancy(subset="train", as_frame=True)
table = occupancy.frame[list(occupancy.feature_names) + ["Occupancy"]]
table = table.rename(columns={"Occupancy": "state"}).reset_index(drop=True)
# sphinx_gallery_start_ignore
import os  # noqa: E402

QUICK = bool(os.environ.get("SKAUTOMATA_DOCS_QUICK"))  # the documentation build
every = 2 if QUICK else 1  # which keeps every second minute
table = table.iloc[::every].reset_index(drop=True)
# sphinx_gallery_end_ignore

path = Path(tempfile.mkdtemp()) / "my_table.csv"
table.to_csv(path, index=False)

frame = pd.read_csv(path)
signals = [c for c in frame.columns if c != "state"]
print(f"{len(frame)} rows, signals {signals}")
print(frame["state"].value_counts().sort_index().to_string())

# %%
# Sequences: contiguous blocks of time
# ------------------------------------
# The file is one long recording. Cut into blocks of consecutive rows, each
# block is one sequence: the automaton counts transitions inside a block
# only, and a split between training and test rows follows block borders, so
# no test minute has its neighbours in the training rows.
# :func:`~skautomata.benchmark.fixed_size_blocks` numbers the blocks (here of
# 250 minutes each). The last quarter of the blocks is kept as a test period.
block_size = 250
# sphinx_gallery_start_ignore
block_size //= every
# sphinx_gallery_end_ignore
blocks = fixed_size_blocks(len(frame), block_size)
X, y = frame[signals], frame["state"].to_numpy()
test = blocks >= int(0.75 * (blocks.max() + 1))
print(f"{blocks.max() + 1} blocks of {block_size} rows; "
      f"{int((~test).sum())} training rows in {len(np.unique(blocks[~test]))} blocks, "
      f"{int(test.sum())} test rows")

# %%
# Choosing the model
# ------------------
# :class:`~skautomata.model_selection.SequenceModelSelector` fits every
# candidate on folds of whole training blocks, scores its probabilities on the
# held-out blocks (each predicted as its own sequence) and refits the one of
# least log-loss on all training rows. ``cv_results_`` says how each did.
# The default candidates (:func:`~skautomata.model_selection.default_candidates`)
# are the paper's quantiser + automaton with joint or independent outputs, and
# the automaton over a gradient-boosting and over a logistic frame classifier.
# The documentation build leaves out the one over gradient boosting, by far the
# slowest to fit (its output weight and temporal strength are chosen on inner
# folds, each fitting the classifier again). On a machine whose cores are busy
# with other work, gradient boosting's OpenMP threads wait on each other and
# can slow it down many times over; ``OMP_NUM_THREADS=1`` in the environment
# avoids that.
candidates = default_candidates()
# sphinx_gallery_start_ignore
if QUICK:
    del candidates["over_gradient_boosting"]
# sphinx_gallery_end_ignore
selector = SequenceModelSelector(candidates, cv=3)
selector.fit(X[~test], y[~test], sequence_ids=blocks[~test])
results = pd.DataFrame(selector.cv_results_).set_index("candidate")
print(results[["mean_test_score", "std_test_score", "mean_test_accuracy",
               "rank_test_score"]].round(3).to_string())
print(f"chosen: {selector.best_name_}")

# %%
# Held-out log-loss of each candidate over the training folds (the selector's
# score is its negative), the chosen one in a darker colour:
fig, ax = plt.subplots(figsize=(7, 3))
names = results.index.tolist()
ax.barh(names, -results["mean_test_score"], xerr=results["std_test_score"],
        color=["C0" if n == selector.best_name_ else "C7" for n in names])
ax.set(xlabel="held-out log-loss (lower is better)", title="SequenceModelSelector's candidates")
fig.tight_layout()

# %%
# The chosen model on the test period, each block its own sequence:
proba = selector.predict_proba(X[test], sequence_ids=blocks[test])
state = selector.classes_[proba.argmax(1)]
print(f"test period: accuracy {np.mean(state == y[test]):.3f}, "
      f"mean confidence {proba.max(1).mean():.3f}")
display = BeliefDisplay.from_predictions(proba, selector.classes_, y_true=y[test])
display.ax_.set(xlabel="row of the test period",
                title=f"belief of {selector.best_name_} over the test period (state 1: occupied)")
display.figure_.set_size_inches(10, 3.5)
display.figure_.tight_layout()

# %%
# Cross-validation with scikit-learn
# ----------------------------------
# Inside scikit-learn's own model selection, the sequence ids travel by
# metadata routing: ``GroupKFold`` takes them as ``groups`` (whole blocks per
# fold) and :func:`~skautomata.metrics.sequence_scorer` hands each test fold's
# ids to the model's ``predict_proba``, so every test block is filtered as its
# own sequence. Without it, a scikit-learn scorer would call
# ``predict_proba(X)`` alone and the model would see the whole test fold as
# one sequence in row order (a sequence scorer without ids raises an error
# instead). The paper's pipeline, on folds of whole blocks:
sequence_scoring = {"log_loss": sequence_scorer("neg_log_loss"),
                    "accuracy": sequence_scorer("accuracy")}
with sklearn.config_context(enable_metadata_routing=True):
    automaton_scores = cross_validate(
        make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier()), X, y,
        cv=GroupKFold(4), scoring=sequence_scoring, error_score="raise",
        params={"groups": blocks, "sequence_ids": blocks})

# %%
# A frame classifier takes no ``sequence_ids``, and a sequence scorer would
# hand them to it all the same (an error), so it is scored with scikit-learn's
# plain scorers, on the same folds (the same ``groups``):
with sklearn.config_context(enable_metadata_routing=True):
    frame_scores = cross_validate(
        make_pipeline(StandardScaler(), LogisticRegression(max_iter=1000)), X, y,
        cv=GroupKFold(4), scoring={"log_loss": "neg_log_loss", "accuracy": "accuracy"},
        error_score="raise", params={"groups": blocks})
rows = {name: {"log-loss": -scores["test_log_loss"].mean(),
               "accuracy": scores["test_accuracy"].mean(),
               "accuracy std": scores["test_accuracy"].std()}
        for name, scores in [("quantiser + automaton", automaton_scores),
                             ("logistic regression (per frame)", frame_scores)]}
print(pd.DataFrame(rows).T.round(3).to_string())

# %%
# To run the whole paper comparison on the same file instead::
#
#     skautomata benchmark --data my_table.csv --target state
plt.show()
