"""All five perception signals of Sec. 2.3 in one transformer.

Layering: a transformer on the top layer -- it subclasses
:class:`~._transformers.FrameSignalTransformer`, and only :mod:`._signal_table`
and the package import it.
"""

from __future__ import annotations

import numpy as np

from ._base import SIGNAL_NAMES
from ._transformers import FrameSignalTransformer


class PerceptionSignals(FrameSignalTransformer):
    """The five perception signals of Sec. 2.3 from raw laser and stereo frames.

    One row per frame with the columns ``y_gp`` (visible ground cells),
    ``y_o`` (occupied obstacle voxels), ``y_ls`` (cells on the strongest
    line), ``y_fs`` (laser free space, m^2) and ``y_vp`` (share of permeable
    laser returns). The plane fit and the voxel grid are computed once per
    frame and shared. See :class:`GroundPlaneSignal`, :class:`ObstacleSignal`,
    :class:`LinearStructureSignal`, :class:`FreeSpaceSignal` and
    :class:`VegetationPermeabilitySignal` for each signal and its bad-frame
    value.

    Parameters
    ----------
    signals : list of str or None, default=None
        Subset and order of the columns; ``None`` for all five in the order
        above.
    cell_size : float, default=0.25
        Ground grid cell, metres.
    voxel_size : float, default=0.25
        Obstacle voxel, metres.
    x_range : tuple of float, default=(0.0, 10.0)
        Forward extent of the grids, metres.
    y_range : tuple of float, default=(-8.0, 8.0)
        Lateral extent of the grids, metres.
    max_height : float, default=3.0
        Top of the obstacle grid above the plane, metres.
    d_max : float, default=0.2
        ``D_max``, the ground/obstacle height threshold and RANSAC inlier distance.
    n_iter : int, default=100
        RANSAC plane hypotheses per frame.
    max_tilt : float, default=25.0
        Plane hypotheses tilted more than this (degrees) are rejected.
    min_inliers : int, default=30
        Minimal inliers of a plane.
    use_laser : bool, default=True
        Laser returns join the stereo points in the obstacle grid.
    line_n_iter : int, default=200
        RANSAC line hypotheses per frame.
    line_score : {"cells", "column_sum"}, default="cells"
        How a line is scored on the collapsed obstacle grid.
    no_return : {"max_range", "zero"}, default="max_range"
        Length of a no-return beam in the free-space area.
    radius : float, default=0.5
        Radius of the permeability neighbourhoods, metres.
    max_half_window : int, default=60
        At most this many beams on each side are searched for neighbours.
    min_neighbours : int, default=5
        Minimal neighbourhood size for a return to be classified.
    class_models : {"auto", "labels", "default"}, default="auto"
        Where the permeability class models come from.
    vp_summary : {"share", "count"}, default="share"
        ``y_vp`` as share or number of permeable returns.
    add_moving : bool, default=False
        Append the recording's discrete motion input as a last column
        ``moving`` (1 moving, 0 standing still), so that a pipeline from raw
        frames can hand it to an automaton as input ``v``.
    random_state : int, RandomState instance or None, default=0
        Seeds both RANSAC fits; every frame uses the same seed.
    n_jobs : int, default=None
        Parallel jobs over chunks of frames (joblib).

    Attributes
    ----------
    class_models_ : PermeabilityModels
        Permeability class models (when ``y_vp`` is computed).
    feature_names_out_ : ndarray of str
        The column names.

    Notes
    -----
    ``X`` is a :class:`~skautomata.datasets.SensorRecording` or a list of
    them. scikit-learn's cross-validation works on a recording directly:
    ``indexable`` accepts it (it has ``__len__`` and ``__getitem__``) and
    ``_safe_indexing`` turns a fold's indices into a list of one-frame
    recordings, which every perception transformer accepts. Split by tour
    with ``groups=recording.sequence_id``. Each frame's value depends only on
    that frame and ``random_state``, never on its position, the fold or
    ``n_jobs``.

    See Also
    --------
    skautomata.datasets.load_orchard_signals : the signals of simulated tours,
        pre-computed.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import SensorRecording
    >>> from skautomata.perception import PerceptionSignals
    >>> a, b = np.meshgrid(np.arange(0.125, 10, 0.25), np.arange(-4.875, 5, 0.25))
    >>> ground = np.column_stack([a.ravel(), b.ravel(), np.zeros(a.size)])
    >>> angles = np.linspace(-np.pi / 2, np.pi / 2, 361)
    >>> rec = SensorRecording(time=np.arange(2.0), scans=np.full((2, 361), 8.0),
    ...                       scan_angles=angles, max_range=8.0,
    ...                       clouds=[ground, np.zeros((0, 3))])
    >>> signals = PerceptionSignals().set_output(transform="pandas")
    >>> table = signals.fit_transform(rec)
    >>> list(table.columns)
    ['y_gp', 'y_o', 'y_ls', 'y_fs', 'y_vp']
    >>> table["y_gp"].tolist()      # the empty cloud has no plane
    [1600.0, nan]
    """

    def __init__(self, signals=None, *, cell_size=0.25, voxel_size=0.25,
                 x_range=(0.0, 10.0), y_range=(-8.0, 8.0), max_height=3.0, d_max=0.2,
                 n_iter=100, max_tilt=25.0, min_inliers=30, use_laser=True,
                 line_n_iter=200, line_score="cells", no_return="max_range",
                 radius=0.5, max_half_window=60, min_neighbours=5, class_models="auto",
                 vp_summary="share", add_moving=False, random_state=0, n_jobs=None):
        self.signals = signals
        self.cell_size = cell_size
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
        self.no_return = no_return
        self.radius = radius
        self.max_half_window = max_half_window
        self.min_neighbours = min_neighbours
        self.class_models = class_models
        self.vp_summary = vp_summary
        self.add_moving = add_moving
        self.random_state = random_state
        self.n_jobs = n_jobs

    def _names(self):
        return self._signal_columns() + (("moving",) if self.add_moving else ())

    def _signal_columns(self):
        if self.signals is None:
            return SIGNAL_NAMES
        names = tuple(self.signals)
        unknown = [n for n in names if n not in SIGNAL_NAMES]
        if unknown or not names or len(set(names)) != len(names):
            raise ValueError(f"signals must be distinct names among {SIGNAL_NAMES}, "
                             f"got {self.signals!r}")
        return names

    def _computed_names(self):
        return self._signal_columns()

    def _extra_columns(self, recordings):
        if not self.add_moving:
            return None
        if any(r.moving is None for r in recordings):
            raise ValueError("add_moving=True needs recordings with a 'moving' input")
        return np.concatenate([np.asarray(r.moving, dtype=float)
                               for r in recordings])[:, None]
