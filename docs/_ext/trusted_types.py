"""``.. trusted-types::``: the estimators a model file reads by default, from TRUSTED_TYPES.

The list on the page is the one the code checks (:data:`skautomata.inference.TRUSTED_TYPES`),
so the two cannot drift apart.
"""

from __future__ import annotations

import importlib

from docutils import nodes
from docutils.statemachine import StringList
from sklearn.base import BaseEstimator, ClassifierMixin
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles


def trusted_estimators(types=None):
    """``(classifiers, other estimators)``: class names of the scikit-learn estimators on the list.

    The containers, numbers and scikit-learn's internal parts (trees, losses) on the list are
    left out: they are what those estimators hold.
    """
    if types is None:
        from skautomata.inference import TRUSTED_TYPES as types
    classifiers, others = [], []
    for full in types:
        module, _, name = full.rpartition(".")
        if not module.startswith("sklearn."):
            continue
        obj = getattr(importlib.import_module(module), name)
        if isinstance(obj, type) and issubclass(obj, BaseEstimator):
            (classifiers if issubclass(obj, ClassifierMixin) else others).append(name)
    return classifiers, others


def trusted_lines(types=None):
    """The rst bullet list of :func:`trusted_estimators`."""
    classifiers, others = trusted_estimators(types)
    return [f"* classifiers: {', '.join(f'``{n}``' for n in classifiers)};",
            "* density models, preprocessing and the estimators inside the classifiers: "
            f"{', '.join(f'``{n}``' for n in others)}.", ""]


class TrustedTypes(SphinxDirective):
    """``.. trusted-types::``: the list of :func:`trusted_lines`."""

    has_content = False
    required_arguments = 0
    optional_arguments = 0

    def run(self):
        box = nodes.container()
        box.document = self.state.document
        nested_parse_with_titles(self.state, StringList(trusted_lines(), source="TRUSTED_TYPES"),
                                 box)
        return box.children


def setup(app):
    app.add_directive("trusted-types", TrustedTypes)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
