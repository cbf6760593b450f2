"""The simulated laser scanner: a horizontal fan of beams cast into the world."""

from __future__ import annotations

import numpy as np
from sklearn.utils import check_random_state

from ._raycast import cast_scan
from ._recording import HIT_FOLIAGE


#: Most beams a simulated scan may have (real scanners have a few thousand).
MAX_BEAMS = 1_000_000


def scan_angles(resolution_deg=1.0, field_of_view_deg=180.0):
    """Beam directions of a scanner, radians, centred on straight ahead.

    Parameters
    ----------
    resolution_deg : float, default=1.0
        Angle between beams; the paper's scanner offers 0.5 or 1 degree.
    field_of_view_deg : float, default=180.0

    Returns
    -------
    angles : ndarray of shape (n_beams,)
        From ``-fov / 2`` to ``+fov / 2`` inclusive.

    Examples
    --------
    >>> from skautomata.datasets import scan_angles
    >>> scan_angles(1.0).shape, scan_angles(0.5).shape
    ((181,), (361,))
    """
    if resolution_deg <= 0 or field_of_view_deg <= 0 or field_of_view_deg > 360:
        raise ValueError("resolution_deg must be positive and field_of_view_deg in (0, 360]")
    n_float = round(field_of_view_deg / resolution_deg) + 1
    if n_float > MAX_BEAMS:
        raise ValueError(f"resolution_deg={resolution_deg!r} is too small: {n_float:.3g} beams "
                         f"per scan (at most {MAX_BEAMS:,})")
    n = int(n_float)
    half = np.deg2rad(field_of_view_deg) / 2
    return np.linspace(-half, half, n)


def simulate_laser_scan(world, pose, *, angles=None, max_range=8.0, laser_height=0.7,
                        noise=0.0, time=0.0, seed=0, frame=0, random_state=None):
    """One laser scan from ``pose`` in ``world``.

    Beams are cast exactly against circles (trunks, posts, people, crown
    cross-sections at ``laser_height``) and segments (fences, walls). Crowns
    are permeable: a beam entering a crown travels an exponentially
    distributed depth (rate ``density`` per metre) before it returns, and
    passes through if that depth is longer than its chord through the crown.

    Parameters
    ----------
    world : OrchardWorld
    pose : array-like of shape (3,)
        ``(x, y, heading)`` of the laser in the world frame.
    angles : ndarray of shape (n_beams,), optional
        Beam directions relative to the heading; default :func:`scan_angles`.
    max_range : float, default=8.0
    laser_height : float, default=0.7
        Height of the scan plane above the ground, metres.
    noise : float, default=0.0
        Standard deviation of the Gaussian range noise of a return, metres.
    time : float, default=0.0
        Where the people are.
    seed, frame : int, default=0
        Keys of the foliage and fence permeability draws.
    random_state : int, RandomState instance or None
        Generator of the range noise.

    Returns
    -------
    ranges : ndarray of shape (n_beams,)
        ``max_range`` exactly where a beam has no return.
    labels : ndarray of shape (n_beams,) of int8
        ``HIT_*`` code of what each beam hit.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import OrchardWorld, simulate_laser_scan
    >>> w = OrchardWorld(trunks=[[5.0, 0.0, 0.5, 2.0]])
    >>> r, lab = simulate_laser_scan(w, (0.0, 0.0, 0.0), angles=np.array([0.0, 1.0]))
    >>> r.round(3).tolist(), lab.tolist()
    ([4.5, 8.0], [2, 0])
    """
    if max_range <= 0:
        raise ValueError(f"max_range must be positive, got {max_range}")
    if noise < 0:
        raise ValueError(f"noise must be >= 0, got {noise}")
    angles = scan_angles() if angles is None else np.ascontiguousarray(angles, dtype=float)
    x, y, heading = (float(v) for v in pose)
    geo = world.laser_geometry(laser_height, t=time)
    ranges, labels = cast_scan(x, y, heading, angles, float(max_range), *geo,
                               int(seed), int(frame), HIT_FOLIAGE)
    if noise > 0:
        rng = check_random_state(random_state)
        hit = labels > 0
        noisy = ranges[hit] + noise * rng.standard_normal(int(hit.sum()))
        # a noisy return stays a return: keep it just inside the range
        ranges[hit] = np.clip(noisy, 0.0, np.nextafter(max_range, 0.0))
    return ranges, labels
