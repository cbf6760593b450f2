"""The package's layers: no import circle between subpackages, lazy imports included.

Every ``import`` statement of every module is read (those inside functions
too, which is how circles hide), each mapped to the subpackage (or top-level
module) it names. The graph between them must have no cycle, and the method
reads bottom-up: perception -> quantisation -> automaton -> inference ->
benchmark.
"""

import ast
from pathlib import Path

import pytest
from import_graph import find_cycle

import skautomata

ROOT = Path(skautomata.__file__).parent
# bottom-up: each unit may import only units listed before it
LAYERS = ["_numba_cache", "_sklearn_compat", "_labels", "_sequences", "_json", "_format",
          "datasets",
          "perception", "metrics", "plotting", "quantisation", "preprocessing", "_core",
          "automaton", "<package>",
          "inference", "diagnosis", "model_selection", "orchard", "benchmark"]
OUTPUT_MODEL_CLASSES = ("OutputModel", "JointOutputModel", "IndependentOutputModel",
                        "EstimatorOutputModel", "ClassifierOutputModel",
                        "CompiledClassifierOutputModel", "DensityOutputModel")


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


def _imports(path, package):
    """Every skautomata module named by an import in the file (at any depth)."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names if a.name.startswith("skautomata"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target == "skautomata":
                # `from skautomata import automaton` names a subpackage; other names the top
                for alias in node.names:
                    sub = ROOT / alias.name
                    yield f"skautomata.{alias.name}" if sub.is_dir() or \
                        sub.with_suffix(".py").exists() else "skautomata"
            elif target.startswith("skautomata"):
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
