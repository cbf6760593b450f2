"""The Viterbi kernels: the vectorised max-plus step, the fast (log) kernel against the
exact (product) one, both against hmmlearn and against a path's own probability."""

import warnings

import numpy as np
import pytest
from hmmlearn.hmm import CategoricalHMM
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numba import njit
from numba.core.errors import TypingError

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import IndependentOutputModel, JointOutputModel
from skautomata._core.kernels import (KernelModel, _make_viterbi_fast, _viterbi_exact,
                                           forward_filter, state_values, viterbi)
from skautomata._core.max_plus import max_plus_step
from skautomata._core.vector_ir import VECTOR_STATES


def _stepper(n_states):
    @njit
    def step(score, trans, nxt, back, k):
        return max_plus_step(score, trans, nxt, back, k, n_states)
    return step


@pytest.mark.parametrize("n_states", [1, 2, 3, 4, 5, 8, 13, VECTOR_STATES])
def test_max_plus_step_is_numpys_max_and_first_argmax(n_states):
    rng = np.random.default_rng(n_states)
    step = _stepper(n_states)
    for trial in range(20):
        score = np.log(rng.random(n_states))
        trans = np.log(rng.random((n_states, n_states)))
        if trial % 3 == 0:  # ties: repeated scores and rows, and impossible entries
            score = np.round(score, 1)
            trans = np.round(trans, 1)
            trans[rng.random(trans.shape) < 0.3] = -np.inf
        nxt, back = np.full(n_states, np.nan), np.zeros((3, n_states), np.uint8)
        peak = step(score, trans, nxt, back, 1)
        total = score[:, None] + trans
        np.testing.assert_array_equal(nxt, total.max(axis=0))
        np.testing.assert_array_equal(back[1], total.argmax(axis=0))  # first on ties
        assert peak == total.max()
        assert not back[[0, 2]].any()  # only row k is written


def test_max_plus_step_refuses_what_it_cannot_vectorise():
    n = VECTOR_STATES + 1
    with pytest.raises(TypingError, match="states"):
        _stepper(n)(np.zeros(n), np.zeros((n, n)), np.zeros(n), np.zeros((1, n), np.uint8), 0)
    with pytest.raises(TypingError, match="uint8"):
        _stepper(2)(np.zeros(2), np.zeros((2, 2)), np.zeros(2), np.zeros((1, 2), np.int32), 0)


def _hmm(rng, n_states, n_symbols):
    hmm = CategoricalHMM(n_components=n_states, n_features=n_symbols)
    hmm.startprob_ = rng.dirichlet(np.ones(n_states))
    hmm.transmat_ = rng.dirichlet(np.ones(n_states) * 0.3, size=n_states)
    hmm.emissionprob_ = rng.dirichlet(np.ones(n_symbols) * 0.5, size=n_states)
    return hmm


@pytest.mark.parametrize("n_states", [2, 4, VECTOR_STATES, VECTOR_STATES + 8])
def test_both_kernels_decode_as_hmmlearn(n_states):
    """The vector step (up to 32 states), the scalar one above, and the exact kernel."""
    rng = np.random.default_rng(n_states)
    hmm = _hmm(rng, n_states, 7)
    X, _ = hmm.sample(3000, random_state=1)
    lengths = [1000, 1, 1999]
    theirs = [hmm.decode(X[a:b], algorithm="viterbi") for a, b in
              ((0, 1000), (1000, 1001), (1001, 3000))]
    model = KernelModel.dense(hmm.transmat_[None], hmm.startprob_)
    W, V = X.astype(np.int64), np.zeros(len(X), np.int64)
    starts = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    path, log_prob, mode = viterbi(W, V, starts, hmm.emissionprob_.T[None].copy(), model)
    np.testing.assert_allclose(log_prob, [lp for lp, _ in theirs], rtol=1e-10)
    # paths of exactly equal probability exist (the same transitions in another
    # order), where rounding picks one: compare each path's own score
    pieces = np.split(path.astype(int), starts[1:-1])
    np.testing.assert_allclose([_hmm_score(hmm, p, x) for p, x in
                                zip(pieces, np.split(X, starts[1:-1]))], log_prob, rtol=1e-10)
    assert np.mean(path == np.concatenate([p for _, p in theirs])) > 0.99
    assert not mode.any()
    # the exact kernel, in products, finds the same
    exact_path, exact_log_prob = np.empty_like(path), np.empty(3)
    back = np.empty((len(X), n_states), path.dtype)
    _viterbi_exact(W, V, starts, hmm.emissionprob_.T[None].copy(), model.T, model.Td,
                   model.P0, False, *model.sparse, n_states, 1, exact_path, back, mode,
                   exact_log_prob)
    np.testing.assert_allclose(exact_log_prob, log_prob, rtol=1e-10)
    assert np.mean(exact_path == path) > 0.99


def _hmm_score(hmm, path, X):
    return (np.log(hmm.startprob_[path[0]]) + np.log(hmm.emissionprob_[path, X[:, 0]]).sum()
            + np.log(hmm.transmat_[path[:-1], path[1:]]).sum())


def _path_log_probability(clf, X, path):
    """log P(path, outputs) from the public behavioural function, one step at a time."""
    inputs = clf.input_columns_
    outputs = np.setdiff1d(np.arange(X.shape[1]), inputs)
    total = np.log(clf.initial_distribution_[path[0]])
    for k in range(len(X)):
        L = clf.behavioural_function(X[k, outputs], X[k, inputs] if inputs.size else None)
        total += np.log(L[path[k], path[k + 1]] if k + 1 < len(X) else L[path[k]].sum())
    return total


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(2, 3), st.sampled_from(["joint", "independent"]), st.integers(0, 2**31 - 1),
       st.integers(1, 30), st.sampled_from([0.0, 1e-3]), st.sampled_from([0.0, 1.0]))
def test_the_fast_kernel_returns_a_best_path_or_defers(n_states, output_model, seed, n_test,
                                                       bias, pseudocount):
    """Whenever the log-space kernel answers, its path is optimal and its score is the
    path's own probability; when it defers, the exact kernel's answer stands."""
    rng = np.random.default_rng(seed)
    n = 80
    y = np.repeat(rng.integers(0, n_states, 16), 5)
    y[:n_states] = np.arange(n_states)
    X = np.column_stack([rng.integers(0, 2, n), (y + rng.integers(0, 3, n)) % 4,
                         rng.integers(0, 3, n)])
    kind = {"joint": JointOutputModel, "independent": IndependentOutputModel}[output_model]
    clf = StochasticAutomatonClassifier(output_model=kind(pseudocount=pseudocount),
                                        input_features=[0], output_weight=1.0,
                                        transition_bias=bias)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        clf.fit(X, y)
    X_test = np.column_stack([rng.integers(0, 2, n_test), rng.integers(0, 4, n_test),
                              rng.integers(0, 3, n_test)])
    frame, V, layout = clf._prepare(X_test, None)
    model, n_tables = clf.behaviour_.kernel, frame.O.shape[0]
    path, back = np.empty(n_test, np.uint8), np.empty((n_test, n_states), np.uint8)
    log_prob, mode = np.empty(1), np.zeros(n_test, np.int8)
    with np.errstate(divide="ignore"):
        logs = [np.log(a) for a in (frame.O, model.Td, model.P0, *model.sparse)]
    answered = not _make_viterbi_fast(bool(model.has_sparse), n_states, n_tables)(
        frame.W, V, layout.starts, *logs, path, back, log_prob, np.zeros(1, bool))
    exact_path, exact_log_prob = np.empty_like(path), np.empty(1)
    _viterbi_exact(frame.W, V, layout.starts, frame.O, model.T, model.Td, model.P0,
                   bool(model.has_sparse), *model.sparse, n_states, n_tables, exact_path, back,
                   mode, exact_log_prob)
    if not answered:
        return
    assert not mode.any()  # it answers only when every step is possible
    scale = 0.0 if frame.log_scale is None else frame.log_scale.sum()
    own = _path_log_probability(clf, X_test, path.astype(int))
    np.testing.assert_allclose(log_prob[0] + scale, own, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(log_prob[0], exact_log_prob[0], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("labels", [np.array([3, 7, 9]), np.array([0.5, 1.5, 2.5]),
                                    np.array(["left", "row", "end"]),
                                    np.array([True, False, True]),
                                    np.array([(1, 2), "a", None], dtype=object)])
def test_state_values_is_numpys_gather(labels):
    states = np.random.default_rng(0).integers(0, 3, 500).astype(np.uint8)
    got = state_values(labels, states)
    assert got.dtype == labels.dtype
    np.testing.assert_array_equal(got, labels[states.astype(np.intp)])


def test_the_fast_kernel_defers_on_an_impossible_step():
    """A symbol no state can emit after the predicted state: the fast kernel gives up on that
    sequence only, and the exact one cuts the path there, as the filter does."""
    T = np.array([[[0.9, 0.1, 0.0], [0.0, 0.9, 0.1], [0.0, 0.0, 1.0]]])
    O = np.eye(3)[None]  # O[0, symbol, state]: symbol s only in state s
    model = KernelModel.dense(T, np.array([1.0, 0.0, 0.0]))
    healthy = [[0], [1], [1], [2]]
    broken = [[0], [0], [1], [1], [0], [1], [2]]  # back to state 0: impossible at its row 4
    W = np.array(healthy + broken + healthy + healthy + broken)
    V = np.zeros(len(W), np.int64)
    starts = np.cumsum([0, 4, 7, 4, 4, 7])
    with np.errstate(divide="ignore"):
        logs = [np.log(a) for a in (O, model.Td, model.P0, *model.sparse)]
    path, back = np.empty(len(W), np.uint8), np.empty((len(W), 3), np.uint8)
    failed = np.zeros(5, bool)
    assert _make_viterbi_fast(False, 3, 1)(W, V, starts, *logs, path, back, np.empty(5),
                                           failed) == 2
    assert failed.tolist() == [False, True, False, False, True]
    path, log_prob, mode = viterbi(W, V, starts, O, model)
    assert mode.tolist() == [0] * 8 + [1] + [0] * 14 + [1, 0, 0]
    assert path.tolist() == [0, 1, 1, 2, 0, 0, 1, 1, 0, 1, 2] + [0, 1, 1, 2] * 2 + \
        [0, 0, 1, 1, 0, 1, 2]
    np.testing.assert_array_equal(mode, forward_filter(W, V, starts, O, model)[3])
    # the same as the exact kernel on every sequence
    exact_path, exact_log_prob = np.empty_like(path), np.empty(5)
    exact_mode = np.zeros(len(W), np.int8)
    _viterbi_exact(W, V, starts, O, model.T, model.Td, model.P0, False, *model.sparse, 3, 1,
                   exact_path, back, exact_mode, exact_log_prob)
    np.testing.assert_array_equal(exact_path, path)
    np.testing.assert_array_equal(exact_mode, mode)
    np.testing.assert_allclose(exact_log_prob, log_prob, rtol=1e-12)
