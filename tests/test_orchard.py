"""The orchard factory: the mask follows the simulated map, the pipeline is the hand-written one."""

import doctest

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.compose import ColumnTransformer
from sklearn.pipeline import make_pipeline

import skautomata.orchard._pipeline as pipeline_module
from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import load_orchard_signals, make_orchard_world
from skautomata.orchard import make_orchard_pipeline, orchard_transition_mask


def map_borders(world, step=0.25):
    """Unordered zone pairs that touch on a fine grid over the map."""
    xs, ys = np.meshgrid(np.arange(-30.0, 200.0, step), np.arange(-40.0, 100.0, step))
    zone = world.zone_at(np.column_stack([xs.ravel(), ys.ravel()])).reshape(xs.shape)
    pairs = set()
    for a, b in ((zone[:, 1:], zone[:, :-1]), (zone[1:], zone[:-1])):
        differ = a != b
        pairs |= {tuple(sorted(p)) for p in zip(a[differ].tolist(), b[differ].tolist())}
    return pairs


def test_moving_mask_is_the_maps_borders():
    moving = orchard_transition_mask()[1]
    allowed = {(i + 1, j + 1) for i, j in np.argwhere(moving) if i < j}
    assert allowed == map_borders(make_orchard_world(random_state=0))
    assert moving.diagonal().all()


def test_standing_still_keeps_the_zone():
    mask = orchard_transition_mask([1, 2, 3, 4], 3, still_level=1)
    np.testing.assert_array_equal(mask[1], np.eye(4, dtype=bool))
    np.testing.assert_array_equal(mask[0], mask[2])
    assert orchard_transition_mask(n_inputs=1)[0].sum() > 4     # one level: nothing is "still"


def test_every_change_in_the_tours_is_allowed():
    data = load_orchard_signals()
    mask = orchard_transition_mask()
    y, ids, moving = data.target, data.sequence_id, data.moving
    same = ids[1:] == ids[:-1]
    frm, to, v = y[:-1][same] - 1, y[1:][same] - 1, moving[1:][same]
    assert mask[v, frm, to].all()
    assert (frm != to).any()


@pytest.mark.parametrize("labels, order", [
    ([0, 1, 2, 3], [1, 2, 3, 4]),
    (["open field", "headland", "dense trees", "sparse trees"], [1, 2, 3, 4]),
    (["dense", "headland", "open", "sparse"], [3, 2, 1, 4]),
    (["Sparse trees", "Open field", "Headland", "Dense trees"], [4, 1, 2, 3]),
])
def test_labels_are_read_as_zones(labels, order):
    reference = orchard_transition_mask()
    index = np.array(order) - 1
    np.testing.assert_array_equal(orchard_transition_mask(labels),
                                  reference[:, index][:, :, index])


@pytest.mark.parametrize("labels", [["a", "b", "c", "d"], [1, 2, 3], [5, 6, 7, 8]])
def test_other_labels_allow_every_move(labels):
    mask = orchard_transition_mask(labels)
    assert mask[1].all()
    np.testing.assert_array_equal(mask[0], np.eye(len(labels), dtype=bool))


def test_no_adjacency_allows_every_move():
    assert orchard_transition_mask(adjacency=None)[1].all()


@pytest.fixture(scope="module")
def orchard():
    data = load_orchard_signals(as_frame=True)
    X = data.data.assign(moving=data.moving)
    train = data.sequence_id != 0
    return X, data.target, data.sequence_id, train


def fit(model, orchard):
    X, y, ids, train = orchard
    return model.fit(X[train], y[train],
                     stochasticautomatonclassifier__sequence_ids=ids[train])


def test_pipeline_equals_the_hand_written_one(orchard):
    X, _, _, train = orchard
    quantise = ColumnTransformer(
        [("levels", OptimisedQuantiser(), ["y_gp", "y_o", "y_ls", "y_fs", "y_vp"])],
        remainder="passthrough", verbose_feature_names_out=False).set_output(transform="pandas")
    mask = np.stack([np.eye(4, dtype=bool), np.ones((4, 4), bool)])
    by_hand = make_pipeline(quantise, StochasticAutomatonClassifier(
        input_features=["moving"], transition_mask=mask, output_weight=1.0))
    expected = fit(by_hand, orchard).predict_proba(X[~train])
    model = fit(make_orchard_pipeline(adjacency=None, output_weight=1.0), orchard)
    np.testing.assert_allclose(model.predict_proba(X[~train]), expected, rtol=0, atol=1e-12)


def test_pipeline_follows_the_map(orchard):
    model = fit(make_orchard_pipeline(output_weight=1.0), orchard)
    automaton = model[-1]
    assert automaton.classes_.tolist() == [1, 2, 3, 4]
    feasible = orchard_transition_mask()
    assert (automaton.transition_matrix_[~feasible] == 0).all()
    assert (automaton.transition_matrix_[feasible] > 0).all()
    X, y, _, train = orchard
    assert model.score(X[~train], y[~train]) > 0.85


def test_extra_columns_are_not_outputs(orchard):
    X, _, _, train = orchard
    model = fit(make_orchard_pipeline(output_weight=1.0), orchard)
    noisy = X.assign(noise=np.random.default_rng(0).normal(size=len(X)))
    np.testing.assert_array_equal(model.predict_proba(noisy[~train]),
                                  model.predict_proba(X[~train]))


def test_parameters_reach_the_automaton():
    model = make_orchard_pipeline(output_weight=1.0, output_model="independent",
                                  transition_bias=0.5)
    automaton = clone(model)[-1]
    assert (automaton.output_weight, automaton.output_model, automaton.transition_bias) == (
        1.0, "independent", 0.5)
    assert automaton.input_features == ["moving"]
    with pytest.raises(TypeError, match="transition_mask"):
        make_orchard_pipeline(transition_mask=np.ones((4, 4), bool))


def test_named_states_get_their_mask():
    model = make_orchard_pipeline(classes=["open", "headland", "dense", "sparse"])
    index = np.array([3, 2, 1, 4]) - 1                 # sorted: dense, headland, open, sparse
    np.testing.assert_array_equal(model[-1].transition_mask,
                                  orchard_transition_mask()[:, index][:, :, index])


def test_examples_run():
    result = doctest.testmod(pipeline_module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
