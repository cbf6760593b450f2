"""The perception transformers: their estimator base and one transformer per signal.

:class:`FrameSignalTransformer` checks the parameters and the recordings and
hands the frames to the frame loop; :class:`GroundPlaneSignal`,
:class:`ObstacleSignal`, :class:`LinearStructureSignal`,
:class:`FreeSpaceSignal` and :class:`VegetationPermeabilitySignal` each give
one signal (all five together: :class:`~._signals.PerceptionSignals`).

Layering: the layer above the frame loop -- it builds on :mod:`._frame` and the
primitives of :mod:`._base`, and only :mod:`._signals` and the package import it.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from .._atomic import keeps_previous_fit
from .._sklearn_compat import fit_context
from ._base import DEFAULTS, PARAMETER_CONSTRAINTS, as_recordings, check_grid_sizes
from ._frame import fit_class_models, signals_of_frames


class FrameSignalTransformer(TransformerMixin, BaseEstimator):
    """Base of the perception transformers: one row of signals per frame.

    Subclasses declare ``_signal_names`` and store their parameters; anything
    they do not expose takes its value from :data:`DEFAULTS`.
    """

    _signal_names: tuple = ()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        params = cls._get_param_names()
        cls._parameter_constraints = {p: PARAMETER_CONSTRAINTS.get(p, "no_validation")
                                      for p in params}

    # -- configuration -------------------------------------------------------
    def _names(self):
        """Output columns."""
        return tuple(self._signal_names)

    def _computed_names(self):
        """The signals among the output columns."""
        return self._names()

    def _config(self):
        cfg = dict(DEFAULTS)
        params = self.get_params(deep=False)
        for key in DEFAULTS:
            if key in params:
                cfg[key] = params[key]
        if "vp_summary" in params:
            cfg["summary"] = params["vp_summary"]
        for key in ("x_range", "y_range"):
            low, high = (float(v) for v in cfg[key])
            if not (high > low and np.isfinite(low) and np.isfinite(high)):
                raise ValueError(f"{key} must be (low, high) with finite low < high, "
                                 f"got {cfg[key]!r}")
            cfg[key] = (low, high)
        check_grid_sizes(cfg, self._computed_names())
        return cfg

    def _seed(self):
        rs = self.get_params(deep=False).get("random_state", 0)
        return int(check_random_state(rs).randint(np.iinfo(np.int32).max))

    # -- estimator API -------------------------------------------------------
    @keeps_previous_fit
    @fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Check the parameters and ``X``; fit the permeability class models.

        Parameters
        ----------
        X : SensorRecording or list of SensorRecording
            Raw frames.
        y : ignored
            Accepted for pipelines (e.g. the true zone of each frame).

        Returns
        -------
        self : object
        """
        recordings = as_recordings(X)
        self._cfg_ = self._config()
        if "y_vp" in self._computed_names():
            self.class_models_ = fit_class_models(recordings, self._cfg_)
        self.feature_names_out_ = np.asarray(self._names(), dtype=object)
        return self

    def transform(self, X):
        """Compute the signals of every frame.

        Parameters
        ----------
        X : SensorRecording or list of SensorRecording
            Raw frames.

        Returns
        -------
        signals : ndarray of shape (n_frames, n_signals)
            One row per frame in order; NaN where a frame cannot give a value
            (see the class notes).
        """
        check_is_fitted(self)
        recordings = as_recordings(X)
        extra = self._extra_columns(recordings)   # fails early, before the signals
        signals = signals_of_frames(recordings, self._computed_names(), self._cfg_,
                                    getattr(self, "class_models_", None), self._seed(),
                                    self.get_params(deep=False).get("n_jobs"))
        return signals if extra is None else np.hstack([signals, extra])

    def _extra_columns(self, recordings):
        return None

    def get_feature_names_out(self, input_features=None):
        """Names of the signals, e.g. ``["y_gp", "y_o", ...]``.

        Parameters
        ----------
        input_features : ignored
            The input is a recording, not named columns.

        Returns
        -------
        feature_names_out : ndarray of str objects
        """
        check_is_fitted(self)
        return self.feature_names_out_.copy()

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = False
        tags.input_tags.allow_nan = True
        tags.requires_fit = True
        tags.non_deterministic = False
        return tags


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


class FreeSpaceSignal(FrameSignalTransformer):
    """Laser free space ``y_fs``: the area spanned by each scan (Sec. 2.3.4).

    Each pair of adjacent beams ``l_i, l_{i+1}`` spans a triangle with the
    scanner; its area is Heron's formula of the sides ``l_i``, ``l_{i+1}`` and
    ``d_i = |p_i - p_{i+1}|`` (computed in Kahan's numerically stable form),
    and ``y_fs`` is the sum over the scan.

    Parameters
    ----------
    no_return : {"max_range", "zero"}, default="max_range"
        Length given to a beam that hit nothing (reading at or beyond the
        recording's ``max_range``): ``max_range`` or 0.
    n_jobs : int, default=None
        Parallel jobs over chunks of frames (joblib).

    Attributes
    ----------
    feature_names_out_ : ndarray of str
        ``["y_fs"]``.

    Notes
    -----
    With the default an all-no-return scan gives the full sector area
    ``max_range**2 / 2 * sum(sin(diff(angles)))``, not NaN: the laser saw no
    obstacle within range. NaN readings leave out their two triangles; a scan
    of NaN readings gives NaN.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import SensorRecording
    >>> from skautomata.perception import FreeSpaceSignal
    >>> angles = np.linspace(-np.pi / 2, np.pi / 2, 361)
    >>> rec = SensorRecording(time=np.zeros(1), scans=np.full((1, 361), 4.0),
    ...                       scan_angles=angles, max_range=8.0,
    ...                       clouds=[np.zeros((0, 3))])
    >>> area = FreeSpaceSignal().fit_transform(rec)[0, 0]
    >>> bool(np.isclose(area, 0.5 * 4.0**2 * 360 * np.sin(np.pi / 360)))
    True
    """

    _signal_names = ("y_fs",)

    def __init__(self, *, no_return="max_range", n_jobs=None):
        self.no_return = no_return
        self.n_jobs = n_jobs


class VegetationPermeabilitySignal(FrameSignalTransformer):
    """Vegetation permeability ``y_vp`` from the laser scan (Sec. 2.3.5).

    Each laser return gets the eigenvalues ``l1 >= l2`` of the covariance of
    its neighbours in the scan plane (Lalonde et al., 2006 saliency: scatter
    vs linear/surface) and is classified foliage (permeable) or solid by
    maximum likelihood under two Gaussian models of ``(log10(l2/l1),
    log10(sqrt(l2)))``. The signal summarises the permeable returns.

    Parameters
    ----------
    radius : float, default=0.5
        Neighbours of a return are the returns within this distance (metres).
    max_half_window : int, default=60
        Neighbours are searched among at most this many beams on each side.
    min_neighbours : int, default=5
        Returns with fewer neighbours (itself included) are not classified.
    class_models : {"auto", "labels", "default"}, default="auto"
        ``"labels"`` fits the two models in :meth:`fit` from the recording's
        ``scan_labels`` (foliage vs trunk, structure, person); ``"default"``
        uses :data:`DEFAULT_MODELS`; ``"auto"`` fits when labels exist and
        falls back to the defaults otherwise.
    summary : {"share", "count"}, default="share"
        Share of classified returns that are permeable, or their number.
    n_jobs : int, default=None
        Parallel jobs over chunks of frames (joblib).

    Attributes
    ----------
    class_models_ : PermeabilityModels
        The models used, with ``source`` telling where they came from.
    feature_names_out_ : ndarray of str
        ``["y_vp"]``.

    Notes
    -----
    The region of interest is the whole scan: every return short of the
    laser's maximum range. With ``summary="share"`` a scan without classifiable returns (open field,
    every beam at max range) gives NaN; with ``"count"`` it gives 0.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import SensorRecording
    >>> from skautomata.perception import VegetationPermeabilitySignal
    >>> angles = np.linspace(-np.pi / 2, np.pi / 2, 361)
    >>> wall = 4.0 / np.maximum(np.cos(angles), 0.5)   # the wall x = 4 m
    >>> scans = np.stack([np.minimum(wall, 8.0)])
    >>> rec = SensorRecording(time=np.zeros(1), scans=scans, scan_angles=angles,
    ...                       max_range=8.0, clouds=[np.zeros((0, 3))])
    >>> VegetationPermeabilitySignal().fit_transform(rec)
    array([[0.]])
    """

    _signal_names = ("y_vp",)

    def __init__(self, *, radius=0.5, max_half_window=60, min_neighbours=5,
                 class_models="auto", summary="share", n_jobs=None):
        self.radius = radius
        self.max_half_window = max_half_window
        self.min_neighbours = min_neighbours
        self.class_models = class_models
        self.summary = summary
        self.n_jobs = n_jobs
