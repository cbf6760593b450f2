"""Estimator output models in the safe model file: round trips and every tampering refused."""

import io
import json
import re
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.ensemble import HistGradientBoostingClassifier, RandomForestClassifier
from sklearn.linear_model import LogisticRegression, SGDClassifier
from sklearn.mixture import GaussianMixture
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import make_quantisation_demo
from skautomata.inference import (TRUSTED_TYPES, ModelFileError, RecursiveObserver, load_model,
                                  save_model)
from skautomata.inference import model_file
from skautomata.inference.model_file import checksum

pytest.importorskip("skops")


def _online(obs, rows):
    return np.array([obs.update(row).copy() for row in rows])


@pytest.fixture(scope="module")
def demo():
    X, y = make_quantisation_demo(1500, random_state=4)
    return X, y


def _with_nans(X, seed=0):
    X = X.copy()
    rng = np.random.default_rng(seed)
    X[rng.random(X.shape) < 0.1] = np.nan
    return X


ESTIMATORS = {
    "hgb-multiclass": lambda: HistGradientBoostingClassifier(max_iter=40, random_state=0),
    "logistic": lambda: LogisticRegression(),
    "sgd-log-loss": lambda: SGDClassifier(loss="log_loss", random_state=0),
    "gaussian-nb (skops)": lambda: GaussianNB(),
    "random-forest (skops)": lambda: RandomForestClassifier(n_estimators=5, random_state=0),
    "scaled logistic (skops)": lambda: make_pipeline(StandardScaler(), LogisticRegression()),
    "gaussian-mixture density (skops)": lambda: GaussianMixture(2, random_state=0),
    "scaled gaussian-mixture density (skops)": lambda: make_pipeline(
        StandardScaler(), GaussianMixture(2, random_state=0)),
}
# how each is written: (kind, evaluator) of the file's output-model metadata
WRITTEN_AS = {
    "hgb-multiclass": ("classifier", "trees"),
    "logistic": ("classifier", "linear"),
    "sgd-log-loss": ("classifier", "linear"),
    "gaussian-nb (skops)": ("classifier", "skops"),
    "random-forest (skops)": ("classifier", "skops"),
    "scaled logistic (skops)": ("classifier", "skops"),
    "gaussian-mixture density (skops)": ("density", "skops"),
    "scaled gaussian-mixture density (skops)": ("density", "skops"),
}


def test_the_round_trips_cover_every_way_an_estimator_is_written():
    assert set(WRITTEN_AS) == set(ESTIMATORS)
    assert set(WRITTEN_AS.values()) == {("classifier", "trees"), ("classifier", "linear"),
                                        ("classifier", "skops"), ("density", "skops")}


@pytest.mark.parametrize("name", sorted(ESTIMATORS))
def test_round_trip_gives_the_pipelines_predict_proba_row_by_row(demo, tmp_path, name):
    X, y = demo
    X = _with_nans(X) if name.startswith("hgb") else X
    clf = StochasticAutomatonClassifier(output_model=ESTIMATORS[name](), output_weight=0.7,
                                        temporal_strength=1.0)
    clf.fit(X[:1000], y[:1000])
    test = X[1000:1300]
    expected = clf.predict_proba(test)
    path = save_model(clf, tmp_path / "m.npz")
    with np.load(path, allow_pickle=False) as archive:
        meta = json.loads(archive["__header__"].tobytes())["output_model"]["meta"]
    assert (meta["kind"], meta["evaluator"]) == WRITTEN_AS[name]
    obs = load_model(path)
    np.testing.assert_allclose(_online(obs, test), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_online(RecursiveObserver(clf), test), expected, rtol=0,
                               atol=1e-12)
    np.testing.assert_allclose(obs.automaton.predict_proba(test), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(obs.automaton.score_samples(test), clf.score_samples(test),
                               rtol=0, atol=1e-9)


@pytest.mark.parametrize("estimator", [
    HistGradientBoostingClassifier(max_iter=30, random_state=0), LogisticRegression()])
def test_binary_classifiers_in_a_quantiser_free_pipeline_with_an_input(tmp_path, estimator):
    """Two states (a sigmoid link), an input column, NaN routed by the trees."""
    rng = np.random.default_rng(1)
    n = 1200
    y = (np.arange(n) // 60) % 2
    X = np.column_stack([rng.normal(2.0 * y, 1.0), rng.normal(-y, 1.0),
                         (np.arange(n) % 5 > 0).astype(float)])
    if isinstance(estimator, HistGradientBoostingClassifier):
        X[rng.random(n) < 0.15, 0] = np.nan
    clf = StochasticAutomatonClassifier(output_model=estimator, input_features=[2],
                                        output_weight=1.0, temporal_strength=1.0)
    clf.fit(X[:800], y[:800])
    obs = load_model(save_model(clf, tmp_path / "m.npz"))
    np.testing.assert_allclose(_online(obs, X[800:]), clf.predict_proba(X[800:]), rtol=0,
                               atol=1e-12)
    assert obs.automaton.behaviour_.output_model.estimator_.classes_.tolist() == [0, 1]


@pytest.mark.parametrize("output_model", ["joint", "independent"])
def test_quantised_models_still_round_trip(demo, tmp_path, output_model):
    X, y = demo
    pipe = make_pipeline(OptimisedQuantiser(),
                         StochasticAutomatonClassifier(output_model=output_model))
    pipe.fit(X[:1000], y[:1000])
    obs = load_model(save_model(pipe, tmp_path / "m.npz"))
    np.testing.assert_allclose(_online(obs, X[1000:1200]), pipe.predict_proba(X[1000:1200]),
                               rtol=0, atol=1e-12)


def test_a_categorical_gradient_boosting_model_is_refused_clearly(tmp_path):
    """Category bitsets are not supported: a clear error, and the in-memory observer
    still equals the batch rows (through scikit-learn)."""
    rng = np.random.default_rng(2)
    y = (np.arange(600) // 50) % 2
    X = np.column_stack([np.where(rng.random(600) < 0.8, y, 1 - y) + 2 * rng.integers(0, 2, 600),
                         rng.normal(y, 1.0)])
    hgb = HistGradientBoostingClassifier(max_iter=10, categorical_features=[0], random_state=0)
    clf = StochasticAutomatonClassifier(output_model=hgb, output_weight=1.0,
                                        temporal_strength=1.0).fit(X[:400], y[:400])
    with pytest.raises(ValueError, match="categorical features"):
        save_model(clf, tmp_path / "m.npz")
    obs = RecursiveObserver(clf)
    np.testing.assert_allclose(_online(obs, X[400:]), clf.predict_proba(X[400:]), rtol=0,
                               atol=1e-12)


# ------------------------------------------------------------------ tampering
@pytest.fixture(scope="module")
def saved_trees(demo, tmp_path_factory):
    X, y = demo
    clf = StochasticAutomatonClassifier(
        output_model=HistGradientBoostingClassifier(max_iter=5, max_leaf_nodes=8,
                                                    random_state=0),
        output_weight=1.0).fit(_with_nans(X), y)
    path = save_model(clf, tmp_path_factory.mktemp("m") / "trees.npz")
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    return arrays


def _resigned(arrays, path, header_change=None, allow_pickle=False):
    out = {k: v for k, v in arrays.items() if k != "__header__"}
    header = json.loads(arrays["__header__"].tobytes().decode())
    if header_change is not None:
        header_change(header)
    header["checksum"] = checksum(header, out)
    out["__header__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    with open(path, "wb") as handle:
        if allow_pickle:
            np.savez(handle, **out)
        else:
            np.savez(handle, **{k: np.asarray(v) for k, v in out.items()})
    return path


def _first_inner(arrays):
    leaf = arrays["output.is_leaf"]
    return int(np.flatnonzero(leaf == 0)[0])


def _tamper_child_out_of_range(a):
    a["output.left"][_first_inner(a)] = 10_000


def _tamper_cycle(a):
    i = _first_inner(a)
    inner = np.flatnonzero(a["output.is_leaf"][: a["output.starts"][1]] == 0)
    # a later inner node of the first tree points back at the root
    a["output.right"][inner[-1]] = 0 if len(inner) > 1 else i


def _tamper_self_loop(a):
    i = _first_inner(a)
    a["output.left"][i] = i


def _tamper_two_parents(a):
    i = _first_inner(a)
    a["output.right"][i] = a["output.left"][i]


def _tamper_leaf_flag_on_inner(a):
    a["output.is_leaf"][_first_inner(a)] = 1


def _tamper_leaf_flag_off_leaf(a):
    a["output.is_leaf"][int(np.flatnonzero(a["output.is_leaf"] == 1)[0])] = 0


def _tamper_nan_threshold(a):
    a["output.threshold"][_first_inner(a)] = np.nan


def _tamper_inf_value(a):
    a["output.value"][int(np.flatnonzero(a["output.is_leaf"] == 1)[0])] = np.inf


def _tamper_feature(a):
    a["output.feature"][_first_inner(a)] = 2


def _tamper_starts(a):
    a["output.starts"][-1] += 1


def _tamper_tree_count(a):
    a["output.starts"] = a["output.starts"][:-1].copy()
    a["output.starts"][-1] = len(a["output.is_leaf"])


def _tamper_baseline(a):
    a["output.baseline"] = a["output.baseline"][:-1].copy()


def _tamper_classes(a):
    a["output.classes"] = np.array([0, 0, 1])


def _tamper_prior(a):
    a["output.prior"] = np.array([0.0, 0.5, 0.5])


def _tamper_flag_value(a):
    a["output.nan_left"][0] = 7


TREE_TAMPERING = {
    "child out of range": (_tamper_child_out_of_range, "outside its tree"),
    "a cycle": (_tamper_cycle, "outside its tree|parents"),
    "a self loop": (_tamper_self_loop, "not after its parent"),
    "two parents": (_tamper_two_parents, "parents"),
    "leaf flag on an inner node": (_tamper_leaf_flag_on_inner, "a leaf has a left child"),
    "leaf flag off a leaf": (_tamper_leaf_flag_off_leaf, "not after its parent"),
    "NaN threshold": (_tamper_nan_threshold, "'threshold' holds NaN"),
    "infinite leaf value": (_tamper_inf_value, "'value' holds NaN or infinite"),
    "feature out of range": (_tamper_feature, "'feature' holds values outside"),
    "node count": (_tamper_starts, "shape"),
    "tree count": (_tamper_tree_count, "whole number of iterations"),
    "baseline size": (_tamper_baseline, "'baseline' has shape"),
    "classes": (_tamper_classes, "increasing state codes"),
    "prior": (_tamper_prior, "'prior' must be positive"),
    "flag value": (_tamper_flag_value, "'nan_left' holds values outside"),
}


@pytest.mark.parametrize("case", sorted(TREE_TAMPERING))
def test_inconsistent_tree_arrays_are_model_file_errors(saved_trees, tmp_path, case):
    tamper, match = TREE_TAMPERING[case]
    arrays = {k: np.array(v) for k, v in saved_trees.items()}
    tamper(arrays)
    with pytest.raises(ModelFileError, match=match):
        load_model(_resigned(arrays, tmp_path / "bad.npz"))


def test_the_untampered_tree_file_loads(saved_trees, tmp_path):
    obs = load_model(_resigned(dict(saved_trees), tmp_path / "good.npz"))
    assert np.isfinite(obs.update([np.nan, 0.5])).all()


@pytest.mark.parametrize("change, match", [
    (lambda m: m.update(evaluator="pickle"), "not a known pair"),
    (lambda m: m.update(kind="density"), "not a known pair"),
    (lambda m: m.update(floor=1.5), "'floor'"),
])
def test_tampered_estimator_metadata_is_a_model_file_error(saved_trees, tmp_path, change,
                                                           match):
    def header_change(header):
        change(header["output_model"]["meta"])

    with pytest.raises(ModelFileError, match=match):
        load_model(_resigned(dict(saved_trees), tmp_path / "bad.npz", header_change))


def test_a_pickled_object_array_is_refused(saved_trees, tmp_path):
    arrays = dict(saved_trees)
    arrays["output.value"] = np.array([{"__reduce__": "os.system"}], dtype=object)
    with pytest.raises(ModelFileError, match="Python objects"):
        load_model(_resigned(arrays, tmp_path / "bad.npz", allow_pickle=True))


# ---------------------------------------------------------------- skops path
@pytest.fixture(scope="module")
def saved_skops(demo, tmp_path_factory):
    X, y = demo
    clf = StochasticAutomatonClassifier(output_model=GaussianNB(), output_weight=1.0).fit(X, y)
    path = save_model(clf, tmp_path_factory.mktemp("m") / "nb.npz")
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    return arrays


def _rewrite_schema(data: bytes, change) -> bytes:
    source = zipfile.ZipFile(io.BytesIO(data))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as target:
        for info in source.infolist():
            content = source.read(info.filename)
            if info.filename == "schema.json":
                schema = json.loads(content)
                change(schema)
                content = json.dumps(schema).encode()
            target.writestr(info.filename, content)
    return out.getvalue()


def _as_array(data: bytes):
    return np.frombuffer(data, dtype=np.uint8).copy()


def _name_os_system(schema):
    schema["__module__"], schema["__class__"] = "os", "system"


def _nest_an_untrusted_type(schema):
    schema["content"]["content"]["extra"] = {"__class__": "Popen", "__module__": "subprocess",
                                             "__loader__": "ObjectNode", "content": {}}


@pytest.mark.parametrize("change", [_name_os_system, _nest_an_untrusted_type])
def test_untrusted_skops_types_are_model_file_errors(saved_skops, tmp_path, change):
    arrays = dict(saved_skops)
    data = arrays["output.estimator"].tobytes()
    arrays["output.estimator"] = _as_array(_rewrite_schema(data, change))
    with pytest.raises(ModelFileError, match="not trusted"):
        load_model(_resigned(arrays, tmp_path / "bad.npz"))


def _types_named(schema):
    """Every module.class a skops schema names, walked here independently of skautomata."""
    if isinstance(schema, dict):
        own = {f"{schema['__module__']}.{schema['__class__']}"} if "__class__" in schema else set()
        return own.union(*(_types_named(v) for v in schema.values()))
    if isinstance(schema, list):
        return set().union(*(_types_named(v) for v in schema))
    return set()


def _schema(data: bytes):
    return json.loads(zipfile.ZipFile(io.BytesIO(data)).read("schema.json"))


def test_a_forged_type_off_the_trusted_types_is_refused_by_name(saved_skops, tmp_path):
    """LinearSVC is a genuine scikit-learn classifier, but not on TRUSTED_TYPES: a file naming
    it is refused, and the error names exactly the types off the list."""
    forged = "sklearn.svm._classes.LinearSVC"
    assert forged not in TRUSTED_TYPES

    def rename(schema):
        schema["__module__"], schema["__class__"] = forged.rsplit(".", 1)

    data = _rewrite_schema(saved_skops["output.estimator"].tobytes(), rename)
    off_the_list = sorted(_types_named(_schema(data)) - set(TRUSTED_TYPES))
    assert off_the_list == [forged]
    arrays = dict(saved_skops)
    arrays["output.estimator"] = _as_array(data)
    with pytest.raises(ModelFileError,
                       match=re.escape(f"not trusted: {off_the_list}")):
        load_model(_resigned(arrays, tmp_path / "bad.npz"))


def test_the_list_a_file_is_checked_against_is_trusted_types(saved_skops, tmp_path,
                                                             monkeypatch):
    """Every type of the genuine file is on skautomata.inference.TRUSTED_TYPES and it loads;
    with GaussianNB taken off that list, the same file is refused naming it."""
    assert TRUSTED_TYPES is model_file.TRUSTED_TYPES
    assert _types_named(_schema(saved_skops["output.estimator"].tobytes())) <= \
        set(TRUSTED_TYPES)
    path = _resigned(dict(saved_skops), tmp_path / "nb.npz")
    load_model(path)
    nb = "sklearn.naive_bayes.GaussianNB"
    monkeypatch.setattr(model_file, "TRUSTED_TYPES", tuple(t for t in TRUSTED_TYPES if t != nb))
    with pytest.raises(ModelFileError, match=re.escape(f"not trusted: {[nb]}")):
        load_model(path)


def test_a_trusted_looking_estimator_of_another_kind_is_refused(saved_skops, tmp_path):
    """A transformer in place of the classifier: on the list, but not a classifier."""
    import skops.io

    arrays = dict(saved_skops)
    arrays["output.estimator"] = _as_array(skops.io.dumps(StandardScaler().fit([[0.0], [1.0]])))
    with pytest.raises(ModelFileError, match="not a classifier"):
        load_model(_resigned(arrays, tmp_path / "bad.npz"))


@pytest.mark.parametrize("data, match", [
    (b"not a zip at all", "not skops' format"),
    (None, "expand"),
])
def test_malformed_skops_bytes_are_model_file_errors(saved_skops, tmp_path, data, match):
    if data is None:  # a small deflated member declaring a huge size
        out = io.BytesIO()
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("schema.json", b" " * 50_000_000)
        data = out.getvalue()
    arrays = dict(saved_skops)
    arrays["output.estimator"] = _as_array(data)
    with pytest.raises(ModelFileError, match=match):
        load_model(_resigned(arrays, tmp_path / "bad.npz"))


def test_a_loaded_classifier_cannot_be_refitted_but_clones(demo, tmp_path):
    from sklearn.base import clone

    X, y = demo
    clf = StochasticAutomatonClassifier(output_model=LogisticRegression(), output_weight=1.0,
                                        temporal_strength=1.0).fit(X[:500], y[:500])
    automaton = load_model(save_model(clf, tmp_path / "m.npz")).automaton
    with pytest.raises(ValueError, match="cannot be refitted"):
        clone(automaton).fit(X[:500], y[:500])


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_any_change_to_a_tree_array_is_refused_or_still_walks(saved_trees, tmp_path_factory,
                                                             data):
    """A re-signed file with one changed node entry either fails validation or is a
    working model whose walks end (children after parents): never a hang or a crash."""
    name = data.draw(st.sampled_from(["output.feature", "output.left", "output.right",
                                      "output.is_leaf", "output.nan_left", "output.nan_split",
                                      "output.starts"]))
    arrays = {k: np.array(v) for k, v in saved_trees.items()}
    a = arrays[name].astype(np.int64)
    a[data.draw(st.integers(0, a.size - 1))] = data.draw(st.integers(-3, 2 * a.max() + 3))
    arrays[name] = a
    path = _resigned(arrays, tmp_path_factory.mktemp("bad") / "bad.npz")
    try:
        obs = load_model(path)
    except ModelFileError:
        return
    for row in ([np.nan, np.nan], [0.0, 0.0], [np.inf, -np.inf], [5.0, -5.0]):
        assert np.all(np.isfinite(obs.update(row)))
