"""The safe model file: round trip, and every corruption is a clear ModelFileError."""

import io
import json
import pickle
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.automaton import JointOutputModel
from skautomata.datasets import load_orchard_signals, make_quantisation_demo
from skautomata.inference import ModelFileError, RecursiveObserver, load_model, save_model
from skautomata.inference.model_file import checksum
from skautomata.orchard import make_orchard_pipeline


def _online(obs, rows):
    return np.array([obs.update(row).copy() for row in rows])


@pytest.fixture(scope="module")
def demo():
    X, y = make_quantisation_demo(1200, random_state=3)
    return X, y


@pytest.mark.parametrize("output_model", ["joint", "independent"])
def test_round_trip_gives_identical_outputs(demo, tmp_path, output_model):
    X, y = demo
    pipe = make_pipeline(OptimisedQuantiser(),
                         StochasticAutomatonClassifier(output_model=output_model))
    pipe.fit(X[:800], y[:800])
    path = save_model(pipe, tmp_path / "model.npz")
    obs = load_model(path)
    X_test = X[800:].copy()
    X_test[10, 1] = np.nan
    np.testing.assert_array_equal(_online(obs, X_test), _online(RecursiveObserver(pipe), X_test))
    np.testing.assert_allclose(_online(load_model(path), X_test), pipe.predict_proba(X_test),
                               atol=1e-12)
    levels = pipe[0].transform(X_test)
    np.testing.assert_array_equal(obs.automaton.predict_proba(levels),
                                  pipe[-1].predict_proba(levels))
    assert obs.automaton.output_weight_ == pipe[-1].output_weight_
    # pickle keeps working as for any scikit-learn estimator
    again = pickle.loads(pickle.dumps(pipe))
    np.testing.assert_array_equal(again.predict_proba(X_test), pipe.predict_proba(X_test))


@pytest.mark.parametrize("strength", [0.0, 1.0, 7.5, np.inf])
def test_the_joint_back_off_in_use_is_recorded(demo, tmp_path, strength):
    """The file says which strength the model uses (not "auto"), inf included, and the
    loaded observer is that model."""
    X, y = demo
    levels = OptimisedQuantiser().fit(X[:800], y[:800]).transform(X)
    clf = StochasticAutomatonClassifier(output_weight=0.5,
                                        output_model=JointOutputModel(smoothing=strength))
    clf.fit(levels[:800], y[:800])
    obs = load_model(save_model(clf, tmp_path / "model.npz"))
    assert obs.automaton.joint_smoothing_ == strength == clf.joint_smoothing_
    np.testing.assert_allclose(obs.automaton.predict_proba(levels[800:]),
                               clf.predict_proba(levels[800:]), atol=1e-12)


def test_orchard_pipeline_with_input_and_topology(tmp_path):
    data = load_orchard_signals(as_frame=True)
    X = data.data.assign(moving=data.moving)
    pipe = make_orchard_pipeline()
    still = np.eye(4, dtype=bool)
    ids = np.asarray(data.sequence_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pipe.fit(X[ids != 0], data.target[ids != 0],
                 stochasticautomatonclassifier__sequence_ids=ids[ids != 0])
    rows = X[ids == 0].to_numpy()[:400]
    obs = load_model(save_model(pipe, tmp_path / "orchard.npz"))
    np.testing.assert_allclose(_online(obs, rows), pipe.predict_proba(X[ids == 0][:400]),
                               atol=1e-12)
    assert obs.automaton.transition_matrix_[0][~still].max() == 0  # still: no zone change


class _OwnClassifier(ClassifierMixin, BaseEstimator):
    """A classifier of a type no model file trusts."""

    def fit(self, X, y):
        self.classes_ = np.unique(y)
        self.n_features_in_ = X.shape[1]
        return self

    def predict_proba(self, X):
        return np.full((len(X), len(self.classes_)), 1 / len(self.classes_))


def test_what_cannot_be_written_without_pickle_is_refused(demo, tmp_path):
    X, y = demo
    over_own = StochasticAutomatonClassifier(output_model=_OwnClassifier(), output_weight=1.0)
    with pytest.raises(ValueError, match="not trusted.*pickle"):
        save_model(over_own.fit(X, y), tmp_path / "m.npz")
    with pytest.raises(ValueError, match="fitted"):
        save_model(StochasticAutomatonClassifier(), tmp_path / "m.npz")


@pytest.fixture(scope="module")
def saved(demo, tmp_path_factory):
    X, y = demo
    pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier()).fit(X, y)
    path = save_model(pipe, tmp_path_factory.mktemp("m") / "model.npz")
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    return path, arrays


def _write(arrays, path):
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)
    return path


def _header(arrays):
    return json.loads(arrays["__header__"].tobytes().decode())


def _with_header(arrays, header):
    out = {k: v for k, v in arrays.items() if k != "__header__"}
    header = dict(header)
    header["checksum"] = checksum(header, out)  # a tamperer who re-signs
    out["__header__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    return out


CORRUPTIONS = ["nan", "negative", "shape", "rows", "drop", "dtype"]


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_any_corrupted_array_is_a_model_file_error(saved, tmp_path_factory, data):
    _, arrays = saved
    name = data.draw(st.sampled_from(sorted(k for k in arrays if k != "__header__")))
    how = data.draw(st.sampled_from(CORRUPTIONS))
    bad = dict(arrays)
    a = np.array(arrays[name])
    if how == "drop":
        del bad[name]
    elif how == "shape":
        bad[name] = a.reshape(-1)[:-1] if a.size > 1 else np.zeros(3)
    elif how == "dtype":
        bad[name] = np.array(["x"] * max(a.size, 1))
    elif a.size == 0:
        bad[name] = np.ones(3)
    elif how == "nan":
        if a.dtype.kind != "f":
            return
        a.flat[data.draw(st.integers(0, a.size - 1))] = np.nan
        bad[name] = a
    elif how == "negative":
        a.flat[data.draw(st.integers(0, a.size - 1))] = -1
        bad[name] = a
    else:  # "rows": a probability (or count) changed without renormalising
        a = a.astype(float)
        a.flat[data.draw(st.integers(0, a.size - 1))] += 0.25
        bad[name] = a
    path = _write(bad, tmp_path_factory.mktemp("bad") / "bad.npz")
    with pytest.raises(ModelFileError, match="checksum|missing"):
        load_model(path)
    # with the checksum recomputed, validation itself must refuse what is not a model
    header = _header(arrays)
    bad.pop("__header__")
    resigned = _write(_with_header(bad, header), tmp_path_factory.mktemp("bad") / "bad.npz")
    try:
        obs = load_model(resigned)
    except ModelFileError as exc:
        assert str(resigned) in str(exc)
        return
    # what validation lets through is still a working model (e.g. a moved cut point)
    assert how in ("rows", "negative")
    assert np.all(np.isfinite(obs.update(np.zeros(obs._n_raw))))


@pytest.mark.parametrize("change, match", [
    (lambda h: h.update(version=1), "version 1"),
    (lambda h: h.update(format="pickle"), "format"),
    (lambda h: h.update(classes=[0]), "classes"),
    (lambda h: h.update(output_model="estimator"), "output_model"),
    (lambda h: h.update(output_weight=float("nan")), "output_weight"),
    (lambda h: h.update(front_end=[["exec", 0]]), "front_end"),
    (lambda h: h.update(input_columns=[5]), "partition"),
    (lambda h: h.update(input_columns=[0, 1], output_columns=[],
                        input_radices=[2**40, 2**40]), "input radices"),
    (lambda h: h.update(classes=[[1], [2], [3]]), "classes"),
    (lambda h: h.update(temporal_strength=2.0), "temporal_strength"),
    (lambda h: h.update(output_model={"name": "joint"}), "output_model"),
    (lambda h: h["params"].update(cv=1), "invalid parameters.*'cv'"),
])
def test_tampered_header_is_a_model_file_error(saved, tmp_path, change, match):
    _, arrays = saved
    header = _header(arrays)
    change(header)
    with pytest.raises(ModelFileError, match=match):
        load_model(_write(_with_header(arrays, header), tmp_path / "bad.npz"))


def test_any_change_breaks_the_checksum(saved, tmp_path):
    _, arrays = saved
    header = _header(arrays)
    header["output_weight"] = header["output_weight"] / 2  # a valid-looking change
    bad = dict(arrays)
    bad["__header__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    with pytest.raises(ModelFileError, match="checksum"):
        load_model(_write(bad, tmp_path / "bad.npz"))


def test_not_a_model_file(saved, tmp_path):
    path, _ = saved
    raw = path.read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ModelFileError, match="not a skautomata model file"):
        load_model(tmp_path / "cut.npz")
    buffer = io.BytesIO()
    pickle.dump({"a": 1}, buffer)
    (tmp_path / "pickle.npz").write_bytes(buffer.getvalue())
    with pytest.raises(ModelFileError):
        load_model(tmp_path / "pickle.npz")


@pytest.mark.parametrize("strength", [0.5, np.inf])
def test_a_loaded_joint_model_takes_another_back_off_strength(demo, tmp_path, strength):
    X, y = demo
    pipe = make_pipeline(OptimisedQuantiser(),
                         StochasticAutomatonClassifier(output_weight=0.7)).fit(X[:600], y[:600])
    obs = load_model(save_model(pipe, tmp_path / "model.npz"))
    levels = pipe[0].transform(X[600:700])
    loaded, fitted = obs.automaton.behaviour_, pipe[-1].behaviour_
    for model in (loaded, fitted):
        model.output_model.set_smoothing(strength)
        model.set_output_weight(0.7)
    frame_loaded = loaded.frame(levels, np.zeros(len(levels), dtype=np.int64))
    frame_fitted = fitted.frame(levels, np.zeros(len(levels), dtype=np.int64))
    np.testing.assert_array_equal(frame_loaded.W, frame_fitted.W)
    np.testing.assert_allclose(frame_loaded.O, frame_fitted.O, rtol=1e-12)
    np.testing.assert_allclose(loaded.kernel.blocks, fitted.kernel.blocks, rtol=1e-12)


def _zip(path, members, compression=0):
    import zipfile

    with zipfile.ZipFile(path, "w", compression) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return path


def _npy(array):
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def test_a_file_of_deflated_zeros_is_refused_before_decompression(tmp_path):
    import zipfile

    path = _zip(tmp_path / "bomb.npz", {"zeros.npy": _npy(np.zeros(20_000_000))},
                zipfile.ZIP_DEFLATED)
    assert path.stat().st_size < 1_000_000
    with pytest.raises(ModelFileError, match="expands to 160,000,128 bytes"):
        load_model(path)


def test_a_member_declaring_a_huge_shape_is_refused_before_allocation(tmp_path):
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False,
                                                  "shape": (10**12,)})
    path = _zip(tmp_path / "shape.npz", {"transition.npy": header.getvalue() + bytes(64)})
    with pytest.raises(ModelFileError, match="declares shape"):
        load_model(path)


@pytest.mark.parametrize("members, match", [
    ({"notes.txt": b"not an array"}, "not a numpy array"),
    ({"objects.npy": _npy(np.array([{"a": 1}], dtype=object))}, "Python objects"),
])
def test_foreign_members_are_refused(tmp_path, members, match):
    with pytest.raises(ModelFileError, match=match):
        load_model(_zip(tmp_path / "foreign.npz", members))


def test_a_plain_npy_file_is_a_model_file_error(tmp_path):
    np.save(tmp_path / "plain.npy", np.zeros(3))
    with pytest.raises(ModelFileError, match="not a skautomata model file"):
        load_model(tmp_path / "plain.npy")


def test_a_deeply_nested_header_is_a_model_file_error(saved, tmp_path):
    _, arrays = saved
    bad = dict(arrays)
    bad["__header__"] = np.frombuffer(b"[" * 100_000 + b"]" * 100_000, dtype=np.uint8)
    with pytest.raises(ModelFileError, match="header"):
        load_model(_write(bad, tmp_path / "deep.npz"))
