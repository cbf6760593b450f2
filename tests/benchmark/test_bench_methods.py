"""The method registry: orchard topology, the motion input, user estimators."""

import numpy as np
import pytest
import sklearn

from skautomata.benchmark import make_methods, orchard_transition_mask, run_benchmark

# The map's adjacency, written out by hand: 1 open field, 2 headland, 3 dense, 4 sparse;
# the headland lies between the road and both orchard blocks.
FIG2_MOVING = np.array([[1, 1, 0, 0],
                        [1, 1, 1, 1],
                        [0, 1, 1, 0],
                        [0, 1, 0, 1]], dtype=bool)


@pytest.mark.parametrize("classes", [[1, 2, 3, 4], [0, 1, 2, 3],
                                     ["open field", "headland", "dense trees", "sparse trees"]])
def test_orchard_mask_is_fig2(classes):
    mask = orchard_transition_mask(classes, 2, still_level=0)
    assert mask.shape == (2, 4, 4)
    np.testing.assert_array_equal(mask[0], np.eye(4, dtype=bool))
    np.testing.assert_array_equal(mask[1], FIG2_MOVING)


def test_orchard_mask_follows_class_order():
    names = ["dense", "headland", "open", "sparse"]  # sorted alphabetically
    mask = orchard_transition_mask(names, 2)[1]
    perm = [2, 1, 0, 3]  # zone index (0-based) of each class
    np.testing.assert_array_equal(mask, FIG2_MOVING[np.ix_(perm, perm)])


def test_unknown_labels_allow_every_move():
    mask = orchard_transition_mask(["a", "b", "c"], 3, still_level=1)
    assert mask[0].all() and mask[2].all()
    np.testing.assert_array_equal(mask[1], np.eye(3, dtype=bool))


@pytest.fixture(scope="module")
def orchard():
    datasets = pytest.importorskip("skautomata.datasets")
    if not hasattr(datasets, "load_orchard_signals"):
        pytest.skip("built-in orchard table not available")
    b = datasets.load_orchard_signals()
    keep = np.isin(b.sequence_id, [0, 1])
    return b.data[keep], b.target[keep], b.sequence_id[keep], b.moving[keep]


@pytest.mark.filterwarnings("ignore:transition_mask forbids transitions")
def test_topology_pipeline_forbids_infeasible_moves(orchard):
    pytest.importorskip("skautomata.automaton")
    X, y, seq, moving = orchard
    classes = np.unique(y)
    (method,) = make_methods(["automaton_topology"], classes=classes, n_signals=X.shape[1],
                             n_inputs=2, has_nan=True)
    assert method.sequence and method.uses_input
    Xm = np.column_stack([X, moving.astype(float)])
    with sklearn.config_context(enable_metadata_routing=True):
        est = sklearn.base.clone(method.estimator)
        est.fit(Xm, y, sequence_ids=seq)
        proba = est.predict_proba(Xm, sequence_ids=seq)
    # the input column reaches the automaton unquantised
    levels = est[:-1].transform(Xm)
    np.testing.assert_array_equal(levels[:, -1], moving)
    T = est[-1].transition_matrix_
    assert np.all(T[0][~np.eye(4, dtype=bool)] == 0)  # standing still: no zone change
    assert np.all(T[1][~FIG2_MOVING] == 0)  # moving: only Fig. 2 neighbours
    assert np.all(T[1][FIG2_MOVING] > 0)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)


def test_automatons_run_in_the_harness(orchard):
    pytest.importorskip("skautomata.automaton")
    X, y, seq, moving = orchard
    step = 4
    res = run_benchmark(X[::step], y[::step], seq[::step], input_values=moving[::step],
                        methods=["automaton", "automaton_topology"], n_repeats=1,
                        protocol="paper", quick=True, verbose=False)
    assert (res.folds["error"] == "").all(), res.folds["error"].tolist()
    assert (res.folds["accuracy"] > 0.6).all()
    assert res.folds["log_loss"].notna().all()
