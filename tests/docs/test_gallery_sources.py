"""The gallery's scripts are in sphinx-gallery's format and use only the public API.

They are executed by the documentation build (``SKAUTOMATA_DOCS_QUICK=1``); here only their
sources are read, so the test is fast.
"""

import ast
import importlib
import re

import pytest

from checkout import require  # noqa: E402

EXAMPLES = require("examples")
SCRIPTS = sorted(EXAMPLES.glob("plot_*.py"))
TITLE = re.compile(r"^\s*\n?(=+)\n([^\n]+)\n(=+)\n", re.MULTILINE)


def test_the_gallery_has_its_header_and_scripts():
    header = (EXAMPLES / "README.rst").read_text()
    assert re.search(r"^[^\n]+\n=+\n", header, re.MULTILINE), "README.rst needs a title"
    assert len(SCRIPTS) >= 6


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_a_script_opens_with_an_rst_title_and_has_text_cells(script):
    source = script.read_text()
    tree = ast.parse(source)
    docstring = ast.get_docstring(tree, clean=False)
    assert docstring is not None, "a gallery script starts with a module docstring"
    match = TITLE.match(docstring)
    assert match, "the docstring starts with an over- and underlined title"
    over, title, under = match.groups()
    assert len(over) == len(under) >= len(title.rstrip())
    cells = source.split("\n# %%\n")
    assert len(cells) >= 3, "code cells separated by '# %%' lines"
    for cell in cells[1:]:
        assert cell.startswith("# "), "every cell opens with rst text in comments"


def _public_names(module_name):
    module = importlib.import_module(module_name)
    return set(getattr(module, "__all__", ()))


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_a_script_imports_only_public_names(script):
    tree = ast.parse(script.read_text())
    private = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(
                "skautomata"):
            if any(part.startswith("_") for part in node.module.split(".")):
                private.append(node.module)
                continue
            public = _public_names(node.module)
            private += [f"{node.module}.{alias.name}" for alias in node.names
                        if alias.name not in public]
        elif isinstance(node, ast.Import):
            private += [alias.name for alias in node.names
                        if alias.name.startswith("skautomata")
                        and any(p.startswith("_") for p in alias.name.split("."))]
        elif isinstance(node, ast.Attribute) and node.attr.startswith("_") \
                and not node.attr.startswith("__"):
            private.append(node.attr)
    assert not private, f"not public: {private}"
