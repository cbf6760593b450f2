"""Per-frame time of the five perception signals against the 14 ms budget.

The laser runs at about 70 Hz, so all five signals of one frame -- a 361-beam
scan (0.5 degree over 180 degrees) and a 20,000-point stereo cloud -- must be
computed within 14 ms on one core. Frames come from the orchard simulator, one
per zone run, their clouds resampled to exactly 20,000 points.

Run with ``python benchmarks/bench_perception.py [--repeats N]``. The first
call compiles the numba kernels (cached on disk afterwards); it is not timed.
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")       # one core, BLAS included
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from skautomata.datasets import simulate_orchard_tour  # noqa: E402
from skautomata.perception import PerceptionSignals  # noqa: E402
from skautomata.perception._base import _frame_items  # noqa: E402
from skautomata.perception._frame import frame_signals  # noqa: E402

BUDGET_MS = 14.0
N_POINTS = 20_000


def bench_frames(n_frames=24, seed=0):
    """Frames spread over the tour: 361 beams, clouds of exactly N_POINTS."""
    rec = simulate_orchard_tour(random_state=seed, n_frames=n_frames, laser_resolution=0.5,
                                n_cloud_points=N_POINTS + N_POINTS // 2)
    rng = np.random.default_rng(seed)
    for i, cloud in enumerate(rec.clouds):
        pick = rng.choice(len(cloud), N_POINTS, replace=len(cloud) < N_POINTS)
        rec.clouds[i] = cloud[pick]
        rec.cloud_labels[i] = rec.cloud_labels[i][pick]
    return rec


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args(argv)

    rec = bench_frames()
    signals = PerceptionSignals().fit(rec)
    signals.transform(rec[:2])                          # compile / load the kernels
    items = _frame_items([rec])
    names, cfg, models = signals._names(), signals._cfg_, signals.class_models_
    seed = signals._seed()

    core = []
    for _ in range(args.repeats):
        for item in items:
            t0 = time.perf_counter()
            frame_signals(item, names, cfg, models, seed)
            core.append(time.perf_counter() - t0)
    frames = [rec[i] for i in range(len(rec))]
    api = []
    for _ in range(args.repeats):
        for one in frames:
            t0 = time.perf_counter()
            signals.transform(one)
            api.append(time.perf_counter() - t0)
    core_ms, api_ms = 1e3 * np.median(core), 1e3 * np.median(api)
    print(f"frames                      : {len(rec)} ({rec.n_beams} beams, "
          f"{N_POINTS} points), zones {sorted(set(rec.zone.tolist()))}, "
          f"{args.repeats} repeats")
    print(f"five signals, frame kernel  : median {core_ms:6.2f} ms, p90 "
          f"{1e3 * np.percentile(core, 90):6.2f} ms, ratio to {BUDGET_MS:.0f} ms budget "
          f"{core_ms / BUDGET_MS:.2f}")
    print(f"five signals, transform(1)  : median {api_ms:6.2f} ms, ratio "
          f"{api_ms / BUDGET_MS:.2f}  (includes container checks)")
    for name in names:
        one = PerceptionSignals(signals=[name]).fit(rec)
        t = []
        for item in items * 5:
            t0 = time.perf_counter()
            frame_signals(item, (name,), one._cfg_, getattr(one, "class_models_", None), seed)
            t.append(time.perf_counter() - t0)
        print(f"  {name:<4} alone              : median {1e3 * np.median(t):6.2f} ms")
    print("real time" if core_ms < BUDGET_MS else "TOO SLOW for real time")


if __name__ == "__main__":
    main()
