"""One filter step in vector instructions: a weighted sum of the rows of a step matrix.

The observer's prediction is ``next[z'] = sum_z b[z] M[z, z']`` (b the belief
times the step's likelihood, M its step matrix). numba compiles the loops over
states to scalar code (:mod:`~skautomata._core.vector_ir`), so at 4 states that
is 16 scalar multiply-adds and 16 loads a step, a third of a filter step's
instructions. :func:`row_sum_step` writes it in LLVM vector operations over the
next states: each ``b[z]`` broadcast, times row z loaded as one vector, added up
in a vector of N lanes, stored once: about 1.1x faster filtering and held-out
scoring at 4 states on this machine. The sum runs over z in order, one rounding
per multiply-add; the scalar loop it replaces agrees to rounding (LLVM may
reorder that one under the kernels' fast-math flags). :func:`scale_rows` writes
a step block from its factors the same way. Above
:data:`~skautomata._core.vector_ir.VECTOR_STATES` states the kernels use their
scalar loop instead.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from .vector_ir import check_array, i64, literal_states, row_pointer, splat


def _checked(function, n_states, *arrays):
    """The number of states, once ``n_states`` and the float64 ``arrays`` ((name, type,
    ndim) each) are what a vector step takes."""
    n = literal_states(function, n_states)
    for name, array, ndim in arrays:
        check_array(function, name, array, ndim, types.float64)
    return n


def _weighted_rows(context, builder, signature, args, n):
    """The vector type, each ``(w[z] in every lane, row z of M)`` of the step's first two
    arguments (w, M), and its third (the output)."""
    w_a, M_a, out_a = [context.make_array(t)(context, builder, v)
                       for t, v in zip(signature.args[:3], args[:3])]
    lanes = ir.VectorType(ir.DoubleType(), n)
    rows = [(splat(builder, builder.load(builder.gep(w_a.data, [i64(z)])), lanes),
             builder.load(row_pointer(builder, M_a, z, lanes), align=8)) for z in range(n)]
    return lanes, rows, out_a


@intrinsic
def row_sum_step(typingctx, b, M, nxt, n_states):
    """``nxt[z'] = sum_z b[z] M[z, z']``.

    ``n_states`` must be a compile-time constant of at most
    :data:`~skautomata._core.vector_ir.VECTOR_STATES`; ``b`` and ``nxt`` hold
    (at least) that many float64 values and ``M`` is a C-contiguous
    (n_states, n_states) float64 array. No bounds are checked.

    Examples
    --------
    >>> import numpy as np
    >>> from numba import njit
    >>> @njit
    ... def step(b, M, nxt):
    ...     row_sum_step(b, M, nxt, 2)
    >>> nxt = np.empty(2)
    >>> step(np.array([0.5, 0.25]), np.array([[0.9, 0.1], [0.2, 0.8]]), nxt)
    >>> nxt.tolist()
    [0.5, 0.25]
    """
    n = _checked("row_sum_step", n_states, ("b", b, 1), ("M", M, 2), ("nxt", nxt, 1))

    def codegen(context, builder, signature, args):
        lanes, rows, nxt_a = _weighted_rows(context, builder, signature, args, n)
        fma = cgutils.get_or_insert_function(builder.module, ir.FunctionType(lanes, [lanes] * 3),
                                             f"llvm.fma.v{n}f64")
        # unrolled: one vector of next states per previous state, added in order
        total = builder.fmul(*rows[0])
        for w, row in rows[1:]:
            total = builder.call(fma, [w, row, total])
        builder.store(total, builder.bitcast(nxt_a.data, lanes.as_pointer()), align=8)
        return context.get_dummy_value()

    return types.none(b, M, nxt, n_states), codegen


@intrinsic
def scale_rows(typingctx, e, M, out, n_states):
    """``out[z, z'] = e[z] M[z, z']``: a step block from its factors (rows of M scaled).

    The same constraints as :func:`row_sum_step`; ``out`` is a C-contiguous
    (n_states, n_states) float64 array.

    Examples
    --------
    >>> import numpy as np
    >>> from numba import njit
    >>> @njit
    ... def block(e, M, out):
    ...     scale_rows(e, M, out, 2)
    >>> out = np.empty((2, 2))
    >>> block(np.array([2.0, 0.5]), np.array([[0.9, 0.1], [0.2, 0.8]]), out)
    >>> out.tolist()
    [[1.8, 0.2], [0.1, 0.4]]
    """
    n = _checked("scale_rows", n_states, ("e", e, 1), ("M", M, 2), ("out", out, 2))

    def codegen(context, builder, signature, args):
        lanes, rows, out_a = _weighted_rows(context, builder, signature, args, n)
        for z, (w, row) in enumerate(rows):
            builder.store(builder.fmul(w, row), row_pointer(builder, out_a, z, lanes), align=8)
        return context.get_dummy_value()

    return types.none(e, M, out, n_states), codegen
