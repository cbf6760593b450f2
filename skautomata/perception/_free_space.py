"""Signal y_fs, laser free space (Sec. 2.3.4): its value in one frame.

Layering: a signal module -- it imports only :mod:`._geometry`, the frame loop
(:mod:`._frame`) calls it and :class:`~._transformers.FreeSpaceSignal` wraps it.
"""

from __future__ import annotations

import numpy as np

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
