"""The temporal strength: from the automaton (s = 1) down to its frame model (s = 0).

At s = 0 the automaton over a classifier, with output weight 1 and no
emission floor, is the classifier's own ``predict_proba``; at s = 1 it is the
automaton of the counted transitions; in between, every row of the
transitions in use is a distribution that keeps the topology.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import ClassifierOutputModel
from skautomata.automaton._identification import mix_with_initial
from skautomata.automaton._tuning import choose
from skautomata.datasets import make_quantisation_demo
from skautomata.inference import RecursiveObserver


@pytest.fixture(scope="module")
def demo():
    return make_quantisation_demo(1500, random_state=4)


@pytest.mark.parametrize("classifier", [LogisticRegression(),
                                        HistGradientBoostingClassifier(max_iter=30)])
def test_at_strength_zero_the_automaton_is_its_classifier(demo, classifier):
    X, y = demo
    alone = classifier.fit(X[:1000], y[:1000])
    over = StochasticAutomatonClassifier(output_model=ClassifierOutputModel(classifier, floor=0.0),
                                         output_weight=1.0, temporal_strength=0.0)
    over.fit(X[:1000], y[:1000])
    np.testing.assert_allclose(over.predict_proba(X[1000:]), alone.predict_proba(X[1000:]),
                               rtol=0, atol=1e-12)
    online = RecursiveObserver(over)
    rows = np.vstack([online.update(row) for row in X[1000:1100]])
    np.testing.assert_allclose(rows, alone.predict_proba(X[1000:1100]), rtol=0, atol=1e-12)


def test_at_strength_one_the_automaton_is_its_counted_transitions(demo):
    X, y = demo
    levels = np.digitize(X, [2.0, 5.0])
    one = StochasticAutomatonClassifier(output_weight=0.5, temporal_strength=1.0)
    one.fit(levels[:1000], y[:1000])
    np.testing.assert_array_equal(one.behaviour_.transition, one.transition_matrix_)
    # the same automaton, its transitions given back as counted: the same beliefs
    half = StochasticAutomatonClassifier(output_weight=0.5, temporal_strength=0.5)
    half.fit(levels[:1000], y[:1000])
    np.testing.assert_array_equal(half.transition_matrix_, one.transition_matrix_)
    half.behaviour_.set_temporal_strength(1.0)
    np.testing.assert_allclose(half.predict_proba(levels[1000:]),
                               one.predict_proba(levels[1000:]), atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(st.integers(2, 5), st.integers(1, 3), st.floats(0, 1), st.integers(0, 2**31 - 1))
def test_mixed_transitions_are_distributions_that_keep_the_topology(n_states, n_inputs,
                                                                    strength, seed):
    rng = np.random.default_rng(seed)
    mask = rng.random((n_inputs, n_states, n_states)) < 0.6
    mask[:, np.arange(n_states), np.arange(n_states)] = True
    T = np.where(mask, rng.random(mask.shape), 0.0)
    T /= T.sum(axis=2, keepdims=True)
    P0 = rng.dirichlet(np.ones(n_states))
    P0[rng.integers(n_states)] = 0.0  # a state never seen first: rows still sum to one
    P0 /= P0.sum()
    mixed = mix_with_initial(T, P0, mask, strength)
    np.testing.assert_allclose(mixed.sum(axis=2), 1.0, atol=1e-12)
    assert np.all(mixed[~mask] == 0) and np.all(mixed >= 0)


def test_auto_keeps_the_automaton_where_time_helps(demo):
    """Sticky states: the held-out log-loss of s = 1 is far below that of s = 0."""
    X, y = demo
    levels = np.digitize(X, [2.0, 5.0])
    auto = StochasticAutomatonClassifier(output_model="independent").fit(levels, y)
    assert auto.temporal_strength_ == 1.0
    losses = dict(zip(auto.temporal_strength_grid_, auto.temporal_strength_log_loss_))
    assert losses[1.0] < losses[0.0]


def _clearly_best_strength(scores, folds, strengths):
    """The index of the strength the one rule keeps (one candidate, two weights)."""
    choice = choose((scores, folds), candidates=(1.0,), reference=1.0, tuning_name="x",
                    temporal_strength="auto", weights=(0.5, 1.0))
    return list(strengths).index(choice.strength)


def test_the_choice_gives_way_only_to_a_clearly_better_strength():
    strengths = (0.0, 0.5, 1.0)
    # (candidates=1, strengths, weights=2); s = 0 lowest on every fold by 0.1: chosen
    steady = np.array([[[0.30, 0.31], [0.35, 0.36], [0.40, 0.41]]])
    folds = np.stack([steady + d for d in (-0.01, 0.0, 0.01)])
    assert _clearly_best_strength(steady, folds, strengths) == 0
    # the same means, but the gain changes sign from fold to fold: the automaton stays
    noisy = np.stack([steady.copy() for _ in range(3)])
    noisy[0, 0, 0] -= 0.5
    noisy[1, 0, 0] += 0.4
    noisy[2, 0, 0] += 0.1
    assert _clearly_best_strength(steady, noisy, strengths) == 2
    # no finite score for the automaton: the best finite strength
    broken = steady.copy()
    broken[0, 2] = np.nan
    assert _clearly_best_strength(broken, folds, strengths) == 0


def test_a_fixed_weight_keeps_the_automaton_unless_told(demo):
    X, y = demo
    levels = np.digitize(X, [2.0, 5.0])
    fixed = StochasticAutomatonClassifier(output_weight=1.0).fit(levels, y)
    assert fixed.temporal_strength_ == 1.0
    assert not hasattr(fixed, "temporal_strength_grid_")


def test_a_sure_and_often_wrong_classifier_gets_a_floor():
    """1-nearest-neighbour posteriors are 0 or 1; with 20 % label noise and overlapping
    states they are sure and wrong on many held-out frames, which only a floor can soften:
    a floor beats the least one by more than the spread of the folds, so the rule takes it."""
    from sklearn.neighbors import KNeighborsClassifier

    rng = np.random.default_rng(1)
    y = np.repeat(rng.integers(0, 3, 60), 20)
    X = rng.normal(y, 0.6)[:, None]
    noisy = np.where(rng.random(len(y)) < 0.2, rng.integers(0, 3, len(y)), y)
    auto = StochasticAutomatonClassifier(output_model=KNeighborsClassifier(1))
    auto.fit(X, noisy, sequence_ids=np.repeat(np.arange(12), 100))
    assert auto.emission_floor_ > 1e-6
    table = auto.emission_floor_log_loss_
    assert table.min() == pytest.approx(
        table[list(auto.emission_floor_grid_).index(auto.emission_floor_)].min())


def test_the_floors_scored_together_equal_each_floor_set_alone(demo):
    X, y = demo
    model = StochasticAutomatonClassifier(output_model=LogisticRegression(),
                                          output_weight=1.0).fit(X, y)
    outputs = model.behaviour_.output_model
    V = np.zeros(200, dtype=np.int64)
    together = list(outputs.tuned_frames(X[:200], V, (1e-6, 0.05, 0.2)))
    for floor, frame in together:
        outputs.set_tuning(floor)
        alone = outputs.frame(X[:200], V)
        np.testing.assert_allclose(frame.O, alone.O, rtol=1e-14)
        np.testing.assert_allclose(frame.log_scale, alone.log_scale, rtol=1e-14)


@pytest.mark.parametrize("output_model", ["joint", LogisticRegression()])
def test_auto_on_data_too_small_to_score_warns_and_keeps_the_paper(output_model):
    X, y = np.array([[0.0], [1.0]]), np.array([0, 1])
    with pytest.warns(UserWarning, match="could not score any held-out fold"):
        model = StochasticAutomatonClassifier(output_model=output_model).fit(X, y)
    assert model.output_weight_ == 1.0 and model.temporal_strength_ == 1.0
    assert np.all(np.isfinite(model.predict_proba(X)))
