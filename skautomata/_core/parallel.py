"""One batch call on several cores: the sequences cut into chunks, one thread per chunk.

The kernels release the GIL (``nogil=True``), and sequences are independent,
so each thread runs the same kernel on its own contiguous run of sequences
and writes its rows of the outputs, allocated once. Results equal one call
over all sequences.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from joblib import effective_n_jobs

from .kernels import allocate_outputs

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


def over_sequences(kernel, frame_of, V, starts, model, n_jobs=None, **options):
    """``kernel`` over every sequence, the sequences spread over threads.

    ``kernel`` is :func:`forward_filter`, :func:`forward_backward` or
    :func:`viterbi`; ``frame_of(lo, hi)`` makes the :class:`Frame` of steps
    ``lo:hi``, so each thread encodes its own steps too. Every array a kernel
    returns has a row per step or a row per sequence, so each thread writes
    its rows of arrays allocated once. ``n_jobs`` as in joblib (None: 1,
    -1: all cores); one sequence, or too few steps per thread, runs in the
    calling thread.

    Returns
    -------
    out : tuple of ndarray
        What ``kernel`` returns for all steps.
    log_scale : ndarray of shape (n_steps,) or None
        The frames' per-step log scale (None when they have none).
    unseen : float
        The share of steps whose output was never seen in training.
    """
    n_jobs = effective_n_jobs(n_jobs)
    n_steps = int(starts[-1])
    n_sequences = len(starts) - 1
    n_jobs = min(n_jobs, n_sequences, max(1, n_steps // _MIN_STEPS_PER_JOB))
    if n_jobs <= 1:
        frame = frame_of(0, n_steps)
        return (kernel(frame.W, V, starts, frame.O, model, **options), frame.log_scale,
                frame.unseen)
    chunks = sequence_chunks(starts, n_jobs)
    out = allocate_outputs(kernel, n_steps, n_sequences, int(model.P0.shape[0]),
                           **{k: v for k, v in options.items()
                              if k in ("want_loglik", "store_predicted")})

    def run(chunk):
        a, b = chunk
        lo, hi = starts[a], starts[b]
        frame = frame_of(lo, hi)
        # each output has a row per step or per sequence (the same slice when every sequence
        # is one step), or none when not asked for
        part = tuple(array[lo:hi] if len(array) == n_steps
                     else array[a:b] if len(array) == n_sequences else array
                     for array in out)
        kernel(frame.W, V[lo:hi], starts[a:b + 1] - lo, frame.O, model, out=part, **options)
        return frame.log_scale, frame.unseen * (hi - lo)

    with ThreadPoolExecutor(max_workers=len(chunks)) as pool:
        parts = list(pool.map(run, chunks))
    scales = [scale for scale, _ in parts]
    log_scale = None if all(x is None for x in scales) else np.concatenate(scales)
    return out, log_scale, sum(u for _, u in parts) / max(n_steps, 1)
