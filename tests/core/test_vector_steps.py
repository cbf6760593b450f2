"""The filter's vector steps against numpy: the prediction's row sum and the scaled rows."""

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from skautomata._core.vector_ir import VECTOR_STATES
from skautomata._core.sum_product import row_sum_step, scale_rows


def _row_sum(n_states):
    @njit
    def step(b, M, nxt):
        row_sum_step(b, M, nxt, n_states)
    return step


def _scaled(n_states):
    @njit
    def step(e, M, out):
        scale_rows(e, M, out, n_states)
    return step


@pytest.mark.parametrize("n_states", [1, 2, 3, 4, 5, 8, 13, VECTOR_STATES])
def test_row_sum_step_is_the_vector_matrix_product(n_states):
    rng = np.random.default_rng(n_states)
    step = _row_sum(n_states)
    for scale in (1.0, 1e-250, 1e250):
        b = rng.random(n_states) * scale
        M = rng.random((n_states, n_states))
        M[rng.random(M.shape) < 0.3] = 0.0
        nxt = np.full(n_states + 2, np.nan)  # only the first n_states are written
        step(b, M, nxt)
        np.testing.assert_allclose(nxt[:n_states], b @ M, rtol=1e-14, atol=0)
        assert np.isnan(nxt[n_states:]).all()


@pytest.mark.parametrize("n_states", [1, 2, 3, 4, 7, VECTOR_STATES])
def test_scale_rows_is_the_rows_times_their_factors(n_states):
    rng = np.random.default_rng(n_states)
    e, M = rng.random(n_states), rng.random((n_states, n_states))
    out = np.full((n_states, n_states), np.nan)
    _scaled(n_states)(e, M, out)
    np.testing.assert_array_equal(out, e[:, None] * M)  # one product each: exact


def test_vector_steps_refuse_what_they_cannot_vectorise():
    n = VECTOR_STATES + 1
    with pytest.raises(TypingError, match="states"):
        _row_sum(n)(np.zeros(n), np.zeros((n, n)), np.zeros(n))
    with pytest.raises(TypingError, match="C-contiguous"):
        _row_sum(2)(np.zeros(2), np.zeros((2, 4))[:, ::2], np.zeros(2))
    with pytest.raises(TypingError, match="float64"):
        _scaled(2)(np.zeros(2), np.zeros((2, 2), np.float32), np.zeros((2, 2)))
