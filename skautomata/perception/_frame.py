"""The frame loop: the signals of every frame, sharing the plane fit and the voxel grid.

Layering: this module sits above the signal modules and below the
transformers -- it calls every signal module and :mod:`._base`, and only the
transformer base :class:`~._transformers.FrameSignalTransformer` calls it.
"""

from __future__ import annotations

import numpy as np
from joblib import Parallel, delayed, effective_n_jobs

from .._warnings import warn
from ._base import _frame_items
from ._free_space import free_space
from ._geometry import NOMINAL_GROUND, fit_plane_ransac, plane_coordinates
from ._ground import visible_ground
from ._linear import linear_structure
from ._obstacles import obstacle_grid
from ._permeability import (DEFAULT_MODELS, fit_permeability_models,
                            permeability, saliency_features)


def _finite_cloud(cloud):
    cloud = np.asarray(cloud, dtype=np.float64).reshape(-1, 3)
    finite = np.isfinite(cloud.sum(axis=1))    # NaN or inf in any coordinate
    return cloud if finite.all() else cloud[finite]


def _laser_xyz(ranges, angles, max_range, laser_height):
    hit = np.isfinite(ranges) & (ranges < max_range) & (ranges > 0)
    r, a = ranges[hit], angles[hit]
    return np.column_stack([r * np.cos(a), r * np.sin(a), np.full(r.shape, laser_height)])


def frame_signals(item, names, cfg, models, seed):
    """Values of the signals ``names`` for one frame ``item``."""
    ranges, angles, max_range, laser_height, cloud = item
    out = {}
    if {"y_gp", "y_o", "y_ls"} & set(names):
        cloud = _finite_cloud(cloud)
        plane = fit_plane_ransac(cloud, n_iter=cfg["n_iter"], threshold=cfg["d_max"],
                                 max_tilt=cfg["max_tilt"],
                                 min_inliers=cfg["min_inliers"], seed=seed)
        ground = plane if plane is not None else NOMINAL_GROUND
        coords = plane_coordinates(cloud, ground)
        if "y_gp" in names:
            out["y_gp"] = visible_ground(coords if plane is not None else None,
                                         x_range=cfg["x_range"], y_range=cfg["y_range"],
                                         cell_size=cfg["cell_size"], d_max=cfg["d_max"])
        if {"y_o", "y_ls"} & set(names):
            if cfg["use_laser"]:
                laser = plane_coordinates(
                    _laser_xyz(ranges, angles, max_range, laser_height), ground)
                coords = tuple(np.concatenate(pair) for pair in zip(coords, laser))
            grid = obstacle_grid(coords, x_range=cfg["x_range"], y_range=cfg["y_range"],
                                 voxel_size=cfg["voxel_size"],
                                 max_height=cfg["max_height"], d_max=cfg["d_max"])
            out["y_o"] = float(np.count_nonzero(grid))
            if "y_ls" in names:
                out["y_ls"] = linear_structure(grid, line_n_iter=cfg["line_n_iter"],
                                               line_score=cfg["line_score"],
                                               seed=seed + 1)
    if "y_fs" in names:
        out["y_fs"] = free_space(ranges, angles, max_range, no_return=cfg["no_return"])
    if "y_vp" in names:
        feats = saliency_features(ranges, angles, max_range,
                                  max_half_window=cfg["max_half_window"], radius=cfg["radius"],
                                  min_neighbours=cfg["min_neighbours"])
        out["y_vp"] = permeability(feats, models, summary=cfg["summary"])
    return [out[n] for n in names]


def frame_block(items, start, names, cfg, models, seed):
    """Signals of consecutive frames as an array of shape (len(items), len(names))."""
    result = np.empty((len(items), len(names)))
    for k, item in enumerate(items):
        try:
            result[k] = frame_signals(item, names, cfg, models, seed)
        except Exception as exc:  # name the frame; bad data is handled upstream
            raise RuntimeError(f"frame {start + k}: {exc}") from exc
    return result


def signals_of_frames(recordings, names, cfg, models, seed, n_jobs=None):
    """Signals ``names`` of every frame of ``recordings``, shape (n_frames, len(names)).

    With more than one job, chunks of consecutive frames are computed in
    threads: the numba kernels release the GIL and frames need no pickling.
    """
    items = _frame_items(recordings)
    n_workers = min(effective_n_jobs(n_jobs), max(1, len(items)))
    if n_workers == 1 or len(items) < 2:
        return frame_block(items, 0, names, cfg, models, seed)
    bounds = np.linspace(0, len(items), 4 * n_workers + 1).astype(int)
    blocks = Parallel(n_jobs=n_workers, prefer="threads")(
        delayed(frame_block)(items[a:b], a, names, cfg, models, seed)
        for a, b in zip(bounds[:-1], bounds[1:]) if b > a)
    return np.vstack(blocks)


def fit_class_models(recordings, cfg):
    """Permeability class models for ``cfg["class_models"]`` (see the signal)."""
    mode = cfg["class_models"]
    if mode == "default":
        return DEFAULT_MODELS
    labelled = [r for r in recordings if r.scan_labels is not None]
    if not labelled:
        if mode == "labels":
            raise ValueError("class_models='labels' needs recordings with scan_labels")
        return DEFAULT_MODELS
    feats, labels = [], []
    for rec in labelled:
        angles = np.asarray(rec.scan_angles, dtype=np.float64)
        scans = np.asarray(rec.scans, dtype=np.float64)
        for i in range(len(rec)):
            feats.append(saliency_features(
                scans[i], angles, float(rec.max_range), max_half_window=cfg["max_half_window"],
                radius=cfg["radius"], min_neighbours=cfg["min_neighbours"]))
            labels.append(np.asarray(rec.scan_labels[i]))
    models = fit_permeability_models(np.vstack(feats), np.concatenate(labels))
    if models is None:
        if mode == "labels":
            raise ValueError("too few labelled foliage or solid returns to fit "
                             "the permeability models")
        warn("too few labelled foliage or solid returns; using the "
             "default permeability models", UserWarning)
        return DEFAULT_MODELS
    return models
