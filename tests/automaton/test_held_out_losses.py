"""The compiled held-out scoring: every candidate's log-loss is its own observer's, steps
that are impossible included; the joint model's factored blocks are its step blocks."""

import numpy as np
import pytest

from skautomata._core import KernelModel, forward_filter, truth_log_loss
from skautomata._core import scoring
from skautomata._core.scoring import FactoredBlocks, held_out_losses
from skautomata.automaton._identification import identify
from skautomata.automaton._steps import LabelledSteps
from skautomata.automaton.output_models import JointOutputModel


def _random_model(rng, n_inputs, n_states):
    T = rng.random((n_inputs, n_states, n_states)) * (rng.random((n_inputs, n_states,
                                                                   n_states)) < 0.7)
    T[:, np.arange(n_states), np.arange(n_states)] += 0.1
    return T / T.sum(axis=2, keepdims=True)


@pytest.mark.parametrize("n_states", [2, 5, 12])
def test_each_candidate_is_its_own_filter_with_restarts_and_ignored_steps(n_states):
    rng = np.random.default_rng(n_states)
    n, n_inputs, n_rows = 400, 2, 6
    O = rng.random((2, n_rows, n_states))
    O[0, 0] = 0.0                         # an output impossible in every state: ignored
    O[1, 1, : n_states // 2 + 1] = 0.0    # impossible in some states: restarts often
    W = rng.integers(0, n_rows, (n, 2))
    V = rng.integers(0, n_inputs, n)
    starts = np.array([0, 7, 150, 151, 400])
    truth = rng.integers(0, n_states, n)
    P0 = rng.random(n_states)
    P0 /= P0.sum()
    transitions = [_random_model(rng, n_inputs, n_states) for _ in range(2)]
    # a step that pins state 0, then under input 0 (which keeps the state) an output
    # impossible in state 0 only: the filter restarts from P0
    O[0, 2], O[0, 3], O[1, 2] = 0.0, 1.0, 1.0
    O[0, 2, 0], O[0, 3, 0] = 1.0, 0.0
    for T in transitions:
        T[0] = np.eye(n_states)
    for k in (20, 90, 300):
        W[k], W[k + 1], V[k] = (2, 2), (3, 2), 0
    weights = (0.05, 0.5, 1.0)
    O_stack = np.stack([O ** g for g in weights])
    # candidates: (transitions t, weight i), t major
    which_O = np.tile(np.arange(len(weights)), len(transitions))
    which_T = np.repeat(np.arange(len(transitions)), len(weights))
    Td = np.stack([transitions[t] for t in which_T])
    losses = held_out_losses(W, V, starts, truth, O_stack, np.stack(transitions), Td, P0)
    expected = []
    for t, i in zip(which_T, which_O):
        filtered, _, _, mode, _ = forward_filter(W, V, starts, O_stack[i],
                                                 KernelModel.dense(transitions[t], P0))
        expected.append(truth_log_loss(filtered, truth))
    assert set(np.unique(mode)) == {0, 1, 2}  # normal, restarted and ignored steps all met
    np.testing.assert_allclose(losses, expected, rtol=1e-12)


def _joint(rng, n_states=4, n_inputs=3, n_rows=800):
    y = np.repeat(rng.integers(0, n_states, n_rows // 25 + 1), 25)[:n_rows]
    X = np.where(rng.random((n_rows, 3)) < 0.5, y[:, None] % 3,
                 rng.integers(0, 3, (n_rows, 3))).astype(np.int64)
    V = rng.integers(0, n_inputs, n_rows).astype(np.int64)
    steps = LabelledSteps(Z=y.astype(np.int64), V=V,
                          starts=np.array([0, 300, 550, n_rows], dtype=np.int64),
                          weight=np.ones(n_states),
                          mask=np.ones((n_inputs, n_states, n_states), dtype=bool))
    return identify(JointOutputModel(), X, steps, transition_bias=1.0,
                    initial_state="frequency"), X, V, y


@pytest.mark.parametrize("smoothing", [1.0, 0.3, np.inf])
@pytest.mark.parametrize("written", [True, False])
def test_factored_joint_blocks_are_the_kernel_models_blocks(smoothing, written, monkeypatch):
    # the blocks written once per candidate, or used as factors at every step
    monkeypatch.setattr(scoring, "_MATERIALISE_CELLS", 10**9 if written else 0)
    rng = np.random.default_rng(11)
    model, X, V, y = _joint(rng)
    om = model.output_model
    om.set_smoothing(smoothing)
    # held-out rows: new tuples and pairs too; only some pairs are used
    test_X = np.where(rng.random((150, 3)) < 0.2, rng.integers(0, 4, (150, 3)), X[:150])
    test_V = V[:150]
    frame = om.frame(test_X, test_V, 1.0)
    transitions = [model.transition, 0.5 * model.transition + 0.5 / 4,
                   0.2 * model.transition + 0.8 / 4]
    weights = np.array([0.02, 0.5, 1.0, 1.4, 0.7])
    Td, pair_v, E, ptr, ez, ezn, T_entry, difference, W = om._weighted_kernels(
        transitions, weights, frame.W)
    n_used = len(pair_v)
    assert n_used < len(om.pairs)  # the frame does not use every pair
    assert (ptr[-1] == 0) == (smoothing == np.inf)
    for t, T in enumerate(transitions):
        for i, g in enumerate(weights):
            c = t * len(weights) + i
            kernel = om.kernel_model(T, model.initial, g)
            np.testing.assert_array_equal(Td[c], kernel.Td)
            # every step's block, rebuilt from the factors, is the one the kernel model uses
            rebuilt = np.empty((n_used + len(T), 4, 4))
            rebuilt[:n_used] = E[i][:, :, None] * Td[c][pair_v]
            for p in range(n_used):
                for e in range(ptr[p], ptr[p + 1]):
                    rebuilt[p, ez[e], ezn[e]] += T_entry[t, e] * difference[i, e]
            rebuilt[n_used:] = Td[c]
            np.testing.assert_allclose(rebuilt[W[:, -1]], kernel.blocks[frame.W[:, -1]],
                                       rtol=1e-13, atol=1e-300)
    # and the compiled losses are the observer's at each candidate
    starts = np.array([0, 60, 150])
    O = np.stack([frame.O ** g for g in weights])
    losses = held_out_losses(W, test_V, starts, y[:150], O, np.stack(transitions), Td,
                             model.initial, FactoredBlocks(pair_v, E, ptr, ez, ezn, T_entry,
                                                           difference))
    for c in range(len(Td)):
        kernel = om.kernel_model(transitions[c // len(weights)], model.initial,
                                 weights[c % len(weights)])
        filtered = forward_filter(frame.W, test_V, starts, O[c % len(weights)], kernel)[0]
        assert losses[c] == pytest.approx(truth_log_loss(filtered, y[:150]), rel=1e-12)


def test_bad_input_is_named():
    T = np.full((1, 2, 2), 0.5)
    O = np.ones((1, 1, 1, 2))
    W, V, starts = np.zeros((3, 1), np.int64), np.zeros(3, np.int64), np.array([0, 3])
    args = (V, starts, np.zeros(3, np.int64), O, T[None], T[None], np.full(2, 0.5))
    with pytest.raises(ValueError, match="floor must be at least 1e-15"):
        held_out_losses(W, *args, floor=1e-20)
    with pytest.raises(ValueError, match="2 symbol columns for 1 emission tables"):
        held_out_losses(np.zeros((3, 2), np.int64), *args)
    with pytest.raises(ValueError, match="2 dense factors for 1 transitions x 1 output"):
        held_out_losses(W, *args[:5], np.stack([T, T]), args[6])


def test_a_compacted_frame_scores_as_the_whole_table():
    """Frame.compacted keeps the rows W uses (renumbered), so every kernel reads the same
    values: the same losses bit for bit, from a smaller table."""
    from skautomata._core import Frame

    rng = np.random.default_rng(3)
    n, n_states = 300, 3
    O = rng.random((2, 50, n_states))
    W = np.column_stack([rng.choice([4, 17, 30], n), rng.integers(0, 50, n)])
    W[:, 1] = np.where(W[:, 1] > 40, 49, W[:, 1] % 7)  # the second table: 8 rows of 50
    V, truth = np.zeros(n, np.int64), rng.integers(0, n_states, n)
    starts, P0 = np.array([0, 120, n]), np.full(n_states, 1 / n_states)
    T = _random_model(rng, 1, n_states)
    frame = Frame(W=W, O=O)
    small = frame.compacted()
    assert small.O.shape == (2, 8, n_states)
    np.testing.assert_array_equal(small.O[np.arange(2), small.W], O[np.arange(2), W])
    scores = [held_out_losses(f.W, V, starts, truth, f.O[None], T[None], T[None], P0)
              for f in (frame, small)]
    np.testing.assert_array_equal(*scores)
    assert small.compacted() is small  # its widest table is all used: nothing to drop
