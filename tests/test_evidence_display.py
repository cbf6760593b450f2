"""EvidenceDisplay: the belief over the evidence per signal, changes and alarms marked."""

import warnings

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from sklearn.pipeline import make_pipeline  # noqa: E402

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier  # noqa: E402
from skautomata.automaton import IndependentOutputModel  # noqa: E402
from skautomata.plotting import EvidenceDisplay  # noqa: E402


def _model():
    X = pd.DataFrame({"obstacles": [0, 0, 0, 0, 1, 1, 1, 1], "noise": [0, 1, 0, 1, 0, 1, 0, 1]})
    y = np.repeat(["road", "headland"], 4)
    mask = np.array([[True, False], [True, True]])      # headland -> road forbidden
    model = StochasticAutomatonClassifier(output_model=IndependentOutputModel(pseudocount=0.0),
                                          transition_mask=mask, output_weight=1.0,
                                          temporal_strength=1.0, transition_bias=1.0)
    return model.fit(X, y, np.repeat([0, 1], 4)), X


def test_the_display_draws_belief_evidence_changes_and_alarms(tmp_path):
    model, _ = _model()
    # road, road, then headland (a change), road: impossible from headland (a restart)
    X_test = pd.DataFrame({"obstacles": [1, 1, 0, 0, 0, 1], "noise": [0, 1, 0, 1, 0, 1]})
    times = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5])
    ex = model.explain(X_test, times=times)
    assert ex.recoveries().size >= 1 and ex.changes().size >= 1
    disp = EvidenceDisplay.from_explanation(ex)
    assert list(disp.lines_) == ["transitions", "obstacles", "noise"]
    drawn = disp.lines_["obstacles"].get_ydata()
    expected = np.clip(np.nan_to_num(ex.contributions[:, 1], posinf=20, neginf=-20), -20, 20)
    np.testing.assert_allclose(drawn[:len(expected)], expected)
    assert np.all(np.abs(disp.margin_line_.get_ydata()) <= 20)
    # one set of change lines and one of alarm lines on each panel, at the right times
    assert len(disp.change_lines_) == 2 and len(disp.alarm_lines_) == 2
    alarm_x = sorted({seg[0][0] for seg in disp.alarm_lines_[0].get_segments()})
    assert alarm_x == times[ex.recoveries()].tolist()
    change_x = sorted({seg[0][0] for seg in disp.change_lines_[1].get_segments()})
    assert change_x == times[ex.changes()].tolist()
    assert disp.ax_.get_ylabel() == "P(state | past)"
    assert disp.evidence_ax_.get_xlabel() == "time (s)"
    path = tmp_path / "evidence.png"
    disp.figure_.savefig(path)
    plt.close(disp.figure_)
    assert path.stat().st_size > 5000


def test_alarms_of_a_monitor_and_given_axes():
    model, X = _model()
    ex = model.explain(X)
    fig, axes = plt.subplots(2, 1)
    disp = EvidenceDisplay.from_explanation(ex, alarms=[3], ax=axes)
    assert disp.ax_ is axes[0] and disp.evidence_ax_ is axes[1] and disp.figure_ is fig
    assert [seg[0][0] for seg in disp.alarm_lines_[0].get_segments()] == [3.0]
    plt.close(fig)
    with pytest.raises(ValueError, match="two Axes"):
        EvidenceDisplay.from_explanation(ex, ax=axes[0])
    with pytest.raises(ValueError, match="alarms must be rows"):
        EvidenceDisplay.from_explanation(ex, alarms=[99])
    with pytest.raises(ValueError, match="contributions must have shape"):
        EvidenceDisplay(ex.proba, ex.classes, ex.contributions[:, :2], ex.term_names, ex.margin)
    with pytest.raises(ValueError, match="clip must be"):
        EvidenceDisplay(ex.proba, ex.classes, ex.contributions, ex.term_names, ex.margin,
                        clip=0)
    plt.close("all")


def test_from_estimator_through_a_pipeline():
    rng = np.random.default_rng(0)
    z = np.repeat([0, 1, 0, 1], 40)
    X = pd.DataFrame({"obstacles": z + rng.normal(0, 0.3, len(z)),
                      "noise": rng.normal(0, 1, len(z))})
    pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier(
        output_model="independent", output_weight=1.0)).fit(X, z)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        disp = EvidenceDisplay.from_estimator(pipe, X)
    ex = pipe[-1].explain(pipe[0].transform(X))
    np.testing.assert_array_equal(disp.contributions, ex.contributions)
    np.testing.assert_array_equal(disp.proba, pipe.predict_proba(X))
    plt.close("all")
    with pytest.raises(TypeError, match="has no explain"):
        EvidenceDisplay.from_estimator(OptimisedQuantiser().fit(X, z), X)
