"""A bad value in one row is a ValueError naming the column and what is wrong with it."""

import warnings

import numpy as np
import pandas as pd
import pytest
from sklearn.compose import ColumnTransformer
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import make_quantisation_demo
from skautomata.inference import RecursiveObserver, load_model, save_model


@pytest.fixture(scope="module")
def frame():
    X, y = make_quantisation_demo(900, random_state=2)
    moving = (np.arange(900) % 9 > 0).astype(float)
    return pd.DataFrame({"ground": X[:, 0], "obstacles": X[:, 1], "moving": moving}), y


@pytest.fixture(scope="module")
def pipe(frame):
    X, y = frame
    quantise = ColumnTransformer([("levels", OptimisedQuantiser(), ["ground", "obstacles"])],
                                 remainder="passthrough")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return make_pipeline(quantise, StochasticAutomatonClassifier(
            input_features=[2], output_weight=1.0)).fit(X, y)


def _observers(pipe, tmp_path):
    return [RecursiveObserver(pipe), load_model(save_model(pipe, tmp_path / "m.npz"))]


@pytest.mark.parametrize("value, problem", [
    (np.nan, "is NaN"), (np.inf, "is infinite"), (-np.inf, "is infinite"),
    (0.5, "is 0.5, not an integer"), (2.0, "is 2, outside the range"),
    (-1.0, "is -1, outside the range"), (1e300, "is 1e\\+300, outside the range")])
def test_a_bad_input_value_names_the_input_column(pipe, frame, tmp_path, value, problem):
    X, _ = frame
    for obs in _observers(pipe, tmp_path):
        row = X.iloc[0].to_numpy().copy()
        row[2] = value
        with pytest.raises(ValueError, match=f"input column 'moving' {problem}.*\\[0, 2\\)"):
            obs.update(row)
        obs.update(X.iloc[1].to_numpy())  # the observer keeps working after the refusal


def test_a_plain_list_or_array_row_of_a_dataframe_model_is_read_in_fitted_order(
        pipe, frame, tmp_path):
    X, _ = frame
    expected = pipe.predict_proba(X.iloc[:20])
    for obs in _observers(pipe, tmp_path):
        rows = [obs.update(list(X.iloc[k])).copy() for k in range(20)]
        np.testing.assert_allclose(rows, expected, atol=1e-12)


def test_a_row_of_the_wrong_length_is_refused(pipe, frame, tmp_path):
    for obs in _observers(pipe, tmp_path):
        with pytest.raises(ValueError, match="expected 3 raw values, got 2"):
            obs.update([0.0, 1.0])


def test_the_bare_automaton_checks_x_and_inputs_apart():
    X, y = make_quantisation_demo(600, random_state=0)
    levels = OptimisedQuantiser().fit(X, y).transform(X)
    moving = (np.arange(600) % 9 > 0).astype(int)
    clf = StochasticAutomatonClassifier(input_features=[2], output_weight=1.0)
    clf.fit(np.column_stack([levels, moving]), y)
    obs = RecursiveObserver(clf)
    with pytest.raises(ValueError, match=r"inputs has 2 values, expected 1: the input columns"):
        obs.update(levels[0], inputs=[1, 1])
    with pytest.raises(ValueError, match=r"inputs has 0 values, expected 1"):
        obs.update(levels[0], inputs=[])
    with pytest.raises(ValueError, match=r"x has 3 values, expected 2: the output columns"):
        obs.update([0, 1, 1], inputs=[1])
    with pytest.raises(ValueError, match="input column 2 is NaN"):
        obs.update(levels[0], inputs=[np.nan])
    with pytest.raises(ValueError, match="output column 0 is infinite: .*integer levels"):
        obs.update([np.inf, 1], inputs=[1])
    with pytest.raises(ValueError, match="output column 1 is NaN: .*quantise first"):
        obs.update([0, np.nan], inputs=[1])
    np.testing.assert_allclose(obs.update(levels[0], inputs=[moving[0]]),
                               clf.predict_proba(np.column_stack([levels, moving])[:1])[0])


def test_a_classifier_that_takes_no_nan_names_the_output_column(frame, tmp_path):
    X, y = frame
    clf = StochasticAutomatonClassifier(output_model=LogisticRegression(), input_features=[2],
                                        output_weight=1.0, temporal_strength=1.0).fit(X, y)
    signals = X[["ground", "obstacles"]]
    scaled = make_pipeline(StandardScaler(), StochasticAutomatonClassifier(
        output_model=LogisticRegression(), output_weight=1.0,
        temporal_strength=1.0)).fit(signals, y)
    loaded = load_model(save_model(clf, tmp_path / "m.npz"))
    for obs in (RecursiveObserver(clf), loaded):
        for value, what in ((np.nan, "NaN"), (np.inf, "infinite")):
            row = X.iloc[0].to_numpy().copy()
            row[1] = value
            with pytest.raises(ValueError, match=f"output column 'obstacles' is {what}, which "
                                                 "the output model"):
                obs.update(row)
    row = signals.iloc[0].to_numpy().copy()
    row[0] = np.inf
    with pytest.raises(ValueError, match="raw column 'ground' is infinite"):
        RecursiveObserver(scaled).update(row)
