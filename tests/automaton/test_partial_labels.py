"""Partially labelled sequences: the E-step against enumeration, EM against a known automaton."""

import itertools
import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression
from sklearn.mixture import GaussianMixture

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata._core import Frame, KernelModel, step_matrix
from skautomata._core.expectation import expected_pairs
from skautomata.automaton import JointOutputModel, LabelledSteps, fit_partitioned
from skautomata.automaton import IndependentOutputModel
from skautomata.automaton._identification import count_steps
from skautomata.inference import load_model, save_model


def _brute_force(W, V, O, model, known):
    """Posteriors by enumerating every state path of one sequence (known states clamped)."""
    n, N = len(V), len(model.P0)
    gamma, pairs, total = np.zeros((n, N)), np.zeros((n, N, N)), 0.0
    M = [step_matrix(k, W, V, O, model) for k in range(n)]
    for path in itertools.product(range(N), repeat=n):
        if any(k >= 0 and k != z for k, z in zip(known, path)):
            continue
        p = model.P0[path[0]] * M[-1][path[-1]].sum()
        for k in range(n - 1):
            p *= M[k][path[k], path[k + 1]]
        total += p
        for k, z in enumerate(path):
            gamma[k, z] += p
        for k in range(n - 1):
            pairs[k, path[k], path[k + 1]] += p
    with np.errstate(divide="ignore", invalid="ignore"):
        return gamma / total, pairs / total, np.log(total)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 3), st.integers(1, 6), st.integers(0, 2**31 - 1))
def test_e_step_equals_enumeration_of_every_path(n_states, length, seed):
    rng = np.random.default_rng(seed)
    n_inputs, n_codes = 2, 3
    mask = rng.random((n_inputs, n_states, n_states)) < 0.7
    mask[:, np.arange(n_states), np.arange(n_states)] = True  # every state keeps a successor
    T = np.where(mask, rng.random(mask.shape) + 0.05, 0.0)
    T /= T.sum(axis=2, keepdims=True)
    O = rng.random((1, n_codes, n_states)) + 0.05
    O[0, 0, 0] = 0.0  # code 0 is impossible in state 0
    model = KernelModel.dense(T, rng.dirichlet(np.ones(n_states)))
    W = rng.integers(0, n_codes, (length, 1))
    V = rng.integers(0, n_inputs, length)
    known = np.where(rng.random(length) < 0.4, rng.integers(0, n_states, length), -1)
    truth = _brute_force(W, V, O, model, known)
    if not np.isfinite(truth[2]):  # the labels contradict the model: nothing to compare
        return
    frame = Frame(W=W, O=O)
    gamma, pairs, log_likelihood, _ = expected_pairs(frame, V, np.array([0, length]), model,
                                                     known, np.arange(length), length)
    np.testing.assert_allclose(gamma, truth[0], atol=1e-10)
    np.testing.assert_allclose(pairs[:length - 1], truth[1][:length - 1], atol=1e-10)
    np.testing.assert_allclose(pairs[length - 1:], 0.0)
    np.testing.assert_allclose(log_likelihood, truth[2], rtol=1e-10)


def test_e_step_of_the_joint_model_equals_enumeration(rng):
    """The joint model's step matrices (the output depends on z and z') through the same E-step."""
    X = rng.integers(0, 2, (300, 3))
    y = np.repeat(rng.integers(0, 3, 30), 10)
    X[:, 0] = np.where(rng.random(300) < 0.7, y % 2, X[:, 0])
    clf = StochasticAutomatonClassifier(output_model="joint", input_features=[2],
                                        output_weight=1.0).fit(X, y)
    Xs = X[:5].copy()
    Xs[2, :2] = [7, 7]  # a tuple never seen: the factorised back-off
    frame = clf.behaviour_.output_model.frame(Xs[:, :2], Xs[:, 2])
    model = clf.behaviour_.kernel
    known = np.array([-1, 1, -1, -1, 2])
    truth = _brute_force(frame.W, Xs[:, 2], frame.O, model, known)
    gamma, pairs, log_likelihood, _ = expected_pairs(frame, Xs[:, 2], np.array([0, 5]), model,
                                                     known, np.arange(5), 5)
    np.testing.assert_allclose(gamma, truth[0], atol=1e-10)
    np.testing.assert_allclose(pairs[:4], truth[1][:4], atol=1e-10)
    scale = 0.0 if frame.log_scale is None else frame.log_scale.sum()
    np.testing.assert_allclose(log_likelihood, truth[2] + scale, rtol=1e-10)


@pytest.mark.parametrize("spec", [JointOutputModel(smoothing=1.0),
                                  JointOutputModel(smoothing=np.inf)])
def test_expected_counts_of_certain_posteriors_are_the_labelled_counts(rng, spec):
    """With one-hot posteriors the E-step's counts are the labelled counts."""
    n, N, M = 400, 3, 2
    Z = np.repeat(rng.integers(0, N, 40), 10)
    V = rng.integers(0, M, n)
    outputs = rng.integers(0, 3, (n, 2))
    steps = LabelledSteps(Z=Z, V=V, starts=np.array([0, n]), weight=np.ones(N),
                          mask=np.ones((M, N, N), dtype=bool))
    counter = spec.expected_counter(outputs, V, steps.mask)
    pairs = np.zeros((len(counter.group_input), N, N))
    np.add.at(pairs, (counter.group[:-1], Z[:-1], Z[1:]), 1.0)
    expected = counter.count(np.eye(N)[Z], pairs)
    hard = count_steps(spec, outputs, steps).output
    a = JointOutputModel(smoothing=spec.smoothing).fit_counts(expected, np.ones(N))
    b = JointOutputModel(smoothing=spec.smoothing).fit_counts(hard, np.ones(N))
    T = np.full((M, N, N), 1.0 / N)
    np.testing.assert_allclose(a.kernel_model(T, np.ones(N) / N).blocks,
                               b.kernel_model(T, np.ones(N) / N).blocks, atol=1e-12)
    np.testing.assert_allclose(a.state_probabilities, b.state_probabilities, atol=1e-12)


def _known_automaton(rng, n_sequences, length):
    T = np.array([[[0.9, 0.08, 0.02], [0.05, 0.9, 0.05], [0.1, 0.1, 0.8]]])
    E = np.array([[0.7, 0.2, 0.1], [0.1, 0.7, 0.2], [0.2, 0.1, 0.7]])
    Z = np.empty(n_sequences * length, dtype=np.int64)
    for s in range(n_sequences):
        z = rng.integers(0, 3)
        for k in range(length):
            Z[s * length + k] = z
            z = rng.choice(3, p=T[0, z])
    u = rng.random(len(Z))[:, None]
    W = (u > np.cumsum(E[Z], axis=1)).sum(axis=1)[:, None]
    return W, Z, np.repeat(np.arange(n_sequences), length), T, E


def _em(**params):
    return StochasticAutomatonClassifier(
        output_model=IndependentOutputModel(pseudocount=0.0), output_weight=1.0,
        temporal_strength=1.0, unlabelled=-1, unlabelled_weight=1.0, transition_bias=1e-3,
        initial_state=np.full(3, 1 / 3), max_iter=2000, tol=1e-7, **params)


def test_em_recovers_a_known_automaton_better_with_more_data(rng):
    errors = []
    for n_sequences in (8, 80):
        W, Z, ids, T, E = _known_automaton(rng, n_sequences, 250)
        y = np.where(rng.random(len(Z)) < 0.1, Z, -1)
        model = _em().fit(W, y, ids)
        assert model.converged_
        assert -1 not in model.classes_.tolist()
        emission = np.array(model.emission_probabilities_)[0, :3]
        errors.append(max(np.abs(model.transition_matrix_ - T).max(),
                          np.abs(emission - E.T).max()))
        # exact counting (once every feasible cell has an expected count, the bias of unseen
        # transitions is gone): EM never lowers log P(outputs, labelled states)
        assert np.all(np.isfinite(model.em_log_likelihood_))
        assert np.all(np.diff(model.em_log_likelihood_[1:]) >= -1e-9 * len(Z))
    assert errors[1] < 0.05
    assert errors[1] < errors[0]


def test_unlabelled_weight_zero_is_the_automaton_of_the_labelled_steps(rng):
    W, Z, ids, _, _ = _known_automaton(rng, 6, 200)
    y = np.where(rng.random(len(Z)) < 0.5, Z, -1)
    partial = _em().set_params(unlabelled_weight=0.0).fit(W, y, ids)
    # the same labelled steps, cut where an unlabelled step interrupts them
    keep = y >= 0
    run = np.cumsum(np.r_[True, (np.diff(ids) != 0) | ~keep[:-1]])
    labelled = _em().set_params(unlabelled_weight=0.0).fit(W[keep], y[keep], run[keep])
    np.testing.assert_array_equal(partial.transition_matrix_, labelled.transition_matrix_)
    np.testing.assert_array_equal(partial.predict_proba(W, ids), labelled.predict_proba(W, ids))
    assert partial.n_iter_ == 1 and partial.em_log_likelihood_.size == 0


def test_fully_labelled_fit_ignores_the_em_parameters(rng):
    W, Z, ids, _, _ = _known_automaton(rng, 5, 100)
    plain = StochasticAutomatonClassifier(output_weight=1.0).fit(W, Z, ids)
    other = StochasticAutomatonClassifier(output_weight=1.0, unlabelled_weight=0.3,
                                          max_iter=1, tol=0.5).fit(W, Z, ids)
    np.testing.assert_array_equal(plain.predict_proba(W, ids), other.predict_proba(W, ids))
    assert plain.n_iter_ == 1 and plain.unlabelled_weight_ == 0.0
    assert not hasattr(plain, "em_log_likelihood_")


def test_unlabelled_sequences_improve_the_fit_and_auto_says_so(rng):
    W, Z, ids, _, _ = _known_automaton(rng, 40, 250)
    # the first 150 steps of three sequences labelled (as many as cv: whole sequences are
    # held out), the rest unlabelled
    labelled = (ids < 3) & (np.arange(len(Z)) - 250 * ids < 150)
    y = np.where(labelled, Z, -1)
    test_W, test_Z, test_ids, _, _ = _known_automaton(rng, 10, 250)
    labelled_only = StochasticAutomatonClassifier(output_model="independent").fit(
        W[labelled], Z[labelled], ids[labelled])
    partial = StochasticAutomatonClassifier(output_model="independent", unlabelled=-1).fit(
        W, y, ids)
    assert partial.unlabelled_weight_ > 0
    assert partial.unlabelled_weight_grid_.tolist() == [0.0, 0.25, 1.0]
    assert np.all(np.isfinite(partial.unlabelled_weight_log_loss_))
    # the unlabelled tours bring the model closer to the one that made the data
    assert partial.score(test_W, test_Z, test_ids) >= labelled_only.score(test_W, test_Z,
                                                                          test_ids) - 0.005


def test_every_step_unlabelled_is_an_error():
    with pytest.raises(ValueError, match="every step of y is unlabelled"):
        StochasticAutomatonClassifier(unlabelled=-1).fit(np.zeros((5, 1), dtype=int),
                                                         np.full(5, -1))
    with pytest.raises(ValueError, match="every row of y is unlabelled"):
        OptimisedQuantiser(unlabelled=-1).fit(np.zeros((5, 1)), np.full(5, -1))


def test_without_a_marker_minus_one_is_a_class(rng):
    X = rng.integers(0, 2, (40, 1))
    y = np.repeat([-1, 1], 20)
    assert StochasticAutomatonClassifier().fit(X, y).classes_.tolist() == [-1, 1]
    assert OptimisedQuantiser().fit(rng.normal(size=(40, 1)), y).classes_.tolist() == [-1, 1]


def test_string_labels_take_a_string_marker(rng):
    W, Z, ids, _, _ = _known_automaton(rng, 6, 100)
    names = np.array(["row", "gap", "field"])[Z]
    names[ids >= 2] = "?"
    model = _em().set_params(unlabelled="?").fit(W, names, ids)
    assert sorted(model.classes_.tolist()) == ["field", "gap", "row"]
    assert model.n_iter_ > 1


def test_partial_fit_and_fit_partitioned_refuse_unlabelled_steps():
    model = StochasticAutomatonClassifier(unlabelled=-1)
    with pytest.raises(ValueError, match="partial_fit and fit_partitioned take labelled"):
        model.partial_fit(np.zeros((3, 1), int), [0, -1, 1], classes=[0, 1])
    with pytest.raises(ValueError, match="unlabelled=-1 is among classes"):
        model.partial_fit(np.zeros((3, 1), int), [0, 1, 1], classes=[-1, 0, 1])
    frame = pd.DataFrame({"w": [0, 1, 1, 0], "y": [0, -1, 1, 1]})
    with pytest.raises(ValueError, match="partial_fit and fit_partitioned take labelled"):
        fit_partitioned(model, [frame], target="y", classes=[0, 1])


def test_max_iter_reached_warns(rng):
    W, Z, ids, _, _ = _known_automaton(rng, 4, 100)
    y = np.where(ids == 0, Z, -1)
    with pytest.warns(ConvergenceWarning, match="max_iter=1"):
        model = _em().set_params(max_iter=1).fit(W, y, ids)
    assert not model.converged_


@pytest.mark.parametrize("estimator", [LogisticRegression(), GaussianMixture(1)])
def test_estimator_output_models_learn_from_unlabelled_rows(rng, estimator):
    """LogisticRegression takes the posteriors as sample weights, GaussianMixture self-trains;
    both raise the log-likelihood of the data over the labelled-only model."""
    z = np.repeat(np.tile([0, 1, 2], 10), 40)
    X = rng.normal(1.5 * z, 1.0)[:, None]
    ids = np.repeat(np.arange(10), 120)
    y = np.where(ids < 2, z, -1)
    model = StochasticAutomatonClassifier(output_model=estimator, output_weight=1.0,
                                          temporal_strength=1.0, unlabelled=-1,
                                          unlabelled_weight=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(X, y, ids)
    assert model.em_log_likelihood_[-1] > model.em_log_likelihood_[0]
    assert model.score(X, z, ids) > 0.85


def test_quantiser_places_levels_on_labelled_rows_only(rng):
    X = rng.normal(size=(600, 2))
    y = (X[:, 0] > 0).astype(int)
    y_partial = np.where(rng.random(600) < 0.3, y, -1)
    keep = y_partial >= 0
    a = OptimisedQuantiser(unlabelled=-1).fit(X, y_partial)
    b = OptimisedQuantiser().fit(X[keep], y[keep])
    assert a.classes_.tolist() == [0, 1]
    for ea, eb in zip(a.bin_edges_, b.bin_edges_):
        np.testing.assert_array_equal(ea, eb)


@pytest.mark.parametrize("output_model", ["joint", "independent"])
def test_em_model_round_trips_through_the_model_file(rng, tmp_path, output_model):
    W, Z, ids, _, _ = _known_automaton(rng, 6, 100)
    X = np.column_stack([W, rng.integers(0, 3, len(W))])
    y = np.where(ids < 2, Z, -1)
    model = StochasticAutomatonClassifier(output_model=output_model, output_weight=1.0,
                                          unlabelled=-1, unlabelled_weight=1.0).fit(X, y, ids)
    observer = load_model(save_model(model, tmp_path / "em.npz"))
    online = np.array([observer.update(row) for row in X[:200]])
    np.testing.assert_allclose(online, model.predict_proba(X[:200]), atol=1e-12)


@pytest.mark.parametrize("output_model", ["joint", "independent"])
def test_em_keeps_the_topology_inputs_and_class_weights(rng, output_model):
    """A forbidden transition stays impossible, standing still keeps the state, and the
    weight 0 model equals the labelled-only one under the same class weights."""
    W, Z, ids, _, _ = _known_automaton(rng, 12, 200)
    moving = (rng.random(len(Z)) < 0.8).astype(int)
    Z = Z.copy()
    for k in range(1, len(Z)):  # standing still (input 0) keeps the state
        if ids[k] == ids[k - 1] and moving[k - 1] == 0:
            Z[k] = Z[k - 1]
    mask = np.ones((2, 3, 3), dtype=bool)
    mask[0] = np.eye(3, dtype=bool)
    mask[1, 0, 2] = mask[1, 2, 0] = False
    Z[1:][(ids[1:] == ids[:-1]) & (Z[:-1] == 0) & (Z[1:] == 2)] = 0  # never 0 -> 2 or 2 -> 0
    for k in range(1, len(Z)):
        if ids[k] == ids[k - 1] and Z[k - 1] != Z[k] and not mask[moving[k - 1], Z[k - 1], Z[k]]:
            Z[k] = Z[k - 1]
    X = np.column_stack([W, moving])
    y = np.where(ids < 3, Z, -1)
    params = dict(output_model=output_model, input_features=[1], transition_mask=mask,
                  class_weight="balanced", unlabelled=-1, output_weight=1.0)
    model = StochasticAutomatonClassifier(unlabelled_weight=1.0, **params).fit(X, y, ids)
    assert np.all(model.transition_matrix_[~mask] == 0)
    assert np.all(np.isfinite(model.em_log_likelihood_))
    proba = model.predict_proba(X, ids)
    assert np.all(np.isfinite(proba))
    zero = StochasticAutomatonClassifier(unlabelled_weight=0.0, **params).fit(X, y, ids)
    labelled = StochasticAutomatonClassifier(**{**params, "unlabelled": None}).fit(
        X[ids < 3], Z[ids < 3], ids[ids < 3])
    np.testing.assert_allclose(zero.predict_proba(X, ids), labelled.predict_proba(X, ids),
                               atol=1e-12)


def test_labels_across_a_forbidden_transition_leave_em_finite(rng):
    """A labelled pair the mask forbids is impossible in the E-step; the observer's recovery
    skips it, and EM still converges on the likelihood of the other steps."""
    W, Z, ids, _, _ = _known_automaton(rng, 6, 200)
    mask = np.ones((3, 3), dtype=bool)
    mask[0, 2] = False
    Z = Z.copy()
    Z[50:52] = [0, 2]  # one labelled 0 -> 2 against the mask
    y = np.where(ids == 0, Z, -1)
    with pytest.warns(UserWarning, match="forbids transitions seen"):
        model = StochasticAutomatonClassifier(output_model="independent", output_weight=1.0,
                                              unlabelled=-1, unlabelled_weight=1.0,
                                              transition_mask=mask).fit(W, y, ids)
    assert np.all(np.isfinite(model.em_log_likelihood_)) and model.converged_
    assert model.transition_matrix_[0, 0, 2] == 0


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from(["joint", "independent"]),
       st.floats(0.05, 0.95))
def test_any_pattern_of_unlabelled_steps_gives_a_finite_model(seed, output_model, share):
    """Random lengths, random unlabelled stretches and sequences: a model with finite
    beliefs, the mark never a class, or a clear error when nothing is labelled."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 120))
    X = rng.integers(0, 3, (n, 2))
    ids = np.sort(rng.integers(0, 4, n))
    y = rng.integers(0, 3, n)
    y[rng.random(n) < share] = -1
    model = StochasticAutomatonClassifier(output_model=output_model, unlabelled=-1, cv=2,
                                          max_iter=5)
    if np.all(y == -1):
        with pytest.raises(ValueError, match="unlabelled"):
            model.fit(X, y, ids)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.fit(X, y, ids)
        proba = model.predict_proba(X, ids)
    assert -1 not in model.classes_.tolist()
    assert np.all(np.isfinite(proba)) and np.allclose(proba.sum(axis=1), 1.0)
    if np.any(y == -1):
        assert np.all(np.isfinite(model.em_log_likelihood_))


def test_a_labelled_refit_drops_what_em_published(rng):
    W, Z, ids, _, _ = _known_automaton(rng, 4, 100)
    model = _em().fit(W, np.where(ids == 0, Z, -1), ids)
    assert hasattr(model, "em_log_likelihood_")
    model.fit(W, Z, ids)
    assert not hasattr(model, "em_log_likelihood_") and not hasattr(model, "converged_")
    assert model.n_iter_ == 1 and model.unlabelled_weight_ == 0.0
