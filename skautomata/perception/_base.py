"""Shared primitives of the perception transformers.

Signal names, every parameter's constraint and default, the grid-size check
and the validation of the input: the transformers take raw recordings
(:class:`~skautomata.datasets.SensorRecording`) instead of arrays and give one
row per frame. ``X`` may also be a list or tuple of recordings: they are taken
one after the other. This is also what scikit-learn's cross-validation
produces, because ``_safe_indexing`` indexes a non-array container element by
element (a list of one-frame recordings).

Layering: this is the bottom layer with :mod:`._geometry` -- it imports no other
module of the package, and the frame loop (:mod:`._frame`) and the transformers
(:mod:`._transformers`, :mod:`._signals`) build on it.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np

from .._sklearn_compat import Interval, StrOptions
from ..datasets import SensorRecording

#: Names of the five perception signals (Sec. 2.3) in the column order of
#: :class:`~skautomata.perception.PerceptionSignals`: ground plane, obstacle,
#: linear structure, free space and vegetation permeability.
SIGNAL_NAMES = ("y_gp", "y_o", "y_ls", "y_fs", "y_vp")

#: Every parameter any perception transformer knows, with its constraint.
PARAMETER_CONSTRAINTS = {
    "cell_size": [Interval(Real, 0, None, closed="neither")],
    "voxel_size": [Interval(Real, 0, None, closed="neither")],
    "x_range": [tuple, list],
    "y_range": [tuple, list],
    "max_height": [Interval(Real, 0, None, closed="neither")],
    "d_max": [Interval(Real, 0, None, closed="neither")],
    "n_iter": [Interval(Integral, 1, None, closed="left")],
    "max_tilt": [Interval(Real, 0, 90, closed="right")],
    "min_inliers": [Interval(Integral, 3, None, closed="left")],
    "use_laser": ["boolean"],
    "line_n_iter": [Interval(Integral, 1, None, closed="left")],
    "line_score": [StrOptions({"cells", "column_sum"})],
    "no_return": [StrOptions({"max_range", "zero"})],
    "max_half_window": [Interval(Integral, 1, None, closed="left")],
    "radius": [Interval(Real, 0, None, closed="neither")],
    "min_neighbours": [Interval(Integral, 2, None, closed="left")],
    "class_models": [StrOptions({"auto", "labels", "default"})],
    "summary": [StrOptions({"share", "count"})],
    "vp_summary": [StrOptions({"share", "count"})],
    "signals": [None, tuple, list],
    "add_moving": ["boolean"],
    "random_state": ["random_state"],
    "n_jobs": [None, Integral],
}

#: Defaults used for parameters a transformer does not expose.
DEFAULTS = {
    "cell_size": 0.25, "voxel_size": 0.25, "x_range": (0.0, 10.0),
    "y_range": (-8.0, 8.0), "max_height": 3.0, "d_max": 0.2, "n_iter": 100,
    "max_tilt": 25.0, "min_inliers": 30, "use_laser": True, "line_n_iter": 200,
    "line_score": "cells", "no_return": "max_range", "max_half_window": 60,
    "radius": 0.5, "min_neighbours": 5, "class_models": "auto", "summary": "share",
}


#: Largest grid (cells of the ground grid, voxels of the obstacle grid) a frame may allocate.
MAX_GRID_CELLS = 50_000_000


def _axis_cells(value_range, size):
    """Cells of width ``size`` over ``value_range``, as a float (no overflow)."""
    return max(1.0, np.ceil((value_range[1] - value_range[0]) / size - 1e-9))


def check_grid_sizes(cfg, names):
    """Refuse grids that would not fit in memory, naming the parameter to change.

    The ground grid (``y_gp``) has ``cell_size`` cells over ``x_range`` x
    ``y_range``; the obstacle grid (``y_o``, ``y_ls``) ``voxel_size`` voxels
    over ``x_range`` x ``y_range`` x ``(0, max_height)``. Either may hold at
    most :data:`MAX_GRID_CELLS` cells.

    Raises
    ------
    ValueError
        Naming the grid, its size and the parameter that makes it too large.
    """
    grids = []
    if "y_gp" in names:
        grids.append(("ground grid", "cell_size", cfg["cell_size"],
                      {"x_range": cfg["x_range"], "y_range": cfg["y_range"]}))
    if {"y_o", "y_ls"} & set(names):
        grids.append(("obstacle voxel grid", "voxel_size", cfg["voxel_size"],
                      {"x_range": cfg["x_range"], "y_range": cfg["y_range"],
                       "max_height": (0.0, cfg["max_height"])}))
    for grid, size_name, size, axes in grids:
        counts = {axis: _axis_cells(r, size) for axis, r in axes.items()}
        total = float(np.prod(list(counts.values())))
        if total <= MAX_GRID_CELLS:
            continue
        widest = max(counts, key=counts.get)
        culprit = (f"{size_name}={size!r} is too small" if min(counts.values()) > 1000 else
                   f"{widest}={cfg.get(widest, axes[widest])!r} is too wide")
        shape = " x ".join(f"{c:.3g}" for c in counts.values())
        raise ValueError(f"{culprit}: the {grid} would have {shape} = {total:.3g} cells "
                         f"per frame (at most {MAX_GRID_CELLS:.3g}); increase {size_name} or "
                         f"narrow {', '.join(axes)}")


def as_recordings(X):
    """Check ``X`` and return it as a list of validated recordings.

    Raises
    ------
    TypeError
        ``X`` is not a recording or a sequence of recordings.
    ValueError
        A recording is malformed; the message names the frame (counted over
        the whole of ``X``).
    """
    recordings = [X] if isinstance(X, SensorRecording) else X
    if not isinstance(recordings, (list, tuple)) or not all(
            isinstance(r, SensorRecording) for r in recordings):
        raise TypeError(
            "X must be a SensorRecording or a list of SensorRecording objects, "
            f"got {type(X).__name__}")
    start = 0
    for rec in recordings:
        try:
            for i, cloud in enumerate(rec.clouds):
                try:
                    cloud = np.asarray(cloud)
                except (TypeError, ValueError) as exc:
                    raise ValueError(f"frame {i}: point cloud is not an array ({exc})")
                if not (np.issubdtype(cloud.dtype, np.number) or cloud.size == 0):
                    raise ValueError(f"frame {i}: point cloud is not numeric "
                                     f"(dtype {cloud.dtype})")
            rec.validate()
            if not np.issubdtype(np.asarray(rec.scans).dtype, np.number):
                raise ValueError("scans are not numeric")
        except ValueError as exc:
            msg = str(exc)
            if msg.startswith("frame "):
                local, rest = msg[6:].split(":", 1)
                msg = f"frame {start + int(local)}:{rest}"
            raise ValueError(f"malformed recording: {msg}") from None
        start += len(rec)
    return list(recordings)


def _frame_items(recordings):
    """One ``(ranges, angles, max_range, laser_height, cloud)`` tuple per frame."""
    items = []
    for rec in recordings:
        angles = np.asarray(rec.scan_angles, dtype=np.float64)
        scans = np.asarray(rec.scans, dtype=np.float64)
        for i in range(len(rec)):
            items.append((scans[i], angles, float(rec.max_range),
                          float(rec.laser_height), rec.clouds[i]))
    return items
