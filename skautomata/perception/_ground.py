"""Signal y_gp, visible ground plane (Sec. 2.3.1)."""

from __future__ import annotations

import numpy as np

from ._base import FrameSignalTransformer
from ._geometry import cell_index, n_cells


def visible_ground(coords, *, x_range, y_range, cell_size, d_max):
    """Number of plane-grid cells holding a point within ``d_max`` of the plane.

    ``coords`` are the points' plane coordinates ``(a, b, h)`` (see
    :func:`plane_coordinates`), or ``None`` when there is no plane (result
    NaN). The grid's first axis runs along the vehicle's forward direction
    projected onto the plane; ``x_range`` and ``y_range`` are the window
    ``[n_0, n_1] x [m_0, m_1]`` in metres.
    """
    if coords is None:
        return np.nan
    a, b, h = coords
    near = np.abs(h) < d_max
    nx, ny = n_cells(x_range, cell_size), n_cells(y_range, cell_size)
    ix = cell_index(a[near], x_range[0], cell_size, nx)
    iy = cell_index(b[near], y_range[0], cell_size, ny)
    inside = (ix >= 0) & (iy >= 0)
    grid = np.zeros(nx * ny, dtype=bool)
    grid[ix[inside] * ny + iy[inside]] = True
    return float(np.count_nonzero(grid))


class GroundPlaneSignal(FrameSignalTransformer):
    """Visible ground plane ``y_gp`` of each frame's stereo cloud (Sec. 2.3.1).

    A RANSAC plane (three non-collinear points per hypothesis, ranked by
    inliers, refined by least squares) is fitted to the cloud; a 2-D grid is
    laid on the plane and the signal is the number of cells that hold a cloud
    point within ``d_max`` of the plane.

    Parameters
    ----------
    cell_size : float, default=0.25
        Side of a ground cell in metres.
    x_range : tuple of float, default=(0.0, 10.0)
        Forward extent of the grid window, metres.
    y_range : tuple of float, default=(-8.0, 8.0)
        Lateral extent of the grid window, metres (positive to the left);
        the default spans the laser's reach to either side.
    d_max : float, default=0.2
        ``D_max``: a point within this distance of the plane is ground, and it
        is also the RANSAC inlier distance.
    n_iter : int, default=100
        RANSAC hypotheses per frame.
    max_tilt : float, default=25.0
        Plane hypotheses tilted more than this (degrees) are rejected.
    min_inliers : int, default=30
        A frame whose best plane has fewer inliers has no plane.
    random_state : int, RandomState instance or None, default=0
        Seeds RANSAC. Every frame uses the same seed, so a frame's value does
        not depend on its position, on chunking or on ``n_jobs``.
    n_jobs : int, default=None
        Parallel jobs over chunks of frames (joblib).

    Attributes
    ----------
    feature_names_out_ : ndarray of str
        ``["y_gp"]``.

    Notes
    -----
    A frame with fewer than ``min_inliers`` finite points, or no acceptable
    plane, gives NaN. Non-finite cloud points are ignored.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import SensorRecording
    >>> from skautomata.perception import GroundPlaneSignal
    >>> a, b = np.meshgrid(np.arange(0.125, 10, 0.25), np.arange(-4.875, 5, 0.25))
    >>> ground = np.column_stack([a.ravel(), b.ravel(), np.zeros(a.size)])
    >>> rec = SensorRecording(time=np.zeros(1), scans=np.full((1, 181), 8.0),
    ...                       scan_angles=np.linspace(-np.pi / 2, np.pi / 2, 181),
    ...                       max_range=8.0, clouds=[ground])
    >>> GroundPlaneSignal().fit_transform(rec)
    array([[1600.]])
    """

    _signal_names = ("y_gp",)

    def __init__(self, *, cell_size=0.25, x_range=(0.0, 10.0), y_range=(-8.0, 8.0),
                 d_max=0.2, n_iter=100, max_tilt=25.0, min_inliers=30,
                 random_state=0, n_jobs=None):
        self.cell_size = cell_size
        self.x_range = x_range
        self.y_range = y_range
        self.d_max = d_max
        self.n_iter = n_iter
        self.max_tilt = max_tilt
        self.min_inliers = min_inliers
        self.random_state = random_state
        self.n_jobs = n_jobs
