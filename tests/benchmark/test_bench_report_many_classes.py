"""A report for many classes stays readable and cheap: no per-cell labels above a class count
(200 classes must not take minutes nor give a solid black confusion figure)."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.axes import Axes
from PIL import Image

from skautomata.benchmark import BenchmarkResult, MethodInfo, write_report
from skautomata.benchmark._figures import ANNOTATE_MAX_CLASSES
from skautomata.benchmark._result import RESULT_COLUMNS, TIME_COLUMNS


def _result(n_classes, methods=("automaton", "svm_rbf")):
    rng = np.random.default_rng(0)
    rows = []
    for protocol in ("paper",):
        for repeat in range(2):
            for fold in range(2):
                for m in methods:
                    cm = rng.integers(0, 2, (n_classes, n_classes)) \
                        + 30 * np.eye(n_classes, dtype=int)
                    rows.append(dict(protocol=protocol, repeat=repeat, fold=fold, method=m,
                                     n_train=100, n_test=int(cm.sum()), accuracy=0.9,
                                     log_loss=0.3, ece=0.05, brier=0.1, error="",
                                     fit_time=0.01, predict_time=0.001, confusion=cm.tolist()))
    folds = pd.DataFrame(rows, columns=RESULT_COLUMNS + TIME_COLUMNS + ["confusion"])
    return BenchmarkResult(folds=folds, labels=list(range(n_classes)),
                           methods={m: MethodInfo(m) for m in methods}, meta={})


@pytest.fixture
def text_calls(monkeypatch):
    calls = []
    original = Axes.text

    def counting(self, *args, **kwargs):
        calls.append(args[2] if len(args) > 2 else "")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Axes, "text", counting)
    return calls


def test_two_hundred_classes_no_cell_labels_and_a_visible_diagonal(tmp_path, text_calls):
    paths = write_report(_result(200), tmp_path)
    assert text_calls == []  # was 2 methods x 40,000 labels
    with Image.open(paths["confusion_paper.png"]) as im:
        width, height = im.size
        grey = np.asarray(im.convert("L"), dtype=float)
    assert width < 3000 and height < 3000
    assert np.mean(grey < 64) < 0.05  # not solid black: mostly white background and cells
    # the diagonal (a dominant class share of ~0.86) is drawn dark
    assert np.mean(grey < 128) > 0.001


def test_few_classes_keep_their_values(tmp_path, text_calls):
    write_report(_result(4), tmp_path)
    values = [t for t in text_calls if isinstance(t, str) and t.count(".") == 1]
    assert len(values) == 2 * 4 * 4  # every cell of both methods
    text_calls.clear()
    write_report(_result(ANNOTATE_MAX_CLASSES + 1), tmp_path)
    assert text_calls == []
