"""The simulated stereo camera: a noisy 3-D point cloud of the field of view.

Rays through random pixels are cast in 3-D against the ground height field,
trunks, crowns, people, posts, fences and walls. The range of each point is
blurred along its ray with a standard deviation growing with the square of
the distance, as for stereo triangulation (``sigma = noise * range**2``);
points drop out at random, more often far away; ``degradation`` (bad light or
weather) makes both worse and shortens the useful range.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils import check_random_state

from ._raycast import cast_camera
from ._recording import HIT_FOLIAGE, HIT_GROUND


def camera_rays(n_rays, *, hfov_deg=66.0, vfov_deg=50.0, pitch_deg=15.0, random_state=None):
    """Unit directions of rays through uniformly random pixels, vehicle frame.

    Parameters
    ----------
    n_rays : int
    hfov_deg, vfov_deg : float, default=66.0, 50.0
        Horizontal and vertical field of view of the (pinhole) camera.
    pitch_deg : float, default=15.0
        Downward tilt of the optical axis.
    random_state : int, RandomState instance or None

    Returns
    -------
    dirs : ndarray of shape (n_rays, 3)

    Examples
    --------
    >>> from skautomata.datasets._stereo import camera_rays
    >>> d = camera_rays(5, random_state=0)
    >>> d.shape, bool((d[:, 0] > 0).all())
    ((5, 3), True)
    """
    rng = check_random_state(random_state)
    u = rng.uniform(-1, 1, n_rays) * np.tan(np.deg2rad(hfov_deg) / 2)
    v = rng.uniform(-1, 1, n_rays) * np.tan(np.deg2rad(vfov_deg) / 2)
    d = np.column_stack([np.ones(n_rays), u, v])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    p = np.deg2rad(pitch_deg)
    # tilt the optical axis down by the pitch (rotation about the y axis)
    x = d[:, 0] * np.cos(p) + d[:, 2] * np.sin(p)
    z = -d[:, 0] * np.sin(p) + d[:, 2] * np.cos(p)
    return np.column_stack([x, d[:, 1], z])


def simulate_stereo_cloud(world, pose, *, n_points=4000, camera_height=1.5, pitch_deg=15.0,
                          hfov_deg=66.0, vfov_deg=50.0, max_range=15.0, noise=0.004,
                          dropout=0.05, degradation=0.0, time=0.0, seed=0, frame=0,
                          random_state=None):
    """One stereo point cloud seen from ``pose`` in ``world``.

    Parameters
    ----------
    world : OrchardWorld
    pose : array-like of shape (3,)
        ``(x, y, heading)`` of the vehicle in the world frame; the camera sits
        ``camera_height`` above the ground there, looking along the heading.
    n_points : int, default=4000
        Number of pixel rays cast (the cloud has fewer points: sky, drop-outs).
    camera_height, pitch_deg, hfov_deg, vfov_deg : float
        Camera mount and optics.
    max_range : float, default=15.0
        Points farther than this are not triangulated.
    noise : float, default=0.004
        Range noise coefficient: ``sigma = noise * range**2`` metres.
    dropout : float in [0, 1], default=0.05
        Base probability that a pixel gives no point; it grows with range.
    degradation : float in [0, 1], default=0.0
        Light or weather degradation: more noise and drop-outs, shorter range.
    time : float, default=0.0
        Where the people are.
    seed, frame : int
        Keys of the foliage and fence permeability draws.
    random_state : int, RandomState instance or None
        Generator of pixels, noise and drop-outs.

    Returns
    -------
    points : ndarray of shape (m, 3) of float32
        Vehicle frame: x forward, y left, z up, origin on the ground below the mount.
    labels : ndarray of shape (m,) of int8
        ``HIT_*`` code of the surface each point came from.

    Examples
    --------
    >>> from skautomata.datasets import OrchardWorld, simulate_stereo_cloud
    >>> pts, lab = simulate_stereo_cloud(OrchardWorld(), (0.0, 0.0, 0.0), n_points=500,
    ...                                  random_state=0)
    >>> pts.shape[1], set(lab.tolist()) == {1}, bool(abs(pts[:, 2]).max() < 1.0)
    (3, True, True)
    """
    if int(n_points) != n_points or n_points < 0:
        raise ValueError(f"n_points must be a non-negative integer, got {n_points}")
    if not 0.0 <= dropout <= 1.0:
        raise ValueError(f"dropout must be in [0, 1], got {dropout}")
    if not 0.0 <= degradation <= 1.0:
        raise ValueError(f"degradation must be in [0, 1], got {degradation}")
    if noise < 0 or max_range <= 0 or camera_height <= 0:
        raise ValueError("noise must be >= 0 and max_range, camera_height positive")
    rng = check_random_state(random_state)
    x, y, heading = (float(v) for v in pose)
    dirs_v = camera_rays(int(n_points), hfov_deg=hfov_deg, vfov_deg=vfov_deg,
                         pitch_deg=pitch_deg, random_state=rng)
    c, s = np.cos(heading), np.sin(heading)
    dirs_w = np.column_stack([c * dirs_v[:, 0] - s * dirs_v[:, 1],
                              s * dirs_v[:, 0] + c * dirs_v[:, 1], dirs_v[:, 2]])
    z_ground = float(world.ground_height(x, y))
    eff_range = max_range * (1.0 - 0.4 * degradation)
    t, lab = cast_camera(x, y, z_ground + camera_height, np.ascontiguousarray(dirs_w),
                         eff_range, world.ground, *world.camera_geometry(t=time),
                         int(seed), int(frame), HIT_GROUND, HIT_FOLIAGE)
    hit = np.isfinite(t)
    p_drop = dropout + (1 - dropout) * (0.3 * (1 + degradation)) * (t / eff_range) ** 2
    p_drop = np.minimum(p_drop + 0.4 * degradation, 1.0)
    keep = hit & (rng.random_sample(len(t)) >= np.where(hit, p_drop, 1.0))
    t = t[keep]
    sigma = noise * (1.0 + 3.0 * degradation) * t ** 2
    t_noisy = np.maximum(t + sigma * rng.standard_normal(len(t)), 0.05)
    pts = dirs_v[keep] * t_noisy[:, None]
    pts[:, 2] += camera_height
    return pts.astype(np.float32), lab[keep]
