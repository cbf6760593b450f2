"""Signal y_gp, visible ground plane (Sec. 2.3.1): its value in one frame.

Layering: a signal module -- it imports only :mod:`._geometry`, the frame loop
(:mod:`._frame`) calls it and :class:`~._transformers.GroundPlaneSignal` wraps it.
"""

from __future__ import annotations

import numpy as np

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
