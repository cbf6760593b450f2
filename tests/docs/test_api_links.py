"""Cross-references in the documentation link to the one API page of each public name, and the
"Bases:" line of a class names no private class. No Sphinx build here (too slow): the resolver
is checked against the public names themselves."""

import importlib
import inspect
import sys

from checkout import require  # noqa: E402

DOCS = require("docs/_ext").parent
sys.path.insert(0, str(DOCS / "_ext"))

from api_links import is_private, page_of, public_bases  # noqa: E402
from public_api import api_pages  # noqa: E402


def test_every_spelling_of_a_public_name_reaches_its_page():
    pages = api_pages()
    for (module, name), page in pages.items():
        assert page_of(f"{module}.{name}") == page
        assert page_of(page) == page
        # the page documents the very object the spelling imports
        home, _, attr = page.rpartition(".")
        assert getattr(importlib.import_module(home), attr) is getattr(
            importlib.import_module(module), name)


def test_a_short_name_reaches_its_page_when_only_one_object_has_it():
    by_name = {}
    for (module, name), page in api_pages().items():
        by_name.setdefault(name, set()).add(page)
    assert page_of("StochasticAutomatonClassifier") == (
        "skautomata.automaton.StochasticAutomatonClassifier")
    for name, pages in by_name.items():
        assert page_of(name) == (pages.pop() if len(pages) == 1 else None)


def test_a_member_is_reached_through_its_class():
    assert page_of("skautomata.StochasticAutomatonClassifier.predict_proba") == (
        "skautomata.automaton.StochasticAutomatonClassifier.predict_proba")
    assert page_of("skautomata.automaton.JointOutputModel.fit") == (
        "skautomata.automaton.output_models.JointOutputModel.fit")


def test_names_outside_the_package_are_left_alone():
    for target in ("GridSearchCV", "sklearn.pipeline.Pipeline", "numpy.ndarray", "fit", "None"):
        assert page_of(target) is None


def test_private_names_are_told_apart():
    assert is_private("skautomata._core.Frame")
    assert is_private("skautomata.automaton.output_models._base.OutputModel")
    assert is_private("EstimatorOutputModel._fit_rows")
    assert not is_private("skautomata.__version__")
    assert not is_private("skautomata.automaton.output_models.OutputModel.fit")


def _public_classes():
    pages = api_pages()
    for page in set(pages.values()):
        home, _, attr = page.rpartition(".")
        obj = getattr(importlib.import_module(home), attr)
        if inspect.isclass(obj):
            yield page, obj


def test_the_bases_shown_are_public_ancestors():
    public = {id(getattr(importlib.import_module(m), n)) for m, n in api_pages()}
    hidden_somewhere = False
    for page, cls in _public_classes():
        shown = public_bases(list(cls.__bases__))
        hidden_somewhere |= shown != [b for b in cls.__bases__ if b is not object]
        for base in shown:
            assert base in cls.__mro__[1:], (page, base)
            in_package = base.__module__.split(".")[0] == "skautomata"
            assert not in_package or id(base) in public, (page, base)
        # nothing public is lost: every public ancestor is shown or is an ancestor of one shown
        for ancestor in cls.__mro__[1:]:
            if ancestor is object or (ancestor.__module__.split(".")[0] == "skautomata"
                                      and id(ancestor) not in public):
                continue
            assert any(issubclass(b, ancestor) for b in shown), (page, ancestor)
    # the package has classes whose direct bases are private helpers
    assert hidden_somewhere
