"""to_jsonable: what json.dumps writes, with no numpy type left and NaN handled as asked."""

import doctest
import json
from pathlib import Path

import numpy as np
import pytest

import skautomata._json as json_module
from skautomata._json import to_jsonable


def only_plain(value):
    """Every value of a nesting is one of JSON's own Python types."""
    if isinstance(value, dict):
        return all(isinstance(k, str) and only_plain(v) for k, v in value.items())
    if isinstance(value, list):
        return all(only_plain(v) for v in value)
    return value is None or type(value) in (bool, int, float, str)


def test_numpy_scalars_and_arrays():
    value = {"i": np.int8(-3), "u": np.uint64(2**63), "f": np.float32(0.5), "b": np.bool_(True),
             "s": np.str_("zone"), "a": np.arange(6).reshape(2, 3), "e": np.zeros((0, 2))}
    out = to_jsonable(value)
    assert out == {"i": -3, "u": 2**63, "f": 0.5, "b": True, "s": "zone",
                   "a": [[0, 1, 2], [3, 4, 5]], "e": []}
    assert only_plain(out)
    assert json.loads(json.dumps(out, allow_nan=False)) == out


def test_containers():
    out = to_jsonable({"t": (1, (2, 3)), "set": {3, 1, 2}, "mixed": {"a", 1},
                       np.int64(4): "numpy key", (1, 2): "tuple key", None: [None, "x"]})
    assert out["t"] == [1, [2, 3]] and out["set"] == [1, 2, 3]
    assert sorted(map(str, out["mixed"])) == ["1", "a"]
    assert out["4"] == "numpy key" and out["(1, 2)"] == "tuple key" and out["None"] == [None, "x"]
    assert only_plain(out)


def test_booleans_stay_booleans():
    out = to_jsonable([True, np.bool_(False), np.array([True, False])])
    assert out == [True, False, [True, False]]
    assert all(type(v) is bool for v in (out[0], out[1], *out[2]))


@pytest.mark.parametrize("bad", [float("nan"), np.float64(np.inf), -np.inf, np.float32("nan")])
def test_non_finite(bad):
    nested = {"x": [1.0, bad], "a": np.array([bad, 2.0])}
    assert to_jsonable(nested) == {"x": [1.0, None], "a": [None, 2.0]}
    json.dumps(to_jsonable(nested), allow_nan=False)            # standard JSON
    kept = to_jsonable(nested, non_finite="keep")
    back = json.loads(json.dumps(kept))
    assert np.array_equal(back["x"], [1.0, bad], equal_nan=True)
    assert np.array_equal(back["a"], [bad, 2.0], equal_nan=True)
    with pytest.raises(ValueError, match="not a finite number"):
        to_jsonable(nested, non_finite="raise")
    with pytest.raises(ValueError, match="non_finite"):
        to_jsonable(1.0, non_finite="drop")


def test_other_objects_need_a_default():
    with pytest.raises(TypeError, match="Path"):
        to_jsonable({"where": Path("report")})
    assert to_jsonable({"where": Path("report")}, default=str) == {"where": "report"}
    # what the default returns is converted in turn
    assert to_jsonable(object(), default=lambda o: (np.int64(1), np.nan)) == [1, None]
    with pytest.raises(TypeError, match="complex"):
        to_jsonable(1 + 2j, default=str)
    with pytest.raises(TypeError):
        to_jsonable(np.array([1 + 1j]))


def test_plain_values_unchanged():
    value = {"a": [1, 2.5, "x", None, False], "b": {"c": []}}
    assert to_jsonable(value) == value


def test_examples_run():
    result = doctest.testmod(json_module)
    assert result.attempted > 0 and result.failed == 0
