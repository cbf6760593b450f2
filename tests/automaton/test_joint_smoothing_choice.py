"""smoothing="auto": the joint back-off strength chosen with the output weight.

The data come from a known model: a sticky two-state chain, one column that
reads the state with noise, and two binary columns whose exclusive-or is the
state (sign +1) or its complement (sign -1), depending on the sequence. Each
of the two columns alone says nothing about the state, so the independent
model ignores them; the joint model's tuple counts see the interaction. When
the sign is the same in every sequence the interaction is real and the counts
should rule; when it changes between sequences (a shift between recordings)
the counts are misleading, and joint-auto must not do worse than
``"independent"``, while the Witten-Bell default of the previous release
(``smoothing=1``) trusted them.
"""

import numpy as np
import pytest
from sklearn.metrics import log_loss

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import JointOutputModel
from skautomata.automaton import OUTPUT_WEIGHT_GRID
from skautomata.automaton._tuning import JOINT_SMOOTHING_GRID, choose


def _interaction_model(rng, signs, length=400, dwell=0.97, noise=0.3):
    """Sequences of the known model, one per sign; returns X, y, sequence ids."""
    Xs, ys, ids = [], [], []
    for s, sign in enumerate(signs):
        z = np.empty(length, dtype=np.int64)
        z[0] = rng.integers(2)
        for k in range(1, length):
            z[k] = z[k - 1] if rng.random() < dwell else 1 - z[k - 1]
        reading = np.where(rng.random(length) < noise, rng.integers(0, 4, length),
                           2 * z + rng.integers(0, 2, length))
        a = rng.integers(0, 2, length)
        b = a ^ (z if sign > 0 else 1 - z)
        Xs.append(np.column_stack([reading, a, b]))
        ys.append(z)
        ids.append(np.full(length, s))
    return np.vstack(Xs), np.concatenate(ys), np.concatenate(ids)


def _scores(clf, X, y, ids):
    proba = clf.predict_proba(X, sequence_ids=ids)
    return (clf.classes_[proba.argmax(1)] == y).mean(), log_loss(y, proba, labels=clf.classes_)


@pytest.mark.parametrize("seed", [0, 1])
def test_joint_auto_is_no_worse_than_independent_when_tuple_counts_mislead(seed):
    rng = np.random.default_rng(seed)
    # the interaction holds one way in four training sequences, the other way in two,
    # and the other way in every test sequence
    X, y, ids = _interaction_model(rng, [1, 1, 1, 1, -1, -1])
    X_test, y_test, ids_test = _interaction_model(rng, [-1, -1, -1])
    results = {}
    for name, params in [("independent", dict(output_model="independent")),
                         ("joint, a = 1", dict(output_model=JointOutputModel(smoothing=1.0))),
                         ("joint default", {})]:
        clf = StochasticAutomatonClassifier(**params).fit(X, y, sequence_ids=ids)
        results[name] = _scores(clf, X_test, y_test, ids_test)
        if name == "joint default":
            default = clf
    # the ground truth: the reading column alone gives about 0.9 over time
    assert results["independent"][0] > 0.88
    # the fixed Witten-Bell back-off trusts the counts and goes wrong confidently ...
    assert results["joint, a = 1"][0] < results["independent"][0] - 0.05
    assert results["joint, a = 1"][1] > results["independent"][1] + 0.1
    # ... the held-out sequences (those of sign -1) show it, and the default backs off
    assert results["joint default"][0] >= results["independent"][0] - 0.01
    assert results["joint default"][1] <= results["independent"][1] + 0.01
    assert default.joint_smoothing_ > 1.0


def test_joint_auto_keeps_the_counts_when_the_interaction_is_real():
    rng = np.random.default_rng(2)
    X, y, ids = _interaction_model(rng, [1] * 6)
    X_test, y_test, ids_test = _interaction_model(rng, [1] * 3)
    joint = StochasticAutomatonClassifier().fit(X, y, sequence_ids=ids)
    indep = StochasticAutomatonClassifier(output_model="independent").fit(X, y,
                                                                         sequence_ids=ids)
    assert np.isfinite(joint.joint_smoothing_)  # not the factorised model
    acc_joint, loss_joint = _scores(joint, X_test, y_test, ids_test)
    acc_indep, loss_indep = _scores(indep, X_test, y_test, ids_test)
    assert acc_joint > 0.99 and acc_joint > acc_indep + 0.03  # the exclusive-or is the state
    assert loss_joint < 0.5 * loss_indep


def test_the_choice_is_the_least_held_out_log_loss_and_inf_is_the_independent_model():
    rng = np.random.default_rng(3)
    X, y, ids = _interaction_model(rng, [1, -1, 1, 1, -1, 1], length=250)
    joint = StochasticAutomatonClassifier().fit(X, y, sequence_ids=ids)
    table = joint.joint_smoothing_log_loss_
    assert table.shape == (len(JOINT_SMOOTHING_GRID), len(OUTPUT_WEIGHT_GRID))
    np.testing.assert_array_equal(joint.joint_smoothing_grid_, JOINT_SMOOTHING_GRID)
    r = list(JOINT_SMOOTHING_GRID).index(joint.joint_smoothing_)
    i = list(OUTPUT_WEIGHT_GRID).index(joint.output_weight_)
    assert table[r, i] == pytest.approx(np.nanmin(table), abs=1e-9)
    np.testing.assert_array_equal(joint.output_weight_log_loss_, table[r])
    # a = inf drops every joint count: the curve of the independent model, fold by fold
    indep = StochasticAutomatonClassifier(output_model="independent").fit(X, y,
                                                                         sequence_ids=ids)
    np.testing.assert_allclose(table[-1], indep.output_weight_log_loss_, rtol=1e-10)
    assert not hasattr(indep, "joint_smoothing_")


def test_set_smoothing_equals_a_refit_and_auto_with_a_fixed_weight_is_witten_bell():
    rng = np.random.default_rng(4)
    X, y, ids = _interaction_model(rng, [1, -1, 1], length=300)
    base = StochasticAutomatonClassifier(output_model=JointOutputModel(smoothing=1.0),
                                         output_weight=0.7)
    base.fit(X, y, sequence_ids=ids)
    auto = StochasticAutomatonClassifier(output_weight=0.7).fit(X, y, sequence_ids=ids)
    assert auto.joint_smoothing_ == 1.0 and not hasattr(auto, "joint_smoothing_log_loss_")
    np.testing.assert_array_equal(auto.predict_proba(X, ids), base.predict_proba(X, ids))
    for a in (0.0, 10.0, np.inf):
        refit = StochasticAutomatonClassifier(output_model=JointOutputModel(smoothing=a),
                                              output_weight=0.7)
        refit.fit(X, y, sequence_ids=ids)
        base.behaviour_.output_model.set_smoothing(a)
        base.behaviour_.set_output_weight(0.7)
        np.testing.assert_allclose(base.predict_proba(X, ids), refit.predict_proba(X, ids),
                                   rtol=0, atol=1e-12)
    # inf: the factorised model, i.e. the independent automaton
    indep = StochasticAutomatonClassifier(output_model="independent", output_weight=0.7)
    indep.fit(X, y, sequence_ids=ids)
    np.testing.assert_allclose(base.predict_proba(X, ids), indep.predict_proba(X, ids),
                               rtol=0, atol=1e-12)


def _smoothing_and_weight(scores, strengths, grid, folds=None):
    """The (a, g) the one rule chooses from a (strength, weight) table of held-out losses."""
    folds = np.asarray(scores)[None] if folds is None else folds
    choice = choose((np.asarray(scores), folds), candidates=strengths, reference=strengths[0],
                    tuning_name="joint_smoothing", temporal_strength=1.0, weights=grid)
    return choice.candidate, choice.weight


def test_the_choice_breaks_ties_towards_one_then_the_first_strength():
    grid, strengths = (0.5, 1.0), (1.0, 10.0)
    assert _smoothing_and_weight(np.array([[0.3, 0.3], [0.3, 0.3]]), strengths,
                                 grid) == (1.0, 1.0)
    assert _smoothing_and_weight(np.array([[0.4, 0.35], [0.3, 0.35]]), strengths,
                                 grid) == (10.0, 0.5)
    assert _smoothing_and_weight(np.full((2, 2), np.nan), strengths, grid) == (1.0, 1.0)


def test_a_gain_within_the_noise_of_the_folds_keeps_the_joint_counts():
    strengths, grid = (1.0, np.inf), (0.5, 1.0)
    scores = np.array([[0.30, 0.32], [0.29, 0.31]])  # inf better on average by 0.01 ...
    noisy = np.array([[[0.30, 0.3], [0.20, 0.3]], [[0.30, 0.3], [0.38, 0.3]]])  # ... one fold
    steady = np.array([[[0.30, 0.3], [0.29, 0.3]], [[0.30, 0.3], [0.289, 0.3]]])
    assert _smoothing_and_weight(scores, strengths, grid, noisy) == (1.0, 0.5)
    assert _smoothing_and_weight(scores, strengths, grid, steady) == (np.inf, 0.5)
    assert _smoothing_and_weight(scores, strengths, grid) == (np.inf, 0.5)
