"""A safe model file: a fitted quantiser + automaton as plain arrays and JSON, no pickle.

A model file from elsewhere cannot execute code: it is an ``.npz`` archive
read with ``allow_pickle=False`` holding numeric arrays and one JSON header
(``__header__``, UTF-8 bytes). Loading validates everything before use — the
format and version, every shape, that probabilities are finite, non-negative
and sum to one — and gives a working :class:`RecursiveObserver` that takes
raw signal rows.

Format ``skautomata-model`` version 1
-------------------------------------
Header (JSON): ``format``, ``version``, ``checksum`` (:func:`checksum`), ``output_model`` ("joint" or
"independent"), ``classes`` (the state labels), ``params`` (the automaton's
scalar parameters; for the joint model ``joint_smoothing`` is the strength in
use, a number or "inf", never "auto"), ``n_features`` (automaton columns), ``n_raw`` (raw
columns), ``input_columns``, ``output_columns``, ``input_radices``,
``output_weight``, ``front_end`` (per automaton column ``["level",
raw_column, nan_level]`` with its cut points in array ``cuts_<k>``, or
``["pass", raw_column]``), ``feature_names`` (or null).
Arrays: ``transition`` (M, N, N), ``initial`` (N,), ``probabilities``
(n_outputs, n_codes, N), ``values_<j>`` (the training values of output
column j); joint model also ``symbol_rows``, ``state_probabilities``,
``mu``, ``lam``, ``ctx``, ``sym``, ``freq``, ``order``, ``pairs``, ``ptr``.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from pathlib import Path

import numpy as np
from sklearn.pipeline import Pipeline

FORMAT = "skautomata-model"
VERSION = 1
_TOL = 1e-9


class ModelFileError(ValueError):
    """A model file that is malformed, of another version, or inconsistent."""


def checksum(header: dict, arrays: dict) -> str:
    """SHA-256 over the header (without its ``checksum``) and every array's name, dtype,
    shape and bytes: any change to a written file, valid-looking or not, is detected."""
    digest = hashlib.sha256()
    body = {k: v for k, v in header.items() if k != "checksum"}
    digest.update(json.dumps(body, sort_keys=True).encode("utf-8"))
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}|{a.dtype.str}|{a.shape}|".encode("utf-8"))
        digest.update(a.tobytes())
    return digest.hexdigest()


def _jsonable(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in value]
    return value


def save_model(model, path) -> Path:
    """Write a fitted quantiser + automaton pipeline (or a bare automaton) to a safe file.

    Parameters
    ----------
    model : StochasticAutomatonClassifier or Pipeline
        Fitted; quantised output models only (``"joint"`` or
        ``"independent"``); a pipeline's transformers must be one
        ``OptimisedQuantiser`` or one ``ColumnTransformer`` of quantisers and
        passthrough columns. An estimator output model cannot be written
        without pickle: use pickle/joblib for those, from sources you trust.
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
    from ..automaton import StochasticAutomatonClassifier
    from ..automaton._emissions import IndependentEmission, JointEmission
    from .observer import quantisation_spec

    automaton = model[-1] if isinstance(model, Pipeline) else model
    if not isinstance(automaton, StochasticAutomatonClassifier) or \
            not hasattr(automaton, "behaviour_"):
        raise ValueError("save_model needs a fitted StochasticAutomatonClassifier or a fitted "
                         "pipeline ending in one")
    emission = automaton.behaviour_.emission
    if not isinstance(emission, (IndependentEmission, JointEmission)):
        raise ValueError("an estimator output model cannot be written without pickle; use "
                         "pickle or joblib (and load only files you trust)")
    if isinstance(model, Pipeline) and len(model) > 1:
        n_raw = model.n_features_in_
        spec = quantisation_spec(list(model[:-1]), n_raw)
        if spec is None:
            raise ValueError("save_model supports a pipeline whose transformers are one "
                             "OptimisedQuantiser (ordinal) or one ColumnTransformer of "
                             "quantisers and passthrough columns")
    else:
        n_raw = automaton.n_features_in_
        spec = [("pass", j) for j in range(n_raw)]
    joint = isinstance(emission, JointEmission)
    columns = emission.factorised if joint else emission
    arrays = {"transition": automaton.behaviour_.transition,
              "initial": automaton.behaviour_.initial,
              "probabilities": columns.probabilities}
    for j, values in enumerate(columns.codes.values):
        arrays[f"values_{j}"] = np.asarray(values, dtype=np.int64)
    front = []
    for k, entry in enumerate(spec):
        if entry[0] == "level":
            arrays[f"cuts_{k}"] = np.asarray(entry[2], dtype=float)
            front.append(["level", int(entry[1]), int(entry[3])])
        else:
            front.append(["pass", int(entry[1])])
    if joint:
        arrays.update(symbol_rows=emission.symbol_rows.astype(np.int64),
                      state_probabilities=emission.state_probabilities, mu=emission.mu,
                      lam=emission.lam, ctx=emission._ctx, sym=emission._sym,
                      freq=emission._freq, order=emission._order, pairs=emission.pairs,
                      ptr=emission.ptr)
    params = {k: _jsonable(v) for k, v in automaton.get_params().items()
              if k in ("transition_bias", "output_pseudocount", "joint_smoothing", "cv",
                       "initial_state") and not isinstance(v, np.ndarray)}
    if joint:  # the strength in use, not "auto"; "inf" as a string (JSON has no infinity)
        chosen = float(getattr(automaton, "joint_smoothing_", emission.joint_smoothing))
        params["joint_smoothing"] = "inf" if np.isinf(chosen) else chosen
    header = {
        "format": FORMAT, "version": VERSION, "output_model": "joint" if joint else "independent",
        "classes": _jsonable(automaton.classes_), "params": params,
        "n_features": int(automaton.n_features_in_), "n_raw": int(n_raw),
        "input_columns": _jsonable(automaton.input_columns_),
        "output_columns": _jsonable(automaton.output_columns_),
        "input_radices": _jsonable(automaton.input_radices_),
        "output_weight": float(automaton.output_weight_), "front_end": front,
        "feature_names": _jsonable(getattr(model, "feature_names_in_", None)),
    }
    header["checksum"] = checksum(header, arrays)
    arrays["__header__"] = np.frombuffer(json.dumps(header).encode("utf-8"), dtype=np.uint8)
    path = Path(path)
    with open(path, "wb") as handle:
        np.savez_compressed(handle, **arrays)
    return path


# ------------------------------------------------------------------ loading
def _fail(path, message):
    raise ModelFileError(f"{path}: {message}")


def _read(path):
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        _fail(path, f"not a skautomata model file ({exc})")
    if "__header__" not in arrays:
        _fail(path, "no __header__: not a skautomata model file")
    try:
        header = json.loads(arrays.pop("__header__").astype(np.uint8).tobytes().decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        _fail(path, f"the header is not valid JSON ({exc})")
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        _fail(path, f"format is {header.get('format') if isinstance(header, dict) else None!r}, "
                    f"expected {FORMAT!r}")
    if header.get("version") != VERSION:
        _fail(path, f"version {header.get('version')!r} is not supported (this skautomata "
                    f"reads version {VERSION})")
    if header.get("checksum") != checksum(header, arrays):
        _fail(path, "its contents do not match its checksum: the file was modified or damaged")
    return header, arrays


def _array(path, arrays, name, shape=None, kind="f"):
    if name not in arrays:
        _fail(path, f"array {name!r} is missing")
    a = arrays[name]
    if a.dtype.kind not in ("iu" if kind == "i" else "fiu"):
        _fail(path, f"array {name!r} has dtype {a.dtype}, expected {'integers' if kind == 'i' else 'numbers'}")
    if shape is not None and a.shape != tuple(shape):
        _fail(path, f"array {name!r} has shape {a.shape}, expected {tuple(shape)}")
    if kind == "f":
        a = a.astype(np.float64)
        if not np.all(np.isfinite(a)):
            _fail(path, f"array {name!r} holds NaN or infinite values")
    return a


def _probabilities(path, name, a, axis):
    if np.any(a < 0) or np.any(a > 1 + _TOL):
        _fail(path, f"array {name!r} holds values outside [0, 1]")
    sums = a.sum(axis=axis)
    if np.any(np.abs(sums - 1) > 1e-6):
        _fail(path, f"array {name!r} does not sum to one (sums from {sums.min():.6g} to "
                    f"{sums.max():.6g})")


def _int_list(path, header, key):
    value = header.get(key)
    if not isinstance(value, list) or not all(isinstance(v, int) for v in value):
        _fail(path, f"header entry {key!r} must be a list of integers")
    return value


def load_model(path):
    """Read a model file written by :func:`save_model`: a working streaming observer.

    Everything is validated before use; nothing is unpickled.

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
    from ..automaton import StochasticAutomatonClassifier
    from ..automaton._emissions import IndependentEmission, JointEmission
    from ..automaton._identification import BehaviouralModel
    from ..automaton._symbols import ColumnCodes, SymbolTable
    from .observer import RecursiveObserver

    header, arrays = _read(path)
    classes = header.get("classes")
    if not isinstance(classes, list) or len(classes) < 2 or len(set(map(str, classes))) != len(classes):
        _fail(path, "header entry 'classes' must list at least two distinct state labels")
    N = len(classes)
    n_features, n_raw = header.get("n_features"), header.get("n_raw")
    if not (isinstance(n_features, int) and isinstance(n_raw, int) and n_features > 0 and n_raw > 0):
        _fail(path, "header entries 'n_features' and 'n_raw' must be positive integers")
    inputs, outputs = _int_list(path, header, "input_columns"), _int_list(path, header, "output_columns")
    radices = _int_list(path, header, "input_radices")
    if sorted(inputs + outputs) != list(range(n_features)) or len(radices) != len(inputs) \
            or any(r < 1 for r in radices):
        _fail(path, "input and output columns must partition the automaton's columns, with one "
                    "positive radix per input column")
    M = int(np.prod(radices)) if radices else 1
    T = _array(path, arrays, "transition", (M, N, N))
    _probabilities(path, "transition", T, axis=2)
    P0 = _array(path, arrays, "initial", (N,))
    _probabilities(path, "initial", P0, axis=0)
    probs = _array(path, arrays, "probabilities")
    if probs.ndim != 3 or probs.shape[0] != len(outputs) or probs.shape[2] != N:
        _fail(path, f"array 'probabilities' has shape {probs.shape}, expected "
                    f"({len(outputs)}, n_codes, {N})")
    values = [_array(path, arrays, f"values_{j}", kind="i") for j in range(len(outputs))]
    for j, v in enumerate(values):
        if v.ndim != 1 or v.size + 1 > probs.shape[1] or np.any(np.diff(v) <= 0):
            _fail(path, f"array 'values_{j}' must be increasing, with a probability row per value")
        _probabilities(path, "probabilities", probs[j, :v.size + 1], axis=0)
    weight = header.get("output_weight")
    if not isinstance(weight, (int, float)) or not 0 < weight < np.inf:
        _fail(path, "header entry 'output_weight' must be a positive number")
    front = header.get("front_end")
    if not isinstance(front, list) or len(front) != n_features:
        _fail(path, f"header entry 'front_end' must have one entry per automaton column "
                    f"({n_features})")
    spec = []
    for k, entry in enumerate(front):
        if not isinstance(entry, list) or not entry or entry[0] not in ("level", "pass") \
                or not all(isinstance(e, int) for e in entry[1:]) \
                or not 0 <= entry[1] < n_raw:
            _fail(path, f"front_end entry {k} is malformed: {entry!r}")
        if entry[0] == "level":
            cuts = _array(path, arrays, f"cuts_{k}")
            if len(entry) != 3 or cuts.ndim != 1 or np.any(np.diff(cuts) < 0) \
                    or cuts.size != entry[2] - 1:
                _fail(path, f"cut points of front_end entry {k} must be a non-decreasing list "
                            "of (levels - 1) values, the NaN level being the last")
            spec.append(("level", entry[1], cuts.tolist(), entry[2]))
        else:
            spec.append(("pass", entry[1]))

    params = header.get("params") if isinstance(header.get("params"), dict) else {}
    allowed = {"transition_bias", "output_pseudocount", "joint_smoothing", "cv", "initial_state"}
    automaton = StochasticAutomatonClassifier(
        output_model=header.get("output_model"), output_weight=float(weight),
        input_features=inputs or None, **{k: v for k, v in params.items() if k in allowed})
    codes = ColumnCodes.from_values(values)
    columns = IndependentEmission(params.get("output_pseudocount", 1.0))
    columns.codes, columns.probabilities, columns.tables = codes, probs, probs
    if header.get("output_model") == "joint":
        emission = _joint_emission(path, arrays, columns, codes, N, M, SymbolTable,
                                   JointEmission, params)
    elif header.get("output_model") == "independent":
        emission = columns
    else:
        _fail(path, f"output_model {header.get('output_model')!r} is not 'joint' or 'independent'")
    automaton.classes_ = np.asarray(classes)
    automaton.n_features_in_ = n_features
    automaton.input_columns_ = np.asarray(inputs, dtype=np.int64)
    automaton.output_columns_ = np.asarray(outputs, dtype=np.int64)
    automaton.input_radices_ = np.asarray(radices, dtype=np.int64)
    automaton.n_inputs_ = M
    automaton.behaviour_ = BehaviouralModel(T, P0, emission).set_output_weight(float(weight))
    automaton.output_weight_ = float(weight)
    if header.get("output_model") == "joint":
        automaton.joint_smoothing_ = emission.joint_smoothing
        automaton.joint_smoothing = emission.joint_smoothing
    automaton._publish_model()
    return RecursiveObserver.from_quantisation(automaton, spec, n_raw)


def _joint_emission(path, arrays, columns, codes, N, M, SymbolTable, JointEmission, params):
    rows = _array(path, arrays, "symbol_rows", kind="i")
    if rows.ndim != 2 or rows.shape[1] != len(codes.values) or rows.shape[0] == 0:
        _fail(path, "array 'symbol_rows' must hold one row of output values per symbol")
    R = rows.shape[0]
    table = SymbolTable(codes.encode(rows), codes.sizes + 1)
    if not np.array_equal(table.encode(codes.encode(rows)), np.arange(R)):
        _fail(path, "array 'symbol_rows' is not the sorted list of distinct training tuples")
    state = _array(path, arrays, "state_probabilities", (R, N))
    if np.any(state < 0) or np.any(state > 1 + _TOL):
        _fail(path, "array 'state_probabilities' holds values outside [0, 1]")
    mu = _array(path, arrays, "mu", (N,))
    lam = _array(path, arrays, "lam", (M, N, N))
    if np.any((mu < 0) | (mu > 1)) or np.any((lam < 0) | (lam > 1)):
        _fail(path, "back-off weights 'mu' and 'lam' must lie in [0, 1]")
    ctx = _array(path, arrays, "ctx", kind="i")
    n = ctx.shape[0]
    sym = _array(path, arrays, "sym", (n,), kind="i")
    freq = _array(path, arrays, "freq", (n,))
    order = _array(path, arrays, "order", (n,), kind="i")
    pairs = _array(path, arrays, "pairs", kind="i")
    ptr = _array(path, arrays, "ptr", (pairs.shape[0] + 2,), kind="i")
    if ctx.ndim != 1 or np.any((ctx < 0) | (ctx >= M * N * N)) or np.any((sym < 0) | (sym >= R)) \
            or np.any((freq < 0) | (freq > 1)) or not np.array_equal(np.sort(order), np.arange(n)) \
            or np.any(np.diff(ptr) < 0) or ptr[0] != 0 or ptr[-1] != n \
            or np.any(np.diff(pairs) <= 0) or np.any((pairs < 0) | (pairs >= M * R)):
        _fail(path, "the joint counts (ctx, sym, freq, order, pairs, ptr) are inconsistent")
    per_context = np.bincount(ctx, weights=freq, minlength=M * N * N)[np.unique(ctx)]
    if np.any(np.abs(per_context - 1) > 1e-6):
        _fail(path, "array 'freq' does not sum to one within each transition context")
    if np.any(state.sum(axis=0) > 1 + 1e-6):
        _fail(path, "array 'state_probabilities' sums above one for a state")
    emission = JointEmission.__new__(JointEmission)
    emission.output_pseudocount = params.get("output_pseudocount", 1.0)
    try:
        emission.joint_smoothing = float(params.get("joint_smoothing", 1.0))
    except (TypeError, ValueError):
        _fail(path, "header entry 'joint_smoothing' must be a number or \"inf\"")
    if not emission.joint_smoothing >= 0:
        _fail(path, "header entry 'joint_smoothing' must be >= 0")
    emission.factorised, emission.symbols, emission.n_symbols = columns, table, R
    emission.symbol_rows, emission.state_probabilities, emission.mu = rows, state, mu
    emission.lam, emission._ctx, emission._sym, emission._freq = lam, ctx, sym, freq
    emission._order, emission.pairs, emission.ptr = order, pairs, ptr.astype(np.int64)
    return emission
