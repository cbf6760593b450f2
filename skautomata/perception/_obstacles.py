"""Signal y_o, obstacles (Sec. 2.3.2)."""

from __future__ import annotations

import numpy as np

from ._base import FrameSignalTransformer
from ._geometry import cell_index, n_cells


def obstacle_grid(coords, *, x_range, y_range, voxel_size, max_height, d_max):
    """Boolean voxel grid of points at least ``d_max`` above the plane.

    ``coords`` are the points' plane coordinates ``(a, b, h)`` (forward, left,
    height; see :func:`plane_coordinates`). Voxels are cubes of side
    ``voxel_size`` over the window ``x_range x y_range x [0, max_height)``.
    """
    a, b, h = coords
    keep = (h >= d_max) & (h < max_height)
    nx, ny = n_cells(x_range, voxel_size), n_cells(y_range, voxel_size)
    nz = n_cells((0.0, max_height), voxel_size)
    ix = cell_index(a[keep], x_range[0], voxel_size, nx)
    iy = cell_index(b[keep], y_range[0], voxel_size, ny)
    iz = cell_index(h[keep], 0.0, voxel_size, nz)
    inside = (ix >= 0) & (iy >= 0) & (iz >= 0)
    grid = np.zeros(nx * ny * nz, dtype=bool)
    grid[(ix[inside] * ny + iy[inside]) * nz + iz[inside]] = True
    return grid.reshape(nx, ny, nz)


class ObstacleSignal(FrameSignalTransformer):
    """Obstacles ``y_o``: occupied voxels above the ground plane (Sec. 2.3.2).

    Stereo points and (with ``use_laser``) laser returns are put into a 3-D
    voxel grid aligned with the frame's RANSAC ground plane; a voxel is
    occupied when it holds a point whose height above the plane is at least
    ``d_max``. The signal is the number of occupied voxels.

    Parameters
    ----------
    voxel_size : float, default=0.25
        Side of a voxel in metres.
    x_range : tuple of float, default=(0.0, 10.0)
        Forward extent of the grid, metres.
    y_range : tuple of float, default=(-8.0, 8.0)
        Lateral extent of the grid, metres.
    max_height : float, default=3.0
        Top of the grid above the plane, metres.
    d_max : float, default=0.2
        ``D_max``: minimal height of an obstacle point; RANSAC inlier distance.
    n_iter : int, default=100
        RANSAC hypotheses per frame.
    max_tilt : float, default=25.0
        Plane hypotheses tilted more than this (degrees) are rejected.
    min_inliers : int, default=30
        Minimal inliers of a plane.
    use_laser : bool, default=True
        Add the laser returns (at the laser height) to the stereo points.
    random_state : int, RandomState instance or None, default=0
        Seeds RANSAC (same seed for every frame).
    n_jobs : int, default=None
        Parallel jobs over chunks of frames (joblib).

    Attributes
    ----------
    feature_names_out_ : ndarray of str
        ``["y_o"]``.

    Notes
    -----
    When a frame's cloud admits no plane (empty, too few points), heights are
    taken above the nominal ground ``z = 0`` of the vehicle frame, so laser
    obstacles still count; a frame with no points at all gives 0.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import SensorRecording
    >>> from skautomata.perception import ObstacleSignal
    >>> box = np.array([[5.1, 0.1, 1.1], [5.2, 0.2, 1.2], [6.1, 0.1, 1.1]])
    >>> rec = SensorRecording(time=np.zeros(1), scans=np.full((1, 181), 8.0),
    ...                       scan_angles=np.linspace(-np.pi / 2, np.pi / 2, 181),
    ...                       max_range=8.0, clouds=[box])
    >>> ObstacleSignal().fit_transform(rec)
    array([[2.]])
    """

    _signal_names = ("y_o",)

    def __init__(self, *, voxel_size=0.25, x_range=(0.0, 10.0), y_range=(-8.0, 8.0),
                 max_height=3.0, d_max=0.2, n_iter=100, max_tilt=25.0, min_inliers=30,
                 use_laser=True, random_state=0, n_jobs=None):
        self.voxel_size = voxel_size
        self.x_range = x_range
        self.y_range = y_range
        self.max_height = max_height
        self.d_max = d_max
        self.n_iter = n_iter
        self.max_tilt = max_tilt
        self.min_inliers = min_inliers
        self.use_laser = use_laser
        self.random_state = random_state
        self.n_jobs = n_jobs
