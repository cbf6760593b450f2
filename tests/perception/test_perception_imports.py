"""The modules of skautomata.perception import each other without a cycle.

The import graph is read from the source with :mod:`ast`, so it counts every
import statement, also the ones inside functions that break a cycle only at
run time; the layers of :data:`LAYERS` (those of the package docstring) are
checked too: primitives, signal modules, frame loop, transformers.
"""

import ast
from pathlib import Path

import pytest
from import_graph import find_cycle

import skautomata.perception

PACKAGE = "skautomata.perception"
FOLDER = Path(skautomata.perception.__file__).resolve().parent

#: The layers, lowest first: a module imports only from lower layers.
LAYERS = (
    ("_base", "_geometry"),                                   # shared primitives
    ("_free_space", "_ground", "_linear", "_obstacles", "_permeability"),  # one signal each
    ("_frame",),                                              # the frame loop over the signals
    ("_transformers",),                                       # the estimator base, one signal each
    ("_signals",),                                            # all five signals
    ("_signal_table",),
    ("__init__",),
)


def _resolve(node):
    """Absolute name of the module ``node`` (an ``ImportFrom`` in the package) imports from."""
    if node.level == 0:
        return node.module or ""
    package = PACKAGE.split(".")        # of a submodule and of __init__ alike
    base = package[:len(package) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph(folder=FOLDER):
    """Intra-package imports of every module of ``folder``: name -> set of names.

    Names are module names without the package (``"_base"``); the package
    itself is ``"__init__"``.
    """
    modules = {p.stem: p for p in folder.glob("*.py")}

    def local(absolute):
        if absolute == PACKAGE:
            return "__init__"
        if absolute.startswith(PACKAGE + "."):
            name = absolute[len(PACKAGE) + 1:].split(".")[0]
            return name if name in modules else None
        return None

    graph = {}
    for name, path in modules.items():
        edges = set()
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                source = _resolve(node)
                # ``from . import _x`` imports the submodule _x, else a name of the package
                targets = ([f"{source}.{a.name}" if a.name in modules else source
                            for a in node.names] if source == PACKAGE else [source])
            else:
                continue
            edges.update(t for t in map(local, targets) if t is not None and t != name)
        graph[name] = edges
    return graph


def test_find_cycle_finds_cycles():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_import_graph_reads_imports_inside_functions(tmp_path):
    (tmp_path / "_low.py").write_text("import numpy as np\n")
    (tmp_path / "_high.py").write_text("from . import _low\nfrom ._low import x\n")
    (tmp_path / "_late.py").write_text(
        "def f():\n    from ._high import y\n    from skautomata.perception._low import z\n")
    (tmp_path / "__init__.py").write_text("from ._late import f\n")
    (tmp_path / "_up.py").write_text("def g():\n    from . import f\n    from .. import x\n")
    assert import_graph(tmp_path) == {"_low": set(), "_high": {"_low"},
                                      "_late": {"_high", "_low"}, "__init__": {"_late"},
                                      "_up": {"__init__"}}


def test_perception_imports_are_acyclic():
    graph = import_graph()
    assert {"_base", "_frame", "_ground"} <= set(graph)    # the package was read
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle in skautomata.perception: " + " -> ".join(cycle)


@pytest.mark.parametrize("level", range(len(LAYERS)))
def test_modules_import_only_from_lower_layers(level):
    graph = import_graph()
    lower = {m for layer in LAYERS[:level] for m in layer}
    for module in LAYERS[level]:
        assert module in graph, f"{module} is listed in LAYERS but does not exist"
        upward = graph[module] - lower
        assert not upward, (f"{module} (layer {level}) imports {sorted(upward)} "
                            "from its own layer or above")
