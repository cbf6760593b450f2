"""Cross-references to the package's names link to their one API page.

A public object has one page (:func:`public_api.canonical_name`), but docstrings and pages name
it as they import it: ``StochasticAutomatonClassifier``,
``skautomata.StochasticAutomatonClassifier``, ``skautomata.automaton.JointOutputModel``
(documented under ``skautomata.automaton.output_models``), or one of its members. Sphinx finds
only the documented full name; every other spelling would be shown as plain code.

As a Sphinx extension, a Python reference Sphinx could not resolve is resolved through
:func:`page_of`, and a reference that still names the package without a page, or names a
private module or member, is a warning (so that ``sphinx -W`` fails on it). A class's "Bases:"
line names public classes only (:func:`public_bases`).
"""

from __future__ import annotations

import functools


@functools.lru_cache(maxsize=None)
def _spellings():
    """``{spelling: page}`` for every public full name and every unambiguous short name."""
    from public_api import api_pages

    full, short = {}, {}
    for (module, name), page in api_pages().items():
        full[f"{module}.{name}"] = page
        full[page] = page
        short.setdefault(name, set()).add(page)
    unique = {name: pages.pop() for name, pages in short.items() if len(pages) == 1}
    return {**unique, **full}


def page_of(target):
    """The documented full name that ``target`` names, or None.

    ``target`` is a public name as any of its exporting modules spells it, or its short name
    when only one public object has that name, optionally followed by a member
    (``StochasticAutomatonClassifier.fit``).

    Examples
    --------
    >>> page_of("skautomata.StochasticAutomatonClassifier")
    'skautomata.automaton.StochasticAutomatonClassifier'
    >>> page_of("JointOutputModel.fit")
    'skautomata.automaton.output_models.JointOutputModel.fit'
    >>> page_of("GridSearchCV") is None
    True
    """
    found = _object_and_members(target)
    return None if found is None else ".".join([found[0], *found[1]])


def _object_and_members(target):
    """``(page of the public object, [member, ...])`` that ``target`` names, or None."""
    spellings = _spellings()
    parts = target.split(".")
    for k in range(len(parts), 0, -1):
        page = spellings.get(".".join(parts[:k]))
        if page is not None:
            return page, parts[k:]
    return None


def is_private(target):
    """Whether ``target`` goes through a private module or member (``_core``, ``_fit_rows``).

    Examples
    --------
    >>> is_private("skautomata._core.Frame"), is_private("skautomata.__version__")
    (True, False)
    """
    return any(p.startswith("_") and not (p.startswith("__") and p.endswith("__"))
               for p in target.split("."))


@functools.lru_cache(maxsize=None)
def _public_objects():
    import importlib

    from public_api import api_pages

    return {id(getattr(importlib.import_module(m), n)) for m, n in api_pages()}


def _is_hidden(cls):
    """A class of the package that has no page of its own: a private helper base."""
    module = getattr(cls, "__module__", "") or ""
    return _names_the_package(module) and id(cls) not in _public_objects()


def public_bases(bases):
    """``bases`` with every private base of the package replaced by its own bases, in turn.

    A class's "Bases:" line then names what a user can look up (``ClassifierMixin``, a public
    output model), never a private helper class.
    """
    shown = []
    for base in bases:
        for b in (public_bases(base.__bases__) if _is_hidden(base) else [base]):
            if b not in shown and b is not object:
                shown.append(b)
    return shown


def _on_process_bases(app, name, obj, options, bases):
    bases[:] = public_bases(bases)


def _names_the_package(target):
    return target == "skautomata" or target.startswith("skautomata.")


def _on_missing_reference(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    found = _object_and_members(target)
    page = None if found is None else page_of(target)
    if found is not None:
        # the page itself, else the nearest documented object holding it (a member that has
        # no entry of its own, such as a fitted attribute, links to its class)
        domain = env.get_domain("py")
        obj, members = found
        for k in range(len(members), -1, -1):
            name = ".".join([obj, *members[:k]])
            if name == target:
                continue
            for role in dict.fromkeys((node.get("reftype"), "obj")):
                found = domain.resolve_xref(env, node["refdoc"], app.builder, role, name, node,
                                            contnode)
                if found is not None:
                    return found
    from sphinx.util import logging

    logger = logging.getLogger(__name__)
    if is_private(target) and (_names_the_package(target) or page is not None
                               or "." in target):
        logger.warning(f"reference to a private name on a public page: {target!r}",
                       location=node, type="api_links")
    elif _names_the_package(target) or page is not None:
        logger.warning(f"reference to {target!r} has no API page to link to",
                       location=node, type="api_links")
    return None


def setup(app):
    app.connect("missing-reference", _on_missing_reference)
    app.connect("autodoc-process-bases", _on_process_bases)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
