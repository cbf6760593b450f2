"""The held-out scoring of output_weight="auto": bounded steps, and the same log-loss as the
automaton's own observer; the joint model's step blocks against the equations."""

import numpy as np
import pytest
from sklearn.base import clone

from skautomata._core import forward_filter, truth_log_loss
from skautomata.automaton import TEMPORAL_STRENGTH_GRID
from skautomata.automaton._identification import identify
from skautomata.automaton._tuning import (OUTPUT_WEIGHT_GRID, FoldModels,
                                                  held_out_log_loss, scored_steps)
from skautomata.automaton._steps import LabelledSteps, run_starts
from skautomata.automaton.output_models import IndependentOutputModel, JointOutputModel


def _steps(rng, n_rows, n_states=3, n_inputs=2, n_columns=3, n_sequences=12):
    y = np.repeat(rng.integers(0, n_states, n_rows // 20 + 1), 20)[:n_rows]
    X = np.where(rng.random((n_rows, n_columns)) < 0.5, y[:, None] % 3,
                 rng.integers(0, 3, (n_rows, n_columns))).astype(np.int64)
    V = rng.integers(0, n_inputs, n_rows).astype(np.int64)
    cuts = np.sort(rng.choice(np.arange(1, n_rows), n_sequences - 1, replace=False))
    starts = np.concatenate([[0], cuts, [n_rows]]).astype(np.int64)
    # input 0 forbids some changes of state, never one the labels make
    mask = np.ones((n_inputs, n_states, n_states), dtype=bool)
    mask[0] = np.eye(n_states, dtype=bool) | (rng.random((n_states, n_states)) < 0.5)
    inside = np.setdiff1d(np.arange(n_rows - 1), starts[1:-1] - 1)
    mask[V[inside], y[inside], y[inside + 1]] = True
    return X, LabelledSteps(Z=y.astype(np.int64), V=V, starts=starts,
                            weight=np.ones(n_states), mask=mask)


def _by_the_observer(folds, tuning_grid, temporal_grid, max_steps):
    """The pooled held-out log-loss the slow way: the fold model's own set_tuning,
    set_temporal_strength and set_output_weight, then its kernel, for every candidate."""
    candidates = (None,) if tuning_grid is None else tuning_grid
    total = np.zeros((len(candidates), len(temporal_grid), len(OUTPUT_WEIGHT_GRID)))
    n_scored = 0
    for f in range(folds.n_folds):
        test = np.flatnonzero(folds.fold == f)
        rows, starts = scored_steps(run_starts(folds.piece[test]), max_steps)
        test = test[rows]
        model = folds.train_model(f)
        for r, candidate in enumerate(candidates):
            if candidate is not None:
                model.output_model.set_tuning(candidate)
            for t, strength in enumerate(temporal_grid):
                model.set_temporal_strength(strength)
                for i, g in enumerate(OUTPUT_WEIGHT_GRID):
                    model.set_output_weight(g)
                    frame = model.frame(folds.outputs[test], folds.steps.V[test])
                    filtered = forward_filter(frame.W, folds.steps.V[test], starts, frame.O,
                                              model.kernel)[0]
                    total[r, t, i] += truth_log_loss(filtered, folds.steps.Z[test], 1e-15)
        n_scored += test.size
    return total / n_scored


def test_scored_steps_keep_a_small_fold_whole():
    starts = np.array([0, 7, 7, 30, 41])
    rows, kept = scored_steps(starts, max_steps=41)
    np.testing.assert_array_equal(rows, np.arange(41))
    np.testing.assert_array_equal(kept, starts)


@pytest.mark.parametrize("max_steps", [1, 9, 64, 1000])
def test_scored_steps_are_bounded_contiguous_pieces_spread_over_the_fold(max_steps):
    rng = np.random.default_rng(max_steps)
    lengths = np.concatenate([rng.integers(0, 30, 200), [5000]])  # short ones and a long one
    starts = np.concatenate([[0], np.cumsum(rng.permutation(lengths))]).astype(np.int64)
    n = int(starts[-1])
    rows, kept = scored_steps(starts, max_steps)
    assert len(rows) == kept[-1] <= max_steps
    assert np.all(np.diff(rows) > 0)
    size = max(max_steps // 8, 1)
    sequence = np.searchsorted(starts, rows, side="right") - 1
    for lo, hi in zip(kept[:-1], kept[1:]):
        piece = rows[lo:hi]
        assert 0 < hi - lo <= size
        assert np.all(np.diff(piece) == 1)  # contiguous
        assert np.all(sequence[lo:hi] == sequence[lo])  # inside one sequence
        # a piece starts at its sequence's start or at a multiple of the piece size in it
        assert (piece[0] - starts[sequence[lo]]) % size == 0
    if max_steps > 1:
        assert rows[-1] > n // 2  # not only the beginning of the fold
    again = scored_steps(starts, max_steps)
    np.testing.assert_array_equal(again[0], rows)  # deterministic


def test_scored_steps_keep_whole_short_sequences():
    starts = np.arange(0, 10_001, 10)  # 1000 sequences of 10 steps
    rows, kept = scored_steps(starts, max_steps=800)
    assert np.all(np.diff(kept) == 10)
    assert np.all(rows[kept[:-1]] % 10 == 0)
    # every 13th sequence (10,000 steps / 800, rounded up)
    np.testing.assert_array_equal(rows[kept[:-1]], np.arange(0, 10_000, 130))


@pytest.mark.parametrize("spec, tuning", [(JointOutputModel(smoothing="auto"), (1.0, np.inf)),
                                          (IndependentOutputModel(), None)])
@pytest.mark.parametrize("max_steps", [10**9, 120])
def test_held_out_log_loss_is_the_observers_on_the_scored_steps(spec, tuning, max_steps):
    rng = np.random.default_rng(3)
    X, steps = _steps(rng, 900)
    folds = FoldModels(spec, X, steps, 3, transition_bias=1.0, initial_state="frequency")
    fast = held_out_log_loss(folds, tuning_grid=tuning, temporal_grid=TEMPORAL_STRENGTH_GRID,
                             max_steps=max_steps)
    slow = _by_the_observer(folds, tuning, TEMPORAL_STRENGTH_GRID, max_steps)
    np.testing.assert_allclose(fast, slow.squeeze(axis=0) if tuning is None else slow,
                               rtol=1e-12, atol=0)


def _dense_step_matrices(model, T, g):
    """L[v, s, z, z'] = T[v, z, z'] Q(w_s | z, v, z')^g from the model's stored parts:
    Q = lam P(w | z) + (1 - lam) C(v, z, z', w) / N(v, z, z')."""
    M, N, _ = model._ctx_shape
    R = model.n_symbols
    freq = np.zeros((M * N * N, R))
    freq[model._ctx, model._sym] = model._freq
    freq = freq.reshape(M, N, N, R)
    lam = model.lam[..., None]
    Q = lam * model.state_probabilities.T[None, :, None, :] + (1 - lam) * freq
    return np.moveaxis(T[..., None] * Q ** g, 3, 1)  # (M, R, N, N)


def test_joint_step_blocks_are_the_equations_whatever_was_built_before():
    rng = np.random.default_rng(5)
    X, steps = _steps(rng, 600, n_states=4, n_inputs=3, n_columns=2)
    model = identify(JointOutputModel(), X, steps, transition_bias=1.0,
                     initial_state="frequency")
    om = model.output_model
    R = om.n_symbols
    mixed = [model.transition, 0.5 * model.transition + 0.5 / 4]
    # every change of strength, weight and transitions, in an order that revisits each
    for a, g, T in [(1.0, 1.0, mixed[0]), (1.0, 0.3, mixed[1]), (np.inf, 0.3, mixed[0]),
                    (0.2, 1.4, mixed[1]), (1.0, 0.3, mixed[1]), (1.0, 1.0, mixed[0])]:
        om.set_smoothing(a)
        kernel = om.kernel_model(T, model.initial, g)
        L = _dense_step_matrices(om, T, g)
        pairs = om.pairs
        # an observed (input, symbol) pair: its block is the whole step matrix
        np.testing.assert_allclose(kernel.blocks[:len(pairs)], L[pairs // R, pairs % R],
                                   rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(kernel.block_lik, kernel.blocks.sum(axis=2), rtol=1e-12)
        # any other step: E[z] = P(w | z)^g times the block Td[v]
        for v in range(T.shape[0]):
            E = om.symbol_table(g)[:, :, None]
            seen = np.isin(np.arange(R), pairs[pairs // R == v] % R)
            np.testing.assert_allclose((E * kernel.blocks[len(pairs) + v])[~seen],
                                       L[v][~seen], rtol=1e-12, atol=1e-300)
        # and the same as a model that never built anything before
        fresh = clone(om).fit(X, steps)
        fresh.set_smoothing(a)
        again = fresh.kernel_model(T, model.initial, g)
        np.testing.assert_array_equal(again.blocks, kernel.blocks)
        np.testing.assert_array_equal(again.block_lik, kernel.block_lik)
