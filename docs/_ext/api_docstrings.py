"""What the API pages show of docstrings that are not the package's own numpydoc text.

* A constant's description is its ``#:`` comment where it is defined (autodoc reads only
  the comments of the module it documents, the public ``__init__``), never the docstring
  of its type (``int([x]) -> integer``, ...).
* Members inherited from scikit-learn (``get_params``, ``score``, ``set_*_request``) keep
  their docstrings, whose ``:ref:`` and ``:term:`` roles point into scikit-learn's own user
  guide (not part of this site; no intersphinx): those roles are shown as plain text.
* "Sec. 3.3" and "Fig. 10" do not end a docstring's first sentence, its summary in the
  API tables.
"""

from __future__ import annotations

import functools
import inspect
import re
import sys

from sphinx.ext import autosummary
from sphinx.pycode import ModuleAnalyzer, PycodeError

_SKLEARN_ROLE = re.compile(r":(?:ref|term):`([^`<]*?)\s*(?:<[^`>]*>)?`")

#: Values whose identity says nothing (small ints are shared by unrelated names).
_SCALARS = (int, float, complex, str, bytes, bool, type(None))


@functools.lru_cache(maxsize=None)
def _attribute_comments(module_name):
    """``name -> lines`` of the module-level ``#:`` comments of a module."""
    try:
        docs = ModuleAnalyzer.for_module(module_name).find_attr_docs()
    except PycodeError:
        return {}
    return {name: list(lines) for (namespace, name), lines in docs.items() if namespace == ""}


def constant_comment(full_name, obj):
    """The ``#:`` comment of a package constant, in whichever module defines it.

    The module of the same name holding the same object is looked up first; a container
    imported under another name (``ORCHARD_ADJACENCY`` is ``ZONE_ADJACENCY``) is found by
    identity.

    Returns
    -------
    lines : list of str or None
    """
    package = full_name.split(".")[0]
    name = full_name.rpartition(".")[2]
    modules = [(m, mod) for m, mod in sorted(sys.modules.items())
               if (m == package or m.startswith(package + ".")) and mod is not None]
    for m, mod in modules:
        if getattr(mod, name, None) is obj and name in _attribute_comments(m):
            return _attribute_comments(m)[name]
    if isinstance(obj, _SCALARS):
        return None
    for m, mod in modules:
        for other, lines in _attribute_comments(m).items():
            if getattr(mod, other, None) is obj:
                return lines
    return None


def _process_docstring(app, what, name, obj, options, lines):
    if what == "data":
        comment = constant_comment(name, obj)
        type_doc = inspect.getdoc(type(obj)) or ""
        if comment:
            lines[:] = comment + [""]
        elif type_doc and "\n".join(lines).strip().startswith(type_doc.strip()[:60]):
            lines[:] = []
        return
    module = getattr(obj, "__module__", None) or ""
    if module == "sklearn" or module.startswith("sklearn."):
        lines[:] = [_SKLEARN_ROLE.sub(r"\1", line).replace(
            "See User Guide", "See scikit-learn's User Guide") for line in lines]


def setup(app):
    autosummary.WELL_KNOWN_ABBREVIATIONS = tuple(dict.fromkeys(
        tuple(autosummary.WELL_KNOWN_ABBREVIATIONS) + ("Sec.", "Secs.", "Fig.", "Eq.")))
    # before numpydoc (priority 500) reads the text
    app.connect("autodoc-process-docstring", _process_docstring, priority=400)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
