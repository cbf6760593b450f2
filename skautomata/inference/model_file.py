"""A safe model file: a fitted quantiser + automaton as plain arrays and JSON, no pickle.

A model file from elsewhere cannot execute code: it is an ``.npz`` archive
read with ``allow_pickle=False`` holding numeric arrays and one JSON header
(``__header__``, UTF-8 bytes). Loading validates everything before use — the
format and version, every shape, that probabilities are finite, non-negative
and sum to one — and gives a working :class:`RecursiveObserver` that takes
raw signal rows. The checksum detects damage, not tampering (anyone can
recompute it): the contents are validated, never trusted.

Format ``skautomata-model`` version 4
-------------------------------------
Header (JSON): ``format``, ``version``, ``checksum`` (:func:`checksum`),
``classes`` (the state labels), ``params`` (the automaton's scalar
parameters), ``n_features`` (automaton columns), ``n_raw`` (raw columns),
``input_columns``, ``output_columns``, ``input_radices``, ``output_weight``,
``front_end`` (per automaton column ``["level", raw_column, nan_level]``
with its cut points in array ``cuts_<k>``, or ``["pass", raw_column]``),
``temporal_strength`` (s: the observer uses s T + (1 - s) P0 within the
mask), ``feature_names`` (or null), ``window_features`` (null, or the
parameters of :class:`~skautomata.preprocessing.WindowFeatures` first in
the pipeline: ``windows``, ``statistics``, ``min_periods``, ``ddof``,
``keep_original``, ``n_features`` and ``n_features_out``; the front end's
columns are then its output columns) and ``output_model``: ``{"name": ...,
"meta": {...}}``, the output model's name and metadata. Version 3 (read
too) is version 4 without window features.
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
is in :data:`TRUSTED_TYPES` or among the types the caller trusts
(``load_model(path, trusted=[...])``). Each estimator on
:data:`TRUSTED_TYPES` then has the fitted arrays its prediction uses
checked (a tree's nodes, every shape) before it is used, so a forged file
can at worst be refused. Everything a file decompresses, its skops members
included, shares one budget bounded by the file's size, and only a regular
file is read.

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
import os
import stat
import zipfile
from pathlib import Path

import numpy as np
from sklearn.base import clone
from sklearn.pipeline import Pipeline

from .._files import atomic_write
from .._json import to_jsonable
from ..automaton import StochasticAutomatonClassifier, StorableOutputModel, restore_automaton
from ..automaton.output_models import output_model_class
from ..preprocessing import WindowFeatures
from ._estimator_checks import InvalidEstimator, check_estimator
from ._front_end import LevelColumn, PassColumn, chosen_model, front_end
from .observer import RecursiveObserver

FORMAT = "skautomata-model"
VERSION = 4
# the versions this module reads: version 3 is version 4 without window features
_READABLE = (3, 4)
# window features' stream state (columns x windows x largest window) a file may ask for
_MAX_WINDOW_CELLS = 2**22
_WINDOW_KEYS = ("windows", "statistics", "min_periods", "ddof", "keep_original", "n_features",
                "n_features_out")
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

#: The types the estimator of a model file may name by default (``module.qualified_name``),
#: in skops' format: every type it names must be on this list (or among the types the caller
#: trusts, ``load_model(path, trusted=[...])``), checked before skops reads anything else,
#: and skops is given the same list. Each estimator on it has its fitted arrays checked
#: after skops reads it and before it is used (a tree's nodes, every shape), so a forged file
#: can at worst be refused. No function is on it (skops would look it up by name), so an
#: estimator holding one (a ``FunctionTransformer``) is refused.
TRUSTED_TYPES = (
    # containers, numbers and arrays
    "builtins.dict", "builtins.list", "builtins.tuple", "builtins.str", "builtins.int",
    "builtins.float", "builtins.bool", "builtins.NoneType", "numpy.ndarray", "numpy.dtype",
    "numpy.float64", "numpy.float32", "numpy.int64", "numpy.int32", "numpy.uint64",
    "numpy.uint32", "numpy.uint8", "numpy.int8", "numpy.bool_", "numpy.bool",
    "numpy.random.mtrand.RandomState", "numpy.random._generator.Generator",
    "numpy.random._pcg64.PCG64",
    # classifiers
    "sklearn.naive_bayes.GaussianNB", "sklearn.linear_model._logistic.LogisticRegression",
    "sklearn.tree._classes.DecisionTreeClassifier", "sklearn.tree._classes.ExtraTreeClassifier",
    "sklearn.tree._tree.Tree", "sklearn.ensemble._forest.RandomForestClassifier",
    "sklearn.ensemble._forest.ExtraTreesClassifier", "sklearn.dummy.DummyClassifier",
    # density models (one per state)
    "sklearn.mixture._gaussian_mixture.GaussianMixture",
    # preprocessing in front of either
    "sklearn.pipeline.Pipeline", "sklearn.preprocessing._data.StandardScaler",
    "sklearn.preprocessing._data.MinMaxScaler", "sklearn.preprocessing._data.RobustScaler",
    "sklearn.preprocessing._data.MaxAbsScaler", "sklearn.decomposition._pca.PCA",
)


class ModelFileError(ValueError):
    """A model file that is malformed, of another version, or inconsistent."""


# ------------------------------------------------------------ skops' format
class _Untrusted(ValueError):
    """Estimator bytes that name a type off the list, or are not skops' format."""


class _Budget:
    """The bytes a model file may still decompress: one budget for its arrays and for the
    skops members inside them, so nested archives do not multiply the allowance."""

    def __init__(self, limit: int):
        self.remaining = limit

    def spend(self, n: int, what: str) -> None:
        if n > self.remaining:
            raise _Untrusted(f"{what} expands to {n:,} bytes, beyond what a file of its size "
                             "may hold: refused")
        self.remaining -= n


def _trusted_types(trusted=()) -> frozenset:
    """The default list and the types the caller names."""
    if isinstance(trusted, str) or not all(isinstance(t, str) for t in trusted):
        raise TypeError("trusted must be a list of type names ('module.qualified_name')")
    return frozenset(TRUSTED_TYPES).union(trusted)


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


def _check_skops(data: bytes, trusted: frozenset, budget: _Budget | None = None) -> None:
    """Bounded sizes and only trusted types, before skops reads the content."""
    if budget is None:
        budget = _Budget(_MAX_EXPANSION * len(data) + _SLACK_BYTES)
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            members = archive.infolist()
            if len(members) > _MAX_SKOPS_MEMBERS:
                raise _Untrusted(f"{len(members)} members in the estimator's bytes")
            budget.spend(sum(info.file_size for info in members), "the estimator's bytes")
            schema = json.loads(archive.read("schema.json").decode("utf-8"))
    except (zipfile.BadZipFile, KeyError, ValueError, UnicodeDecodeError, RecursionError,
            EOFError, OSError) as exc:
        if isinstance(exc, _Untrusted):
            raise
        raise _Untrusted(f"the estimator's bytes are not skops' format "
                         f"({type(exc).__name__})") from exc
    untrusted = sorted(_schema_types(schema) - trusted)
    if untrusted:
        raise _Untrusted(f"the estimator names types that are not trusted: {untrusted} "
                         "(skautomata.inference.TRUSTED_TYPES are read, and the types named "
                         "by load_model's trusted=)")


def _skops_dumps(estimator, trusted: frozenset) -> np.ndarray:
    """The estimator in skops' format as uint8 bytes; ValueError if it could not be read."""
    data = _skops().dumps(estimator)
    try:
        _check_skops(data, trusted)
        check_estimator(estimator, trusted)
    except (_Untrusted, InvalidEstimator) as exc:
        raise ValueError(f"{type(estimator).__name__} cannot be written to a model file: {exc}; "
                         "name the types you trust in save_model's and load_model's trusted=, "
                         "or use pickle or joblib, from sources you trust") from exc
    return np.frombuffer(data, dtype=np.uint8).copy()


def _skops_loads(array: np.ndarray, trusted: frozenset, budget: _Budget | None = None):
    """The estimator of :func:`_skops_dumps`, checked; :class:`_Untrusted` on anything else."""
    data = np.ascontiguousarray(array, dtype=np.uint8).tobytes()
    _check_skops(data, trusted, budget)
    skops_io = _skops()
    try:
        estimator = skops_io.loads(data, trusted=sorted(trusted))
    except Exception as exc:  # skops raises many kinds on malformed content
        raise _Untrusted(f"skops could not read the estimator ({type(exc).__name__}: "
                         f"{exc})") from exc
    try:
        check_estimator(estimator, trusted)
    except InvalidEstimator as exc:
        raise _Untrusted(f"the estimator is inconsistent: {exc}") from exc
    return estimator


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
    trusted : list of str, default=()
        Types an estimator may name besides :data:`TRUSTED_TYPES`
        (``module.qualified_name``), read as they are where no check covers
        them.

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

    def __init__(self, arrays: dict, source: str, prefix: str = "", *, trusted=(),
                 _budget=None):
        self._arrays = arrays
        self.source = str(source)
        self.prefix = prefix
        self.trusted = tuple(trusted)
        self._budget = _budget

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
        or :attr:`trusted` (checked before skops reads anything else) and its
        bytes are bounded; then every estimator's fitted arrays are checked
        (types the caller trusts and no check covers are read as they are).
        Anything else, and a missing skops, fails.
        """
        data = self.array(name, kind="i", ndim=1)
        self.in_range(name, data, 0, 256)
        try:
            return _skops_loads(data.astype(np.uint8), _trusted_types(self.trusted),
                                self._budget)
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


def _classes_problem(classes) -> str | None:
    """Why a list of state labels cannot be a model's states, or None.

    At least two, all strings, all integers or all finite floats (a JSON
    ``true`` is no number here), and distinct as values: ``1`` and ``1.0``
    are one state, ``[0, "0"]`` would be two labels printed alike.
    """
    if not isinstance(classes, list) or len(classes) < 2:
        return "at least two state labels are needed"
    kinds = {str if isinstance(c, str) else
             int if isinstance(c, int) and not isinstance(c, bool) else
             float if isinstance(c, float) and math.isfinite(c) else None for c in classes}
    if len(kinds) != 1 or None in kinds:
        return "the state labels must be all strings, all integers or all finite numbers"
    if len(set(classes)) != len(classes):
        return "the state labels must be distinct"
    return None


def save_model(model, path, *, trusted=()) -> Path:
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
        passthrough columns, optionally after
        :class:`~skautomata.preprocessing.WindowFeatures` first (or
        ``WindowFeatures`` alone, in front of an estimator output model):
        the file stores their parameters, and the loaded observer steps
        them one raw row at a time. A ``HistGradientBoostingClassifier`` (without
        categorical features) is written as its trees' arrays, a
        ``LogisticRegression``, ``LogisticRegressionCV`` or
        ``SGDClassifier(loss="log_loss")`` as its coefficients; any other
        estimator in skops' safe format (the ``skops`` extra), provided
        every type it holds is on the list of trusted types
        (:data:`TRUSTED_TYPES`), else a ValueError: use pickle/joblib for
        those, from sources you trust.
    path : str or Path
        The file to write (``.npz`` is customary).
    trusted : list of str, default=()
        Types (``module.qualified_name``) an estimator in skops' format may
        hold besides :data:`TRUSTED_TYPES`; the file is then read only by
        ``load_model(path, trusted=...)`` naming them.

    Returns
    -------
    path : Path

    Raises
    ------
    ValueError
        A model that the file could not hold or that :func:`load_model`
        would refuse (one state, state labels of mixed types), before
        anything is written.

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
    trusted = _trusted_types(trusted)
    classes = to_jsonable(automaton.classes_)
    problem = _classes_problem(classes)
    if problem is not None:
        raise ValueError(f"this model cannot be written to a model file: {problem} (its "
                         f"states are {classes!r})")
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
    own = {name: value if _is_array(value) else _skops_dumps(value, trusted)
           for name, value in own.items()}
    window = None
    if isinstance(model, Pipeline) and len(model) > 1:
        n_raw = model.n_features_in_
        window, rules = front_end(list(model[:-1]), n_raw)
        if rules is None:
            raise ValueError("save_model supports a pipeline whose transformers are one "
                             "OptimisedQuantiser (ordinal) or one ColumnTransformer of "
                             "quantisers and passthrough columns, optionally after "
                             "WindowFeatures first (or WindowFeatures alone)")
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
        "classes": classes,
        "params": to_jsonable(params, non_finite="raise"),
        "n_features": int(automaton.n_features_in_), "n_raw": int(n_raw),
        "input_columns": to_jsonable(automaton.input_columns_),
        "output_columns": to_jsonable(automaton.output_columns_),
        "input_radices": to_jsonable(automaton.input_radices_),
        "output_weight": float(automaton.output_weight_),
        "temporal_strength": float(behaviour.temporal_strength), "front_end": front,
        "feature_names": to_jsonable(getattr(model, "feature_names_in_", None)),
        "window_features": None if window is None else _window_section(window),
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


def _open(path):
    """The file, opened for reading only if it is a regular file (a device such as
    ``/dev/zero`` would be read until memory runs out, a FIFO would wait for a writer)."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        _fail(path, f"cannot be opened ({type(exc).__name__}: {exc})")
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        _fail(path, "is not a regular file")
    if hasattr(os, "set_blocking"):
        os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


def _check_sizes(path, handle) -> _Budget:
    """Refuse a file whose members declare more bytes than a model file can hold, before
    anything is decompressed or allocated (a small file of deflated zeros, a header
    declaring a huge shape); what is left of the budget is for the skops members."""
    try:
        size = os.fstat(handle.fileno()).st_size
        budget = _Budget(_MAX_EXPANSION * size + _SLACK_BYTES)
        with zipfile.ZipFile(handle) as archive:
            members = archive.infolist()
            if len(members) > _MAX_MEMBERS:
                _fail(path, f"{len(members)} members: not a skautomata model file")
            for info in members:
                if not info.filename.endswith(".npy"):
                    _fail(path, f"member {info.filename!r} is not a numpy array")
                try:
                    budget.spend(info.file_size, f"member {info.filename!r}")
                except _Untrusted as exc:
                    _fail(path, f"{exc} (a {size:,}-byte file)")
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
    return budget


def _read(path):
    with _open(path) as handle:
        budget = _check_sizes(path, handle)
        handle.seek(0)
        arrays = _arrays(path, handle)
    if "__header__" not in arrays:
        _fail(path, "no __header__: not a skautomata model file")
    try:
        header = json.loads(arrays.pop("__header__").astype(np.uint8).tobytes().decode("utf-8"))
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:
        _fail(path, f"the header is not valid JSON ({type(exc).__name__})")
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        _fail(path, f"format is {header.get('format') if isinstance(header, dict) else None!r}, "
                    f"expected {FORMAT!r}")
    if header.get("version") not in _READABLE or isinstance(header.get("version"), bool):
        _fail(path, f"version {header.get('version')!r} is not supported (this skautomata "
                    f"reads versions {', '.join(map(str, _READABLE))}; save the model again "
                    "with this version)")
    if header.get("checksum") != checksum(header, arrays):
        _fail(path, "its contents do not match its checksum: the file was modified or damaged")
    return header, arrays, budget


def _arrays(path, handle):
    try:
        with np.load(handle, allow_pickle=False) as archive:
            return {name: archive[name] for name in archive.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        _fail(path, f"not a skautomata model file ({exc})")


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
    """The front end's rules; ``n_raw`` is the number of columns they read."""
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


def _window_section(window) -> dict:
    """The header section of fitted window features: their parameters and column counts."""
    params = window.get_params()
    windows = [params["windows"]] if isinstance(params["windows"], numbers.Integral) \
        else list(params["windows"])
    statistics = [params["statistics"]] if isinstance(params["statistics"], str) \
        else list(params["statistics"])
    min_periods = params["min_periods"]
    return {"windows": [int(k) for k in windows], "statistics": [str(s) for s in statistics],
            "min_periods": None if min_periods is None else int(min_periods),
            "ddof": int(params["ddof"]), "keep_original": bool(params["keep_original"]),
            "n_features": int(window.n_features_in_),
            "n_features_out": len(window.get_feature_names_out())}


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _window(path, header, n_raw, names):
    """The fitted window features the header describes (None without any), checked."""
    section = header.get("window_features")
    if section is None:
        return None
    if header.get("version") == 3:
        _fail(path, "a version 3 file has no window features")
    if not isinstance(section, dict) or sorted(section) != sorted(_WINDOW_KEYS):
        _fail(path, f"header entry 'window_features' must have the entries {list(_WINDOW_KEYS)}")
    windows, statistics = section["windows"], section["statistics"]
    if not isinstance(windows, list) or not windows or not all(_is_int(k) for k in windows) \
            or min(windows) < 1 or len(set(windows)) != len(windows):
        _fail(path, f"window_features 'windows' must be distinct whole numbers of at least 1 "
                    f"row, got {windows!r}")
    # the names themselves are checked by WindowFeatures below
    if not isinstance(statistics, list) or not statistics \
            or not all(isinstance(s, str) for s in statistics) \
            or len(set(statistics)) != len(statistics):
        _fail(path, f"window_features 'statistics' must be distinct statistic names, "
                    f"got {statistics!r}")
    min_periods, ddof = section["min_periods"], section["ddof"]
    if min_periods is not None and not (_is_int(min_periods) and 1 <= min_periods
                                        <= min(windows)):
        _fail(path, f"window_features 'min_periods' must be null or a whole number from 1 to "
                    f"the smallest window, got {min_periods!r}")
    if not _is_int(ddof) or ddof < 0:
        _fail(path, f"window_features 'ddof' must be a whole number of at least 0, "
                    f"got {ddof!r}")
    if not isinstance(section["keep_original"], bool):
        _fail(path, "window_features 'keep_original' must be true or false")
    if section["n_features"] != n_raw or isinstance(section["n_features"], bool):
        _fail(path, f"window_features 'n_features' is {section['n_features']!r}, but the model "
                    f"takes {n_raw} raw columns")
    if n_raw * len(windows) * max(windows) > _MAX_WINDOW_CELLS:
        _fail(path, f"window_features of {n_raw} columns over windows up to {max(windows)} rows "
                    "would not fit in memory")
    window = WindowFeatures(windows=tuple(windows), statistics=tuple(statistics),
                            min_periods=min_periods, ddof=ddof,
                            keep_original=section["keep_original"])
    try:
        if names is None:
            window.fit(np.zeros((1, n_raw)))
        else:
            import pandas as pd

            window.fit(pd.DataFrame(np.zeros((1, n_raw)), columns=names))
    except ValueError as exc:
        _fail(path, f"the window features cannot be rebuilt from it: {exc}")
    n_out = len(window.get_feature_names_out())
    if section["n_features_out"] != n_out or isinstance(section["n_features_out"], bool):
        _fail(path, f"window_features 'n_features_out' is {section['n_features_out']!r}, but "
                    f"its parameters give {n_out} columns")
    return window


def _automaton_params(header, output_model, inputs):
    """The automaton's parameters as the header records them (checked when restored)."""
    params = header.get("params")
    params = {k: v for k, v in params.items() if k in _PARAMS} if isinstance(params, dict) \
        else {}
    if params.get("output_model") is None or not isinstance(params.get("output_model"), str):
        params["output_model"] = clone(output_model)
    return {**params, "input_features": inputs or None}


def load_model(path, *, trusted=()):
    """Read a model file written by :func:`save_model`: a working streaming observer.

    Everything is validated before use; nothing is unpickled, and no code is
    named by the file: its output model is looked up among the output-model
    classes of the running process.

    Parameters
    ----------
    path : str or Path
        A regular file (a device or a FIFO is refused before it is read).
    trusted : list of str, default=()
        Types (``module.qualified_name``) that an estimator in skops' format
        may name besides :data:`TRUSTED_TYPES`, as skops' own ``trusted``:
        name only types you trust from this file's source. Each estimator on
        :data:`TRUSTED_TYPES` has its fitted arrays checked; a type named
        here that no check covers is read as it is.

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
    trusted = tuple(sorted(_trusted_types(trusted) - frozenset(TRUSTED_TYPES)))
    header, arrays, budget = _read(path)
    classes = header.get("classes")
    problem = _classes_problem(classes)
    if problem is not None:
        _fail(path, f"header entry 'classes' is not a list of state labels: {problem}")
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
    names = header.get("feature_names")
    if names is not None and (not isinstance(names, list) or len(names) != n_raw
                              or not all(isinstance(n, str) for n in names)):
        _fail(path, f"header entry 'feature_names' must be null or {n_raw} column names")
    window = _window(path, header, n_raw, names)
    n_front = n_raw if window is None else header["window_features"]["n_features_out"]
    rules = _rules(path, header, arrays, n_features, n_front)

    section = header.get("output_model")
    if not isinstance(section, dict) or not isinstance(section.get("name"), str) \
            or not isinstance(section.get("meta"), dict):
        _fail(path, "header entry 'output_model' must be {\"name\": ..., \"meta\": {...}}")
    cls = output_model_class(section["name"])
    if cls is None:
        _fail(path, f"output_model {section['name']!r} is not an output model known to this "
                    "process (import the module that defines it before loading)")
    output_model = cls.from_arrays(section["meta"],
                                   StoredArrays(arrays, str(path), _OUTPUT_PREFIX,
                                                trusted=trusted, _budget=budget),
                                   n_states=N, n_inputs=M, n_outputs=len(outputs))
    try:
        automaton = restore_automaton(
            _automaton_params(header, output_model, inputs), classes=np.asarray(classes),
            input_columns=inputs, output_columns=outputs, input_radices=radices, transition=T,
            initial=P0, output_model=output_model, output_weight=float(weight),
            temporal_strength=float(strength), mask=mask)
    except ValueError as exc:
        _fail(path, f"the automaton cannot be rebuilt from it: {exc}")
    return RecursiveObserver.from_quantisation(automaton, rules, n_raw, names, window)
