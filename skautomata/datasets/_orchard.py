"""Simulate a full tractor tour of the orchard: synchronised laser and stereo frames."""

from __future__ import annotations

import numpy as np
from sklearn.utils import check_random_state

from ._laser import scan_angles, simulate_laser_scan
from ._recording import SensorRecording
from ._stereo import simulate_stereo_cloud
from ._tour import make_tour
from ._world import SEASONS, make_orchard_world


#: Largest recording (scans, clouds and their labels) the simulator builds, in bytes.
MAX_RECORDING_BYTES = 16 * 2**30


def _check_recording_size(n_frames, n_beams, n_cloud_points):
    """Refuse a recording that would not fit in memory, naming the parameter to reduce."""
    per_frame = {"laser_resolution": n_beams * 9.0,           # float64 range + int8 label
                 "n_cloud_points": n_cloud_points * 25.0}     # 3 float64 + int8 label
    total = n_frames * sum(per_frame.values())
    if total > MAX_RECORDING_BYTES:
        biggest = max(per_frame, key=per_frame.get)
        raise ValueError(
            f"the recording would take {total / 2**30:.3g} GiB (at most "
            f"{MAX_RECORDING_BYTES / 2**30:.3g}): reduce n_frames={n_frames} or {biggest} "
            f"({n_beams} beams, {n_cloud_points} cloud points per frame)")


def simulate_orchard_tour(random_state=0, *, n_frames=2281, season="summer", n_people=6,
                          laser_noise=0.02, laser_resolution=1.0, max_range=8.0,
                          laser_height=0.7, n_cloud_points=5000, stereo_noise=0.004,
                          stereo_dropout=0.05, stereo_degradation=0.0, stereo_max_range=15.0,
                          camera_height=1.5, missing_tree_rate=0.3, n_stops=5,
                          pose_noise=(0.02, 0.005), world=None, sequence_id=0):
    """Raw sensor recording of a tractor touring the orchard of the paper's Fig. 2.

    The tour goes garage -> road (zone 1) -> headland (2) -> a lane of the
    dense apple block (3) -> along the back fence (2) -> a lane of the sparse
    pear block (4) -> headland (2) -> back road home (1), at 1-2 m/s with
    stops. Each frame holds a 180-degree laser scan and a stereo point cloud,
    taken from the true pose; the recorded pose carries GPS-like noise.

    Parameters
    ----------
    random_state : int, RandomState instance or None, default=0
        Seeds the world (tree jitter, missing trees, people), the tour
        (stops, pose noise) and the sensors.
    n_frames : int, default=2281
        Number of synchronised observations (the paper's data set has 2,281).
    season : {"summer", "spring", "autumn", "winter"}, default="summer"
        Foliage density and size.
    n_people : int, default=6
        People standing or walking near the route.
    laser_noise : float, default=0.02
        Standard deviation of the laser range noise, metres.
    laser_resolution : float, default=1.0
        Degrees between beams (0.5 or 1 on the paper's scanner).
    max_range : float, default=8.0
        Laser maximum range; beams without return read exactly this.
    laser_height : float, default=0.7
        Height of the scan plane, metres.
    n_cloud_points : int, default=5000
        Pixel rays per stereo frame; clouds hold somewhat fewer points.
    stereo_noise : float, default=0.004
        Stereo range noise ``sigma = stereo_noise * range**2``.
    stereo_dropout : float, default=0.05
        Base drop-out probability of a stereo pixel.
    stereo_degradation : float in [0, 1], default=0.0
        Light/weather degradation of the stereo camera.
    stereo_max_range : float, default=15.0
    camera_height : float, default=1.5
    missing_tree_rate : float, default=0.3
        Fraction of missing trees in the sparse block.
    n_stops : int, default=5
        Stops on the way (the tractor also stands still at start and end).
    pose_noise : (float, float), default=(0.02, 0.005)
        Noise of the recorded position (m) and heading (rad).
    world : OrchardWorld, optional
        Use this world (and its route) instead of the default map; ``season``,
        ``n_people`` and ``missing_tree_rate`` then do not apply.
    sequence_id : int or str, default=0
        Written to every frame's ``sequence_id``.

    Returns
    -------
    recording : SensorRecording
        ``zone`` holds the true zone (1 open field, 2 headland, 3 dense trees,
        4 sparse trees), ``moving`` the motion input (1 moving, 0 still),
        ``cloud_labels`` / ``scan_labels`` what each point or beam hit.
        ``meta["world"]`` is the :class:`OrchardWorld` and
        ``meta["true_pose"]`` the pose the sensors were simulated from (meta
        is copied, not sliced, when frames are selected with ``rec[...]``).

    Examples
    --------
    >>> from skautomata.datasets import simulate_orchard_tour
    >>> rec = simulate_orchard_tour(random_state=0, n_frames=60, n_cloud_points=500)
    >>> len(rec), rec.scans.shape[1], sorted(set(rec.zone.tolist()))
    (60, 181, [1, 2, 3, 4])
    """
    if season not in SEASONS:
        raise ValueError(f"season must be one of {sorted(SEASONS)}, got {season!r}")
    for name, value in (("n_people", n_people), ("n_cloud_points", n_cloud_points),
                        ("n_stops", n_stops)):
        if int(value) != value or value < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {value}")
    if int(n_frames) != n_frames or n_frames < 2:
        raise ValueError(f"n_frames must be an integer >= 2, got {n_frames}")
    if laser_noise < 0 or stereo_noise < 0:
        raise ValueError("laser_noise and stereo_noise must be >= 0")
    if max_range <= 0 or laser_height <= 0:
        raise ValueError("max_range and laser_height must be positive")
    try:
        angles = scan_angles(laser_resolution)
    except ValueError as exc:
        raise ValueError(f"laser_resolution: {exc}") from None
    _check_recording_size(int(n_frames), len(angles), int(n_cloud_points))
    rng = check_random_state(random_state)
    if world is None:
        world = make_orchard_world(season=season, n_people=n_people,
                                   missing_tree_rate=missing_tree_rate, random_state=rng)
    tour = make_tour(world.route, world.route_speed, n_frames=n_frames, n_stops=n_stops,
                     pose_noise=pose_noise, random_state=rng)
    seed = int(rng.randint(2 ** 31 - 1))
    n = int(n_frames)
    scans = np.empty((n, len(angles)))
    scan_labels = np.empty((n, len(angles)), dtype=np.int8)
    clouds, cloud_labels = [], []
    for i in range(n):
        pose = tour.true_pose[i]
        t = tour.time[i]
        scans[i], scan_labels[i] = simulate_laser_scan(
            world, pose, angles=angles, max_range=max_range, laser_height=laser_height,
            noise=laser_noise, time=t, seed=seed, frame=i, random_state=rng)
        pts, lab = simulate_stereo_cloud(
            world, pose, n_points=n_cloud_points, camera_height=camera_height,
            max_range=stereo_max_range, noise=stereo_noise, dropout=stereo_dropout,
            degradation=stereo_degradation, time=t, seed=seed, frame=i, random_state=rng)
        clouds.append(pts)
        cloud_labels.append(lab)
    zone = world.zone_at(tour.true_pose[:, :2])
    meta = {
        "source": "simulate_orchard_tour",
        "season": world.meta.get("season", season),
        "world": world,
        "true_pose": tour.true_pose,
        "camera_height": camera_height,
        "laser_noise": laser_noise,
        "stereo_noise": stereo_noise,
        "stereo_degradation": stereo_degradation,
        "frame_rate": (n - 1) / tour.time[-1],
    }
    return SensorRecording(time=tour.time, scans=scans, scan_angles=angles,
                           max_range=float(max_range), clouds=clouds, pose=tour.pose,
                           speed=tour.speed, laser_height=float(laser_height), zone=zone,
                           moving=tour.moving, cloud_labels=cloud_labels,
                           scan_labels=scan_labels, sequence_id=np.full(n, sequence_id),
                           meta=meta)
