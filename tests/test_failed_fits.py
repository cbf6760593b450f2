"""Every estimator of the library: a fit that raises leaves it as it was fitted before."""

import importlib
import inspect
import pkgutil

import numpy as np
import pytest
from sklearn.base import BaseEstimator

import skautomata
from skautomata import OptimisedQuantiser
from skautomata.automaton.output_models import OutputModel
from skautomata.preprocessing import WindowFeatures

_FITTING = ("fit", "partial_fit", "fit_transform")


def _estimators():
    """Every estimator class of the library but the output models, which only an automaton
    fits, always on a new clone (the automaton's own fit keeps the previous one)."""
    found = {}
    for info in pkgutil.walk_packages(skautomata.__path__, "skautomata."):
        if info.name.endswith("__main__"):
            continue
        try:
            module = importlib.import_module(info.name)
        except ImportError:   # an optional extra that is not installed
            continue
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if cls.__module__.startswith("skautomata") and issubclass(cls, BaseEstimator) \
                    and not issubclass(cls, OutputModel):
                found[f"{cls.__module__}.{cls.__qualname__}"] = cls
    return found


ESTIMATORS = _estimators()


def test_the_walk_finds_the_estimators():
    names = {cls.__name__ for cls in ESTIMATORS.values()}
    assert {"OptimisedQuantiser", "StochasticAutomatonClassifier", "SequenceModelSelector",
            "WindowFeatures"} <= names


@pytest.mark.parametrize("name", sorted(ESTIMATORS))
def test_every_fitting_method_restores_the_estimator_when_it_raises(name):
    """Each fit, partial_fit and fit_transform the library defines is wrapped so that an
    exception puts the attributes of the fit before back."""
    cls = ESTIMATORS[name]
    for method in _FITTING:
        owner = next((k for k in cls.__mro__ if method in vars(k)), None)
        if owner is None or not owner.__module__.startswith("skautomata"):
            continue   # inherited from scikit-learn (fit_transform: fit, then transform)
        assert getattr(vars(owner)[method], "keeps_previous_fit", False), \
            f"{owner.__qualname__}.{method} does not keep the previous fit when it raises"


def _same(before, after):
    assert before.keys() == after.keys()
    for key, value in before.items():
        assert after[key] is value, key


def test_a_quantiser_refit_that_fails_late_keeps_the_levels():
    """A class prior of the wrong length is found once the new classes are known, after the
    fit has begun; the levels, classes and columns of the previous fit stay."""
    rng = np.random.default_rng(0)
    y = rng.integers(0, 2, 400)
    X = rng.normal(y[:, None], 1.0, (400, 2))
    quantiser = OptimisedQuantiser(class_prior=[0.5, 0.5]).fit(X, y)
    before, levels = dict(vars(quantiser)), quantiser.transform(X)
    y3 = rng.integers(0, 3, 400)
    with pytest.raises(ValueError, match="class_prior"):
        quantiser.fit(np.c_[X, X], y3)
    with pytest.raises(ValueError, match="class_prior"):
        quantiser.fit_transform(np.c_[X, X], y3)
    _same(before, vars(quantiser))
    np.testing.assert_array_equal(quantiser.transform(X), levels)


def test_window_features_refit_with_bad_ids_keeps_the_columns():
    X = np.arange(20.0).reshape(10, 2)
    windows = WindowFeatures(windows=2, statistics="mean").fit(X)
    before, features = dict(vars(windows)), windows.transform(X)
    with pytest.raises(ValueError):
        windows.fit(np.c_[X, X], sequence_ids=np.full(10, np.nan))
    _same(before, vars(windows))
    np.testing.assert_array_equal(windows.transform(X), features)
