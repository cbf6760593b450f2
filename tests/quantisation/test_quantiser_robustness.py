"""OptimisedQuantiser against sensor glitches: outliers, huge values, huge offsets."""

import numpy as np
import pytest
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import make_quantisation_demo


@pytest.fixture(scope="module")
def split():
    X, y = make_quantisation_demo(3000, random_state=0)
    return X[:2000], y[:2000], X[2000:], y[2000:]


def _with_outlier(X, value=1e6, row=500):
    X = X.copy()
    X[row, 0] = value
    return X


def _level_accuracy(q, X, y, j=0):
    """Held-out accuracy of the dominant class of each value's level."""
    return np.mean(q.level_classes_[j][q.transform(X)[:, j]] == y)


@pytest.mark.parametrize("bandwidth", ["scott", "silverman", "cv", 0.3])
def test_one_outlier_costs_nothing(split, bandwidth):
    X, y, X_test, y_test = split
    clean = OptimisedQuantiser(bandwidth=bandwidth).fit(X, y)
    glitch = OptimisedQuantiser(bandwidth=bandwidth).fit(_with_outlier(X), y)
    np.testing.assert_allclose(glitch.bandwidths_, clean.bandwidths_, rtol=0.02)
    assert _level_accuracy(glitch, X_test, y_test) >= _level_accuracy(clean, X_test, y_test) - 0.01
    # the grid stays on the data: the demo's signal lies within a few tens of units
    assert max(d.grid[-1] for d in glitch.densities_[0]) < 100
    # the glitch itself is in the outer level
    assert glitch.transform([[1e6, 0.0]])[0, 0] == glitch.n_levels_[0] - 1


def test_one_outlier_keeps_the_pipeline_score(split):
    X, y, X_test, y_test = split

    def score(X_train):
        model = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier())
        return model.fit(X_train, y).score(X_test, y_test)

    clean = score(X)
    assert clean > 0.9
    assert score(_with_outlier(X)) >= clean - 0.01
    assert score(_with_outlier(X, value=-1e6, row=1500)) >= clean - 0.01


def test_explicit_bandwidth_is_honoured_exactly(split):
    X, y, _, _ = split
    q = OptimisedQuantiser(bandwidth=0.3).fit(_with_outlier(X), y)
    np.testing.assert_array_equal(q.bandwidths_, 0.3)
    for density in q.densities_[0]:
        assert density.bandwidth == 0.3


@pytest.mark.parametrize("value", [1e200, 1e300, -1e308])
def test_huge_single_values_are_outliers(split, value):
    X, y, X_test, y_test = split
    clean = OptimisedQuantiser().fit(X, y)
    q = OptimisedQuantiser().fit(_with_outlier(X, value=value), y)
    assert _level_accuracy(q, X_test, y_test) >= _level_accuracy(clean, X_test, y_test) - 0.01


@pytest.mark.parametrize("factor", [1e200, 1e-300])
def test_levels_do_not_depend_on_the_unit(split, factor):
    X, y, X_test, _ = split
    clean = OptimisedQuantiser().fit(X, y)
    scaled = OptimisedQuantiser().fit(X * factor, y)
    np.testing.assert_array_equal(scaled.n_levels_, clean.n_levels_)
    agree = np.mean(scaled.transform(X_test * factor) == clean.transform(X_test))
    assert agree > 0.99


@pytest.mark.parametrize("offset", [5e14, 1e15])
def test_huge_offset_with_unit_spread(split, offset):
    X, y, X_test, y_test = split
    clean = OptimisedQuantiser().fit(X, y)
    shift = np.array([offset, 0.0])
    q = OptimisedQuantiser().fit(X + shift, y)
    assert np.all(np.isfinite(q.bin_edges_[0][1:-1]))
    reference = _level_accuracy(clean, X_test, y_test)
    assert _level_accuracy(q, X_test + shift, y_test) >= reference - 0.03


def test_values_beyond_the_float_range_are_a_clear_error(split):
    X, y, _, _ = split
    X = X.copy()
    X[y == 0, 0] = -1e308
    X[y == 1, 0] = 1e308
    with pytest.raises(ValueError, match="feature 0: .*floating-point range"):
        OptimisedQuantiser().fit(X, y)


def test_genuine_long_tails_are_not_clipped():
    """Only gross glitches are outliers: heavy tails of real signals keep shaping the levels."""
    from skautomata.datasets import load_orchard_signals

    rng = np.random.default_rng(4)
    x = np.r_[rng.exponential(1.0, 2000), rng.lognormal(0.0, 1.0, 2000)]
    y = np.repeat([0, 1], 2000)
    q = OptimisedQuantiser().fit(x[:, None], y)
    for z in (0, 1):
        assert q.densities_[0][z].grid[-1] > x[y == z].max()
    data = load_orchard_signals()
    q = OptimisedQuantiser().fit(data.data, data.target)
    for j in range(data.data.shape[1]):
        for z, c in enumerate(q.classes_):
            values = data.data[(data.target == c) & np.isfinite(data.data[:, j]), j]
            grid = q.densities_[j][z].grid
            assert grid[0] < values.min() and grid[-1] > values.max()
