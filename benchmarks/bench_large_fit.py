"""Ten million rows: the orchard model fitted on a table that is never in memory at once.

Run: python benchmarks/bench_large_fit.py [--rows 10000000] [--chunk 1000000]

The orchard's signal table (six tours) is tiled, with a little noise, into
``--rows`` rows, made one chunk of ``--chunk`` rows at a time (as
``pandas.read_csv(..., chunksize=...)`` would read them); each repetition
of a tour is its own sequence, and tours run on across chunk boundaries.
:func:`skautomata.automaton.fit_partitioned` fits the paper's pipeline
(quantiser on the first 100,000 rows, the automaton's counts chunk by
chunk) at a fixed output weight. It prints the fit time and the peak
resident memory of this process, and, for scale, the time of one chunk's
in-memory fit with the same pipeline (the cost grows linearly in the rows)
and with the pipeline's defaults (``output_weight="auto"``: weight, temporal
strength and back-off chosen on held-out folds), as a ratio to the fixed one.
Targets: 10^7 rows x 5 signals in at most 30 s and 2 GB; the default
in-memory fit at most 1.3x the fixed one.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np
from sklearn.base import clone

from skautomata.automaton import fit_partitioned
from skautomata.datasets import load_orchard_signals
from skautomata.orchard import make_orchard_pipeline


def _chunks(base, rows, chunk, seed=0):
    """``rows`` rows of the tiled orchard table, ``chunk`` at a time."""
    rng = np.random.default_rng(seed)
    signals = ["y_gp", "y_o", "y_ls", "y_fs", "y_vp"]
    spread = base[signals].std().to_numpy()
    n = len(base)
    for start in range(0, rows, chunk):
        index = np.arange(start, min(start + chunk, rows))
        part = base.iloc[index % n].reset_index(drop=True)
        part[signals] = part[signals].to_numpy() + rng.normal(0, 0.01, (len(part), 5)) * spread
        part["tour_id"] = part["tour_id"].to_numpy() + 100 * (index // n)  # each copy a tour
        yield part


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=lambda v: int(float(v)), default=10_000_000)
    parser.add_argument("--chunk", type=lambda v: int(float(v)), default=1_000_000)
    args = parser.parse_args(argv)
    data = load_orchard_signals(as_frame=True)
    base = data.frame[["tour_id", "moving", "zone", "y_gp", "y_o", "y_ls", "y_fs", "y_vp"]]
    pipeline = make_orchard_pipeline(output_weight=0.3, temporal_strength=1.0)
    print(f"{args.rows:,} rows x 5 signals in chunks of {args.chunk:,}; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t0 = time.perf_counter()
    model = fit_partitioned(clone(pipeline), _chunks(base, args.rows, args.chunk),
                            target="zone", sequence="tour_id")
    fit_time = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"fit_partitioned: {fit_time:.1f} s, peak resident memory {peak:.0f} MB "
          f"({before:.0f} MB before the fit)")
    one = next(_chunks(base, args.chunk, args.chunk))

    def in_memory(model):
        t0 = time.perf_counter()
        model.fit(one.drop(columns=["zone", "tour_id"]), one["zone"],
                  stochasticautomatonclassifier__sequence_ids=one["tour_id"])
        return time.perf_counter() - t0

    # alternated, the least of two each: the first large fit of a process pays for its memory
    times = [in_memory(clone(model)) for model in (pipeline, make_orchard_pipeline()) * 2]
    chunk_time, default_time = min(times[0::2]), min(times[1::2])
    print(f"for scale, one in-memory fit of {args.chunk:,} rows: {chunk_time:.2f} s "
          f"(x {args.rows / args.chunk:.0f} chunks = {chunk_time * args.rows / args.chunk:.1f} s)")
    print(f"the same rows with the defaults (output_weight='auto'): {default_time:.2f} s, "
          f"{default_time / chunk_time:.2f}x the fixed-weight fit (target <= 1.3x)")
    steps = model[-1].transition_matrix_.shape
    print(f"fitted: {steps[1]} states, {steps[0]} input values")


if __name__ == "__main__":
    main()
