"""The shortcuts the quantiser's fit relies on, each against numpy's own routine."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from skautomata import OptimisedQuantiser
from skautomata.datasets import make_quantisation_demo
from skautomata.quantisation import _kde
from skautomata.quantisation._kde import (SampleStatistics, _convolve, _grid_for, outlier_fences,
                                          rule_of_thumb_bandwidth)
from skautomata.quantisation._levels import merge_dominated, posteriors
from skautomata.quantisation.quantiser import _level_centres

# finite samples with many ties (a few distinct values) or spread over many magnitudes
_tied = arrays(np.float64, st.integers(1, 60),
               elements=st.sampled_from([-3.0, -0.5, 0.0, 0.0, 1.0, 1.0, 2.5, 1e6]))
_spread = arrays(np.float64, st.integers(1, 60),
                 elements=st.floats(-1e200, 1e200, allow_nan=False, allow_infinity=False))
_samples = st.one_of(_tied, _spread)


@pytest.fixture(params=["sorted", "partitioned"])
def sort_limit(request, monkeypatch):
    """Run a test on the sorted path and on the partition path of large samples."""
    if request.param == "partitioned":
        monkeypatch.setattr(_kde, "SORT_LIMIT", 0)
    return request.param


def _check_statistics(x):
    stats = SampleStatistics(x)
    with np.errstate(over="ignore", invalid="ignore"):
        expected = np.percentile(x, [1, 25, 75, 99])
        median = np.median(x)
    np.testing.assert_array_equal(stats.percentiles, expected)
    assert stats.median == median or (np.isnan(stats.median) and np.isnan(median))
    assert (stats.minimum, stats.maximum) == (x.min(), x.max())
    if stats.ordered is not None:
        np.testing.assert_array_equal(stats.ordered, np.sort(x))


@settings(max_examples=150, deadline=None)
@given(x=_samples)
def test_sample_statistics_equal_numpy(x):
    _check_statistics(x)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 101, 1000])
def test_sample_statistics_equal_numpy_on_both_paths(sort_limit, n):
    rng = np.random.default_rng(n)
    for x in (rng.normal(size=n), np.round(rng.normal(size=n)), rng.exponential(size=n) * 1e15):
        _check_statistics(x)


@settings(max_examples=100, deadline=None)
@given(x=_samples)
def test_outlier_fences_and_bandwidth_equal_numpy_formulas(x):
    """The fences are the extreme values within 30 robust spreads of the quartiles, and the
    standard deviation is numpy's on the sample centred on its median and scaled."""
    with np.errstate(over="ignore", invalid="ignore"):
        q01, q25, q75, q99 = np.percentile(x, [1, 25, 75, 99])
        spread = next((s for s in (q75 - q25, q99 - q01) if s > 0 and np.isfinite(s)),
                      q75 - q25 if np.isinf(q75 - q25) else x.max() - x.min())
        inside = x[(x >= q25 - 30 * spread) & (x <= q75 + 30 * spread)]
    assert outlier_fences(x) == (inside.min(), inside.max())
    if x.shape[0] < 2:
        return
    centre = np.median(x)
    with np.errstate(over="ignore", invalid="ignore"):
        scale = np.max(np.abs(x - centre))
        if scale == 0:
            sd = 0.0
        elif not np.isfinite(scale):
            sd = np.std(x, ddof=1)
        else:
            sd = scale * np.std((x - centre) / scale, ddof=1)
        assert rule_of_thumb_bandwidth(x, "scott") == x.shape[0] ** -0.2 * sd


@settings(max_examples=100, deadline=None)
@given(lo=st.floats(-1e300, 1e300), width=st.floats(0, 1e6),
       h=st.one_of(st.just(0.0), st.floats(1e-9, 1e4)))
def test_grid_is_numpys_linspace(lo, width, h):
    hi = lo + width
    if not np.isfinite(hi):
        return
    grid = _grid_for(lo, hi, h)
    assert grid[0] <= lo and grid[-1] >= hi
    np.testing.assert_array_equal(grid, np.linspace(grid[0], grid[-1], grid.shape[0]))


@pytest.mark.parametrize("n, reach", [(3, 1), (10, 4), (257, 128), (400, 81), (50, 30)])
def test_centred_convolution_is_the_middle_of_the_full_one(n, reach):
    rng = np.random.default_rng(n)
    signal = rng.random(n) * (rng.random(n) < 0.4)
    kernel = rng.random(2 * reach + 1)
    full = np.convolve(signal, kernel, mode="full")
    np.testing.assert_array_equal(_convolve(signal, kernel), full[reach:reach + n])


@settings(max_examples=60, deadline=None)
@given(x=_tied, cut_seed=st.integers(0, 2**16), n_cuts=st.integers(0, 6))
def test_level_centres_are_per_level_medians(x, cut_seed, n_cuts):
    rng = np.random.default_rng(cut_seed)
    cuts = np.unique(np.concatenate([rng.choice(x, n_cuts), rng.normal(size=n_cuts)]))
    level = np.searchsorted(cuts, x, side="left")
    for ordered in (np.sort(x), None):
        centres = _level_centres(x, cuts, ordered)
        assert centres.shape == (len(cuts) + 1,)
        for lev in range(len(cuts) + 1):
            if np.any(level == lev):
                assert centres[lev] == np.median(x[level == lev])
            else:  # an empty level: the middle of its finite edges
                edges = [cuts[i] for i in (lev - 1, lev) if 0 <= i < len(cuts)]
                assert centres[lev] == (np.mean(edges) if edges else 0.0)


def _merge_reference(cut_points, mass, prior):
    """Eq. 13 spelt out with numpy: grow the current level while its dominant class (of the
    merged masses) also dominates the next level."""
    groups = [[0]]
    for i in range(1, mass.shape[0]):
        run = mass[groups[-1]].sum(axis=0)
        post_run = posteriors(run[None, :], prior)[0]
        dominant = int(np.argmax(post_run)) if (run * prior).sum() > 0 else int(np.argmax(prior))
        post_i = posteriors(mass[i][None, :], prior)[0]
        if post_i[dominant] >= post_i.max() - 1e-12:
            groups[-1].append(i)
        else:
            groups.append([i])
    kept = [g[0] for g in groups[1:]]
    return cut_points[np.array(kept, dtype=int) - 1], np.array([mass[g].sum(axis=0)
                                                                 for g in groups])


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_levels=st.integers(1, 30),
       n_classes=st.integers(1, 4), zero_prior=st.booleans())
def test_merge_dominated_matches_a_reference(seed, n_levels, n_classes, zero_prior):
    rng = np.random.default_rng(seed)
    mass = rng.random((n_levels, n_classes)) ** 3 * (rng.random((n_levels, n_classes)) < 0.7)
    prior = rng.random(n_classes)
    if zero_prior:
        prior[0] = 0.0
    prior /= prior.sum() if prior.sum() > 0 else 1.0
    cuts = np.sort(rng.normal(size=n_levels - 1))
    got_cuts, got_mass = merge_dominated(cuts, mass, prior)
    want_cuts, want_mass = _merge_reference(cuts, mass, prior)
    np.testing.assert_array_equal(got_cuts, want_cuts)
    np.testing.assert_allclose(got_mass, want_mass, rtol=1e-12)


def test_stacked_densities_evaluate_like_each_density():
    X, y = make_quantisation_demo(600, random_state=1)
    q = OptimisedQuantiser().fit(X, y)
    densities = q.densities_[0]
    stack = _kde.DensityStack([None, *densities])
    assert stack.members == [1, 2, 3]
    points = np.concatenate([[-np.inf, np.nan, np.inf], np.linspace(-5, 5, 41)])
    p = np.linspace(0.0, 1.0, 21)
    for row, density in enumerate(densities):
        # one pass over the stack gives each density's own CDF and quantiles
        np.testing.assert_array_equal(stack.cdf(points)[row], density.cdf_at(points))
        np.testing.assert_array_equal(stack.quantile(p)[row], density.quantile(p))
        cdf = density.cdf_at(points)
        assert cdf[0] == 0 and cdf[2] == 1 and np.all(np.diff(cdf[3:]) >= 0)
        # the quantile inverts the CDF
        np.testing.assert_allclose(density.cdf_at(density.quantile(p[1:-1])), p[1:-1],
                                   atol=1e-6)
    assert np.ndim(densities[0].quantile(0.5)) == 0 and densities[0].cdf_at(0.0).shape == ()


@pytest.mark.parametrize("encode", ["ordinal", "onehot", "posterior"])
def test_fit_transform_is_fit_then_transform(encode):
    X, y = make_quantisation_demo(500, random_state=2)
    X[::17, 1] = np.nan
    q = OptimisedQuantiser(encode=encode, unlabelled=-1)
    y = np.where(np.arange(len(y)) % 11 == 0, -1, y)
    np.testing.assert_array_equal(q.fit_transform(X, y), q.fit(X, y).transform(X))
