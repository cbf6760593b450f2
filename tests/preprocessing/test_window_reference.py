"""WindowFeatures against plain pandas, sequence by sequence."""

import numpy as np
import pandas as pd
import pytest
from window_reference import pandas_window_features

from skautomata.preprocessing import WindowFeatures

ALL = ("mean", "std", "min", "max", "diff", "ewm")


def signals(rng, n, p=3, missing=0.0):
    X = rng.normal(size=(n, p)) + np.arange(p) * 10
    X[rng.random(X.shape) < missing] = np.nan
    return X


def assert_matches(ours, reference):
    assert ours.shape == reference.shape
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(reference))
    np.testing.assert_allclose(ours, reference, rtol=1e-9, atol=1e-10, equal_nan=True)


@pytest.mark.parametrize("min_periods", [1, 2, None])
def test_every_statistic_matches_pandas_on_interleaved_sequences(rng, min_periods):
    X = signals(rng, 600)
    ids = rng.choice(["left", "right", "mid"], size=len(X))
    kw = dict(windows=(2, 5, 17), statistics=ALL, min_periods=min_periods)
    ours = WindowFeatures(**kw).fit_transform(X, sequence_ids=ids)
    assert_matches(ours, pandas_window_features(X, ids, **kw))


def test_missing_values_are_skipped_as_pandas_does(rng):
    X = signals(rng, 800, missing=0.3)
    ids = rng.integers(0, 4, len(X))
    kw = dict(windows=(2, 4, 9), statistics=ALL, min_periods=2)
    ours = WindowFeatures(**kw).fit_transform(X, sequence_ids=ids)
    assert_matches(ours, pandas_window_features(X, ids, **kw))


def test_a_gap_of_missing_readings(rng):
    x = rng.normal(size=200)
    x[100:140] = np.nan
    wf = WindowFeatures(9, statistics=("mean", "std", "max", "ewm"), min_periods=2,
                        keep_original=False)
    mean, std, top, ewm = wf.fit_transform(x[:, None]).T
    # fewer than two readings in the window from row 107 on: undefined, not a stale number
    assert np.isfinite(mean[106]) and np.isnan(mean[107:140]).all()
    assert np.isnan(std[107:140]).all() and np.isnan(top[107:140]).all()
    assert mean[141] == pytest.approx(x[140:142].mean())
    # the exponential mean holds through the gap, then the first reading after it counts
    # for more: the old mean's weight has aged over the 41 steps since its last reading
    assert np.all(ewm[100:140] == ewm[99])
    a = 2 / 10
    aged = (1 - a) ** 41
    assert ewm[140] == pytest.approx((aged * ewm[99] + a * x[140]) / (aged + a), rel=1e-12)


def test_sequences_shorter_than_the_window(rng):
    lengths = [1, 2, 3, 7, 30]
    ids = np.repeat(np.arange(len(lengths)), lengths)
    X = signals(rng, len(ids), p=2, missing=0.1)
    for min_periods in (1, None):
        kw = dict(windows=(8, 20), statistics=ALL, min_periods=min_periods)
        ours = WindowFeatures(**kw).fit_transform(X, sequence_ids=ids)
        assert_matches(ours, pandas_window_features(X, ids, **kw))
    # full windows only: nothing at all for sequences shorter than the smaller window
    short = WindowFeatures(8, statistics=("mean", "max", "diff"), min_periods=None,
                           keep_original=False).fit_transform(X, sequence_ids=ids)
    assert np.isnan(short[ids < 3]).all()


def test_constant_stretches_give_exact_means_and_zero_spread(rng):
    X = signals(rng, 300, p=1)
    X[50:90] = 0.1                    # not representable: the running updates would drift
    X[200:230] = 1e6 + 0.3
    kw = dict(windows=(3, 10), statistics=("mean", "std"), min_periods=1)
    ours = WindowFeatures(**kw).fit_transform(X)
    # exactly the constant and exactly zero (pandas leaves a residue of 1e-8 in the std)
    assert np.all(ours[52:90, 1] == 0.1) and np.all(ours[52:90, 2] == 0.0)
    assert np.all(ours[59:90, 3] == 0.1) and np.all(ours[59:90, 4] == 0.0)
    assert np.all(ours[209:230, 3] == 1e6 + 0.3) and np.all(ours[209:230, 4] == 0.0)
    # every window as computed on its own (pandas' running sums keep an error of 1e-4 in
    # the spread for as long as the sequence lasts after the jump to 1e6); 1e-9 absolute is
    # the rounding of values of 1e6 (1e-15 of them) that left the window a few rows earlier
    for col, k in ((1, 3), (3, 10)):
        windows = [X[max(0, t - k + 1):t + 1, 0] for t in range(len(X))]
        np.testing.assert_allclose(ours[:, col], [w.mean() for w in windows], rtol=1e-12,
                                   atol=1e-9)
        np.testing.assert_allclose(ours[1:, col + 1], [w.std(ddof=1) for w in windows[1:]],
                                   rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("ddof", [0, 1, 2])
def test_ddof_of_the_standard_deviation(rng, ddof):
    X = signals(rng, 200, p=2, missing=0.1)
    ids = np.repeat([0, 1], 100)
    kw = dict(windows=(3, 6), statistics=("std",), ddof=ddof, min_periods=1)
    ours = WindowFeatures(**kw).fit_transform(X, sequence_ids=ids)
    assert_matches(ours, pandas_window_features(X, ids, **kw))


def test_a_long_sequence_stays_accurate(rng):
    # a random walk of large values over 200,000 rows: running sums lose digits as they go
    # (pandas' rolling std is off by 1e-5 here); each window computed on its own instead
    n, k = 200_000, 7
    x = 1e4 + np.cumsum(rng.normal(size=n))
    ours = WindowFeatures(k, statistics=("mean", "std"),
                          keep_original=False).fit_transform(x[:, None])
    windows = np.lib.stride_tricks.sliding_window_view(x, k)
    np.testing.assert_allclose(ours[k - 1:, 0], windows.mean(axis=1), rtol=1e-13)
    np.testing.assert_allclose(ours[k - 1:, 1], windows.std(axis=1, ddof=1), rtol=1e-8)


def test_output_columns_and_names():
    X = pd.DataFrame({"speed": [1.0, 2.0, 3.0], "range": [5.0, 4.0, 2.0]})
    wf = WindowFeatures(windows=(2, 3), statistics=("mean", "diff")).fit(X)
    names = wf.get_feature_names_out().tolist()
    assert names == ["speed", "range",
                     "speed__mean_2", "speed__diff_2", "speed__mean_3", "speed__diff_3",
                     "range__mean_2", "range__diff_2", "range__mean_3", "range__diff_3"]
    Xt = wf.transform(X)
    assert Xt.shape == (3, len(names))
    np.testing.assert_array_equal(Xt[:, :2], X.to_numpy())
    assert Xt[2, names.index("range__diff_2")] == 2.0 - 5.0
    assert Xt[2, names.index("speed__mean_3")] == 2.0
    bare = WindowFeatures(windows=2, statistics="max", keep_original=False).fit(X.to_numpy())
    assert bare.get_feature_names_out().tolist() == ["x0__max_2", "x1__max_2"]
    assert bare.get_feature_names_out(["a", "b"]).tolist() == ["a__max_2", "b__max_2"]


def test_pandas_output_through_set_output(rng):
    X = pd.DataFrame(signals(rng, 20, p=2), columns=["a", "b"])
    out = WindowFeatures(windows=3).set_output(transform="pandas").fit_transform(X)
    assert isinstance(out, pd.DataFrame)
    assert list(out.columns)[:3] == ["a", "b", "a__mean_3"]
    assert_matches(out.to_numpy(), pandas_window_features(X, None, (3,), ("mean", "std",
                                                                           "diff")))


def test_fit_learns_nothing_but_the_columns(rng):
    X = signals(rng, 50)
    wf = WindowFeatures().fit(X * 100 + 7)
    np.testing.assert_array_equal(wf.transform(X),
                                  WindowFeatures().fit_transform(X))
    assert {k for k in vars(wf) if k.endswith("_") and not k.startswith("_")} == {
        "n_features_in_"}
