"""Time the default orchard tour against the 60 s target (one core).

Run with ``python benchmarks/bench_simulator.py``. The first call compiles
the numba kernels (cached on disk afterwards); it is timed separately.
"""

import time

import numpy as np

from skautomata.datasets import simulate_orchard_tour

TARGET_SECONDS = 60.0


def main():
    t0 = time.perf_counter()
    simulate_orchard_tour(random_state=1, n_frames=5, n_cloud_points=100)
    warm = time.perf_counter() - t0

    t0 = time.perf_counter()
    rec = simulate_orchard_tour(random_state=0)
    elapsed = time.perf_counter() - t0

    n_points = np.array([len(c) for c in rec.clouds])
    zone = rec.zone
    edges = np.flatnonzero(np.diff(zone)) + 1
    runs = [(int(zone[s]), int(e - s))
            for s, e in zip(np.r_[0, edges], np.r_[edges, len(zone)])]
    print(f"compile + warm-up          : {warm:6.2f} s")
    print(f"default tour               : {len(rec)} frames, {rec.n_beams} beams/scan, "
          f"{rec.time[-1]:.0f} s of driving at {rec.meta['frame_rate']:.2f} Hz")
    print(f"points per cloud           : min {n_points.min()}, median "
          f"{int(np.median(n_points))}, max {n_points.max()}")
    print(f"zone runs (zone, frames)   : {runs}")
    print(f"simulation time            : {elapsed:6.2f} s  (target {TARGET_SECONDS:.0f} s: "
          f"{'OK' if elapsed < TARGET_SECONDS else 'TOO SLOW'})")


if __name__ == "__main__":
    main()
