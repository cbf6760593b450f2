"""Signal y_fs, laser free space (Sec. 2.3.4)."""

from __future__ import annotations

import numpy as np

from ._base import FrameSignalTransformer
from ._geometry import heron_areas


def free_space(ranges, angles, max_range, *, no_return):
    """Area swept by one scan: Heron areas of the triangles of adjacent beams.

    Readings at or above ``max_range`` (and ``+inf``) are no-returns: they count
    as ``max_range`` (``no_return="max_range"``, the beam saw free space at
    least that far) or as 0 (``"zero"``, only measured space counts). Negative
    readings are clipped to 0. A NaN reading is invalid: the two triangles it
    belongs to are left out; NaN when every triangle is left out.
    """
    r = np.asarray(ranges, dtype=np.float64)
    r = np.where(r >= max_range, max_range if no_return == "max_range" else 0.0,
                 np.maximum(r, 0.0))
    x, y = r * np.cos(angles), r * np.sin(angles)
    d = np.hypot(np.diff(x), np.diff(y))
    areas = heron_areas(r[:-1], r[1:], d)
    valid = ~np.isnan(areas)
    if not valid.any():
        return np.nan
    return float(areas[valid].sum())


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
