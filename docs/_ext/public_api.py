"""The public names of skautomata and the one API page each is documented on.

A name exported by several subpackages (``skautomata.StochasticAutomatonClassifier`` is
``skautomata.automaton.StochasticAutomatonClassifier``) has one page, under the public
module that defines it: of the modules exporting the object, the one sharing most of the
dotted path of the object's ``__module__`` (a tie goes to the more specific module).
"""

from __future__ import annotations

import importlib
import inspect

#: The public modules whose ``__all__`` the API reference covers: the package, then its
#: subpackages in layer order (bottom first), then the command line on top of them.
PUBLIC_MODULES = (
    "skautomata",
    "skautomata.datasets",
    "skautomata.perception",
    "skautomata.metrics",
    "skautomata.plotting",
    "skautomata.quantisation",
    "skautomata.preprocessing",
    "skautomata.automaton",
    "skautomata.automaton.output_models",
    "skautomata.inference",
    "skautomata.diagnosis",
    "skautomata.model_selection",
    "skautomata.orchard",
    "skautomata.benchmark",
    "skautomata.cli",
)


def public_names(modules=PUBLIC_MODULES):
    """Every ``(module, name)`` of the ``__all__`` lists, in module order."""
    return [(m, n) for m in modules for n in importlib.import_module(m).__all__]


def _shared_parts(a, b):
    k = 0
    for x, y in zip(a.split("."), b.split(".")):
        if x != y:
            break
        k += 1
    return k


def canonical_name(module, name, modules=PUBLIC_MODULES):
    """The full name of the API page that documents ``module.name``.

    Examples
    --------
    >>> canonical_name("skautomata", "StochasticAutomatonClassifier")
    'skautomata.automaton.StochasticAutomatonClassifier'
    >>> canonical_name("skautomata.benchmark", "brier_score")
    'skautomata.metrics.brier_score'
    """
    obj = getattr(importlib.import_module(module), name)
    exporters = [m for m in modules
                 if name in importlib.import_module(m).__all__
                 and getattr(importlib.import_module(m), name) is obj]
    defined_in = getattr(obj, "__module__", None)
    if not (inspect.isclass(obj) or inspect.isroutine(obj)) or not isinstance(defined_in, str):
        return f"{exporters[0]}.{name}"  # a constant: the first module exporting it
    best = max(exporters, key=lambda m: (_shared_parts(m, defined_in), m.count(".")))
    return f"{best}.{name}"


def api_pages(modules=PUBLIC_MODULES):
    """Every public ``(module, name)`` with the full name of its page.

    Returns
    -------
    pages : dict
        ``(module, name) -> canonical full name``.
    """
    return {(m, n): canonical_name(m, n, modules) for m, n in public_names(modules)}
