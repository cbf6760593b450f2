"""OptimisedQuantiser against scipy's KDE, the paper's properties (Fig. 9-11) and edge cases."""

import numpy as np
import pandas as pd
import pytest
from scipy.stats import gaussian_kde
from sklearn.preprocessing import KBinsDiscretizer

from skautomata import OptimisedQuantiser
from skautomata.datasets import make_quantisation_demo


@pytest.fixture(scope="module")
def demo():
    X, y = make_quantisation_demo(3000, random_state=0)
    return X, y


@pytest.mark.parametrize("rule", ["scott", "silverman"])
def test_class_cdf_matches_scipy_gaussian_kde(demo, rule):
    X, y = demo
    q = OptimisedQuantiser(bandwidth=rule).fit(X, y)
    for j in range(2):
        for z in range(3):
            sample = X[y == z, j]
            reference = gaussian_kde(sample, bw_method=rule)
            density = q.densities_[j][z]
            assert density.bandwidth == pytest.approx(np.sqrt(reference.covariance[0, 0]))
            points = np.linspace(sample.min() - 1, sample.max() + 1, 15)
            expected = [reference.integrate_box_1d(-np.inf, t) for t in points]
            np.testing.assert_allclose(density.cdf_at(points), expected, atol=1e-5)
            np.testing.assert_allclose(density.pdf_at(points), reference(points), atol=1e-4)


def test_initial_cut_points_are_class_quantiles(demo):
    X, y = demo
    q = OptimisedQuantiser(merge=False).fit(X, y)
    edges = q.initial_bin_edges_[0]
    assert len(edges) - 2 == 3 * 9  # N_x = N * N_p interior cut points
    p = np.arange(1, 10) / 10
    for z in range(3):
        density = q.densities_[0][z]
        cuts = density.quantile(p)
        np.testing.assert_allclose(density.cdf_at(cuts), p, atol=1e-6)
        assert np.isin(np.round(cuts, 12), np.round(edges, 12)).all()
    np.testing.assert_array_equal(q.bin_edges_[0], edges)


def test_fig9_merging_properties(demo):
    X, y = demo
    q = OptimisedQuantiser().fit(X, y)
    unmerged = OptimisedQuantiser(merge=False).fit(X, y)
    X_test, y_test = make_quantisation_demo(3000, random_state=1)
    for j in range(2):
        edges = q.bin_edges_[j]
        assert np.all(np.diff(edges) > 0)
        assert q.n_levels_[j] < len(q.initial_bin_edges_[j]) - 1
        dominant = q.level_classes_[j][:-1]  # NaN level excluded
        assert np.all(dominant[1:] != dominant[:-1])
        np.testing.assert_allclose(q.level_posteriors_[j].sum(axis=1), 1.0)
        for data, labels in [(X, y), (X_test, y_test)]:
            merged_acc = np.mean(q.level_classes_[j][q.transform(data)[:, j]] == labels)
            initial_acc = np.mean(
                unmerged.level_classes_[j][unmerged.transform(data)[:, j]] == labels)
            assert merged_acc >= initial_acc - 1e-12


def test_eq13_merges_exactly_the_runs_of_equal_dominant_class(demo):
    """Left-to-right merging keeps a cut only where the dominant class changes."""
    X, y = demo
    q = OptimisedQuantiser().fit(X, y)
    for j in range(2):
        initial = q.initial_bin_edges_[j]
        dominant = np.argmax(q.initial_level_posteriors_[j], axis=1)
        change = np.flatnonzero(dominant[1:] != dominant[:-1])
        expected = np.concatenate([[-np.inf], initial[1:-1][change], [np.inf]])
        np.testing.assert_array_equal(q.bin_edges_[j], expected)


def test_level_posteriors_match_empirical_frequencies():
    X, y = make_quantisation_demo(60000, random_state=3)
    q = OptimisedQuantiser().fit(X, y)
    levels = q.transform(X)
    for j in range(2):
        for lev in range(q.n_levels_[j]):
            inside = levels[:, j] == lev
            freq = np.bincount(y[inside], minlength=3) / inside.sum()
            np.testing.assert_allclose(q.level_posteriors_[j][lev], freq, atol=0.02)


def test_balanced_prior_uses_class_conditional_masses_only():
    rng = np.random.default_rng(0)
    y = np.r_[np.zeros(900, int), np.ones(100, int)]
    X = rng.normal(size=(1000, 1)) + y[:, None] * 1.5
    empirical = OptimisedQuantiser(merge=False).fit(X, y)
    balanced = OptimisedQuantiser(merge=False, class_prior="balanced").fit(X, y)
    np.testing.assert_allclose(balanced.class_prior_, [0.5, 0.5])
    np.testing.assert_allclose(empirical.class_prior_, [0.9, 0.1])
    # same cut points (priors do not move quantiles), posteriors re-weighted by Bayes' rule
    np.testing.assert_array_equal(empirical.bin_edges_[0], balanced.bin_edges_[0])
    pe, pb = empirical.level_posteriors_[0][:-1], balanced.level_posteriors_[0][:-1]
    ratio_e = pe[:, 1] / pe[:, 0]
    ratio_b = pb[:, 1] / pb[:, 0]
    np.testing.assert_allclose(ratio_b, ratio_e * 9, rtol=1e-9)


def test_nan_gets_own_level_and_inf_the_outer_levels(demo):
    X, y = demo
    X = X.copy()
    X[::10, 0] = np.nan
    q = OptimisedQuantiser().fit(X, y)
    n = q.n_levels_[0]
    Xt = q.transform(np.array([[np.nan, 1.0], [np.inf, 1.0], [-np.inf, 1.0]]))
    assert Xt[:, 0].tolist() == [n, n - 1, 0]
    # NaN level posterior from the training share of NaN in each class (all equal here)
    nan_rows = np.isnan(X[:, 0])
    share = np.array([nan_rows[y == z].mean() for z in range(3)])
    expected = share * q.class_prior_ / np.sum(share * q.class_prior_)
    np.testing.assert_allclose(q.level_posteriors_[0][-1], expected)
    assert np.isnan(q.inverse_transform(Xt)[0, 0])


def test_encodings_names_and_pandas_output(demo):
    X, y = demo
    frame = pd.DataFrame(X, columns=["free_space", "obstacles"])
    labels = np.array(["road", "headland", "dense"])[y]
    onehot = OptimisedQuantiser(encode="onehot").fit(frame, labels)
    Xt = onehot.transform(frame)
    assert Xt.shape[1] == int(np.sum(onehot.n_levels_ + 1))
    np.testing.assert_array_equal(Xt.sum(axis=1), 2.0)
    names = onehot.get_feature_names_out()
    assert names[0] == "free_space_level0" and "obstacles_nan" in names
    np.testing.assert_allclose(onehot.inverse_transform(Xt),
                               OptimisedQuantiser().fit(frame, labels).inverse_transform(
                                   OptimisedQuantiser().fit(frame, labels).transform(frame)))

    post = OptimisedQuantiser(encode="posterior").fit(frame, labels).set_output(transform="pandas")
    out = post.transform(frame)
    assert isinstance(out, pd.DataFrame)
    assert list(out.columns[:3]) == [f"free_space_P({c})" for c in sorted(set(labels))]
    np.testing.assert_allclose(out.iloc[:, :3].sum(axis=1), 1.0)
    with pytest.raises(ValueError, match="not defined for encode='posterior'"):
        post.inverse_transform(out.to_numpy())

    ordinal = OptimisedQuantiser().fit(frame, labels).set_output(transform="pandas")
    assert list(ordinal.transform(frame).columns) == ["free_space", "obstacles"]
    table = ordinal.binning_table("obstacles")
    assert list(table.index)[-1] == "nan"
    assert set(table["dominant"][:-1]) <= set(labels)


def test_inverse_transform_round_trips_levels(demo):
    X, y = demo
    q = OptimisedQuantiser().fit(X, y)
    levels = q.transform(X)
    np.testing.assert_array_equal(q.transform(q.inverse_transform(levels)), levels)
    with pytest.raises(ValueError, match="levels must be integers"):
        q.inverse_transform(np.array([[99, 0]]))


def test_many_classes_and_columns_with_string_labels():
    rng = np.random.default_rng(1)
    n_classes = 20
    y = rng.integers(0, n_classes, 6000)
    X = rng.normal(size=(6000, 12)) + y[:, None] * np.linspace(0.2, 2.0, 12)
    labels = np.array([f"zone-{i:02d}" for i in range(n_classes)])[y]
    q = OptimisedQuantiser().fit(X, labels)
    assert q.classes_.shape == (n_classes,)
    assert q.transform(X).shape == (6000, 12)
    # the most separated column keeps more levels than the least separated one
    assert q.n_levels_[-1] > q.n_levels_[0]


def test_min_confidence_leaves_only_confident_levels(demo):
    X, y = demo
    q = OptimisedQuantiser(min_confidence=0.8).fit(X, y)
    for j in range(2):
        confidence = q.level_posteriors_[j][:-1].max(axis=1)
        assert q.n_levels_[j] == 1 or confidence.min() >= 0.8
        assert q.n_levels_[j] <= OptimisedQuantiser().fit(X, y).n_levels_[j]


def test_cv_bandwidth_narrower_than_scott_on_bimodal_class():
    rng = np.random.default_rng(2)
    x = np.r_[rng.normal(-10, 0.3, 1500), rng.normal(10, 0.3, 1500)]
    y = np.zeros(3000, int)
    y[::2] = 1
    scott = OptimisedQuantiser(bandwidth="scott").fit(x[:, None], y)
    cv = OptimisedQuantiser(bandwidth="cv").fit(x[:, None], y)
    assert np.all(cv.bandwidths_ < 0.5 * scott.bandwidths_)
    fixed = OptimisedQuantiser(bandwidth=0.7).fit(x[:, None], y)
    np.testing.assert_allclose(fixed.bandwidths_, 0.7)


def test_degenerate_inputs_give_defined_levels():
    y = np.array([0, 1] * 50)
    constant = np.ones((100, 1))
    q = OptimisedQuantiser().fit(constant, y)
    assert q.n_levels_[0] >= 1 and np.all(np.isfinite(q.level_posteriors_[0]))
    one_class = OptimisedQuantiser().fit(np.arange(100.0)[:, None], np.zeros(100))
    assert one_class.n_levels_[0] == 1
    assert one_class.transform(np.array([[5.0], [np.nan]])).ravel().tolist() == [0, 1]
    all_nan = np.c_[np.full(100, np.nan), np.arange(100.0)]
    q = OptimisedQuantiser().fit(all_nan, y)
    assert q.n_levels_[0] == 1
    assert np.all(np.isfinite(q.transform(all_nan)))


def test_bad_parameters_raise_clear_errors(demo):
    X, y = demo
    with pytest.raises(ValueError, match="strictly between 0 and 1"):
        OptimisedQuantiser(probabilities=[0.0, 0.5]).fit(X, y)
    with pytest.raises(ValueError, match="class_prior must hold 3"):
        OptimisedQuantiser(class_prior=[0.5, 0.5]).fit(X, y)
    with pytest.raises(ValueError, match="unknown feature"):
        OptimisedQuantiser().fit(X, y).binning_table("nope")


def test_more_informative_than_unsupervised_bins_at_equal_level_count(demo):
    """A supervised quantiser beats quantile bins with as many levels (dominant-class accuracy)."""
    X, y = demo
    X_test, y_test = make_quantisation_demo(3000, random_state=5)
    q = OptimisedQuantiser().fit(X, y)
    # scikit-learn 1.6 has only the linear quantiles; 1.7 to 1.8 warn that their default changes
    quantiles = ({"quantile_method": "averaged_inverted_cdf"}
                 if "quantile_method" in KBinsDiscretizer().get_params() else {})
    for j in range(2):
        ours = np.mean(q.level_classes_[j][q.transform(X_test)[:, j]] == y_test)
        kb = KBinsDiscretizer(n_bins=int(q.n_levels_[j]), encode="ordinal",
                              strategy="quantile", **quantiles)
        bins = kb.fit_transform(X[:, [j]]).astype(int).ravel()
        majority = np.array([np.bincount(y[bins == b], minlength=3).argmax()
                             for b in range(int(bins.max()) + 1)])
        test_bins = kb.transform(X_test[:, [j]]).astype(int).ravel()
        theirs = np.mean(majority[test_bins] == y_test)
        assert ours >= theirs - 0.01


def test_subsample_keeps_each_class_share_and_the_priors_of_all_rows():
    X, y = make_quantisation_demo(6000, random_state=0)
    y = np.where(np.arange(6000) < 60, 9, y)  # a rare class of 60 rows
    q = OptimisedQuantiser(subsample=1000, random_state=0)
    code = np.unique(y, return_inverse=True)[1].ravel()
    rows = q._subsample_rows(code, np.bincount(code).astype(float))
    kept = np.bincount(code[rows])
    assert kept[-1] == 60  # the rare class whole (fewer rows than the minimum per class)
    assert len(np.unique(rows)) == len(rows) and np.all(np.diff(rows) > 0)
    q.fit(X, y)
    full = OptimisedQuantiser().fit(X, y)
    np.testing.assert_allclose(q.class_prior_, full.class_prior_)  # from all rows
    again = OptimisedQuantiser(subsample=1000, random_state=0).fit(X, y)
    for a, b in zip(q.bin_edges_, again.bin_edges_):
        np.testing.assert_array_equal(a, b)  # the draw is seeded


def test_subsample_above_the_rows_changes_nothing():
    X, y = make_quantisation_demo(3000, random_state=1)
    a = OptimisedQuantiser(subsample=3000).fit(X, y)
    b = OptimisedQuantiser().fit(X, y)
    for ea, eb in zip(a.bin_edges_, b.bin_edges_):
        np.testing.assert_array_equal(ea, eb)
