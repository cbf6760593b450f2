"""One batch call on several cores: the sequences cut into chunks, one thread per chunk.

The kernels release the GIL (``nogil=True``), and sequences are independent,
so each thread runs the same kernel on its own contiguous run of sequences
and writes its own outputs. Results equal one call over all sequences.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from joblib import effective_n_jobs

# below this many steps per thread, starting threads costs more than it saves
_MIN_STEPS_PER_JOB = 20_000


def sequence_chunks(starts: np.ndarray, n_chunks: int) -> list:
    """Runs of whole sequences ``(a, b)`` of about equal numbers of steps.

    Examples
    --------
    >>> import numpy as np
    >>> sequence_chunks(np.array([0, 10, 20, 30, 40]), 2)
    [(0, 2), (2, 4)]
    """
    n_sequences = len(starts) - 1
    targets = np.linspace(0, starts[-1], n_chunks + 1)[1:-1]
    cuts = np.searchsorted(starts, targets)
    bounds = np.unique(np.concatenate([[0], np.clip(cuts, 0, n_sequences), [n_sequences]]))
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def over_sequences(kernel, W, V, starts, O, model, n_jobs=None, **options):
    """``kernel(W, V, starts, O, model, **options)`` with the sequences spread over threads.

    ``kernel`` is :func:`forward_filter`, :func:`forward_backward` or
    :func:`viterbi`: every array it returns has a row per step or a row per
    sequence, so the chunks' results are joined row-wise. ``n_jobs`` as in
    joblib (None: 1, -1: all cores); one sequence, or too few steps per
    thread, runs in the calling thread.
    """
    n_jobs = effective_n_jobs(n_jobs)
    n_steps = int(starts[-1])
    n_jobs = min(n_jobs, len(starts) - 1, max(1, n_steps // _MIN_STEPS_PER_JOB))
    if n_jobs <= 1:
        return kernel(W, V, starts, O, model, **options)
    chunks = sequence_chunks(starts, n_jobs)

    def run(chunk):
        a, b = chunk
        lo, hi = starts[a], starts[b]
        return kernel(W[lo:hi], V[lo:hi], starts[a:b + 1] - lo, O, model, **options)

    with ThreadPoolExecutor(max_workers=len(chunks)) as pool:
        parts = list(pool.map(run, chunks))
    return tuple(np.concatenate(arrays) for arrays in zip(*parts))
