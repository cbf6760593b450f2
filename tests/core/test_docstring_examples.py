"""The runnable examples in the core modules' docstrings run and print what they say."""

import doctest
import importlib

import pytest

MODULES = ["skautomata.automaton.classifier", "skautomata.automaton._output_weight",
           "skautomata.automaton._symbols", "skautomata.inference.observer",
           "skautomata._sequences", "skautomata.inference._buffers",
           "skautomata.inference._max_plus",
           "skautomata.automaton._identification"]


@pytest.mark.parametrize("name", MODULES)
def test_examples(name):
    result = doctest.testmod(importlib.import_module(name),
                             optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
