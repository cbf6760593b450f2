"""A model file holds a pipeline with window features, and a forged window section is refused.

The loaded observer steps the window features one raw row at a time in its ring
buffers; it is checked against the original pipeline's batch ``predict_proba``
(whole sequences transformed at once, then the batch filter), sequence by sequence.
"""

import json
import zipfile

import numpy as np
import pandas as pd
import pytest
import sklearn
from orchard_replay import COLUMNS
from sklearn.compose import ColumnTransformer
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.cli import main
from skautomata.inference import ModelFileError, RecursiveObserver, load_model, replay_log, \
    save_model
from skautomata.inference.model_file import checksum
from skautomata.preprocessing import WindowFeatures


@pytest.fixture(scope="module")
def tours():
    rng = np.random.default_rng(3)
    y = np.repeat(rng.integers(0, 3, 36), 15)
    X = rng.normal(y[:, None] * np.array([1.0, -0.5, 0.3]), 1.5, (len(y), 3))
    X[rng.random(X.shape) < 0.02] = np.nan       # missing readings: skipped by the windows
    ids = np.repeat(np.arange(6), 90)
    return pd.DataFrame(X, columns=["speed", "height", "width"]), y, ids


def _trees():
    return HistGradientBoostingClassifier(max_iter=10, random_state=0)


def _quantised(frame):
    return [OptimisedQuantiser(), StochasticAutomatonClassifier(output_model="independent",
                                                                output_weight=1.0)]


def _columns(frame):
    """A column transformer quantising two window features, passing one through."""
    ct = ColumnTransformer([("q", OptimisedQuantiser(), [3, 4]),
                            ("raw", "passthrough", [0])])
    return [ct, StochasticAutomatonClassifier(output_model=_trees(), output_weight=0.5,
                                              temporal_strength=0.7)]


def _trees_only(frame):
    return [StochasticAutomatonClassifier(output_model=_trees(), output_weight=0.5)]


def _fit(tours, rest, window=None, as_frame=True):
    X, y, ids = tours
    X = X if as_frame else X.to_numpy()
    window = window or WindowFeatures(windows=(3, 7), statistics=("mean", "std", "min", "diff",
                                                                  "ewm"))
    with sklearn.config_context(enable_metadata_routing=True):
        pipe = make_pipeline(window, *rest(X)).fit(X, y, sequence_ids=ids)
        batch = pipe.predict_proba(X, sequence_ids=ids)
    return pipe, batch


def _online(observer, X, ids):
    X = np.asarray(X, dtype=float)
    rows = []
    for s in np.unique(ids):
        observer.reset()
        rows += [observer.update(x).copy() for x in X[ids == s]]
    return np.vstack(rows)


@pytest.mark.parametrize("rest", [_trees_only, _quantised, _columns])
@pytest.mark.parametrize("as_frame", [True, False])
def test_the_loaded_observer_gives_the_batch_beliefs(tours, rest, as_frame, tmp_path):
    X, y, ids = tours
    pipe, batch = _fit(tours, rest, as_frame=as_frame)
    loaded = load_model(save_model(pipe, tmp_path / "m.npz"))
    np.testing.assert_allclose(_online(loaded, X, ids), batch, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_online(RecursiveObserver(pipe), X, ids), batch, rtol=0,
                               atol=1e-12)


def test_parameters_other_than_the_defaults_round_trip(tours, tmp_path):
    X, y, ids = tours
    window = WindowFeatures(windows=5, statistics="max", min_periods=None, ddof=0,
                            keep_original=False)
    pipe, batch = _fit(tours, _trees_only, window)
    path = save_model(pipe, tmp_path / "m.npz")
    with zipfile.ZipFile(path) as archive:
        header = json.loads(np.lib.format.read_array(archive.open("__header__.npy")).tobytes())
    assert header["window_features"] == {
        "windows": [5], "statistics": ["max"], "min_periods": None, "ddof": 0,
        "keep_original": False, "n_features": 3, "n_features_out": 3}
    np.testing.assert_allclose(_online(load_model(path), X, ids), batch, rtol=0, atol=1e-12)


def test_a_pandas_row_is_read_by_name_and_a_reset_restarts_the_windows(tours, tmp_path):
    X, y, ids = tours
    pipe, batch = _fit(tours, _trees_only)
    loaded = load_model(save_model(pipe, tmp_path / "m.npz"))
    shuffled = X[["width", "speed", "height"]]
    first = np.vstack([loaded.update(shuffled.iloc[k]).copy() for k in range(90)])
    np.testing.assert_allclose(first, batch[:90], rtol=0, atol=1e-12)
    # without a reset the next tour's windows start in the last rows of the first
    loaded.update(X.iloc[90])
    assert not np.allclose(loaded.belief, batch[90], atol=1e-6)
    loaded.reset()
    np.testing.assert_allclose(loaded.update(X.iloc[90]), batch[90], rtol=0, atol=1e-12)


def test_a_transformer_between_the_windows_and_the_automaton_is_refused_at_save(tours,
                                                                                tmp_path):
    pipe, _ = _fit(tours, lambda X: [StandardScaler(), *_trees_only(X)])
    with pytest.raises(ValueError, match="optionally after WindowFeatures first"):
        save_model(pipe, tmp_path / "m.npz")
    assert not (tmp_path / "m.npz").exists()


# ------------------------------------------------------------------ forged sections
@pytest.fixture(scope="module")
def genuine(tours, tmp_path_factory):
    pipe, _ = _fit(tours, _quantised)
    path = save_model(pipe, tmp_path_factory.mktemp("genuine") / "m.npz")
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    header = json.loads(arrays.pop("__header__").tobytes())
    return header, arrays


def _forged(genuine, path, change):
    """The genuine file with its header changed and the checksum recomputed, as a forger
    would."""
    header, arrays = json.loads(json.dumps(genuine[0])), dict(genuine[1])
    change(header)
    header["checksum"] = checksum(header, arrays)
    np.savez_compressed(path, **arrays, __header__=np.frombuffer(json.dumps(header).encode(),
                                                                 dtype=np.uint8))
    return path


def _section(**entries):
    def change(header):
        header["window_features"].update(entries)
    return change


def _drop(key):
    def change(header):
        del header["window_features"][key]
    return change


FORGED = [
    (_section(windows=[0, 7]), "'windows' must be distinct whole numbers"),
    (_section(windows=[7, 7]), "'windows' must be distinct whole numbers"),
    (_section(windows=[3.0, 7]), "'windows' must be distinct whole numbers"),
    (_section(windows=[float("nan"), 7]), "'windows' must be distinct whole numbers"),
    (_section(windows=[True, 7]), "'windows' must be distinct whole numbers"),
    (_section(windows=[]), "'windows' must be distinct whole numbers"),
    (_section(windows=7), "'windows' must be distinct whole numbers"),
    (_section(windows=[3, 10**12]), "would not fit in memory"),
    (_section(statistics=["mean", "median"]), "cannot be rebuilt from it: unknown statistic "
                                               "'median'; choose among"),
    (_section(statistics="mean"), "'statistics' must be distinct statistic names"),
    (_section(statistics=[["mean"]]), "'statistics' must be distinct statistic names"),
    (_section(statistics=["mean", "mean"]), "'statistics' must be distinct statistic names"),
    (_section(min_periods=float("nan")), "'min_periods' must be null or a whole number"),
    (_section(min_periods=4), "'min_periods' must be null or a whole number"),
    (_section(min_periods=0), "'min_periods' must be null or a whole number"),
    (_section(ddof=-1), "'ddof' must be a whole number"),
    (_section(ddof=float("inf")), "'ddof' must be a whole number"),
    (_section(keep_original="yes"), "'keep_original' must be true or false"),
    (_section(n_features=2), "'n_features' is 2, but the model takes 3 raw columns"),
    (_section(n_features_out=30), "'n_features_out' is 30, but its parameters give 33"),
    (_section(windows=[3]), "'n_features_out' is 33, but its parameters give 18"),
    (_drop("ddof"), "must have the entries"),
    (lambda h: h.update(window_features=[3, 7]), "must have the entries"),
    (lambda h: h.update(version=3), "a version 3 file has no window features"),
    (lambda h: h["front_end"][0].__setitem__(1, 33), "front_end entry 0 is malformed"),
]


@pytest.mark.parametrize("change, match", FORGED)
def test_a_forged_window_section_is_a_model_file_error(genuine, tmp_path, change, match):
    path = _forged(genuine, tmp_path / "forged.npz", change)
    with pytest.raises(ModelFileError, match=match):
        load_model(path)


def test_the_unchanged_section_rewritten_still_loads(genuine, tours, tmp_path):
    X, y, ids = tours
    path = _forged(genuine, tmp_path / "same.npz", lambda header: None)
    pipe, batch = _fit(tours, _quantised)
    np.testing.assert_allclose(_online(load_model(path), X, ids), batch, rtol=0, atol=1e-12)


# ------------------------------------------------------------------ replay
def test_a_csv_replays_through_the_window_model_file(window_fitted, window_model_file, table,
                                                     tmp_path, capsys):
    part = table[table.tour.isin([0, 1])].groupby("tour").head(120)
    path = tmp_path / "signals.csv"
    part.drop(columns=["zone"]).to_csv(path, index=False)
    with sklearn.config_context(enable_metadata_routing=True):
        expected = window_fitted.predict_proba(part[COLUMNS], sequence_ids=part.tour)
    result = replay_log(window_model_file, path, sequence="tour")
    np.testing.assert_allclose(result.filter(regex="^p_").to_numpy(), expected, atol=1e-12)
    out = tmp_path / "belief.csv"
    assert main(["replay", str(window_model_file), str(path), "--sequence", "tour", "--out",
                 str(out), "--quiet"]) == 0
    written = pd.read_csv(out)
    np.testing.assert_allclose(written.filter(regex="^p_").to_numpy(), expected, atol=1e-12)
    np.testing.assert_array_equal(written.state, window_fitted[-1].classes_[
        expected.argmax(axis=1)])
