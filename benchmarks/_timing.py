"""Timing helpers shared by the benchmark scripts (run from this folder, which Python puts on
the path of a script)."""

from __future__ import annotations

import time

import numpy as np

#: One frame of a 70 Hz laser, in microseconds.
FRAME_BUDGET_US = 1e6 / 70


def median_time(fn, repeats):
    """Median seconds of ``repeats`` calls of ``fn()``, after one warm-up call (compiled
    kernels load from the disk cache)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def interleaved_medians(fns: dict, repeats):
    """Median seconds of each ``fns[name]()`` over ``repeats`` rounds that call every one in
    turn (after one warm-up call each), so that a slow spell of a shared machine falls on all
    of them alike."""
    for fn in fns.values():
        fn()
    times = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    return {name: float(np.median(t)) for name, t in times.items()}


def per_update_us(update, rows, repeats=5):
    """Median over ``repeats`` passes of the mean time of one update, in microseconds."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for row in rows:
            update(row)
        times.append((time.perf_counter() - start) / len(rows) * 1e6)
    return float(np.median(times))
