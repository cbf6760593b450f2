"""skautomata.inference uses the automaton through its public names only.

Every import of every module of skautomata/inference is read (those inside
functions too): none names a private module of skautomata.automaton, nor a
private name from it; and no attribute the module reads of an object other
than its own (``self``, ``cls``, ``obs``) is a private member of the classifier.
"""

import ast
from pathlib import Path

import numpy as np
import pytest

import skautomata
from skautomata import StochasticAutomatonClassifier

INFERENCE = Path(skautomata.__file__).parent / "inference"
MODULES = sorted(INFERENCE.rglob("*.py"))


def _imports(path):
    """(module, names) of every import in the file, relative imports resolved."""
    package = ["skautomata", *path.relative_to(INFERENCE.parent).parent.parts]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, []
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            yield module, [alias.name for alias in node.names]


def _private_of_the_automaton(module, names):
    """The private modules or names of skautomata.automaton an import names."""
    parts = module.split(".")
    if parts[:2] != ["skautomata", "automaton"]:
        return []
    return [p for p in parts[2:] + names if p.startswith("_") and not p.startswith("__")]


def test_the_reader_resolves_relative_imports():
    found = {m for path in MODULES for m, _ in _imports(path)}
    assert "skautomata.automaton" in found  # from ..automaton import ...
    assert _private_of_the_automaton("skautomata.automaton._restore", ["x"]) == ["_restore"]
    assert _private_of_the_automaton("skautomata.automaton", ["_restore"]) == ["_restore"]
    assert _private_of_the_automaton("skautomata.automaton.output_models",
                                     ["output_model_class"]) == []


@pytest.mark.parametrize("path", MODULES, ids=lambda p: p.name)
def test_no_private_module_or_name_of_the_automaton_is_imported(path):
    private = [(m, n) for m, n in _imports(path) if _private_of_the_automaton(m, n)]
    assert not private, private


def _private_members():
    X = np.array([[0, 0], [1, 1], [0, 1], [1, 0]] * 3)
    fitted = StochasticAutomatonClassifier(input_features=[0]).fit(X, [0, 1, 1, 0] * 3)
    names = set(dir(StochasticAutomatonClassifier)) | set(vars(fitted))
    return {n for n in names if n.startswith("_") and not n.startswith("__")}


@pytest.mark.parametrize("path", MODULES, ids=lambda p: p.name)
def test_no_private_member_of_the_classifier_is_read(path):
    private = _private_members()
    assert {"_publish_model", "_validate_params", "_input_list"} <= private
    read = [ast.unparse(node) for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
            if isinstance(node, ast.Attribute) and node.attr in private
            and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls", "obs"))]
    assert not read, read
