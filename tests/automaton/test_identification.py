"""The behavioural function L against frequency counts recomputed by hand (Sec. 3.4)."""

import itertools

import numpy as np
import pytest

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import IndependentOutputModel, JointOutputModel
from skautomata.automaton._symbols import ColumnCodes, SymbolTable

from sequence_data import random_sequences


def _reference_counts(X_out, V, y, ids, n_states, n_inputs, weight):
    """Plain-Python counts: transitions only between consecutive rows of one sequence."""
    order = sorted(range(len(y)), key=lambda i: (list(dict.fromkeys(ids)).index(ids[i]), i))
    trans = np.zeros((n_inputs, n_states, n_states))
    joint = {}
    out = {}
    state = np.zeros(n_states)
    for pos, i in enumerate(order):
        state[y[i]] += weight[y[i]]
        w = tuple(X_out[i])
        out[(w, y[i])] = out.get((w, y[i]), 0) + weight[y[i]]
        if pos + 1 < len(order) and ids[order[pos + 1]] == ids[i]:
            j = order[pos + 1]
            trans[V[i], y[i], y[j]] += weight[y[i]]
            key = (V[i], y[i], y[j], w)
            joint[key] = joint.get(key, 0) + weight[y[i]]
    return trans, joint, out, state


def _witten_bell(n, types, a):
    return a * types / (n + a * types) if n > 0 else 1.0


@pytest.mark.parametrize("class_weight", [None, "balanced"])
def test_joint_L_equals_backed_off_frequency_counts(rng, class_weight):
    X, y = random_sequences(rng, 300, n_inputs=2)
    ids = np.repeat([7, 3, 9], 100)
    mask = np.ones((2, 3, 3), bool)
    mask[0] = np.eye(3, dtype=bool)  # standing still: no state change
    bias, gamma, a = 0.5, 0.3, 2.0
    clf = StochasticAutomatonClassifier(
        input_features=[0], transition_mask=mask, transition_bias=bias,
        output_model=JointOutputModel(pseudocount=gamma, smoothing=a), class_weight=class_weight,
        output_weight=1.0)
    with pytest.warns(UserWarning, match="transition_mask forbids"):
        clf.fit(X, y, sequence_ids=ids)
    counts = np.bincount(y, minlength=3)
    weight = np.ones(3) if class_weight is None else len(y) / (3 * counts)
    trans, joint, out, state = _reference_counts(X[:, 1:], X[:, 0], y, list(ids), 3, 2, weight)
    trans_u, joint_u, out_u, state_u = _reference_counts(X[:, 1:], X[:, 0], y, list(ids), 3, 2,
                                                         np.ones(3))
    trans, trans_u = trans * mask, trans_u * mask
    T = np.where(mask, trans + bias * (trans == 0), 0)
    T = T / T.sum(axis=2, keepdims=True)
    symbols = sorted({tuple(r) for r in X[:, 1:]})
    levels = [np.unique(X[:, 1 + j]) for j in range(2)]

    def p_ind(w, z):  # the factorised back-off, per-column counts with the pseudo-count
        p = 1.0
        for j, lev in enumerate(levels):
            c = sum(out.get((s, z), 0) for s in symbols if s[j] == w[j])
            p *= (c + gamma) / (state[z] + gamma * (len(lev) + 1))
        return p

    def p_state(w, z):
        types = sum(1 for s in symbols if out_u.get((s, z), 0) > 0)
        mu = _witten_bell(state_u[z], types, a)
        return mu * p_ind(w, z) + (1 - mu) * out.get((w, z), 0) / state[z]

    def expected_L(w, v):
        L = np.zeros((3, 3))
        for z, zn in itertools.product(range(3), range(3)):
            if not mask[v, z, zn]:
                continue
            types = sum(1 for s in symbols if joint_u.get((v, z, zn, s), 0) > 0)
            lam = _witten_bell(trans_u[v, z, zn], types, a)
            freq = joint.get((v, z, zn, w), 0) / trans[v, z, zn] if trans[v, z, zn] else 0
            L[z, zn] = T[v, z, zn] * (lam * p_state(w, z) + (1 - lam) * freq)
        return L

    unseen = (99, 98)
    for v, w in itertools.product(range(2), symbols + [unseen, (symbols[0][0], 98)]):
        np.testing.assert_allclose(clf.behavioural_function(w, inputs=[v]), expected_L(w, v),
                                   rtol=1e-10, atol=1e-15)
    # every (z, v) row of L sums to one over z' and every tuple of the product space
    # (the seen values of each column plus one unseen value)
    for v in range(2):
        space = itertools.product(*[list(lev) + [99] for lev in levels])
        total = sum(clf.behavioural_function(w, [v]).sum(axis=1) for w in space)
        np.testing.assert_allclose(total, 1.0)
    # the marginal over w is the transition matrix, bias included
    np.testing.assert_allclose(clf.transition_matrix_, T)
    assert np.all(clf.transition_matrix_[0][~np.eye(3, dtype=bool)] == 0)


def test_joint_with_vanishing_smoothing_is_the_pure_counts(rng):
    X, y = random_sequences(rng, 3000, n_outputs=2, n_levels=3)
    clf = StochasticAutomatonClassifier(output_model=JointOutputModel(smoothing=1e-14),
                                        transition_bias=0.0,
                                        output_weight=1.0).fit(X, y)
    trans, joint, out, state = _reference_counts(X, np.zeros(len(y), int), y, [0] * len(y),
                                                 3, 1, np.ones(3))
    n_from = trans[0].sum(axis=1)
    for w in sorted({tuple(r) for r in X}):
        expected = np.array([[joint.get((0, z, zn, w), 0) / n_from[z] for zn in range(3)]
                             for z in range(3)])
        np.testing.assert_allclose(clf.behavioural_function(w), expected, rtol=0, atol=1e-12)


def test_independent_L_factorises_into_counts(rng):
    X, y = random_sequences(rng, 400, n_outputs=3)
    clf = StochasticAutomatonClassifier(output_model=IndependentOutputModel(pseudocount=1.0),
                                        transition_bias=0.0, output_weight=1.0).fit(X, y)
    trans = np.zeros((3, 3))
    np.add.at(trans, (y[:-1], y[1:]), 1)
    T = trans / trans.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(clf.transition_matrix_[0], T)
    for j in range(3):
        levels = np.unique(X[:, j])
        table = np.array([[np.sum((X[:, j] == lev) & (y == z)) for z in range(3)]
                          for lev in levels], float)
        expected = (table + 1) / (np.bincount(y) + len(levels) + 1)
        np.testing.assert_allclose(clf.emission_probabilities_[j][:-1], expected)
    w = X[5]
    L = clf.behavioural_function(w)
    emit = np.prod([clf.emission_probabilities_[j][np.searchsorted(np.unique(X[:, j]), w[j])]
                    for j in range(3)], axis=0)
    np.testing.assert_allclose(L, emit[:, None] * T)


def test_no_transition_is_counted_across_a_sequence_boundary():
    # state 0 -> 1 happens only between the end of one sequence and the start of the next
    X = np.array([[0], [0], [0], [1], [1], [1]])
    y = np.array([0, 0, 0, 1, 1, 1])
    ids = np.array([0, 0, 0, 1, 1, 1])
    clf = StochasticAutomatonClassifier(output_model="independent", transition_bias=0.0)
    clf.fit(X, y, sequence_ids=ids)
    np.testing.assert_array_equal(clf.transition_matrix_[0], np.eye(2))
    # without ids the same rows form one sequence and the jump is counted
    one = StochasticAutomatonClassifier(output_model="independent", transition_bias=0.0).fit(X, y)
    assert one.transition_matrix_[0, 0, 1] == pytest.approx(1 / 3)


def test_bias_goes_only_to_feasible_unseen_transitions():
    X = np.array([[0]] * 4 + [[1]] * 4)
    y = np.array([0, 0, 0, 0, 1, 1, 1, 1])
    mask = np.array([[1, 1, 0], [1, 1, 1], [1, 1, 1]], bool)
    y3 = y.copy()
    y3[-1] = 2
    clf = StochasticAutomatonClassifier(output_model="independent", transition_bias=0.25,
                                        transition_mask=mask).fit(X, y3)
    T = clf.transition_matrix_[0]
    # row 0: 3 self-transitions and 1 to state 1 seen, 0 -> 2 forbidden: no bias anywhere
    np.testing.assert_allclose(T[0], [0.75, 0.25, 0.0])
    # row 1: 1 -> 1 twice, 1 -> 2 once, 1 -> 0 feasible and unseen: bias 0.25
    np.testing.assert_allclose(T[1], np.array([0.25, 2, 1]) / 3.25)
    # row 2: never left state 2: bias on all three feasible successors, uniform
    np.testing.assert_allclose(T[2], [1 / 3] * 3)


def test_interleaved_sequence_ids_equal_contiguous(rng):
    X, y = random_sequences(rng, 200)
    ids = np.repeat([0, 1], 100)
    a = StochasticAutomatonClassifier().fit(X, y, sequence_ids=ids)
    # interleave the two sequences' rows, keeping time order inside each
    interleave = np.argsort(np.tile([0, 1], 100), kind="stable")
    inv = np.empty(200, int)
    inv[interleave] = np.arange(200)
    c = StochasticAutomatonClassifier().fit(X[inv], y[inv], sequence_ids=ids[inv])
    np.testing.assert_allclose(a.transition_matrix_, c.transition_matrix_)
    np.testing.assert_allclose(a.behaviour_.kernel.blocks, c.behaviour_.kernel.blocks)
    proba = a.predict_proba(X, sequence_ids=ids)
    np.testing.assert_allclose(c.predict_proba(X[inv], sequence_ids=ids[inv]), proba[inv])


def test_joint_symbols_scale_to_fifteen_columns_of_five_levels(rng):
    n = 3000
    y = np.repeat(np.arange(3), n // 3)
    X = (y[:, None] + rng.integers(0, 3, size=(n, 15))) % 5
    clf = StochasticAutomatonClassifier().fit(X, y)
    assert clf.output_symbols_.shape == (len(np.unique(X, axis=0)), 15)
    assert clf.symbol_probabilities_.size <= n * 3  # proportional to seen tuples, not 5**15
    proba = clf.predict_proba(X[:50])
    assert np.all(np.isfinite(proba))
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)


def test_symbol_table_is_a_bijection_on_seen_rows(rng):
    X = rng.integers(0, 7, size=(2000, 40))  # 7**40 tuples: keys need several groups
    codes = ColumnCodes(X)
    table = SymbolTable(codes.encode(X), codes.sizes + 1)
    assert len(table.groups) > 1
    symbols = table.encode(codes.encode(X))
    _, first, inverse = np.unique(X, axis=0, return_index=True, return_inverse=True)
    np.testing.assert_array_equal(np.unique(symbols[first]).size, first.size)
    np.testing.assert_array_equal(symbols, symbols[first][inverse.ravel()])
    changed = X[:5].copy()
    changed[:, 0] = 99
    assert np.all(table.encode(codes.encode(changed)) == table.n_symbols)


@pytest.mark.parametrize("seed", range(5))
def test_count_sequences_equals_a_loop_over_steps(seed):
    """The vectorised counts against a plain loop, with empty and one-step sequences."""
    from skautomata.automaton._identification import count_sequences

    rng = np.random.default_rng(seed)
    lengths = rng.integers(0, 6, size=8)
    starts = np.concatenate([[0], np.cumsum(lengths)])
    n, n_states, n_inputs, n_codes = int(starts[-1]), 3, 2, 4
    Z = rng.integers(0, n_states, n)
    V = rng.integers(0, n_inputs, n)
    W = rng.integers(0, n_codes, (n, 2))
    weight = rng.random(n_states) + 0.5
    trans, out, state, start = count_sequences(Z, V, W, starts, weight, n_inputs, n_states,
                                               n_codes)
    ref_trans = np.zeros_like(trans)
    ref_out, ref_state, ref_start = np.zeros_like(out), np.zeros(n_states), np.zeros(n_states)
    for lo, hi in zip(starts[:-1], starts[1:]):
        for k in range(lo, hi):
            ref_state[Z[k]] += weight[Z[k]]
            for j in range(2):
                ref_out[j, W[k, j], Z[k]] += weight[Z[k]]
            if k == lo:
                ref_start[Z[k]] += weight[Z[k]]
            if k + 1 < hi:
                ref_trans[V[k], Z[k], Z[k + 1]] += weight[Z[k]]
    for ours, ref in ((trans, ref_trans), (out, ref_out), (state, ref_state), (start, ref_start)):
        np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=0)


@pytest.mark.parametrize("radices", [[3, 4, 2], [2000, 3000, 1000], [2**30, 2**30, 2**30, 5]])
def test_symbol_table_of_rows_gives_the_symbols_encode_gives(rng, radices):
    """The direct table, the sorted keys and the groups of columns alike."""
    codes = np.column_stack([rng.integers(0, r, 400) for r in radices])
    codes[200:] = codes[:200]  # repeated rows share a symbol
    table, symbols = SymbolTable.of_rows(codes, np.array(radices))
    np.testing.assert_array_equal(symbols, table.encode(codes))
    assert table.n_symbols == len(np.unique(codes, axis=0))
    np.testing.assert_array_equal(symbols[200:], symbols[:200])
