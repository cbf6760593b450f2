"""The scaling study's data growth and budget logic (no timing assertions)."""

import numpy as np

from skautomata.benchmark import make_methods, replicate_features, run_scaling, tile_rows
from skautomata.datasets import make_quantisation_demo


def test_replicate_features_as_the_paper():
    X = np.arange(10.0).reshape(2, 5)
    wide = replicate_features(X, 15)
    for k in range(3):
        np.testing.assert_array_equal(wide[:, 5 * k:5 * (k + 1)], X)


def test_tile_rows_new_sequences_and_small_jitter():
    X, y = make_quantisation_demo(100, random_state=0)
    seq = np.repeat([5, 9], 50)
    Xt, yt, st, it = tile_rows(X, y, seq, None, 250, jitter=1e-3)
    assert Xt.shape == (250, 2) and it is None
    np.testing.assert_array_equal(yt, np.tile(y, 3)[:250])
    assert len(np.unique(st)) == 5  # every copy gets its own sequences (the last is cut)
    assert not np.any(np.isin(st[:100], st[100:200]))
    assert np.abs(Xt[:100] - X).max() < 0.01 * X.std(axis=0).max()


def test_budget_stops_growth():
    X, y = make_quantisation_demo(300, random_state=0)
    df = run_scaling(make_methods(["adaboost"]), X, y, feature_counts=(2,),
                     sample_sizes=(100, 200, 400), time_budget=0.0, verbose=False)
    samples = df[df["study"] == "samples"]
    status = samples["status"].tolist()
    assert status[0] == "over budget" and all(s.startswith("skipped: ") for s in status[1:])
    assert samples["fit_time"].notna().tolist() == [True, False, False]


def test_tile_rows_blocks_sample_the_whole_table():
    X = np.arange(1000.0)[:, None]
    y = np.repeat([0, 1, 2, 3], 250)  # the first rows hold one class only
    seq = np.repeat([0, 1], 500)
    Xt, yt, st, _ = tile_rows(X, y, seq, None, 400, jitter=0.0, block=50, random_state=0)
    assert len(np.unique(yt)) == 4  # 8 of the 20 blocks, drawn from all over the table
    for s in np.unique(st):  # every block is a contiguous run of one sequence
        rows = Xt[st == s, 0]
        assert len(rows) == 50 and np.all(np.diff(rows) == 1)
        assert len(np.unique(seq[rows.astype(int)])) == 1


def test_input_method_rebuilt_per_feature_count():
    pytest = __import__("pytest")
    pytest.importorskip("skautomata.automaton")
    X, y = make_quantisation_demo(400, random_state=0)
    moving = (np.arange(400) % 7 != 0).astype(float)
    methods = make_methods(["automaton_topology"], classes=np.unique(y), n_signals=2,
                           n_inputs=2)
    df = run_scaling(methods, X, y, None, moving, feature_counts=(2, 5), sample_sizes=(200,),
                     verbose=False)
    assert (df["status"] == "ok").all(), df["status"].tolist()
