"""The compiled densities and levels against the numpy path they replace, and against scipy."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import gaussian_kde

from skautomata import OptimisedQuantiser
from skautomata.datasets import load_orchard_signals, make_quantisation_demo
from skautomata.quantisation import quantiser as quantiser_module
from skautomata.quantisation._kde import DensityStack, GridDensity
from skautomata.quantisation._kde_kernels import _pairwise_sum, class_densities
from skautomata.quantisation._levels import (initial_cut_points, interval_masses,
                                             merge_dominated, posteriors)

BANDWIDTHS = ["scott", "silverman", 0.3]


def _numpy_levels(grid, pdf, cdf, first, size, members, probabilities, finite_share, prior,
                  merge):
    """``feature_levels`` with the numpy functions of ``_levels`` on a ``DensityStack``."""
    densities = [None] * len(prior)
    for a, n, z in zip(first, size, members):
        densities[z] = GridDensity(grid=grid[a:a + n], pdf=pdf[a:a + n], cdf=cdf[a:a + n],
                                   bandwidth=1.0, n_samples=1)
    stack = DensityStack(densities) if len(members) else None
    cuts = initial_cut_points(stack, probabilities)
    mass = interval_masses(stack, finite_share, cuts)
    post = posteriors(mass, prior)
    return (cuts, mass, post) + (merge_dominated(cuts, mass, prior, post) if merge
                                 else (cuts, mass))


def _numpy_fit(X, y, monkeypatch, **params):
    """The quantiser fitted with numpy: class by class, level by level."""
    with monkeypatch.context() as patch:
        patch.setattr(quantiser_module, "class_densities", lambda *args: None)
        patch.setattr(quantiser_module, "feature_levels", _numpy_levels)
        return OptimisedQuantiser(**params).fit(X, y)


def _assert_same_fit(compiled, reference):
    """The same fit bit for bit: bandwidths, densities, cut points, posteriors, centres."""
    np.testing.assert_array_equal(compiled.bandwidths_, reference.bandwidths_)
    for ours, theirs in zip(compiled.densities_, reference.densities_, strict=True):
        for a, b in zip(ours, theirs, strict=True):
            assert (a is None) == (b is None)
            if a is not None:
                for name in ("grid", "pdf", "cdf"):
                    np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
                assert a.n_samples == b.n_samples and a.bandwidth == b.bandwidth
    for name in ("initial_bin_edges_", "bin_edges_", "initial_level_posteriors_",
                 "level_posteriors_", "level_centres_", "level_classes_"):
        for a, b in zip(getattr(compiled, name), getattr(reference, name), strict=True):
            np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(compiled.n_levels_, reference.n_levels_)


@pytest.fixture(scope="module")
def orchard():
    data = load_orchard_signals()
    return data.data, data.target, data.sequence_id


@pytest.mark.parametrize("bandwidth", BANDWIDTHS)
def test_orchard_signals_fit_as_with_numpy(orchard, bandwidth, monkeypatch):
    X, y, tours = orchard
    results = []

    def spy(*args):
        results.append(class_densities(*args))
        return results[-1]

    for rows in (slice(None), tours == 2):
        with monkeypatch.context() as patch:
            patch.setattr(quantiser_module, "class_densities", spy)
            compiled = OptimisedQuantiser(bandwidth=bandwidth).fit(X[rows], y[rows])
        _assert_same_fit(compiled, _numpy_fit(X[rows], y[rows], monkeypatch,
                                              bandwidth=bandwidth))
    assert results and all(r is not None for r in results)  # the compiled path, every signal


@pytest.mark.parametrize("bandwidth", BANDWIDTHS)
@pytest.mark.parametrize("params", [{}, {"min_confidence": 0.6}, {"class_prior": "balanced"}])
def test_demo_fits_as_with_numpy(bandwidth, params, monkeypatch):
    X, y = make_quantisation_demo(2000, random_state=0)
    X[::97, 0] = np.nan
    X[5, 1] = 1e6  # an outlier: clipped, left out of the bandwidth
    compiled = OptimisedQuantiser(bandwidth=bandwidth, **params).fit(X, y)
    _assert_same_fit(compiled, _numpy_fit(X, y, monkeypatch, bandwidth=bandwidth, **params))


def test_the_compiled_path_is_the_one_taken(orchard):
    """The comparisons above compare two paths: the compiled one covers the orchard."""
    X, y, _ = orchard
    code = np.unique(y, return_inverse=True)[1]
    order = np.argsort(code, kind="stable")
    ends = np.cumsum(np.bincount(code))
    column = X[order, 0]
    finite = column[np.isfinite(column)]
    q25, q75 = np.percentile(finite, [25, 75])
    result = class_densities(column, ends - np.bincount(code), ends, "scott", q75 - q25)
    assert result is not None
    assert len(result[1]) == len(ends)


def test_densities_match_scipy_gaussian_kde():
    """Independent reference: the CDF of each class against scipy's exact KDE."""
    X, y = make_quantisation_demo(1500, random_state=3)
    q = OptimisedQuantiser(bandwidth="scott").fit(X, y)
    for j in range(X.shape[1]):
        for z, c in enumerate(q.classes_):
            sample = X[y == c, j]
            reference = gaussian_kde(sample, bw_method=q.bandwidths_[j, z] / sample.std(ddof=1))
            points = np.quantile(sample, np.linspace(0.02, 0.98, 25))
            expected = [reference.integrate_box_1d(-np.inf, p) for p in points]
            np.testing.assert_allclose(q.densities_[j][z].cdf_at(points), expected, atol=2e-4)


@given(st.lists(st.floats(-1e6, 1e6), min_size=0, max_size=2000))
@settings(max_examples=200, deadline=None)
def test_pairwise_sum_is_numpys(values):
    a = np.array(values, dtype=float)
    assert _pairwise_sum(a, 0, a.shape[0]) == np.add.reduce(a)


_values = st.one_of(st.floats(-50, 50), st.sampled_from([0.0, 1.0, 2.5, np.nan]))


@st.composite
def _samples(draw):
    n_rows = draw(st.integers(2, 120))
    n_classes = draw(st.integers(1, 4))
    y = np.array(draw(st.lists(st.integers(0, n_classes - 1), min_size=n_rows,
                               max_size=n_rows)))
    columns = []
    for kind in draw(st.lists(st.sampled_from(["any", "ties", "constant", "outlier"]),
                              min_size=1, max_size=3)):
        if kind == "constant":
            column = np.full(n_rows, draw(st.floats(-1e3, 1e3)))
        elif kind == "ties":
            column = np.array(draw(st.lists(st.sampled_from([0.0, 1.0, 3.0, np.nan]),
                                            min_size=n_rows, max_size=n_rows)))
        else:
            column = np.array(draw(st.lists(_values, min_size=n_rows, max_size=n_rows)))
            if kind == "outlier":
                column[draw(st.integers(0, n_rows - 1))] = draw(st.sampled_from([1e9, -1e12]))
        columns.append(column)
    return np.column_stack(columns), y


@given(_samples(), st.sampled_from(BANDWIDTHS),
       st.sampled_from([{}, {"merge": False}, {"class_prior": "balanced"},
                        {"min_confidence": 0.7}, {"probabilities": [0.05, 0.5, 0.5, 0.95]}]))
@settings(max_examples=200, deadline=None)
def test_generated_samples_fit_as_with_numpy(sample, bandwidth, params):
    """NaN, ties, constant columns, outliers, one class: the same levels either way."""
    X, y = sample
    with warnings.catch_warnings(), pytest.MonkeyPatch.context() as patch:
        warnings.simplefilter("ignore")  # one class: warned about, fitted all the same
        compiled = OptimisedQuantiser(bandwidth=bandwidth, **params).fit(X, y)
        patch.setattr(quantiser_module, "class_densities", lambda *args: None)
        patch.setattr(quantiser_module, "feature_levels", _numpy_levels)
        reference = OptimisedQuantiser(bandwidth=bandwidth, **params).fit(X, y)
    _assert_same_fit(compiled, reference)
