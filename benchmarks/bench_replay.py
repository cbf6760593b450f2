"""What a replay of a ROS bag costs per frame, against its peers measured in the same run.

Run: python benchmarks/bench_replay.py [--frames 120] [--repeats 3]

A simulated orchard tour is written to a ROS 2 bag (sqlite3 and mcap storage:
LaserScan, PointCloud2 and Odometry per frame, with rosbags' writer) and the
same run times:

* ``load_rosbag`` against rosbags' ``AnyReader`` deserialising the same
  messages and nothing more (the cost of turning them into a recording);
* ``replay_log`` of the orchard model file (the built-in table's tours 1-5)
  against its parts: the perception on the recording, and the model's batch
  ``predict_proba`` on the same signals (the frame-by-frame observer's cost
  over the batch filter);
* the frames replayed per second, against a 10 Hz laser (the real-time margin).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from rosbag_writer import write_bag  # noqa: E402

from skautomata.datasets import (load_orchard_signals, load_rosbag,  # noqa: E402
                                 simulate_orchard_tour)
from skautomata.inference import replay_log, save_model  # noqa: E402
from skautomata.orchard import make_orchard_pipeline  # noqa: E402
from skautomata.perception import PerceptionSignals  # noqa: E402

COLUMNS = ["y_gp", "y_o", "y_ls", "y_fs", "y_vp", "moving"]
TOPICS = {"cloud_topic": "/cloud", "odom_topic": "/odom"}


def _median_time(run, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return result, float(np.median(times))


def _deserialise_only(bag):
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(bag)]) as reader:
        return sum(1 for c, _, raw in reader.messages() if reader.deserialize(raw, c.msgtype))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)

    data = load_orchard_signals(as_frame=True)
    X = data.data.assign(moving=data.moving)
    train = data.sequence_id != 0
    model = make_orchard_pipeline(adjacency=None, output_weight=1.0)
    model.fit(X[train], data.target[train],
              stochasticautomatonclassifier__sequence_ids=data.sequence_id[train])
    tour = simulate_orchard_tour(0, n_frames=args.frames)
    n = len(tour)
    with tempfile.TemporaryDirectory() as tmp:
        model_file = save_model(model, Path(tmp) / "orchard.npz")
        print(f"{n} frames of a simulated tour ({tour.n_beams} beams, "
              f"{np.mean([len(c) for c in tour.clouds]):.0f} cloud points per frame), "
              f"median of {args.repeats}")
        for storage in ("sqlite3", "mcap"):
            bag = write_bag(tour, Path(tmp) / storage, storage=storage)
            _, t_peer = _median_time(lambda: _deserialise_only(bag), args.repeats)
            rec, t_load = _median_time(lambda: load_rosbag(bag, **TOPICS,
                                                           laser_height=tour.laser_height),
                                       args.repeats)
            print(f"  {storage}: load_rosbag {1e3 * t_load / n:.2f} ms/frame, "
                  f"AnyReader deserialising only {1e3 * t_peer / n:.2f} ms/frame "
                  f"(ratio {t_load / t_peer:.2f})")
        options = {"laser_height": tour.laser_height}
        result, t_replay = _median_time(
            lambda: replay_log(model_file, bag, bag_options=options, **TOPICS), args.repeats)
        perception = PerceptionSignals(add_moving=True)
        signals, t_perception = _median_time(lambda: perception.fit_transform(rec),
                                             args.repeats)
        frame = pd.DataFrame(signals, columns=COLUMNS)
        proba, t_batch = _median_time(lambda: model.predict_proba(frame), args.repeats)
        t_online = t_replay - t_load - t_perception
        agree = np.allclose(result.filter(regex="^p_").to_numpy(), proba, atol=1e-9)
        print(f"  replay_log {1e3 * t_replay / n:.2f} ms/frame: perception "
              f"{1e3 * t_perception / n:.2f}, reading {1e3 * t_load / n:.2f}, the rest "
              f"(observer frame by frame, tables) {1e3 * t_online / n:.3f}; batch "
              f"predict_proba {1e3 * t_batch / n:.3f} ms/frame (ratio "
              f"{t_online / t_batch:.1f}); beliefs agree with the batch: {agree}")
        print(f"  {n / t_replay:.0f} frames/s replayed: {n / t_replay / 10:.1f} x a 10 Hz laser")


if __name__ == "__main__":
    main()
