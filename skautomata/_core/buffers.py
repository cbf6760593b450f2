"""Working vectors of the kernels on the stack, so that the compiler keeps them in registers.

A kernel's per-state vectors (belief, likelihood, path scores) are read and
written at every time step. Allocated with ``np.empty`` they live on the
heap, and LLVM must assume that every store into an output array (a row of
beliefs, a back-pointer) may overwrite them: each step then reloads them from
memory, which makes a step of the Viterbi recursion about 1.5x slower.
:func:`state_vector` instead reserves the vector in the kernel's stack frame,
which provably aliases nothing else, so the vector stays in registers.

The size must be a compile-time constant (the kernels' number of states is a
closure constant) and the call must sit in the outermost compiled function
(not in an ``inline="always"`` helper called inside a loop): the space is
reserved once, at function entry. Above ``_STACK_STATES`` states the vector
is an ordinary heap array.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils, errors
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array

_STACK_STATES = 256


@intrinsic
def state_vector(typingctx, size):
    """An uninitialised float64 vector of ``size`` entries (a compile-time constant).

    Examples
    --------
    >>> from numba import njit
    >>> N = 3
    >>> @njit
    ... def ones():
    ...     v = state_vector(N)
    ...     for i in range(N):
    ...         v[i] = 1.0
    ...     return v.sum()
    >>> float(ones())
    3.0
    """
    if not isinstance(size, types.IntegerLiteral):
        raise errors.TypingError(f"state_vector needs a compile-time constant size, got {size}")
    n = int(size.literal_value)
    array_type = types.Array(types.float64, 1, "C")

    def codegen(context, builder, signature, args):
        if n > _STACK_STATES:
            return context.compile_internal(builder, lambda k: np.empty(k),
                                            array_type(types.intp),
                                            [context.get_constant(types.intp, n)])
        double = ir.DoubleType()
        buffer = cgutils.alloca_once(builder, ir.ArrayType(double, max(n, 1)))
        data = builder.bitcast(buffer, double.as_pointer())
        array = context.make_array(array_type)(context, builder)
        intp = context.get_value_type(types.intp)
        populate_array(array, data=data, shape=[ir.Constant(intp, n)],
                       strides=[ir.Constant(intp, 8)], itemsize=ir.Constant(intp, 8),
                       meminfo=None)
        return array._getvalue()

    return array_type(size), codegen
