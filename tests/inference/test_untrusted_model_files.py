"""A forged model file can at worst be refused: never a crash, a hang or a runaway allocation.

Every forged file here has its checksum recomputed (anyone can), and is loaded and stepped
in a subprocess with a timeout, so a segfault or a hang fails the test rather than the
suite.
"""

import io
import json
import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.dummy import DummyClassifier
from sklearn.ensemble import ExtraTreesClassifier, RandomForestClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.decomposition import PCA
from sklearn.mixture import GaussianMixture
from sklearn.naive_bayes import GaussianNB
from sklearn.neighbors import KNeighborsClassifier
from sklearn.neural_network import MLPClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import MaxAbsScaler, MinMaxScaler, RobustScaler, StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier, ExtraTreeClassifier

from skautomata import StochasticAutomatonClassifier
from skautomata.datasets import make_quantisation_demo
from skautomata.inference import TRUSTED_TYPES, ModelFileError, load_model, save_model
from skautomata.inference.model_file import checksum

skops_io = pytest.importorskip("skops.io")

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT = 120
REFUSED = 3

# the child loads each file, steps it on a few rows and reports, one JSON line per file; its
# own peak memory is measured around the loads
CHILD = textwrap.dedent("""
    import json, resource, sys
    import numpy as np
    from skautomata.inference import ModelFileError, load_model
    files, rows, trusted = json.loads(sys.stdin.read())
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    code = 0
    for path in files:
        print(json.dumps({"file": path}), flush=True)
        try:
            obs = load_model(path, trusted=trusted)
            out = [obs.update(np.asarray(row, dtype=float)).tolist() for row in rows]
            result = {"ok": out}
        except ModelFileError as exc:
            result, code = {"refused": str(exc)}, 3
        except Exception as exc:
            result, code = {"other": f"{type(exc).__name__}: {exc}"}, 4
        print(json.dumps(result), flush=True)
    grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base
    print(json.dumps({"grown_kib": grown}), flush=True)
    sys.exit(code if len(files) == 1 else 0)
""")


def _run(files, rows, trusted=()):
    """Load and step each file in one subprocess: ``(returncode, results, grown KiB)``."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", CHILD], input=json.dumps(
        [[str(f) for f in files], np.asarray(rows).tolist(), list(trusted)]),
        capture_output=True, text=True, timeout=TIMEOUT, env=env, cwd=ROOT)
    lines = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    assert proc.returncode >= 0, f"the child died of signal {-proc.returncode} at {lines[-1:]}"
    results = [line for line in lines if "file" not in line and "grown_kib" not in line]
    assert len(results) == len(files), proc.stderr[-3000:]
    return proc.returncode, results, lines[-1]["grown_kib"]


def _assert_refused(path, match, rows, trusted=()):
    rc, [result], _ = _run([path], rows, trusted)
    assert rc == REFUSED and "refused" in result, result
    assert match in result["refused"], result["refused"]


@pytest.fixture(scope="module")
def demo():
    return make_quantisation_demo(300, random_state=0)


def _genuine(estimator, demo, tmp_path, trusted=()):
    X, y = demo
    clf = StochasticAutomatonClassifier(output_model=estimator, output_weight=1.0).fit(X, y)
    path = save_model(clf, tmp_path / "genuine.npz", trusted=trusted)
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    header = json.loads(arrays.pop("__header__").tobytes())
    return header, arrays, clf.behaviour_.output_model


def _write(header, arrays, path):
    """The file with its checksum recomputed, as a forger would."""
    header = dict(header)
    header["checksum"] = checksum(header, arrays)
    out = {**arrays, "__header__": np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)}
    np.savez_compressed(path, **out)
    return path


def _forge(header, arrays, estimator, path):
    arrays = dict(arrays)
    arrays["output.estimator"] = np.frombuffer(skops_io.dumps(estimator), dtype=np.uint8)
    return _write(header, arrays, path)


def _fitted(output_model):
    return getattr(output_model, "estimator_", None) or output_model.estimators_


def _with_nodes(tree_est, change):
    """A copy of a fitted tree classifier whose node array was changed in place."""
    est = skops_io.loads(skops_io.dumps(tree_est), trusted=list(TRUSTED_TYPES))
    # the tree's own constructor arguments: their number differs between scikit-learn releases
    cls, args, state = est.tree_.__reduce__()
    state["nodes"] = state["nodes"].copy()
    change(state["nodes"])
    tree = cls(*args)
    tree.__setstate__(state)
    est.tree_ = tree
    return est


def _inner(nodes):
    return int(np.flatnonzero(nodes["left_child"] != -1)[0])


def _set(field, value, at=_inner):
    def change(nodes):
        nodes[field][at(nodes)] = value
    return change


TREE_FORGERIES = {
    "a child past the nodes": _set("left_child", 10**6),
    "a negative child": _set("right_child", -7),
    "the root its own child": _set("left_child", 0, at=lambda nodes: 0),
    "a feature past the columns": _set("feature", 10**6),
    "a negative feature": _set("feature", -3),
}
TREE_MESSAGES = {"a child past the nodes": "child is outside the tree",
                 "a negative child": "child is outside the tree",
                 "the root its own child": "child is outside the tree",
                 "a feature past the columns": "splits on a column outside",
                 "a negative feature": "splits on a column outside"}


# ------------------------------------------------------- 1. forged estimators
@pytest.mark.parametrize("case", sorted(TREE_FORGERIES))
def test_a_forged_decision_tree_is_refused(demo, tmp_path, case):
    header, arrays, model = _genuine(DecisionTreeClassifier(random_state=0), demo, tmp_path)
    forged = _with_nodes(_fitted(model), TREE_FORGERIES[case])
    path = _forge(header, arrays, forged, tmp_path / "forged.npz")
    _assert_refused(path, TREE_MESSAGES[case], demo[0][:2])


@pytest.mark.parametrize("forest", [RandomForestClassifier, ExtraTreesClassifier])
@pytest.mark.parametrize("case", ["a child past the nodes", "the root its own child",
                                  "a feature past the columns"])
def test_a_forest_with_one_forged_tree_is_refused(demo, tmp_path, forest, case):
    header, arrays, model = _genuine(forest(n_estimators=3, random_state=0), demo, tmp_path)
    est = _fitted(model)
    est.estimators_[-1] = _with_nodes(est.estimators_[-1], TREE_FORGERIES[case])
    path = _forge(header, arrays, est, tmp_path / "forged.npz")
    _assert_refused(path, TREE_MESSAGES[case], demo[0][:2])


def test_the_genuine_forest_still_loads_and_steps(demo, tmp_path):
    header, arrays, model = _genuine(RandomForestClassifier(n_estimators=3, random_state=0),
                                     demo, tmp_path)
    path = _forge(header, arrays, _fitted(model), tmp_path / "same.npz")
    rc, [result], _ = _run([path], demo[0][:3])
    assert rc == 0 and np.allclose(np.sum(result["ok"], axis=1), 1), result


@pytest.mark.parametrize("name, attribute, change, match", [
    ("nb", "theta_", lambda a: a[:, :1], "theta_ has shape"),
    ("nb", "var_", lambda a: -a, "var_ must be positive"),
    ("nb", "class_prior_", lambda a: a[:2], "class_prior_"),
    ("gmm", "means_", lambda a: a[:, :1], "means_ has shape"),
    ("gmm", "weights_", lambda a: a * 3, "weights_"),
    ("scaled logistic", "coef_", lambda a: a[:, :1], "coef_ has shape"),
])
def test_wrong_shaped_fitted_arrays_are_refused(demo, tmp_path, name, attribute, change, match):
    estimator = {"nb": GaussianNB(), "gmm": GaussianMixture(2, random_state=0),
                 "scaled logistic": make_pipeline(StandardScaler(), LogisticRegression())}[name]
    header, arrays, model = _genuine(estimator, demo, tmp_path)
    fitted = _fitted(model)
    targets = fitted if isinstance(fitted, list) else [fitted]
    for target in targets:
        target = target[-1] if hasattr(target, "steps") else target
        setattr(target, attribute, np.ascontiguousarray(change(getattr(target, attribute))))
    path = _forge(header, arrays, fitted, tmp_path / "forged.npz")
    _assert_refused(path, match, demo[0][:2])


def _types_named(schema):
    if isinstance(schema, dict):
        own = {f"{schema['__module__']}.{schema['__class__']}"} if "__class__" in schema else set()
        return own.union(*(_types_named(v) for v in schema.values()))
    if isinstance(schema, list):
        return set().union(*(_types_named(v) for v in schema))
    return set()


UNCHECKED = {
    "knn": (lambda: KNeighborsClassifier(3), "KNeighborsClassifier"),
    "svc": (lambda: SVC(probability=True, random_state=0), "SVC"),
    "mlp": (lambda: MLPClassifier((4,), max_iter=50, random_state=0), "MLPClassifier"),
}


def _forge_unchecked(name, est):
    """The forgeries that crashed or read past buffers when these types were read unchecked."""
    if name == "knn":
        est._y = np.full_like(est._y, 10**6)
    elif name == "svc":
        est._dual_coef_ = np.ascontiguousarray(est._dual_coef_[:, :1])
    else:
        est.coefs_[0] = np.ascontiguousarray(est.coefs_[0][:1])
    return est


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
@pytest.mark.parametrize("name", sorted(UNCHECKED))
def test_types_without_a_check_are_refused_by_default(demo, tmp_path, name):
    """No check covers these: a file naming them is refused unless the caller trusts them by
    name, forged or not; trusted, the genuine file loads."""
    make, short = UNCHECKED[name]
    with pytest.raises(ValueError, match="trusted="):
        _genuine(make(), demo, tmp_path)
    data = skops_io.dumps(StochasticAutomatonClassifier(output_model=make(), output_weight=1.0)
                          .fit(*demo).behaviour_.output_model.estimator_)
    extra = sorted(_types_named(json.loads(zipfile.ZipFile(io.BytesIO(data))
                                           .read("schema.json"))) - set(TRUSTED_TYPES))
    header, arrays, model = _genuine(make(), demo, tmp_path, trusted=extra)
    genuine = tmp_path / "genuine.npz"
    _assert_refused(genuine, "not trusted", demo[0][:2])
    rc, [result], _ = _run([genuine], demo[0][:2], trusted=extra)
    assert rc == 0 and "ok" in result, result
    est = _forge_unchecked(name, _fitted(model))
    _assert_refused(_forge(header, arrays, est, tmp_path / "forged.npz"), short, demo[0][:2])


# ------------------------------------------ 2. one budget, regular files only
def test_nested_skops_members_share_the_files_budget(demo, tmp_path):
    """Stored zeros in the skops bytes deflate away in the npz, and a deflated member of
    zeros inside them would have passed a separate allowance for the inner archive."""
    header, arrays, model = _genuine(GaussianNB(), demo, tmp_path)
    genuine = arrays["output.estimator"].tobytes()
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(genuine)) as source, zipfile.ZipFile(out, "w") as target:
        for info in source.infolist():
            target.writestr(info, source.read(info.filename))
        target.writestr("padding", b"\0" * 1_500_000)  # stored: weighs on the outer file
        target.writestr(zipfile.ZipInfo("bomb"), b"\0" * 50_000_000,
                        compress_type=zipfile.ZIP_DEFLATED)
    arrays = {**arrays, "output.estimator": np.frombuffer(out.getvalue(), dtype=np.uint8)}
    path = _write(header, arrays, tmp_path / "nested.npz")
    assert path.stat().st_size < 300_000
    rc, [result], grown = _run([path], demo[0][:1])
    assert rc == REFUSED and "expands to" in result["refused"], result
    assert grown < 256 * 1024


def test_a_device_is_refused_before_it_is_read(demo):
    _assert_refused("/dev/zero", "not a regular file", demo[0][:1])


def test_a_fifo_is_refused_without_waiting_for_a_writer(demo, tmp_path):
    fifo = tmp_path / "model.npz"
    os.mkfifo(fifo)
    _assert_refused(fifo, "not a regular file", demo[0][:1])


def test_a_directory_is_refused(tmp_path):
    with pytest.raises(ModelFileError):
        load_model(tmp_path)


# --------------------------------------------------------- 3. state labels
@pytest.mark.parametrize("classes", [[0, 1, 1.0], [True, 1, 2], [0, 1, "b"], [0, 1, 1],
                                     ["a", "b", "a"], [0.5, 1.5, float("nan")]])
def test_duplicate_or_mixed_state_labels_are_refused(demo, tmp_path, classes):
    header, arrays, _ = _genuine(GaussianNB(), demo, tmp_path)
    path = _write({**header, "classes": classes}, arrays, tmp_path / "forged.npz")
    with pytest.raises(ModelFileError, match="state labels"):
        load_model(path)


def test_labels_of_one_type_still_load(demo, tmp_path):
    header, arrays, _ = _genuine(GaussianNB(), demo, tmp_path)
    for classes in (["a", "b", "c"], [0.5, 1.5, 2.5], [3, 1, 2]):
        path = _write({**header, "classes": classes}, arrays, tmp_path / "labels.npz")
        assert list(load_model(path).automaton.classes_) == classes


def test_a_one_state_model_is_refused_at_save_and_nothing_is_written(tmp_path):
    X = np.random.default_rng(0).integers(0, 2, (30, 1))
    with pytest.warns(UserWarning):
        clf = StochasticAutomatonClassifier().fit(X, np.zeros(30, dtype=int))
    path = tmp_path / "one.npz"
    with pytest.raises(ValueError, match="at least two state labels"):
        save_model(clf, path)
    assert not path.exists()


# ------------------------------------- random corruption of every accepted type
ACCEPTED = {
    "gaussian-nb": lambda: GaussianNB(),
    "decision-tree": lambda: DecisionTreeClassifier(max_depth=4, random_state=0),
    "extra-tree": lambda: ExtraTreeClassifier(max_depth=4, random_state=0),
    "random-forest": lambda: RandomForestClassifier(n_estimators=2, max_depth=3,
                                                    random_state=0),
    "extra-trees": lambda: ExtraTreesClassifier(n_estimators=2, max_depth=3, random_state=0),
    "dummy": lambda: DummyClassifier(),
    "scaled logistic": lambda: make_pipeline(StandardScaler(), LogisticRegression()),
    "gaussian-mixture": lambda: GaussianMixture(2, random_state=0),
    "scaled gaussian-mixture": lambda: make_pipeline(StandardScaler(),
                                                     GaussianMixture(2, covariance_type="diag",
                                                                     random_state=0)),
    "min-max scaled nb": lambda: make_pipeline(MinMaxScaler(clip=True), GaussianNB()),
    "max-abs scaled nb": lambda: make_pipeline(MaxAbsScaler(), GaussianNB()),
    "robust scaled tree": lambda: make_pipeline(RobustScaler(),
                                                DecisionTreeClassifier(max_depth=3)),
    "whitened pca nb": lambda: make_pipeline(PCA(1, whiten=True), GaussianNB()),
    "tied gaussian-mixture": lambda: GaussianMixture(2, covariance_type="tied",
                                                     random_state=0),
    "spherical gaussian-mixture": lambda: GaussianMixture(2, covariance_type="spherical",
                                                          random_state=0),
}


@pytest.fixture(scope="module")
def genuine_files(demo, tmp_path_factory):
    folder = tmp_path_factory.mktemp("genuine")
    out = {}
    for name, make in ACCEPTED.items():
        header, arrays, model = _genuine(make(), demo, folder)
        out[name] = (header, arrays, skops_io.dumps(_fitted(model)))
    return out


def _slots(obj, seen=None):
    """``(owner, key)`` of every fitted array an estimator holds, a tree's nodes included."""
    from sklearn.base import BaseEstimator

    seen = set() if seen is None else seen
    if id(obj) in seen:
        return []
    seen.add(id(obj))
    found = []
    if isinstance(obj, list):
        for i, item in enumerate(obj):
            found += [(obj, i)] if isinstance(item, np.ndarray) else _slots(item, seen)
    elif isinstance(obj, tuple):
        for item in obj:
            found += _slots(item, seen)
    elif isinstance(obj, BaseEstimator):
        for key, value in vars(obj).items():
            if isinstance(value, np.ndarray):
                found.append((obj, key))
            elif key == "tree_":
                found += [(obj, ("tree_", "nodes")), (obj, ("tree_", "values"))]
            else:
                found += _slots(value, seen)
    return found


VALUES = st.one_of(st.integers(-(2**40), 2**40), st.sampled_from(
    [0, -1, 1, 2, 10**6, -(2**31), 2**62, np.nan, np.inf, -np.inf, 1e300, -0.0]),
    st.floats(-1e6, 1e6))


def _corrupt(data, blob):
    """One random change to one fitted array of the estimator in ``blob``."""
    from sklearn.tree._tree import Tree

    est = skops_io.loads(blob, trusted=list(TRUSTED_TYPES))
    slots = _slots(est)
    nodes = [slot for slot in slots if isinstance(slot[1], tuple)]
    # a tree's nodes are what a forged file would crash on: half the draws go to them
    owner, key = data.draw(st.sampled_from(nodes if nodes and data.draw(st.booleans())
                                           else slots))
    if isinstance(key, tuple):
        tree = owner.tree_
        state = tree.__getstate__()
        array = state[key[1]].copy()
    else:
        array = owner[key] if isinstance(owner, list) else getattr(owner, key)
        array = np.array(array)
    how = data.draw(st.sampled_from(["value", "value", "shape", "dtype"]))
    if how == "value" and array.size:
        flat = array.reshape(-1)
        i = data.draw(st.integers(0, flat.size - 1))
        field = data.draw(st.sampled_from(array.dtype.names)) if array.dtype.names else None
        value = data.draw(VALUES)
        try:
            if field is None:
                flat[i] = value
            else:
                flat[i][field] = value
        except (ValueError, OverflowError, TypeError):
            pass
    elif how == "shape" and array.ndim:
        axis = data.draw(st.integers(0, array.ndim - 1))
        array = np.delete(array, 0, axis=axis) if data.draw(st.booleans()) else \
            np.concatenate([array, array.take([0], axis=axis)], axis=axis) if \
            array.shape[axis] else array
    elif how == "dtype" and not array.dtype.names:
        array = array.astype(data.draw(st.sampled_from([np.int8, np.float32, np.int64])))
    array = np.ascontiguousarray(array)
    if isinstance(key, tuple):
        state[key[1]] = array
        new = Tree(tree.n_features, np.asarray(tree.n_classes), tree.n_outputs)
        new.__setstate__(state)  # refuses (in this process) some wrong shapes and dtypes
        owner.tree_ = new
    elif isinstance(owner, list):
        owner[key] = array
    else:
        setattr(owner, key, array)
    return est


def test_the_random_corruption_covers_every_trusted_estimator_type(genuine_files):
    """Every scikit-learn type a model file reads by default is in one of the corrupted
    files, so a type added to TRUSTED_TYPES without a case here fails."""
    named = set().union(*(_types_named(json.loads(zipfile.ZipFile(io.BytesIO(blob))
                                                  .read("schema.json")))
                          for _, _, blob in genuine_files.values()))
    estimators = {name for name in TRUSTED_TYPES if name.startswith("sklearn.")}
    assert estimators - named == set()


@settings(max_examples=3, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_random_corruption_is_refused_or_gives_a_valid_model(genuine_files, demo,
                                                            tmp_path_factory, data):
    folder = tmp_path_factory.mktemp("forged")
    files = []
    for name, (header, arrays, blob) in genuine_files.items():
        try:
            est = _corrupt(data, blob)
            files.append(_forge(header, arrays, est, folder / f"{name}.npz"))
        except (ValueError, TypeError, OverflowError):
            continue  # the forgery itself could not be built
    rc, results, grown = _run(files, demo[0][:3])
    assert rc == 0
    for path, result in zip(files, results):
        assert "other" not in result, (path.name, result)
        if "ok" in result:
            rows = np.asarray(result["ok"])
            assert np.all(np.isfinite(rows)) and np.allclose(rows.sum(axis=1), 1), path.name
    assert grown < 256 * 1024
