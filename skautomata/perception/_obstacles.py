"""Signal y_o, obstacles (Sec. 2.3.2): the voxel grid of one frame.

Layering: a signal module -- it imports only :mod:`._geometry`, the frame loop
(:mod:`._frame`) calls it and :class:`~._transformers.ObstacleSignal` wraps it.
"""

from __future__ import annotations

import numpy as np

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
