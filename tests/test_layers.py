"""The package's layers: no import circle between subpackages, lazy imports included.

Every ``import`` statement of every module is read (those inside functions
too, which is how circles hide), each mapped to the subpackage (or top-level
module) it names. The graph between them must have no cycle, and the method
reads bottom-up: perception -> quantisation -> automaton -> inference ->
benchmark -> the command line. A unit uses another only through its public
names, and no module grows too long to read.
"""

import ast
from pathlib import Path

import pytest
from import_graph import find_cycle

import skautomata

ROOT = Path(skautomata.__file__).parent
# bottom-up: each unit may import only units listed before it
LAYERS = ["_warnings", "_files", "_numba_cache", "_sklearn_compat", "_atomic", "_labels",
          "_sequences", "_sequence_classifier", "_json", "_format",
          "datasets",
          "perception", "metrics", "plotting", "quantisation", "preprocessing", "_core",
          "automaton", "<package>",
          "inference", "diagnosis", "model_selection", "orchard", "benchmark", "cli", "__main__"]
OUTPUT_MODEL_CLASSES = ("OutputModel", "JointOutputModel", "IndependentOutputModel",
                        "EstimatorOutputModel", "ClassifierOutputModel",
                        "CompiledClassifierOutputModel", "DensityOutputModel")
# lines of code a module may have, its docstrings and blank lines not counted
MAX_MODULE_LINES = 600


def _unit(module: str) -> str:
    parts = module.split(".")
    return "<package>" if len(parts) == 1 else parts[1]


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        parts = list(rel.parts)
        package = parts[:-1] if parts[-1] != "__init__" else parts[:-1]
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        yield path, module, ".".join(package)


def _statements(path, package):
    """``(module, names)`` of every skautomata import in the file (at any depth).

    ``module`` is the absolute name of the module imported, or imported from;
    ``names`` the names a ``from`` import takes from it (empty for ``import``).
    """
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            yield from ((a.name, []) for a in node.names if a.name.startswith("skautomata"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("skautomata"):
                yield target, [a.name for a in node.names]


def _is_module(name):
    path = ROOT.parent.joinpath(*name.split("."))
    return path.is_dir() or path.with_suffix(".py").exists()


def _imports(path, package):
    """Every skautomata module named by an import in the file (at any depth)."""
    for target, names in _statements(path, package):
        if target == "skautomata" and names:
            # `from skautomata import automaton` names a subpackage; other names the top
            for name in names:
                yield f"skautomata.{name}" if _is_module(f"skautomata.{name}") else "skautomata"
        else:
            yield target


def _graph():
    edges = {}
    for path, module, package in _modules():
        for target in _imports(path, package):
            a, b = _unit(module), _unit(target)
            if a != b:
                edges.setdefault((a, b), set()).add(f"{module} -> {target}")
    return edges


def _cycle(edges):
    graph = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
    return find_cycle(graph)


def test_the_reader_sees_lazy_imports():
    edges = _graph()
    # the observer's module imports the automaton at its top; a lazy one would count too
    assert ("inference", "automaton") in edges


def test_no_import_circle_between_subpackages():
    edges = _graph()
    cycle = _cycle(edges)
    detail = [] if cycle is None else [sorted(edges[(a, b)])[0] for a, b in zip(cycle, cycle[1:])]
    assert cycle is None, f"import circle {' -> '.join(cycle)}: {detail}"


def test_every_import_goes_down_the_layers():
    upward = [f"{a} -> {b}: {sorted(how)[0]}" for (a, b), how in _graph().items()
              if a in LAYERS and b in LAYERS and LAYERS.index(b) > LAYERS.index(a)]
    assert not upward, upward


def test_every_unit_has_a_layer():
    units = {_unit(module) for _, module, _ in _modules()}
    assert units <= set(LAYERS), units - set(LAYERS)


@pytest.mark.parametrize("path", [p for p in sorted(ROOT.rglob("*.py"))
                                  if "output_models" not in p.parts],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_no_consumer_asks_which_output_model_it_holds(path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "isinstance":
            names = {n.id for n in ast.walk(node.args[1]) if isinstance(n, ast.Name)} | \
                    {n.attr for n in ast.walk(node.args[1]) if isinstance(n, ast.Attribute)}
            assert not names & set(OUTPUT_MODEL_CLASSES), ast.unparse(node)


def _docstring_lines(tree):
    """Line numbers of the module's, its classes' and its functions' docstrings."""
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            first = node.body[0] if node.body else None
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and \
                    isinstance(first.value.value, str):
                lines.update(range(first.lineno, first.end_lineno + 1))
    return lines


def test_the_line_count_leaves_out_docstrings_and_blank_lines():
    source = '"""Module.\n\nMore."""\n\nX = 1\n\n\nclass A:\n    """One."""\n\n' \
             '    def f(self):\n        """Two\n        lines."""\n        return """not a\n' \
             'docstring"""\n'
    tree = ast.parse(source)
    code = [n for n, line in enumerate(source.splitlines(), 1)
            if line.strip() and n not in _docstring_lines(tree)]
    assert code == [5, 8, 11, 14, 15]


@pytest.mark.parametrize("path", sorted(ROOT.rglob("*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_is_too_long(path):
    text = path.read_text(encoding="utf-8")
    docstrings = _docstring_lines(ast.parse(text))
    code = sum(1 for n, line in enumerate(text.splitlines(), 1)
               if line.strip() and n not in docstrings)
    assert code <= MAX_MODULE_LINES, f"{code} lines of code (at most {MAX_MODULE_LINES})"


def _private_uses(path, module, package):
    """What the module takes from other units that is private to them."""
    unit = _unit(module)
    for target, names in _statements(path, package):
        # a name that is a module of the target is one more path component
        taken = [(f"{target}.{n}", None) if _is_module(f"{target}.{n}") else (target, n)
                 for n in names] or [(target, None)]
        for where, name in taken:
            if _unit(where) == unit:
                continue
            below = where.split(".")[2:]  # the path under the unit, which is public itself
            if any(part.startswith("_") for part in below):
                yield f"private module {where}"
            elif name is not None and name.startswith("_") and not name.startswith("__"):
                yield f"private name {where}.{name}"


def test_the_private_uses_reader_tells_modules_and_names(tmp_path):
    package = tmp_path / "skautomata" / "inference"
    package.mkdir(parents=True)
    source = package / "reader.py"
    source.write_text(
        "from __future__ import annotations\n"
        "from ..automaton import StochasticAutomatonClassifier\n"
        "from .._core.scoring import held_out_losses\n"
        "from ..automaton._identification import count_transitions\n"
        "from ..automaton.output_models import _joint\n"
        "from .._sequences import _last_step\n"
        "from . import _model_file\n"
        "from .. import __version__\n"
        "def lazy():\n"
        "    import skautomata.automaton._symbols\n")
    uses = sorted(_private_uses(source, "skautomata.inference.reader", "skautomata.inference"))
    assert uses == ["private module skautomata.automaton._identification",
                    "private module skautomata.automaton._symbols",
                    "private module skautomata.automaton.output_models._joint",
                    "private name skautomata._sequences._last_step"]


@pytest.mark.parametrize("path, module, package",
                         [pytest.param(*m, id=str(m[0].relative_to(ROOT))) for m in _modules()])
def test_no_private_name_crosses_subpackages(path, module, package):
    uses = sorted(set(_private_uses(path, module, package)))
    assert not uses, uses
