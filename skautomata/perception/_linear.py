"""Signal y_ls, linear structures (Sec. 2.3.3)."""

from __future__ import annotations

from ._base import FrameSignalTransformer
from ._geometry import strongest_line


def linear_structure(obstacles, *, line_n_iter, line_score, seed):
    """Cells on the strongest line of the obstacle grid collapsed onto the plane.

    ``obstacles`` is the boolean voxel grid of :func:`obstacle_grid`; it is
    summed along the vertical into ``g_xy`` and a RANSAC line is fitted over
    the occupied cells of ``g_xy``.
    """
    columns = obstacles.sum(axis=2)
    return strongest_line(columns, n_iter=line_n_iter,
                          weighted=(line_score == "column_sum"), seed=seed)


class LinearStructureSignal(FrameSignalTransformer):
    """Linear structures ``y_ls`` such as fences, walls and hedges (Sec. 2.3.3).

    The obstacle voxel grid of :class:`ObstacleSignal` is collapsed onto the
    ground plane by summing occupied voxels along the vertical; RANSAC lines
    through pairs of occupied cells are scored by the cells they intersect,
    and the signal is the score of the strongest line.

    Parameters
    ----------
    voxel_size : float, default=0.25
        Side of a voxel (and of a collapsed cell), metres.
    x_range : tuple of float, default=(0.0, 10.0)
        Forward extent of the grid, metres.
    y_range : tuple of float, default=(-8.0, 8.0)
        Lateral extent of the grid, metres.
    max_height : float, default=3.0
        Top of the grid above the plane, metres.
    d_max : float, default=0.2
        Minimal obstacle height; RANSAC plane inlier distance.
    n_iter : int, default=100
        RANSAC plane hypotheses per frame.
    max_tilt : float, default=25.0
        Plane hypotheses tilted more than this (degrees) are rejected.
    min_inliers : int, default=30
        Minimal inliers of a plane.
    use_laser : bool, default=True
        Add the laser returns to the stereo points.
    line_n_iter : int, default=200
        RANSAC line hypotheses; if the occupied cells form at most this many
        pairs, every pair is tried.
    line_score : {"cells", "column_sum"}, default="cells"
        Count the occupied cells a line intersects, or sum their column
        counts ``g_xy`` (which favours tall structures).
    random_state : int, RandomState instance or None, default=0
        Seeds both RANSAC fits (same seed for every frame).
    n_jobs : int, default=None
        Parallel jobs over chunks of frames (joblib).

    Attributes
    ----------
    feature_names_out_ : ndarray of str
        ``["y_ls"]``.

    Notes
    -----
    A frame without obstacles gives 0.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import SensorRecording
    >>> from skautomata.perception import LinearStructureSignal
    >>> y = np.linspace(-4.9, 4.9, 200)
    >>> wall = np.column_stack([np.full(200, 6.1), y, np.full(200, 1.1)])
    >>> rec = SensorRecording(time=np.zeros(1), scans=np.full((1, 181), 8.0),
    ...                       scan_angles=np.linspace(-np.pi / 2, np.pi / 2, 181),
    ...                       max_range=8.0, clouds=[wall])
    >>> LinearStructureSignal().fit_transform(rec)
    array([[40.]])
    """

    _signal_names = ("y_ls",)

    def __init__(self, *, voxel_size=0.25, x_range=(0.0, 10.0), y_range=(-8.0, 8.0),
                 max_height=3.0, d_max=0.2, n_iter=100, max_tilt=25.0, min_inliers=30,
                 use_laser=True, line_n_iter=200, line_score="cells",
                 random_state=0, n_jobs=None):
        self.voxel_size = voxel_size
        self.x_range = x_range
        self.y_range = y_range
        self.max_height = max_height
        self.d_max = d_max
        self.n_iter = n_iter
        self.max_tilt = max_tilt
        self.min_inliers = min_inliers
        self.use_laser = use_laser
        self.line_n_iter = line_n_iter
        self.line_score = line_score
        self.random_state = random_state
        self.n_jobs = n_jobs
