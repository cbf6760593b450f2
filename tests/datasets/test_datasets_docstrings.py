"""The Examples sections of the datasets module run as written."""

import doctest
import importlib

import matplotlib
import pytest

matplotlib.use("Agg")

MODULES = ["_carmen", "_fetch", "_laser", "_occupancy", "_orchard", "_paths", "_plotting",
           "_recording", "_stereo", "_synthetic", "_tour", "_world"]


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    module = importlib.import_module(f"skautomata.datasets.{name}")
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
