"""Synthetic frames with analytic answers for the perception tests."""

import numpy as np
from skautomata.datasets import SensorRecording
from skautomata.datasets._recording import HIT_FOLIAGE, HIT_NOTHING, HIT_STRUCTURE

ANGLES = np.linspace(-np.pi / 2, np.pi / 2, 361)
MAX_RANGE = 8.0


def flat_ground(n, rng, *, noise=0.02, extent=((0.0, 10.0), (-5.0, 5.0))):
    (x0, x1), (y0, y1) = extent
    return np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n),
                            rng.normal(0.0, noise, n)])


def grid_ground(step=0.25, extent=((0.0, 10.0), (-5.0, 5.0))):
    """One point at the centre of every cell of the default window."""
    (x0, x1), (y0, y1) = extent
    a, b = np.meshgrid(np.arange(x0 + step / 2, x1, step), np.arange(y0 + step / 2, y1, step))
    return np.column_stack([a.ravel(), b.ravel(), np.zeros(a.size)])


def wall_scan(distance=4.0, noise=0.005, rng=None):
    """Ranges to the wall ``x = distance`` (beams pointing away read max range)."""
    rng = rng or np.random.default_rng(0)
    cos = np.cos(ANGLES)
    r = np.where(cos > 1e-9, distance / np.maximum(cos, 1e-9), np.inf)
    r = r + rng.normal(0, noise, r.shape)
    return np.where(r < MAX_RANGE, r, MAX_RANGE)


def foliage_scan(rng, centres=((3.0, 1.5), (3.5, -1.5), (5.0, 0.0)), radius=1.2,
                 mean_depth=0.3, pass_prob=0.2):
    """Beams entering leafy crowns stop at a random depth or pass through."""
    ranges = np.full(ANGLES.shape, MAX_RANGE)
    labels = np.full(ANGLES.shape, HIT_NOTHING)
    d = np.column_stack([np.cos(ANGLES), np.sin(ANGLES)])
    for cx, cy in centres:
        t = d @ np.array([cx, cy])
        miss2 = cx * cx + cy * cy - t * t
        inside = (miss2 < radius**2) & (t > 0)
        half = np.sqrt(np.maximum(radius**2 - miss2, 0.0))
        entry, exit_ = t - half, t + half
        depth = rng.exponential(mean_depth, ANGLES.shape)
        stop = inside & (entry + depth < exit_) & (rng.random(ANGLES.shape) > pass_prob)
        r = np.where(stop, entry + depth, MAX_RANGE)
        closer = r < ranges
        ranges = np.where(closer, r, ranges)
        labels = np.where(closer & stop, HIT_FOLIAGE, labels)
    return ranges, labels


def make_recording(scans, clouds, **extra):
    scans = np.atleast_2d(np.asarray(scans, dtype=float))
    return SensorRecording(time=np.arange(len(scans), dtype=float), scans=scans,
                           scan_angles=ANGLES, max_range=MAX_RANGE, clouds=list(clouds),
                           **extra)


def scene_recording(n_frames=24, seed=0, n_points=3000):
    """Alternating open / foliage / fence frames with zones 1, 3, 2 and labels."""
    rng = np.random.default_rng(seed)
    scans, clouds, zones, labels = [], [], [], []
    for i in range(n_frames):
        kind = i % 3
        ground = flat_ground(n_points, rng)
        if kind == 0:
            scan = np.full(ANGLES.shape, MAX_RANGE)
            lab = np.full(ANGLES.shape, HIT_NOTHING)
            cloud = ground
        elif kind == 1:
            scan, lab = foliage_scan(rng)
            crowns = rng.normal([4.0, 0.0, 1.8], [1.5, 2.0, 0.5], (n_points // 2, 3))
            cloud = np.vstack([ground, crowns])
        else:
            scan = wall_scan(6.0, rng=rng)
            lab = np.where(scan < MAX_RANGE, HIT_STRUCTURE, HIT_NOTHING)
            y = rng.uniform(-5, 5, n_points // 2)
            fence = np.column_stack([np.full(y.shape, 6.1), y, rng.uniform(0.3, 1.5, y.shape)])
            cloud = np.vstack([ground, fence])
        scans.append(scan)
        clouds.append(cloud)
        zones.append((1, 3, 2)[kind])
        labels.append(lab)
    zones = np.array(zones)
    return make_recording(np.array(scans), clouds, zone=zones,
                          moving=np.ones(n_frames, dtype=int),
                          scan_labels=np.array(labels),
                          sequence_id=np.arange(n_frames) // 6)

