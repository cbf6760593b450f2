"""A safe model file: a fitted quantiser + automaton as plain arrays and JSON, no pickle.

A model file from elsewhere cannot execute code: it is an ``.npz`` archive
read with ``allow_pickle=False`` holding numeric arrays and one JSON header
(``__header__``, UTF-8 bytes). Loading validates everything before use — the
format and version, every shape, that probabilities are finite, non-negative
and sum to one — and gives a working :class:`RecursiveObserver` that takes
raw signal rows. The checksum detects damage, not tampering (anyone can
recompute it): the contents are validated, never trusted.

Format ``skautomata-model`` version 3
-------------------------------------
Header (JSON): ``format``, ``version``, ``checksum`` (:func:`checksum`),
``classes`` (the state labels), ``params`` (the automaton's scalar
parameters), ``n_features`` (automaton columns), ``n_raw`` (raw columns),
``input_columns``, ``output_columns``, ``input_radices``, ``output_weight``,
``front_end`` (per automaton column ``["level", raw_column, nan_level]``
with its cut points in array ``cuts_<k>``, or ``["pass", raw_column]``),
``temporal_strength`` (s: the observer uses s T + (1 - s) P0 within the
mask), ``feature_names`` (or null), and ``output_model``: ``{"name": ...,
"meta": {...}}``, the output model's name and metadata.
Arrays: ``transition`` (M, N, N, as identified), ``initial`` (N,), ``mask``
(M, N, N, int8 0/1: the feasible transitions), ``cuts_<k>``, and the
output model's own arrays, each named ``output.<name>`` (see each output
model's ``to_arrays``).

The estimator output models (``"classifier"``, ``"density"``; version 2 named both
``"estimator"``) keep no pickle either: a
HistGradientBoosting classifier is its trees' node arrays (read back into a
compiled evaluator after checking that they form trees), a logistic linear
classifier its coefficients, and any other estimator skops' format: an
output model's ``to_arrays`` may give any value that is not an array (an
estimator, a list of them), written as the uint8 bytes of skops' format and
read back with :meth:`StoredArrays.estimator`, only if every type it names
is in :data:`TRUSTED_TYPES`.

This module owns the whole file: the header, the automaton's and the front
end's arrays, the validated reading of every array (:class:`StoredArrays`,
what each output model's ``from_arrays`` reads its own arrays with), and
skops' reading and writing.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import numbers
import zipfile
from pathlib import Path

import numpy as np
from sklearn.base import clone
from sklearn.pipeline import Pipeline

from .._files import atomic_write
from .._json import to_jsonable
from ..automaton import StochasticAutomatonClassifier, StorableOutputModel, restore_automaton
from ..automaton.output_models import output_model_class
from ._front_end import LevelColumn, PassColumn, chosen_model, quantisation_rules
from .observer import RecursiveObserver

FORMAT = "skautomata-model"
VERSION = 3
_OUTPUT_PREFIX = "output."
# the automaton parameters a file records (scalars; a mask or an estimator is not one)
_PARAMS = ("output_model", "transition_bias", "output_weight", "cv", "initial_state")
# above this many transition cells the tables could not be built (as in the classifier)
_MAX_CELLS = 2**25
# a model file's arrays (and an estimator's skops bytes) deflate at most this much (numbers
# compress a few times; zeros by a thousand): beyond, they are refused before anything is
# decompressed
_MAX_EXPANSION = 64
_SLACK_BYTES = 2**20
_MAX_MEMBERS = 10_000
_MAX_SKOPS_MEMBERS = 100_000
_MAX_SKOPS_DEPTH = 200
_TOL = 1e-9

#: The only types the estimator of a model file may name (``module.qualified_name``), in
#: skops' format: every type it names must be on this list, checked before skops reads
#: anything else, and skops is given the same list. No function is on it (skops would look
#: it up by name), so an estimator holding one (a ``FunctionTransformer``, a
#: HistGradientBoosting model with categorical features) is refused.
TRUSTED_TYPES = (
    # containers, numbers and arrays
    "builtins.dict", "builtins.list", "builtins.tuple", "builtins.str", "builtins.int",
    "builtins.float", "builtins.bool", "builtins.NoneType", "numpy.ndarray", "numpy.dtype",
    "numpy.float64", "numpy.float32", "numpy.int64", "numpy.int32", "numpy.uint64",
    "numpy.uint32", "numpy.uint8", "numpy.int8", "numpy.bool_", "numpy.bool",
    "numpy.random.mtrand.RandomState", "numpy.random._generator.Generator",
    "numpy.random._pcg64.PCG64",
    # classifiers
    "sklearn.naive_bayes.GaussianNB", "sklearn.naive_bayes.BernoulliNB",
    "sklearn.naive_bayes.MultinomialNB", "sklearn.naive_bayes.ComplementNB",
    "sklearn.naive_bayes.CategoricalNB",
    "sklearn.discriminant_analysis.LinearDiscriminantAnalysis",
    "sklearn.discriminant_analysis.QuadraticDiscriminantAnalysis",
    "sklearn.linear_model._logistic.LogisticRegression",
    "sklearn.linear_model._logistic.LogisticRegressionCV",
    "sklearn.linear_model._stochastic_gradient.SGDClassifier",
    "sklearn.svm._classes.SVC", "sklearn.svm._classes.NuSVC",
    "sklearn.tree._classes.DecisionTreeClassifier", "sklearn.tree._classes.ExtraTreeClassifier",
    "sklearn.tree._classes.DecisionTreeRegressor", "sklearn.tree._tree.Tree",
    "sklearn.ensemble._forest.RandomForestClassifier",
    "sklearn.ensemble._forest.ExtraTreesClassifier",
    "sklearn.ensemble._gb.GradientBoostingClassifier", "sklearn.dummy.DummyClassifier",
    "sklearn._loss.loss.HalfBinomialLoss", "sklearn._loss.loss.HalfMultinomialLoss",
    "sklearn._loss._loss.CyHalfBinomialLoss", "sklearn._loss._loss.CyHalfMultinomialLoss",
    "sklearn._loss.link.LogitLink", "sklearn._loss.link.MultinomialLogit",
    "sklearn._loss.link.Interval",
    "sklearn.neighbors._classification.KNeighborsClassifier",
    "sklearn.neighbors._kd_tree.KDTree", "sklearn.neighbors._ball_tree.BallTree",
    "sklearn.metrics._dist_metrics.EuclideanDistance64",
    "sklearn.neural_network._multilayer_perceptron.MLPClassifier",
    "sklearn.neural_network._stochastic_optimizers.AdamOptimizer",
    "sklearn.neural_network._stochastic_optimizers.SGDOptimizer",
    "sklearn.preprocessing._label.LabelBinarizer", "sklearn.preprocessing._label.LabelEncoder",
    # density models (one per state)
    "sklearn.mixture._gaussian_mixture.GaussianMixture",
    "sklearn.mixture._bayesian_mixture.BayesianGaussianMixture",
    "sklearn.neighbors._kde.KernelDensity",
    # preprocessing in front of either
    "sklearn.pipeline.Pipeline", "sklearn.preprocessing._data.StandardScaler",
    "sklearn.preprocessing._data.MinMaxScaler", "sklearn.preprocessing._data.RobustScaler",
    "sklearn.preprocessing._data.MaxAbsScaler", "sklearn.impute._base.SimpleImputer",
    "sklearn.decomposition._pca.PCA",
)


class ModelFileError(ValueError):
    """A model file that is malformed, of another version, or inconsistent."""


# ------------------------------------------------------------ skops' format
class _Untrusted(ValueError):
    """Estimator bytes that name a type off the list, or are not skops' format."""


def _skops():
    try:
        import skops.io
    except ImportError as exc:
        raise ImportError("writing or reading this estimator in a model file needs skops: "
                          "pip install 'skautomata[skops]'") from exc
    return skops.io


def _schema_types(schema) -> set:
    """Every ``module.class`` a skops schema names (iteratively: no recursion limit)."""
    found, stack = set(), [(schema, 0)]
    while stack:
        node, depth = stack.pop()
        if depth > _MAX_SKOPS_DEPTH:
            raise _Untrusted("the estimator's schema is nested too deeply")
        if isinstance(node, dict):
            if "__class__" in node:
                module, name = node.get("__module__"), node.get("__class__")
                if not isinstance(module, str) or not isinstance(name, str):
                    raise _Untrusted("the estimator's schema names a malformed type")
                found.add(f"{module}.{name}")
            stack.extend((v, depth + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, depth + 1) for v in node)
    return found


def _check_skops(data: bytes) -> None:
    """Bounded sizes and only trusted types, before skops reads the content."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            members = archive.infolist()
            if len(members) > _MAX_SKOPS_MEMBERS:
                raise _Untrusted(f"{len(members)} members in the estimator's bytes")
            total = sum(info.file_size for info in members)
            if total > _MAX_EXPANSION * len(data) + _SLACK_BYTES:
                raise _Untrusted(f"the estimator's bytes expand to {total:,} bytes from "
                                 f"{len(data):,}: refused")
            schema = json.loads(archive.read("schema.json").decode("utf-8"))
    except (zipfile.BadZipFile, KeyError, ValueError, UnicodeDecodeError, RecursionError,
            EOFError, OSError) as exc:
        if isinstance(exc, _Untrusted):
            raise
        raise _Untrusted(f"the estimator's bytes are not skops' format "
                         f"({type(exc).__name__})") from exc
    untrusted = sorted(_schema_types(schema) - frozenset(TRUSTED_TYPES))
    if untrusted:
        raise _Untrusted(f"the estimator names types that are not trusted: {untrusted} "
                         "(only skautomata.inference.TRUSTED_TYPES are read)")


def _skops_dumps(estimator) -> np.ndarray:
    """The estimator in skops' format as uint8 bytes; ValueError if a type is not trusted."""
    data = _skops().dumps(estimator)
    try:
        _check_skops(data)
    except _Untrusted as exc:
        raise ValueError(f"{type(estimator).__name__} cannot be written to a model file: {exc}; "
                         "use pickle or joblib, from sources you trust") from exc
    return np.frombuffer(data, dtype=np.uint8).copy()


def _skops_loads(array: np.ndarray):
    """The estimator of :func:`_skops_dumps`; :class:`_Untrusted` on anything not trusted."""
    data = np.ascontiguousarray(array, dtype=np.uint8).tobytes()
    _check_skops(data)
    skops_io = _skops()
    try:
        return skops_io.loads(data, trusted=list(TRUSTED_TYPES))
    except Exception as exc:  # skops raises many kinds on malformed content
        raise _Untrusted(f"skops could not read the estimator ({type(exc).__name__}: "
                         f"{exc})") from exc


def _is_array(value) -> bool:
    """Whether an output model's value is written as a numeric array (else in skops' format)."""
    if isinstance(value, (np.ndarray, np.generic, numbers.Number)):
        return True
    return isinstance(value, (list, tuple)) and all(_is_array(v) for v in value)


# ------------------------------------------------------------ reading arrays
class StoredArrays:
    """The named arrays of one section of a model file, read with checks.

    Every accessor raises :class:`ModelFileError` naming the file and the
    array on anything unexpected: a missing array, another dtype or shape,
    NaN or infinity, probabilities outside [0, 1] or not summing to one, an
    estimator naming a type off :data:`TRUSTED_TYPES`. An output model's
    ``from_arrays`` reads its arrays with these methods.

    Parameters
    ----------
    arrays : dict of str to ndarray
    source : str
        The file, for messages.
    prefix : str, default=""
        Prefix of this section's array names in the file.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.inference import ModelFileError, StoredArrays
    >>> stored = StoredArrays({"p": np.array([0.25, 0.75])}, "model.npz")
    >>> stored.probabilities("p", shape=(2,)).tolist()
    [0.25, 0.75]
    >>> try:
    ...     stored.array("q")
    ... except ModelFileError as exc:
    ...     print(exc)
    model.npz: array 'q' is missing
    """

    def __init__(self, arrays: dict, source: str, prefix: str = ""):
        self._arrays = arrays
        self.source = str(source)
        self.prefix = prefix

    def fail(self, message: str):
        """Raise :class:`ModelFileError` for this file."""
        raise ModelFileError(f"{self.source}: {message}")

    def __contains__(self, name: str) -> bool:
        return self.prefix + name in self._arrays

    def array(self, name: str, shape=None, kind: str = "f", ndim=None) -> np.ndarray:
        """The array ``name``: float64 and finite (``kind="f"``) or integers (``kind="i"``)."""
        key = self.prefix + name
        if key not in self._arrays:
            self.fail(f"array {name!r} is missing")
        a = self._arrays[key]
        if a.dtype.kind not in ("iu" if kind == "i" else "fiu"):
            self.fail(f"array {name!r} has dtype {a.dtype}, expected "
                      f"{'integers' if kind == 'i' else 'numbers'}")
        if shape is not None and a.shape != tuple(shape):
            self.fail(f"array {name!r} has shape {a.shape}, expected {tuple(shape)}")
        if ndim is not None and a.ndim != ndim:
            self.fail(f"array {name!r} has {a.ndim} dimensions, expected {ndim}")
        if kind == "f":
            a = a.astype(np.float64)
            if not np.all(np.isfinite(a)):
                self.fail(f"array {name!r} holds NaN or infinite values")
        else:
            if a.dtype.kind == "u" and a.size and a.max() > np.iinfo(np.int64).max:
                self.fail(f"array {name!r} holds integers beyond the int64 range")
            a = a.astype(np.int64)
        return a

    def probabilities(self, name: str, shape=None, axis=0, ndim=None) -> np.ndarray:
        """A float array of probabilities in [0, 1] summing to one along ``axis``."""
        a = self.array(name, shape, ndim=ndim)
        self.check_probabilities(name, a, axis)
        return a

    def check_probabilities(self, name: str, a: np.ndarray, axis=0) -> None:
        """Fail unless ``a`` lies in [0, 1] and sums to one along ``axis``."""
        if np.any(a < 0) or np.any(a > 1 + _TOL):
            self.fail(f"array {name!r} holds values outside [0, 1]")
        sums = a.sum(axis=axis)
        if np.any(np.abs(sums - 1) > 1e-6):
            self.fail(f"array {name!r} does not sum to one (sums from {np.min(sums):.6g} to "
                      f"{np.max(sums):.6g})")

    def in_range(self, name: str, a: np.ndarray, low, high) -> None:
        """Fail unless every entry of ``a`` lies in [low, high)."""
        if a.size and (a.min() < low or a.max() >= high):
            self.fail(f"array {name!r} holds values outside [{low}, {high})")

    def estimator(self, name: str):
        """The estimator (or list of estimators) written under ``name`` in skops' format.

        Read only if every type its bytes name is in :data:`TRUSTED_TYPES`
        (checked before skops reads anything else) and its bytes are bounded;
        anything else, and a missing skops, fails.
        """
        data = self.array(name, kind="i", ndim=1)
        self.in_range(name, data, 0, 256)
        try:
            return _skops_loads(data.astype(np.uint8))
        except (_Untrusted, ImportError) as exc:
            self.fail(str(exc))


# ------------------------------------------------------------------ writing
def checksum(header: dict, arrays: dict) -> str:
    """SHA-256 over the header (without its ``checksum``) and every array's name, dtype,
    shape and bytes: any change to a written file, valid-looking or not, is detected."""
    digest = hashlib.sha256()
    body = {k: v for k, v in header.items() if k != "checksum"}
    digest.update(json.dumps(body, sort_keys=True).encode("utf-8"))
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        digest.update(a.tobytes())
    return digest.hexdigest()


def _automaton_of(model):
    automaton = model[-1] if isinstance(model, Pipeline) else model
    if not isinstance(automaton, StochasticAutomatonClassifier) or \
            not hasattr(automaton, "behaviour_"):
        raise ValueError("save_model needs a fitted StochasticAutomatonClassifier or a fitted "
                         "pipeline ending in one")
    return automaton


def save_model(model, path) -> Path:
    """Write a fitted quantiser + automaton pipeline (or a bare automaton) to a safe file.

    Parameters
    ----------
    model : StochasticAutomatonClassifier, Pipeline or fitted model selector
        Fitted (a fitted ``SequenceModelSelector`` or search gives the model
        it chose, its ``best_estimator_``), with an output model that can be written as arrays (the
        quantised ``"joint"`` and ``"independent"`` models, an estimator
        output model, or your own :class:`~skautomata.automaton.OutputModel`
        with ``to_arrays``); a pipeline's transformers must be one
        ``OptimisedQuantiser`` or one ``ColumnTransformer`` of quantisers and
        passthrough columns. A ``HistGradientBoostingClassifier`` (without
        categorical features) is written as its trees' arrays, a
        ``LogisticRegression``, ``LogisticRegressionCV`` or
        ``SGDClassifier(loss="log_loss")`` as its coefficients; any other
        estimator in skops' safe format (the ``skops`` extra), provided
        every type it holds is on the list of trusted types
        (:data:`TRUSTED_TYPES`), else a ValueError: use pickle/joblib for
        those, from sources you trust.
    path : str or Path
        The file to write (``.npz`` is customary).

    Returns
    -------
    path : Path

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> from pathlib import Path
    >>> from sklearn.pipeline import make_pipeline
    >>> from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.inference import load_model, save_model
    >>> X, y = make_quantisation_demo(600, random_state=0)
    >>> pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier()).fit(X, y)
    >>> path = save_model(pipe, Path(tempfile.mkdtemp()) / "orchard.npz")
    >>> obs = load_model(path)
    >>> online = np.vstack([obs.update(row).copy() for row in X[:20]])
    >>> bool(np.allclose(online, pipe.predict_proba(X[:20])))
    True
    """
    model = chosen_model(model)
    automaton = _automaton_of(model)
    output_model = automaton.behaviour_.output_model
    if not isinstance(output_model, StorableOutputModel):
        raise ValueError(f"the output model {type(output_model).__name__} cannot be written to "
                         "a model file: it is not a StorableOutputModel (to_arrays/from_arrays)")
    if output_model.name is None or output_model_class(output_model.name) is None:
        output_model.to_arrays()  # the model's own refusal, if it has one
        raise ValueError(f"the output model {type(output_model).__name__} has no name: give "
                         "it a class attribute `name` to write it to a model file")
    meta, own = output_model.to_arrays()
    # an estimator, or anything else that is not an array, is written in skops' format
    own = {name: value if _is_array(value) else _skops_dumps(value)
           for name, value in own.items()}
    if isinstance(model, Pipeline) and len(model) > 1:
        n_raw = model.n_features_in_
        rules = quantisation_rules(list(model[:-1]), n_raw)
        if rules is None:
            raise ValueError("save_model supports a pipeline whose transformers are one "
                             "OptimisedQuantiser (ordinal) or one ColumnTransformer of "
                             "quantisers and passthrough columns")
    else:
        n_raw = automaton.n_features_in_
        rules = [PassColumn(j) for j in range(n_raw)]
    behaviour = automaton.behaviour_
    mask = behaviour.mask if behaviour.mask is not None else \
        np.ones(behaviour.transition.shape, dtype=bool)
    arrays = {"transition": behaviour.identified_transition(), "initial": behaviour.initial,
              "mask": mask.astype(np.int8)}
    arrays.update({_OUTPUT_PREFIX + name: a for name, a in own.items()})
    front = []
    for k, rule in enumerate(rules):
        if isinstance(rule, LevelColumn):
            arrays[f"cuts_{k}"] = np.asarray(rule.cuts, dtype=float)
            front.append(["level", rule.raw_column, rule.nan_level])
        else:
            front.append(["pass", rule.raw_column])
    params = {k: v for k, v in automaton.get_params().items()
              if k in _PARAMS and (v is None or isinstance(v, (str, bool, int, float)))}
    # JSON has no infinity (joint_smoothing=inf): written as the string "inf"
    params = {k: "inf" if isinstance(v, float) and math.isinf(v) else v
              for k, v in params.items()}
    header = {
        "format": FORMAT, "version": VERSION,
        "output_model": {"name": output_model.name,
                         "meta": to_jsonable(meta, non_finite="raise")},
        "classes": to_jsonable(automaton.classes_),
        "params": to_jsonable(params, non_finite="raise"),
        "n_features": int(automaton.n_features_in_), "n_raw": int(n_raw),
        "input_columns": to_jsonable(automaton.input_columns_),
        "output_columns": to_jsonable(automaton.output_columns_),
        "input_radices": to_jsonable(automaton.input_radices_),
        "output_weight": float(automaton.output_weight_),
        "temporal_strength": float(behaviour.temporal_strength), "front_end": front,
        "feature_names": to_jsonable(getattr(model, "feature_names_in_", None)),
    }
    header["checksum"] = checksum(header, arrays)
    arrays["__header__"] = np.frombuffer(json.dumps(header).encode("utf-8"), dtype=np.uint8)
    path = Path(path)
    with atomic_write(path, "wb") as handle:
        np.savez_compressed(handle, **arrays)
    return path


# ------------------------------------------------------------------ loading
def _fail(path, message):
    raise ModelFileError(f"{path}: {message}")


def _check_sizes(path):
    """Refuse a file whose members declare more bytes than a model file can hold, before
    anything is decompressed or allocated (a small file of deflated zeros, a header
    declaring a huge shape)."""
    try:
        size = Path(path).stat().st_size
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            if len(members) > _MAX_MEMBERS:
                _fail(path, f"{len(members)} members: not a skautomata model file")
            total = 0
            for info in members:
                if not info.filename.endswith(".npy"):
                    _fail(path, f"member {info.filename!r} is not a numpy array")
                total += info.file_size
                if info.file_size > _MAX_EXPANSION * size + _SLACK_BYTES or \
                        total > _MAX_EXPANSION * size + _SLACK_BYTES:
                    _fail(path, f"member {info.filename!r} expands to {info.file_size:,} bytes "
                                f"from a {size:,}-byte file: refused")
                with archive.open(info) as member:
                    version = np.lib.format.read_magic(member)
                    read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                            else np.lib.format.read_array_header_2_0)
                    shape, _, dtype = read(member)
                if dtype.hasobject:
                    _fail(path, f"member {info.filename!r} holds Python objects")
                declared = math.prod(shape) * dtype.itemsize
                if declared > info.file_size:
                    _fail(path, f"member {info.filename!r} declares shape {shape} "
                                f"({declared:,} bytes) in {info.file_size:,} bytes")
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        if isinstance(exc, ModelFileError):
            raise
        _fail(path, f"not a skautomata model file ({type(exc).__name__}: {exc})")


def _read(path):
    _check_sizes(path)
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        _fail(path, f"not a skautomata model file ({exc})")
    if "__header__" not in arrays:
        _fail(path, "no __header__: not a skautomata model file")
    try:
        header = json.loads(arrays.pop("__header__").astype(np.uint8).tobytes().decode("utf-8"))
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:
        _fail(path, f"the header is not valid JSON ({type(exc).__name__})")
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        _fail(path, f"format is {header.get('format') if isinstance(header, dict) else None!r}, "
                    f"expected {FORMAT!r}")
    if header.get("version") != VERSION:
        _fail(path, f"version {header.get('version')!r} is not supported (this skautomata "
                    f"reads version {VERSION}; save the model again with this version)")
    if header.get("checksum") != checksum(header, arrays):
        _fail(path, "its contents do not match its checksum: the file was modified or damaged")
    return header, arrays


def _int_list(path, header, key):
    value = header.get(key)
    if not isinstance(value, list) or \
            not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
        _fail(path, f"header entry {key!r} must be a list of integers")
    return value


def _columns(path, header):
    n_features, n_raw = header.get("n_features"), header.get("n_raw")
    if not (isinstance(n_features, int) and isinstance(n_raw, int) and n_features > 0
            and n_raw > 0):
        _fail(path, "header entries 'n_features' and 'n_raw' must be positive integers")
    inputs = _int_list(path, header, "input_columns")
    outputs = _int_list(path, header, "output_columns")
    radices = _int_list(path, header, "input_radices")
    if sorted(inputs + outputs) != list(range(n_features)) or len(radices) != len(inputs) \
            or any(r < 1 for r in radices):
        _fail(path, "input and output columns must partition the automaton's columns, with one "
                    "positive radix per input column")
    return n_features, n_raw, inputs, outputs, radices


def _rules(path, header, arrays, n_features, n_raw):
    front = header.get("front_end")
    if not isinstance(front, list) or len(front) != n_features:
        _fail(path, f"header entry 'front_end' must have one entry per automaton column "
                    f"({n_features})")
    rules = []
    stored = StoredArrays(arrays, str(path))
    for k, entry in enumerate(front):
        if not isinstance(entry, list) or not entry or entry[0] not in ("level", "pass") \
                or not all(isinstance(e, int) and not isinstance(e, bool) for e in entry[1:]) \
                or len(entry) < 2 or not 0 <= entry[1] < n_raw:
            _fail(path, f"front_end entry {k} is malformed: {entry!r}")
        if entry[0] == "level":
            cuts = stored.array(f"cuts_{k}")
            if len(entry) != 3 or cuts.ndim != 1 or np.any(np.diff(cuts) < 0) \
                    or cuts.size != entry[2] - 1:
                _fail(path, f"cut points of front_end entry {k} must be a non-decreasing list "
                            "of (levels - 1) values, the NaN level being the last")
            rules.append(LevelColumn(entry[1], tuple(cuts.tolist()), entry[2]))
        else:
            rules.append(PassColumn(entry[1]))
    return rules


def _automaton_params(header, output_model, inputs):
    """The automaton's parameters as the header records them (checked when restored)."""
    params = header.get("params")
    params = {k: v for k, v in params.items() if k in _PARAMS} if isinstance(params, dict) \
        else {}
    if params.get("output_model") is None or not isinstance(params.get("output_model"), str):
        params["output_model"] = clone(output_model)
    return {**params, "input_features": inputs or None}


def load_model(path):
    """Read a model file written by :func:`save_model`: a working streaming observer.

    Everything is validated before use; nothing is unpickled, and no code is
    named by the file: its output model is looked up among the output-model
    classes of the running process.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    observer : RecursiveObserver
        Takes raw rows (as the saved pipeline took them); ``observer.automaton``
        is the reconstructed automaton (its batch methods work on levels).

    Raises
    ------
    ModelFileError
        A malformed, tampered or other-version file, with what is wrong.
    """
    header, arrays = _read(path)
    classes = header.get("classes")
    if not isinstance(classes, list) or len(classes) < 2 \
            or not all(isinstance(c, (str, int, float)) for c in classes) \
            or len(set(map(str, classes))) != len(classes):
        _fail(path, "header entry 'classes' must list at least two distinct state labels")
    N = len(classes)
    n_features, n_raw, inputs, outputs, radices = _columns(path, header)
    M = math.prod(radices)
    if M * N * N > _MAX_CELLS:
        _fail(path, f"the input radices {radices} span {M} input values: with {N} states the "
                    "transition tables would not fit in memory")
    stored = StoredArrays(arrays, str(path))
    T = stored.probabilities("transition", (M, N, N), axis=2)
    P0 = stored.probabilities("initial", (N,), axis=0)
    weight = header.get("output_weight")
    if isinstance(weight, bool) or not isinstance(weight, (int, float)) \
            or not 0 < weight < np.inf:
        _fail(path, "header entry 'output_weight' must be a positive number")
    mask = stored.array("mask", (M, N, N), kind="i")
    stored.in_range("mask", mask, 0, 2)
    mask = mask.astype(bool)
    if not mask.any(axis=2).all() or np.any(T[~mask] != 0):
        _fail(path, "array 'mask' must leave every state a feasible successor, and the "
                    "transitions must be zero where it forbids them")
    strength = header.get("temporal_strength")
    if isinstance(strength, bool) or not isinstance(strength, (int, float)) \
            or not 0 <= strength <= 1:
        _fail(path, "header entry 'temporal_strength' must be a number in [0, 1]")
    rules = _rules(path, header, arrays, n_features, n_raw)

    section = header.get("output_model")
    if not isinstance(section, dict) or not isinstance(section.get("name"), str) \
            or not isinstance(section.get("meta"), dict):
        _fail(path, "header entry 'output_model' must be {\"name\": ..., \"meta\": {...}}")
    cls = output_model_class(section["name"])
    if cls is None:
        _fail(path, f"output_model {section['name']!r} is not an output model known to this "
                    "process (import the module that defines it before loading)")
    output_model = cls.from_arrays(section["meta"],
                                   StoredArrays(arrays, str(path), _OUTPUT_PREFIX),
                                   n_states=N, n_inputs=M, n_outputs=len(outputs))
    try:
        automaton = restore_automaton(
            _automaton_params(header, output_model, inputs), classes=np.asarray(classes),
            input_columns=inputs, output_columns=outputs, input_radices=radices, transition=T,
            initial=P0, output_model=output_model, output_weight=float(weight),
            temporal_strength=float(strength), mask=mask)
    except ValueError as exc:
        _fail(path, f"the automaton cannot be rebuilt from it: {exc}")
    names = header.get("feature_names")
    if names is not None and (not isinstance(names, list) or len(names) != n_raw
                              or not all(isinstance(n, str) for n in names)):
        _fail(path, f"header entry 'feature_names' must be null or {n_raw} column names")
    return RecursiveObserver.from_quantisation(automaton, rules, n_raw, names)
