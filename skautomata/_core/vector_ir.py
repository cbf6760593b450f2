"""What the kernels' vector steps share: their type checks and the LLVM vectors they build.

numba compiles the kernels' loops over states to scalar code (its SLP
vectoriser is off by default, for a miscompilation in LLVM). The vector steps
(:mod:`~skautomata._core.max_plus` for Viterbi, :mod:`~skautomata._core.sum_product`
for the filter) write their few hot operations in LLVM vector instructions over
the next states instead: one vector of N lanes per previous state, unrolled.
Above :data:`VECTOR_STATES` states the kernels use their scalar loops (the
unrolled code would grow with N squared).
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import errors

VECTOR_STATES = 32


def literal_states(function, n_states):
    """The compile-time constant number of states of a vector step, 1 to
    :data:`VECTOR_STATES` (a typing error otherwise)."""
    if not isinstance(n_states, types.IntegerLiteral):
        raise errors.TypingError(f"{function} needs a compile-time constant number of states, "
                                 f"got {n_states}")
    n = int(n_states.literal_value)
    if not 1 <= n <= VECTOR_STATES:
        raise errors.TypingError(f"{function} takes 1 to {VECTOR_STATES} states, got {n}")
    return n


def check_array(function, name, array, ndim, dtype):
    """A typing error unless ``array`` is a C-contiguous array of ``ndim`` dimensions and
    ``dtype`` (the vector steps read it as whole rows)."""
    if not (isinstance(array, types.Array) and array.ndim == ndim and array.dtype == dtype
            and array.layout == "C"):
        raise errors.TypingError(f"{function}: {name} must be a C-contiguous {ndim}-d "
                                 f"{dtype} array, got {array}")


def i64(value):
    """An LLVM 64-bit integer constant."""
    return ir.Constant(ir.IntType(64), value)


def splat(builder, value, lanes):
    """A vector of the type ``lanes``, ``value`` in every lane."""
    i32 = ir.IntType(32)
    one = builder.insert_element(ir.Constant(lanes, ir.Undefined), value, ir.Constant(i32, 0))
    return builder.shuffle_vector(one, ir.Constant(lanes, ir.Undefined),
                                  ir.Constant(ir.VectorType(i32, lanes.count), [0] * lanes.count))


def row_pointer(builder, array, z, lanes):
    """Row z of a C-contiguous (n, n) array (n the lanes), as a pointer to a vector."""
    return builder.bitcast(builder.gep(array.data, [i64(z * lanes.count)]), lanes.as_pointer())
