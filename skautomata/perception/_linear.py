"""Signal y_ls, linear structures (Sec. 2.3.3): its value in one frame.

Layering: a signal module -- it imports only :mod:`._geometry`, the frame loop
(:mod:`._frame`) calls it and :class:`~._transformers.LinearStructureSignal` wraps it.
"""

from __future__ import annotations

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
