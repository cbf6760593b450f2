"""One Viterbi step in vector instructions: the max-plus product of path scores and a factor.

numba compiles the kernels' loops over states to scalar code
(:mod:`~skautomata._core.vector_ir`). The Viterbi
step is where that costs most: for each next state it takes a maximum and
its arg-max over all previous states. :func:`max_plus_step` writes that step
in LLVM vector operations over the next states, one vector of N lanes per
previous state, which makes the whole Viterbi kernel about 1.4x faster at
4 states on this machine. The arg-max rule is the scalar loop's: a strictly
greater score replaces the best so far, so ties go to the first state, and
NaN never wins.

Above :data:`~skautomata._core.vector_ir.VECTOR_STATES` states the kernels use their
scalar loop instead (the unrolled vector code would grow with N squared).
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import errors
from numba.extending import intrinsic

from .vector_ir import check_array, literal_states, row_pointer, splat


@intrinsic
def max_plus_step(typingctx, score, trans, nxt, back, k, n_states):
    """``nxt[z'] = max_z score[z] + trans[z, z']`` and ``back[k, z'] =`` its arg-max; returns
    ``max(nxt)``.

    ``n_states`` must be a compile-time constant of at most
    :data:`~skautomata._core.vector_ir.VECTOR_STATES`; ``score`` and ``nxt``
    hold (at least) that many float64 values, ``trans`` is a C-contiguous
    (n_states, n_states) float64 array and ``back`` a C-contiguous 2-d uint8
    array with n_states columns.
    No bounds are checked.

    Examples
    --------
    >>> import numpy as np
    >>> from numba import njit
    >>> @njit
    ... def step(score, trans, nxt, back):
    ...     return max_plus_step(score, trans, nxt, back, 0, 2)
    >>> nxt, back = np.empty(2), np.empty((1, 2), np.uint8)
    >>> peak = step(np.log([0.5, 0.5]), np.log([[0.9, 0.1], [0.2, 0.8]]), nxt, back)
    >>> np.exp(nxt).round(3).tolist(), back.tolist(), round(float(np.exp(peak)), 3)
    ([0.45, 0.4], [[0, 1]], 0.45)
    """
    n = literal_states("max_plus_step", n_states)
    check_array("max_plus_step", "score", score, 1, types.float64)
    check_array("max_plus_step", "trans", trans, 2, types.float64)
    check_array("max_plus_step", "nxt", nxt, 1, types.float64)
    check_array("max_plus_step", "back", back, 2, types.uint8)
    if not isinstance(k, types.Integer):
        raise errors.TypingError(f"max_plus_step: k must be an integer, got {k}")

    def codegen(context, builder, signature, args):
        score_value, trans_value, nxt_value, back_value, k_value, _ = args
        arrays = [context.make_array(t)(context, builder, v) for t, v in
                  zip(signature.args[:4], (score_value, trans_value, nxt_value, back_value))]
        score_a, trans_a, nxt_a, back_a = arrays
        i32, i64 = ir.IntType(32), ir.IntType(64)
        lanes = ir.VectorType(ir.DoubleType(), n)
        codes = ir.VectorType(ir.IntType(8), n)
        best = arg = None
        for z in range(n):  # unrolled: one vector of next states per previous state
            s = splat(builder, builder.load(builder.gep(score_a.data, [ir.Constant(i64, z)])),
                      lanes)
            val = builder.fadd(s, builder.load(row_pointer(builder, trans_a, z, lanes), align=8))
            if z == 0:
                best, arg = val, ir.Constant(codes, [0] * n)
                continue
            better = builder.fcmp_ordered(">", val, best)
            best = builder.select(better, val, best)
            arg = builder.select(better, ir.Constant(codes, [z] * n), arg)
        builder.store(best, builder.bitcast(nxt_a.data, lanes.as_pointer()), align=8)
        # the peak from the registers: reading nxt back right after the vector store
        # cost 1 ms per million steps at 4 states (store-to-load forwarding, likely)
        peak = builder.extract_element(best, ir.Constant(i32, 0))
        for zn in range(1, n):
            val = builder.extract_element(best, ir.Constant(i32, zn))
            peak = builder.select(builder.fcmp_ordered(">", val, peak), val, peak)
        k_value = context.cast(builder, k_value, signature.args[4], types.intp)
        row_start = builder.mul(k_value, builder.extract_value(back_a.strides, 0))
        target = builder.gep(builder.bitcast(back_a.data, ir.IntType(8).as_pointer()),
                             [row_start])
        builder.store(arg, builder.bitcast(target, codes.as_pointer()), align=1)
        return peak

    return types.float64(score, trans, nxt, back, k, n_states), codegen
