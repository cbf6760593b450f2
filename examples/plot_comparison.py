"""
==============================================
The paper's comparison, in small (Sec. 4.2)
==============================================

The paper compares the stochastic automaton with SVMs, AdaBoost and a
Gaussian-mixture HMM on the orchard's perception signals, under 5x2
cross-validation with random halves (Fig. 13-15). :func:`skautomata.benchmark.run_benchmark`
is that comparison as a reusable harness; this example runs a small version of
it on the built-in orchard signal table and shows its table and two of the
figures of its report.

The full comparison is one command::

    skautomata benchmark                 # both protocols, every method -> ./benchmark-report/
    skautomata benchmark --quick --out report    # a smaller run
    skautomata benchmark --full          # exhaustive grids on every row (hours)

and ``skautomata benchmark --data your_table.csv --target state --sequence run``
runs it on a table of your own.
"""

# %%
# The data and the methods
# ------------------------
# The built-in table holds six simulated tours of 2,281 frames each. Like the
# command, the example keeps every k-th row of each tour (k = 6 gives the
# paper's 2,281 frames in all).
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from skautomata.benchmark import run_benchmark, write_report
from skautomata.datasets import load_orchard_signals

every = 6
n_repeats = 5
methods = ["automaton", "automaton_per_frame", "svm_rbf", "adaboost", "ghmm",
           "svm_linear", "hgb"]
# sphinx_gallery_start_ignore
import os  # noqa: E402

QUICK = bool(os.environ.get("SKAUTOMATA_DOCS_QUICK"))  # the documentation build
if QUICK:  # every 12th row, 2 repetitions of the 2-fold split, fewer methods
    every, n_repeats, methods = 12, 2, methods[:5]
# sphinx_gallery_end_ignore

data = load_orchard_signals(as_frame=True)
keep = np.arange(len(data.target))[::every]          # tours follow each other in time order
X = data.data.iloc[keep]
y = data.target.iloc[keep]
tours = np.asarray(data.sequence_id)[keep]
moving = np.asarray(data.moving)[keep]
print(f"{len(y)} frames from {len(np.unique(tours))} tours; methods: {', '.join(methods)}")

# %%
# The paper's protocol
# --------------------
# ``protocol="paper"`` is the paper's 5x2 cross-validation: the rows are split
# into random halves, five times. (``protocol="sequence"`` splits whole tours
# instead; random halves put neighbouring frames on both sides of a split and
# are optimistic.) ``automaton`` filters each test half in time order;
# ``automaton_per_frame`` is the same fitted model with every test row on its
# own, which separates what the quantised signals give from what filtering
# over time adds. ``quick=True`` gives the SVMs smaller tuning grids (the
# report says "quick mode"), and ``orchard=True`` checks the paper's findings
# in the report.
result = run_benchmark(X, y, tours, input_values=moving, methods=methods, protocol="paper",
                       n_repeats=n_repeats, quick=True, random_state=0, verbose=False,
                       data_name="orchard", orchard=True)
failed = result.folds[result.folds["error"].fillna("").astype(str) != ""]
if len(failed):                      # a fold that raised is kept in the results, not scored
    raise RuntimeError(f"{len(failed)} folds failed: {failed[['method', 'error']].head()}")

# %%
# The table: mean accuracy, log-loss and expected calibration error (ECE)
# over the folds, and the time per fold (fit time of the SVM includes its
# tuning and calibration).
summary = result.summary()
columns = ["accuracy_mean", "accuracy_std", "log_loss_mean", "ece_mean", "fit_time_mean",
           "predict_time_mean"]
table = summary.loc["paper", columns].sort_values("accuracy_mean", ascending=False)
shown = pd.DataFrame({
    "accuracy": table["accuracy_mean"].map("{:.3f}".format) + " ± "
    + table["accuracy_std"].map("{:.3f}".format),
    "log-loss": table["log_loss_mean"].round(3),
    "ECE": table["ece_mean"].round(3),
    "fit (ms)": (1000 * table["fit_time_mean"]).round(1),
    "predict (ms)": (1000 * table["predict_time_mean"]).round(1),
})
print(shown.to_string())
accuracy = table["accuracy_mean"]
gain = accuracy["automaton"] - accuracy["automaton_per_frame"]
print(f"\nmost accurate: {accuracy.index[0]} ({accuracy.iloc[0]:.3f}); filtering over time "
      f"changes the automaton's accuracy by {gain:+.3f}")

# %%
# The report
# ----------
# :func:`~skautomata.benchmark.write_report` writes what ``skautomata benchmark``
# writes: ``summary.md`` (tables, the paper's findings checked one by one),
# ``results.csv`` / ``results.json`` (every fold) and the figures. Here it
# goes to a temporary folder.
folder = Path(tempfile.mkdtemp())
paths = write_report(result, folder)
print("written:", ", ".join(sorted(paths)))
print("\n".join(paths["summary.md"].read_text().splitlines()[:4]))

# %%
# The accuracy per method, as in the paper's Fig. 13:
def show_png(path, size):
    fig, ax = plt.subplots(figsize=size)
    ax.imshow(plt.imread(path))
    ax.set_axis_off()
    fig.tight_layout()


show_png(paths["accuracy.png"], (9, 5))

# %%
# The mean confusion matrices (Fig. 14): rows are the predicted zone, columns
# the true zone, as in the paper.
show_png(paths["confusion_paper.png"], (12, 4))
plt.show()
