"""The online observer from raw signals agrees exactly with the batch observer."""

import warnings

import numpy as np
import pytest
from sklearn.compose import ColumnTransformer
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.automaton import JointOutputModel
from skautomata.datasets import load_orchard_signals, make_quantisation_demo
from skautomata.inference import RecursiveObserver


def _online(obs, rows):
    proba, loglik, modes = [], [], []
    for row in rows:
        proba.append(obs.update(row).copy())
        loglik.append(obs.log_likelihood)
        modes.append(obs.last_mode)
    return np.array(proba), np.array(loglik), np.array(modes)


@pytest.mark.parametrize("output_model", ["joint", "independent"])
def test_pipeline_from_raw_signals_equals_batch(output_model):
    X, y = make_quantisation_demo(1500, random_state=1)
    pipe = make_pipeline(OptimisedQuantiser(),
                         StochasticAutomatonClassifier(output_model=output_model))
    pipe.fit(X[:1000], y[:1000])
    X_test = X[1000:1300].copy()
    X_test[50] = [1e6, -1e6]        # far outside training: outer levels
    X_test[60, 0] = np.nan          # the NaN level, never seen in training
    obs = RecursiveObserver(pipe)
    proba, loglik, _ = _online(obs, X_test)
    np.testing.assert_allclose(proba, pipe.predict_proba(X_test), atol=1e-12)
    Xq = pipe[0].transform(X_test)
    np.testing.assert_allclose(loglik, pipe[-1].score_samples(Xq), atol=1e-9)
    assert obs.n_steps == len(X_test)
    assert obs.state == pipe[-1].classes_[proba[-1].argmax()]
    assert obs.confidence == pytest.approx(proba[-1].max())
    np.testing.assert_array_equal(obs.possible_states, proba[-1] > 0)
    obs.reset()
    np.testing.assert_allclose(obs.update(X_test[0]), proba[0])


def test_orchard_column_transformer_with_motion_input_and_recovery():
    data = load_orchard_signals(as_frame=True)
    signals = list(data.feature_names)
    X = data.data.assign(moving=data.moving)
    quantise = ColumnTransformer([("levels", OptimisedQuantiser(), signals)],
                                 remainder="passthrough")
    still = np.eye(4, dtype=bool)
    automaton = StochasticAutomatonClassifier(
        input_features=[5], transition_mask=np.stack([still, np.ones((4, 4), bool)]),
        transition_bias=0.0, output_model=JointOutputModel(pseudocount=0.0, smoothing=0.0),
        output_weight=1.0)
    pipe = make_pipeline(quantise, automaton)
    train = np.asarray(data.sequence_id) != 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pipe.fit(X[train], data.target[train],
                 stochasticautomatonclassifier__sequence_ids=data.sequence_id[train])
        rows = X[~train].to_numpy()[:600]
        batch = pipe[-1].filter(pipe[0].transform(X[~train][:600]))
    assert batch.recovered.any()  # pure counts: some steps of the new tour are impossible
    obs = RecursiveObserver(pipe)
    proba, loglik, modes = _online(obs, rows)
    np.testing.assert_allclose(proba, batch.proba, atol=1e-12)
    np.testing.assert_array_equal(modes, batch.mode)
    np.testing.assert_allclose(loglik, batch.log_likelihood, atol=1e-9)


def test_estimator_output_model_and_split_outputs_inputs():
    X, y = make_quantisation_demo(900, random_state=2)
    moving = (np.arange(900) % 9 > 0).astype(float)
    Xi = np.column_stack([X, moving])
    clf = StochasticAutomatonClassifier(output_model=LogisticRegression(), input_features=[2],
                                        output_weight=0.5).fit(Xi[:600], y[:600])
    obs = RecursiveObserver(clf)
    proba, _, _ = _online(obs, Xi[600:700])
    np.testing.assert_allclose(proba, clf.predict_proba(Xi[600:700]), atol=1e-12)
    obs.reset()
    split = np.array([obs.update(row[:2], inputs=row[2:]).copy() for row in Xi[600:700]])
    np.testing.assert_allclose(split, proba, atol=1e-12)
    pipe = make_pipeline(StandardScaler(), StochasticAutomatonClassifier(
        output_model=LogisticRegression(), output_weight=1.0)).fit(X[:600], y[:600])
    online, _, _ = _online(RecursiveObserver(pipe), X[600:650])
    np.testing.assert_allclose(online, pipe.predict_proba(X[600:650]), atol=1e-12)


def test_bad_rows_are_refused():
    X, y = make_quantisation_demo(600, random_state=0)
    pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier()).fit(X, y)
    obs = RecursiveObserver(pipe)
    with pytest.raises(ValueError, match="expected 2 raw values"):
        obs.update([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="inputs=None"):
        obs.update([1.0], inputs=[0])
    bare = RecursiveObserver(pipe[-1])
    with pytest.raises(ValueError, match="integer"):
        bare.update([0.5, 1])
    with pytest.raises(ValueError, match="integer"):
        bare.update([np.nan, 1])
    with pytest.raises(TypeError, match="StochasticAutomatonClassifier"):
        RecursiveObserver(make_pipeline(OptimisedQuantiser()))


def test_a_pandas_row_is_read_by_name_in_any_order(tmp_path):
    import pandas as pd

    from skautomata.inference import load_model, save_model

    X, y = make_quantisation_demo(600, random_state=0)
    frame = pd.DataFrame(X, columns=["a", "b"])
    pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier()).fit(frame, y)
    expected = pipe.predict_proba(frame.iloc[:30])
    for obs in (RecursiveObserver(pipe), load_model(save_model(pipe, tmp_path / "m.npz"))):
        shuffled = [obs.update(frame.iloc[k][["b", "a"]]).copy() for k in range(30)]
        np.testing.assert_allclose(shuffled, expected, atol=1e-12)
        with pytest.raises(ValueError, match="lacks the model's columns"):
            obs.update(frame.iloc[0][["a"]])


def test_an_observer_pickles_with_its_belief():
    import pickle

    X, y = make_quantisation_demo(600, random_state=0)
    pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier()).fit(X, y)
    obs = RecursiveObserver(pipe)
    obs.update(X[0])
    copy = pickle.loads(pickle.dumps(obs))
    np.testing.assert_array_equal(copy.update(X[1]), obs.update(X[1]))
