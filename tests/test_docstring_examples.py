"""The runnable examples in the docstrings of the model's modules run and print what they say."""

import doctest
import importlib
import pkgutil

import pytest


PACKAGES = ("_core", "automaton", "inference", "preprocessing", "quantisation")
MODULES = ["skautomata._files", "skautomata._sequences",
           "skautomata._sequence_classifier"] + sorted(
    info.name for package in PACKAGES
    for info in pkgutil.walk_packages(
        importlib.import_module(f"skautomata.{package}").__path__, f"skautomata.{package}."))


def test_the_model_packages_are_all_covered():
    assert "skautomata.automaton.output_models._joint" in MODULES


@pytest.mark.parametrize("name", MODULES)
def test_examples(name):
    result = doctest.testmod(importlib.import_module(name),
                             optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
